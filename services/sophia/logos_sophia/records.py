"""How sophia writes to the HCG: plans, step and plan status, and moves of the current state.

Pure functions from plans and facts to `GraphChange` records; hcg-store validates and commits them.
A ground fact has exactly one State node (`state_uuid`), owned through HAS_STATE by the entity of its
first argument; which states hold now is the ``current`` flag of those HAS_STATE relationships.
"""

from __future__ import annotations

import uuid as uuid_mod
from collections.abc import Iterable, Mapping
from datetime import datetime, timezone

from logos_shared.domain import DomainModel, Goal
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_shared.ontology import fact_properties, state_uuid
from logos_shared.plans import Plan, PlanStep


def new_id() -> str:
    return str(uuid_mod.uuid4())


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def step_uuid(plan_id: str, index: int) -> str:
    """Stable uuid of step `index` of a plan, so status updates find the same node."""
    return str(uuid_mod.uuid5(uuid_mod.UUID(plan_id), f"step-{index}"))


WORLD = "_world"
"""The entity that owns facts without arguments (PDDL's ``(handempty)``) in an imported scope."""


def state_records(facts: Iterable[Fact], uuids: Mapping[str, str], current: bool | None,
                  scope: str = "") -> tuple[list[NodeRecord], list[RelRecord]]:
    """State nodes for facts, each with its owner's HAS_STATE (``current`` set unless None).

    The owner is the entity of the fact's first argument (the `WORLD` entity for a fact without any)."""
    nodes, rels = [], []
    for fact in facts:
        owner = uuids.get(fact.args[0] if fact.args else WORLD)
        if owner is None:
            raise ValueError(f"no entity {fact.args[0] if fact.args else WORLD} owns the state {fact}")
        sid = state_uuid(fact, scope)
        props = fact_properties(fact)
        if scope:
            props["scope"] = scope
        nodes.append(NodeRecord(sid, ("State",), props))
        if current is not None:
            rels.append(RelRecord("HAS_STATE", owner, sid, {"current": current}))
    return nodes, rels


def performer(step: PlanStep, model: DomainModel) -> str:
    """The entity that performs a step: its first argument that is a Gripper, else its first argument."""
    kinds = {e.name: e.type for e in model.entities}
    parents = {t.name: t.parent for t in model.types}

    def is_gripper(kind: str | None) -> bool:
        while kind is not None:
            if kind == "Gripper":
                return True
            kind = parents.get(kind)
        return False

    for arg in step.args:
        if is_gripper(kinds.get(arg)):
            return arg
    return step.args[0] if step.args else WORLD


def plan_change(plan_id: str, plan: Plan, goal: Goal, model: DomainModel, uuids: Mapping[str, str],
                status: str = "validated", scope: str = "") -> GraphChange:
    """The Plan node, its PlanSteps (INSTANCE_OF, PERFORMED_BY, REQUIRES / CAUSES / DELETES States),
    HAS_STEP, and PRECEDES edges that are exactly the plan's necessary orderings (transitively reduced)."""
    current = set(model.facts)
    nodes = [NodeRecord(plan_id, ("Plan",), {
        "name": f"plan for {', '.join(str(f) for f in goal.facts)}",
        "goal": [str(f) for f in goal.facts] + [f"not {f}" for f in goal.facts_not],
        "cost": float(plan.cost),
        "status": status,
        "created_at": now(),
    })]
    rels: list[RelRecord] = []
    facts: set[Fact] = set()
    for step in plan.steps:
        sid = step_uuid(plan_id, step.index)
        nodes.append(NodeRecord(sid, ("Process", "PlanStep"), {
            "name": step.signature, "action": step.schema, "args": list(step.args),
            "index": step.index, "planned_time": float(step.index), "status": "planned",
        }))
        rels.append(RelRecord("HAS_STEP", plan_id, sid))
        rels.append(RelRecord("INSTANCE_OF", sid, uuids[step.schema]))
        rels.append(RelRecord("PERFORMED_BY", sid, uuids[performer(step, model)]))
        for kind, group in (("REQUIRES", step.requires), ("REQUIRES_NOT", step.requires_not),
                            ("CAUSES", step.causes), ("DELETES", step.deletes)):
            for fact in group:
                rels.append(RelRecord(kind, sid, state_uuid(fact, scope)))
                facts.add(fact)
    for order in plan.precedes:
        rels.append(RelRecord("PRECEDES", step_uuid(plan_id, order.before), step_uuid(plan_id, order.after)))
    # states that hold now already exist with current = true: never overwrite that flag here
    state_nodes, owner_rels = state_records(sorted(facts - current), uuids, current=False, scope=scope)
    held_nodes, _ = state_records(sorted(facts & current), uuids, current=None, scope=scope)
    return GraphChange(upsert_nodes=tuple(nodes + state_nodes + held_nodes), upsert_rels=tuple(rels + owner_rels))


def status_change(plan_id: str, plan_props: Mapping[str, object], status: str,
                  steps: Mapping[int, tuple[Mapping[str, object], str]] = {}) -> GraphChange:
    """New status of a plan and of some of its steps (index → (current properties, new status))."""
    nodes = [NodeRecord(plan_id, ("Plan",), {**plan_props, "status": status})]
    for index, (props, step_status) in steps.items():
        nodes.append(NodeRecord(step_uuid(plan_id, index), ("Process", "PlanStep"), {**props, "status": step_status}))
    return GraphChange(upsert_nodes=tuple(nodes))


def state_move(before: Iterable[Fact], after: Iterable[Fact], uuids: Mapping[str, str]) -> GraphChange:
    """HAS_STATE current moves from the facts that no longer hold to the facts that hold now."""
    before, after = set(before), set(after)
    new_nodes, new_rels = state_records(sorted(after - before), uuids, current=True)
    _, old_rels = state_records(sorted(before - after), uuids, current=False)
    return GraphChange(upsert_nodes=tuple(new_nodes), upsert_rels=tuple(new_rels + old_rels))
