"""The planner's view of the HCG: concepts, entities, process schemas and current states as a DomainModel."""

from __future__ import annotations

import re
from collections import defaultdict

from logos_shared.domain import DomainModel, Entity, Parameter, Predicate, Schema, TypeDef
from logos_shared.facts import Fact
from logos_shared.graph import NodeRecord, RelRecord

_CONSTRAINT = re.compile(r"^\s*(\S+)\s*(!=|=)\s*(\S+)\s*$")


class DomainModelError(ValueError):
    """The graph holds a schema the planner cannot read (named in the message)."""


def _fact(node: NodeRecord) -> Fact:
    return Fact(str(node.properties["predicate"]), tuple(str(a) for a in node.properties.get("args", [])))


def build_domain_model(nodes: list[NodeRecord], rels: list[RelRecord], name: str = "hcg") -> DomainModel:
    """Assemble a `DomainModel` from the domain subgraph read by `GraphStore.domain_subgraph`."""
    by_uuid = {n.uuid: n for n in nodes}
    out: dict[tuple[str, str], list[str]] = defaultdict(list)
    for rel in rels:
        out[(rel.type, rel.start)].append(rel.end)
    current = {(r.start, r.end) for r in rels if r.type == "HAS_STATE" and r.properties.get("current") is True}

    def parent_name(uuid: str) -> str | None:
        parents = sorted(by_uuid[p].properties["name"] for p in out[("IS_A", uuid)] if p in by_uuid)
        return parents[0] if parents else None

    types = []
    entities = []
    schemas = []
    facts = set()
    for node in nodes:
        name_ = str(node.properties.get("name", ""))
        if "Concept" in node.labels:
            types.append(TypeDef(name_, parent_name(node.uuid)))
        elif "Entity" in node.labels:
            kind = parent_name(node.uuid)
            if kind is not None:
                entities.append(Entity(name_, kind))
            for state in out[("HAS_STATE", node.uuid)]:
                if (node.uuid, state) in current and state in by_uuid:
                    facts.add(_fact(by_uuid[state]))
        elif "ProcessSchema" in node.labels:
            schemas.append(_schema(node, by_uuid, out, parent_name))
    predicates: dict[str, Predicate] = {}
    for schema in schemas:
        typed = {p.name: p.type for p in schema.parameters}
        for template in schema.requires + schema.requires_not + schema.causes + schema.deletes:
            if template.predicate not in predicates:
                params = tuple(Parameter(f"?x{i}", typed.get(a, "Object")) for i, a in enumerate(template.args))
                predicates[template.predicate] = Predicate(template.predicate, params)
    return DomainModel(
        name=name,
        types=tuple(sorted(types, key=lambda t: t.name)),
        predicates=tuple(sorted(predicates.values(), key=lambda p: p.name)),
        schemas=tuple(sorted(schemas, key=lambda s: s.name)),
        entities=tuple(sorted(entities, key=lambda e: e.name)),
        facts=tuple(sorted(facts)),
    )


def _schema(node: NodeRecord, by_uuid, out, parent_name) -> Schema:
    name = str(node.properties.get("action") or node.properties.get("name"))
    params = []
    for uuid in out[("HAS_PARAMETER", node.uuid)]:
        param = by_uuid.get(uuid)
        if param is None:
            continue
        kind = parent_name(uuid)
        if kind is None:
            raise DomainModelError(f"schema {name}: parameter {param.properties.get('name')} has no type (IS_A)")
        params.append((int(param.properties.get("index", 0)), Parameter(str(param.properties["name"]), kind)))
    distinct, equal = [], []
    for text in node.properties.get("constraints", []) or []:
        match = _CONSTRAINT.match(str(text))
        if match is None:
            raise DomainModelError(f"schema {name}: cannot read constraint {text!r} (expected '?a != ?b' or '?a = ?b')")
        (distinct if match[2] == "!=" else equal).append((match[1], match[3]))

    def templates(rel: str) -> tuple[Fact, ...]:
        return tuple(sorted(_fact(by_uuid[u]) for u in out[(rel, node.uuid)] if u in by_uuid))

    return Schema(
        name=name,
        parameters=tuple(p for _, p in sorted(params, key=lambda ip: ip[0])),
        requires=templates("REQUIRES"),
        requires_not=templates("REQUIRES_NOT"),
        causes=templates("CAUSES"),
        deletes=templates("DELETES"),
        distinct=tuple(distinct),
        equal=tuple(equal),
        cost=float(node.properties.get("cost", 1.0)),
        description=str(node.properties.get("description", "")),
    )
