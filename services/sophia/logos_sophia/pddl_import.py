"""A PDDL domain and problem as HCG knowledge: concepts, entities, process schemas and current states.

Everything is written in its own scope (``pddl:<domain>/<problem>``), so an imported problem never
mixes with the agent's world or with another problem. Uuids are derived from the scope and names:
importing the same problem twice writes the same nodes.
"""

from __future__ import annotations

import uuid as uuid_mod

from logos_shared.domain import DomainModel, Goal
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_shared.ontology import fact_properties
from logos_sophia import records
from logos_sophia.planning import PddlUnsupported

_NAMESPACE = uuid_mod.UUID("0c6f4d1e-8a2b-4c3d-9e5f-7a1b2c3d4e5f")
WORLD_TYPE = "_World"


def scope_of(model: DomainModel, problem: str) -> str:
    return f"pddl:{model.name}/{problem}"


def _uuid(scope: str, key: str) -> str:
    return str(uuid_mod.uuid5(_NAMESPACE, f"{scope}|{key}"))


def import_change(model: DomainModel, goal: Goal, scope: str) -> tuple[GraphChange, dict[str, str]]:
    """The change that writes `model` into the HCG under `scope`, and the uuid of every entity and schema."""
    nodes: list[NodeRecord] = []
    rels: list[RelRecord] = []
    uuids: dict[str, str] = {}

    def node(key: str, labels: tuple[str, ...], props: dict) -> str:
        uid = _uuid(scope, key)
        nodes.append(NodeRecord(uid, labels, {**props, "scope": scope}))
        return uid

    concepts = {t.name: node(f"type:{t.name}", ("Concept",), {"name": t.name}) for t in model.types}
    concepts[WORLD_TYPE] = node(f"type:{WORLD_TYPE}", ("Concept",), {
        "name": WORLD_TYPE, "description": "The problem's world itself, owner of facts about no object."})
    for t in model.types:
        if t.parent is not None:
            rels.append(RelRecord("IS_A", concepts[t.name], concepts[t.parent]))
    for entity in model.entities:
        uuids[entity.name] = node(f"entity:{entity.name}", ("Entity",), {"name": entity.name})
        rels.append(RelRecord("IS_A", uuids[entity.name], concepts[entity.type]))
    uuids[records.WORLD] = node(f"entity:{records.WORLD}", ("Entity",), {"name": records.WORLD})
    rels.append(RelRecord("IS_A", uuids[records.WORLD], concepts[WORLD_TYPE]))

    for schema in model.schemas:
        if not schema.requires or not schema.causes:
            raise PddlUnsupported(
                f"action {schema.name}",
                "it has no positive precondition or no add effect, and every process in the HCG "
                "REQUIRES and CAUSES at least one state")
        constraints = [f"{a} != {b}" for a, b in schema.distinct] + [f"{a} = {b}" for a, b in schema.equal]
        props = {"name": schema.name, "action": schema.name, "cost": float(schema.cost)}
        if constraints:
            props["constraints"] = constraints
        sid = uuids[schema.name] = node(f"schema:{schema.name}", ("Process", "ProcessSchema"), props)
        for index, param in enumerate(schema.parameters):
            pid = node(f"param:{schema.name}:{param.name}", ("Parameter",), {"name": param.name, "index": index})
            rels.append(RelRecord("HAS_PARAMETER", sid, pid))
            rels.append(RelRecord("IS_A", pid, concepts[param.type]))
        for kind, group in (("REQUIRES", schema.requires), ("REQUIRES_NOT", schema.requires_not),
                            ("CAUSES", schema.causes), ("DELETES", schema.deletes)):
            for template in group:
                tid = _uuid(scope, f"template:{schema.name}:{template}")
                nodes.append(NodeRecord(tid, ("StateTemplate",), {**fact_properties(template), "scope": scope}))
                rels.append(RelRecord(kind, sid, tid))

    state_nodes, state_rels = records.state_records(sorted(set(model.facts)), uuids, current=True, scope=scope)
    nodes += state_nodes
    rels += state_rels
    unique = {n.uuid: n for n in nodes}
    unique_rels = {r.key: r for r in rels}
    return GraphChange(upsert_nodes=tuple(unique.values()), upsert_rels=tuple(unique_rels.values())), uuids
