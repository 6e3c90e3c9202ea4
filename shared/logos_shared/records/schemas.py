"""The domain model in the graph: process schemas, their typed parameters and state templates, the
type tree, the entities and the current state.

The one place where a `Schema` becomes records and records become a `Schema`:

- a ProcessSchema node (labels Process, ProcessSchema) with ``name``, ``action``, ``cost`` (default
  1), ``description`` and ``constraints`` (``"?a != ?b"`` or ``"?a = ?b"``);
- HAS_PARAMETER to one Parameter node per parameter (``name``, ``index``), which IS_A its type;
- REQUIRES / REQUIRES_NOT / CAUSES / DELETES to StateTemplate nodes (see `records.facts`);
- for ADL: ``cost_function`` (``"road-length(?from, ?to)"``), PRECONDITION to its formula and
  HAS_EFFECT to its conditional effects (see `records.formulas`, which also holds the layout of
  axioms and cost-function values). The `WORLD` entity of a scope whose plans have a general cost
  carries ``action_costs``.
"""

from __future__ import annotations

import re
import uuid as uuid_mod
from collections import defaultdict
from collections.abc import Callable, Iterable

from logos_shared.domain import Axiom, DomainModel, Entity, Parameter, Predicate, Schema, TypeDef
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, PropertyValue, RelRecord
from logos_shared.records import formulas
from logos_shared.records.formulas import HAS_PARAMETER, PARAMETER
from logos_shared.records._props import InvalidRecord, Props, put
from logos_shared.records.entities import CONCEPT, ENTITY, IS_A, Taxonomy, concept_uuid
from logos_shared.records.facts import POSITION, WORLD, current_facts, state_records, template_node

PROCESS = "Process"
SCHEMA = "ProcessSchema"

#: Relationship type from a process to its templates, by the `Schema` field it fills.
CONDITIONS = {"requires": "REQUIRES", "requires_not": "REQUIRES_NOT", "causes": "CAUSES", "deletes": "DELETES"}

ACTION_COSTS = "action_costs"
"""On the `WORLD` entity of a scope: its plans have a general cost (PDDL's ``total-cost``)."""

WORLD_TYPE = "_World"
"""The type of the `WORLD` entity in an imported scope."""

_CONSTRAINT = re.compile(r"^\s*(\S+)\s*(!=|=)\s*(\S+)\s*$")
_NAMESPACE = uuid_mod.UUID("0c6f4d1e-8a2b-4c3d-9e5f-7a1b2c3d4e5f")


class _Index:
    """Records indexed for reading: nodes by uuid and relationship ends by (type, start)."""

    def __init__(self, nodes: list[NodeRecord], rels: list[RelRecord]) -> None:
        self.by_uuid = {n.uuid: n for n in nodes}
        self.out: dict[tuple[str, str], list[str]] = defaultdict(list)
        for rel in rels:
            self.out[(rel.type, rel.start)].append(rel.end)
        self.taxonomy = Taxonomy(nodes, rels)
        self.adl = formulas.Reader(self.by_uuid, rels, self.taxonomy)

    def targets(self, rel: str, start: str) -> list[NodeRecord]:
        return [self.by_uuid[u] for u in self.out[(rel, start)] if u in self.by_uuid]


# ------------------------------------------------------------------------------------------ reading
def schema_of(node: NodeRecord, index: _Index) -> Schema:
    """The `Schema` of a ProcessSchema node; raises `InvalidRecord` naming what cannot be read."""
    props = Props(node)
    name = props.text("action", "") or props.text("name")
    distinct, equal = [], []
    for text in props.texts("constraints"):
        match = _CONSTRAINT.match(text)
        if match is None:
            raise InvalidRecord(name, "constraints", f"cannot read {text!r} (expected '?a != ?b' or '?a = ?b')")
        (distinct if match[2] == "!=" else equal).append((match[1], match[3]))
    conditions = {field: index.adl.facts(rel, node.uuid) for field, rel in CONDITIONS.items()}
    precondition = index.targets(formulas.PRECONDITION, node.uuid)
    cost_function = props.optional_text("cost_function")
    try:
        function = Fact.parse(cost_function) if cost_function else None
    except ValueError as exc:
        raise props.fail("cost_function", str(exc)) from exc
    return Schema(
        name=name,
        parameters=index.adl.parameters(HAS_PARAMETER, node.uuid, name),
        distinct=tuple(distinct),
        equal=tuple(equal),
        cost=props.number("cost", 1.0),
        description=props.text("description", ""),
        variant_of=props.text("variant_of", ""),
        precondition=index.adl.condition(precondition[0]) if precondition else None,
        effects=tuple(index.adl.effect(e) for e in index.adl.targets(formulas.HAS_EFFECT, node.uuid)),
        cost_function=function,
        **conditions,
    )


def domain_model(nodes: Iterable[NodeRecord], rels: Iterable[RelRecord], name: str = "hcg") -> DomainModel:
    """The `DomainModel` of a domain subgraph: Concepts, Entities, ProcessSchemas with their
    Parameters and StateTemplates, and the current States with their HAS_STATE links."""
    nodes, rels = list(nodes), list(rels)
    index = _Index(nodes, rels)
    types, entities, schemas, axioms, values = [], [], [], [], []
    action_costs = False
    for node in nodes:
        if CONCEPT in node.labels:
            types.append(TypeDef(Props(node).text("name"), index.taxonomy.type_of(node.uuid)))
        elif ENTITY in node.labels:
            kind = index.taxonomy.type_of(node.uuid)
            if kind is not None:
                entities.append((Props(node).integer("index", 0), Entity(Props(node).text("name"), kind)))
            action_costs = action_costs or (Props(node).text("name") == WORLD
                                            and node.properties.get(ACTION_COSTS) is True)
        elif SCHEMA in node.labels:
            schemas.append((Props(node).integer("index", 0), schema_of(node, index)))
        elif formulas.AXIOM in node.labels:
            axioms.append(index.adl.axiom(node))
        elif formulas.FUNCTION_VALUE in node.labels:
            values.append(formulas.value_of(node))
    schemas = [s for _, s in sorted(schemas, key=lambda i_s: (i_s[0], i_s[1].name))]
    entities = [e for _, e in sorted(entities, key=lambda i_e: (i_e[0], i_e[1].name))]
    owned = {r.end for r in rels if r.start in index.by_uuid and ENTITY in index.by_uuid[r.start].labels}
    facts = current_facts((n for n in nodes if n.uuid in owned), rels)
    return DomainModel(
        name=name,
        types=tuple(sorted(types, key=lambda t: t.name)),
        predicates=_predicates(schemas, axioms, facts, {e.name: e.type for e in entities}),
        schemas=tuple(schemas),
        entities=tuple(entities),
        facts=facts,
        axioms=tuple(a for _, a in sorted(axioms, key=lambda ia: ia[0])),
        values=tuple(sorted(values, key=lambda v: v.function)),
        action_costs=action_costs,
    )


def _predicates(schemas: list[Schema], axioms: list[tuple[int, Axiom]], facts: Iterable[Fact],
                kinds: dict[str, str]) -> tuple[Predicate, ...]:
    """Each predicate once, typed by its first use: the axioms' heads, the templates of the schemas
    (by name), then the current facts (a static predicate no schema tests). An argument takes the
    type of the schema parameter it names, else of the entity it names (a constant), else object."""
    predicates: dict[str, Predicate] = {}

    def note(fact: Fact, typed: dict[str, str]) -> None:
        if fact.predicate not in predicates:
            params = tuple(Parameter(f"?x{i}", typed.get(a) or kinds.get(a, "Object")) for i, a in enumerate(fact.args))
            predicates[fact.predicate] = Predicate(fact.predicate, params)

    for _, axiom in sorted(axioms, key=lambda ia: ia[0]):
        note(Fact(axiom.predicate, tuple(p.name for p in axiom.parameters)), {p.name: p.type for p in axiom.parameters})
    for schema in sorted(schemas, key=lambda s: s.name):
        typed = {p.name: p.type for p in schema.parameters}
        for template in schema.requires + schema.requires_not + schema.causes + schema.deletes:
            note(template, typed)
        for template in formulas.atoms(schema.precondition):
            note(template, typed)
        for effect in schema.effects:
            for template in formulas.effect_facts(effect):
                note(template, typed)
    for _, axiom in axioms:
        for template in formulas.atoms(axiom.condition):
            note(template, {})
    for fact in sorted(facts):
        note(fact, {})
    return tuple(sorted(predicates.values(), key=lambda p: p.name))


def domain_uuids(nodes: Iterable[NodeRecord]) -> dict[str, str]:
    """Name -> uuid of every Entity and ProcessSchema (what plans and states link to)."""
    return {Props(n).text("name"): n.uuid for n in nodes if ENTITY in n.labels or SCHEMA in n.labels}


# ------------------------------------------------------------------------------------------ writing
Uuid = Callable[[str], str]
"""Gives the uuid of a node from a key naming it (``schema:Grasp``, ``param:Grasp:?b``, ...)."""


def scoped_uuid(scope: str) -> Uuid:
    """Stable uuids for the nodes of a scope: writing the same model twice writes the same nodes."""
    return lambda key: str(uuid_mod.uuid5(_NAMESPACE, f"{scope}|{key}"))


def schema_records(schema: Schema, uid: Uuid, concept_uuids: dict[str, str], scope: str = "",
                   index: int | None = None) -> tuple[list[NodeRecord], list[RelRecord]]:
    """The ProcessSchema node of a schema (``index``: its place in its domain), its Parameters and its
    StateTemplates (``position``: their place in the schema's lists)."""
    scoped = {"scope": scope} if scope else {}
    constraints = [f"{a} != {b}" for a, b in schema.distinct] + [f"{a} = {b}" for a, b in schema.equal]
    props: dict[str, PropertyValue] = {"name": schema.name, "action": schema.name, "cost": float(schema.cost),
                                       **scoped}
    put(props, constraints=constraints or None, description=schema.description or None,
        variant_of=schema.variant_of or None,
        cost_function=str(schema.cost_function) if schema.cost_function is not None else None, index=index)
    sid = uid(f"schema:{schema.name}")
    nodes = [NodeRecord(sid, (PROCESS, SCHEMA), props)]
    rels: list[RelRecord] = []
    for i, param in enumerate(schema.parameters):
        pid = uid(f"param:{schema.name}:{param.name}")
        nodes.append(NodeRecord(pid, (PARAMETER,), {"name": param.name, "index": i, **scoped}))
        rels.append(RelRecord(HAS_PARAMETER, sid, pid))
        for kind in param.either or (param.type,):
            rels.append(RelRecord(IS_A, pid, concept_uuid(concept_uuids, kind, f"{schema.name} {param.name}")))
    for field, rel in CONDITIONS.items():
        for i, template in enumerate(getattr(schema, field)):
            tid = uid(f"template:{schema.name}:{template}")
            nodes.append(template_node(tid, template, scope))
            rels.append(RelRecord(rel, sid, tid, {POSITION: i}))
    adl = formulas.Writer(uid, concept_uuids, f"schema:{schema.name}", schema.name, scope)
    if schema.precondition is not None:
        adl.rels.append(RelRecord(formulas.PRECONDITION, sid, adl.condition(schema.precondition, "pre")))
    for i, effect in enumerate(schema.effects):
        adl.effect(sid, effect, f"effect/{i}", i)
    return nodes + adl.nodes, rels + adl.rels


def model_change(model: DomainModel, scope: str, uid: Uuid | None = None) -> tuple[GraphChange, dict[str, str]]:
    """The change that writes a whole model under a scope (types, entities with the `WORLD` entity,
    schemas, axioms, cost-function values, current states), and the uuid of every entity and schema
    by name. The order of the entities, schemas and facts is kept (``index``, ``position``): a
    planner breaks ties by it."""
    uid = uid or scoped_uuid(scope)
    scoped = {"scope": scope} if scope else {}
    nodes: list[NodeRecord] = []
    rels: list[RelRecord] = []
    concepts: dict[str, str] = {}
    types = [(t.name, {}) for t in model.types]
    types.append((WORLD_TYPE, {"description": "The world itself, owner of facts about no object."}))
    for name, extra in types:
        concepts[name] = uid(f"type:{name}")
        nodes.append(NodeRecord(concepts[name], (CONCEPT,), {"name": name, **extra, **scoped}))
    rels += [RelRecord(IS_A, concepts[t.name], concept_uuid(concepts, t.parent, t.name))
             for t in model.types if t.parent is not None]
    uuids: dict[str, str] = {}
    for i, entity in enumerate([e for e in model.entities if e.name != WORLD] + [Entity(WORLD, WORLD_TYPE)]):
        uuids[entity.name] = uid(f"entity:{entity.name}")
        world = {ACTION_COSTS: True} if entity.name == WORLD and model.action_costs else {}
        nodes.append(NodeRecord(uuids[entity.name], (ENTITY,), {"name": entity.name, "index": i, **world, **scoped}))
        rels.append(RelRecord(IS_A, uuids[entity.name], concept_uuid(concepts, entity.type, entity.name)))
    for i, schema in enumerate(model.schemas):
        schema_nodes, schema_rels = schema_records(schema, uid, concepts, scope, index=i)
        uuids[schema.name] = schema_nodes[0].uuid
        nodes += schema_nodes
        rels += schema_rels
    for i, axiom in enumerate(model.axioms):
        axiom_nodes, axiom_rels = formulas.axiom_records(axiom, i, uid, concepts, scope)
        nodes += axiom_nodes
        rels += axiom_rels
    nodes += [formulas.value_node(v, uid, scope) for v in model.values]
    state_nodes, state_rels = state_records(list(dict.fromkeys(model.facts)), uuids, current=True, scope=scope,
                                            ordered=True)
    unique = {n.uuid: n for n in nodes + state_nodes}
    unique_rels = {r.key: r for r in rels + state_rels}
    return GraphChange(upsert_nodes=tuple(unique.values()), upsert_rels=tuple(unique_rels.values())), uuids
