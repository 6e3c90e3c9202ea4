"""Plans in the graph: a Plan node, its PlanSteps and their states, and the PRECEDES orderings.

- the Plan node: ``name``, ``goal`` (facts, ``"not f"`` for a fact that must not hold), ``goal_id``
  (the goal it was made for, empty for a plan asked for on its own), ``cost``, ``status``,
  ``created_at`` and ``description`` (what became of it);
- HAS_STEP to one PlanStep node per step (labels Process, PlanStep; ``name``, ``action``, ``args``,
  ``index``, ``planned_time``, ``cost``, ``status``, ``description``, ``failure``: the typed failure
  of a step that failed, as JSON of `logos_shared.world.AnyFailure`, with its numbers, and
  ``failed_in``: ``rehearsal`` or ``execution``), with INSTANCE_OF its schema,
  PERFORMED_BY the entity that performs it, and REQUIRES / REQUIRES_NOT / CAUSES / DELETES its
  ground States;
- PRECEDES between steps: exactly the plan's necessary orderings, transitively reduced.

The causal links are not stored: they follow from the steps' states and the goal.
"""

from __future__ import annotations

import uuid as uuid_mod
from collections.abc import Iterable, Mapping
from datetime import datetime, timezone
from typing import Literal

import msgspec

from logos_shared.domain import DomainModel, Goal
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_shared.plans import Plan, PlanStep
from logos_shared.records._props import InvalidRecord, Props, put
from logos_shared.records.facts import WORLD, fact_of, state_records, state_uuid
from logos_shared.records.schemas import CONDITIONS, PROCESS
from logos_shared.world import AnyFailure

_failure_json = msgspec.json.Decoder(AnyFailure)

PLAN = "Plan"
STEP = "PlanStep"
HAS_STEP = "HAS_STEP"
INSTANCE_OF = "INSTANCE_OF"
PERFORMED_BY = "PERFORMED_BY"
PRECEDES = "PRECEDES"

PlanStatus = Literal["planned", "validated", "rejected", "running", "done", "failed", "interrupted"]
StepStatus = Literal["planned", "running", "done", "failed", "interrupted"]
"""``interrupted``: a crash stopped it while it ran (sophia marks it so when it finds it)."""


def new_id() -> str:
    return str(uuid_mod.uuid4())


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def step_uuid(plan_id: str, index: int) -> str:
    """Stable uuid of step `index` of a plan, so status updates find the same node."""
    return str(uuid_mod.uuid5(uuid_mod.UUID(plan_id), f"step-{index}"))


class PlanHeader(msgspec.Struct, frozen=True):
    """The Plan node: what the plan is for and where it stands."""

    plan_id: str
    goal: Goal
    status: PlanStatus
    cost: float = 0.0
    goal_id: str = ""
    created_at: str = ""
    description: str = ""
    contradicted: tuple[Fact, ...] = ()
    """Given up on observation: the facts it had caused that the world showed false."""
    unexpected: tuple[Fact, ...] = ()
    """Given up on observation: the facts the world showed true against what it had caused."""

    @property
    def name(self) -> str:
        return f"plan for {', '.join(str(f) for f in self.goal.facts)}"

    @classmethod
    def new(cls, plan_id: str, plan: Plan, goal: Goal, status: PlanStatus = "validated",
            goal_id: str = "") -> PlanHeader:
        return cls(plan_id, goal, status, float(plan.cost), goal_id, now())


FailedIn = Literal["rehearsal", "execution"]
"""Where a step failed: in the imagination's rehearsal of the plan, or in the world."""


class StoredStep(msgspec.Struct, frozen=True):
    """A PlanStep node: the ground step and how its execution stands."""

    step: PlanStep
    status: StepStatus = "planned"
    description: str = ""
    failure: AnyFailure | None = None
    """How the step failed, measured (a failed step; None otherwise)."""
    failed_in: FailedIn | None = None
    """Where the failure happened (a failed step; None otherwise)."""


class StoredPlan(msgspec.Struct, frozen=True):
    """A plan as the graph holds it: its header, its steps in order and its PRECEDES pairs."""

    header: PlanHeader
    steps: tuple[StoredStep, ...]
    precedes: tuple[tuple[int, int], ...] = ()


# ------------------------------------------------------------------------------------------ writing
def plan_node(header: PlanHeader) -> NodeRecord:
    goal = [str(f) for f in header.goal.facts] + [f"not {f}" for f in header.goal.facts_not]
    props = {"name": header.name, "goal": goal, "cost": float(header.cost), "status": header.status}
    put(props, goal_id=header.goal_id or None, created_at=header.created_at or None,
        description=header.description[:500] or None,
        contradicted=[str(f) for f in header.contradicted] or None,
        unexpected=[str(f) for f in header.unexpected] or None)
    return NodeRecord(header.plan_id, (PLAN,), props)


def step_node(plan_id: str, stored: StoredStep) -> NodeRecord:
    step = stored.step
    props = {"name": step.signature, "action": step.schema, "args": list(step.args), "index": step.index,
             "planned_time": float(step.index), "cost": float(step.cost), "status": stored.status}
    put(props, description=stored.description[:500] or None,
        failure=msgspec.json.encode(stored.failure).decode() if stored.failure is not None else None,
        failed_in=stored.failed_in)
    return NodeRecord(step_uuid(plan_id, step.index), (PROCESS, STEP), props)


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


def plan_change(header: PlanHeader, plan: Plan, model: DomainModel, uuids: Mapping[str, str],
                scope: str = "") -> GraphChange:
    """The Plan node, its PlanSteps with their links, the PRECEDES edges (the plan's transitively
    reduced orderings), and the State nodes the steps use; a state that holds now keeps its flag."""
    nodes = [plan_node(header)]
    rels: list[RelRecord] = []
    facts: set[Fact] = set()
    for step in plan.steps:
        node = step_node(header.plan_id, StoredStep(step))
        nodes.append(node)
        rels.append(RelRecord(HAS_STEP, header.plan_id, node.uuid))
        for rel, name in ((INSTANCE_OF, step.schema), (PERFORMED_BY, performer(step, model))):
            if name not in uuids:
                raise InvalidRecord(step.signature, rel, f"no node named {name!r} in the domain")
            rels.append(RelRecord(rel, node.uuid, uuids[name]))
        for field, kind in CONDITIONS.items():
            for fact in getattr(step, field):
                rels.append(RelRecord(kind, node.uuid, state_uuid(fact, scope)))
                facts.add(fact)
    for order in plan.precedes:
        rels.append(RelRecord(PRECEDES, step_uuid(header.plan_id, order.before),
                              step_uuid(header.plan_id, order.after)))
    current = set(model.facts)
    state_nodes, owner_rels = state_records(sorted(facts - current), uuids, current=False, scope=scope)
    held_nodes, _ = state_records(sorted(facts & current), uuids, current=None, scope=scope)
    return GraphChange(upsert_nodes=tuple(nodes + state_nodes + held_nodes), upsert_rels=tuple(rels + owner_rels))


def status_change(header: PlanHeader, steps: Iterable[StoredStep] = ()) -> GraphChange:
    """The Plan node as `header` says and the PlanStep nodes of `steps`, rewritten."""
    nodes = [plan_node(header)] + [step_node(header.plan_id, s) for s in steps]
    return GraphChange(upsert_nodes=tuple(nodes))


# ------------------------------------------------------------------------------------------ reading
def plan_header(node: NodeRecord) -> PlanHeader:
    """The header of a Plan node; raises `InvalidRecord` naming a property of the wrong kind."""
    props = Props(node)
    facts, facts_not = [], []
    for text in props.texts("goal"):
        negated = text.startswith("not ")
        try:
            fact = Fact.parse(text[4:] if negated else text)
        except ValueError as exc:
            raise props.fail("goal", str(exc)) from exc
        (facts_not if negated else facts).append(fact)
    status = props.text("status")
    if status not in PlanStatus.__args__:
        raise props.fail("status", f"{status!r} is not one of {', '.join(PlanStatus.__args__)}")
    observed = {}
    for prop in ("contradicted", "unexpected"):
        try:
            observed[prop] = tuple(Fact.parse(t) for t in props.texts(prop))
        except ValueError as exc:
            raise props.fail(prop, str(exc)) from exc
    return PlanHeader(plan_id=node.uuid, goal=Goal(tuple(facts), tuple(facts_not)), status=status,
                      cost=props.number("cost", 0.0), goal_id=props.text("goal_id", ""),
                      created_at=props.text("created_at", ""), description=props.text("description", ""),
                      **observed)


def stored_step(node: NodeRecord, conditions: Mapping[str, tuple[Fact, ...]]) -> StoredStep:
    props = Props(node)
    status = props.text("status", "planned")
    if status not in StepStatus.__args__:
        raise props.fail("status", f"{status!r} is not one of {', '.join(StepStatus.__args__)}")
    step = PlanStep(index=props.integer("index"), schema=props.text("action"), args=props.texts("args"),
                    cost=props.number("cost", 1.0), **conditions)
    failure = None
    if props.optional_text("failure") is not None:
        try:
            failure = _failure_json.decode(props.text("failure"))
        except msgspec.DecodeError as exc:
            raise props.fail("failure", f"not a typed failure: {exc}") from exc
    failed_in = props.optional_text("failed_in")
    if failed_in is not None and failed_in not in FailedIn.__args__:
        raise props.fail("failed_in", f"{failed_in!r} is not one of {', '.join(FailedIn.__args__)}")
    return StoredStep(step, status, props.text("description", ""), failure, failed_in)


def stored_plan(plan_id: str, nodes: Iterable[NodeRecord], rels: Iterable[RelRecord]) -> StoredPlan:
    """A plan read back from its records (its node, its steps and every relationship leaving them)."""
    by_uuid = {n.uuid: n for n in nodes}
    rels = list(rels)
    if plan_id not in by_uuid or PLAN not in by_uuid[plan_id].labels:
        raise InvalidRecord(plan_id, "labels", "no Plan node with this uuid among the records")
    header = plan_header(by_uuid[plan_id])
    step_ids = [r.end for r in rels if r.type == HAS_STEP and r.start == plan_id and r.end in by_uuid]
    relation = {rel: field for field, rel in CONDITIONS.items()}
    conditions: dict[str, dict[str, list[Fact]]] = {s: {f: [] for f in CONDITIONS} for s in step_ids}
    for rel in rels:
        if rel.type in relation and rel.start in conditions and rel.end in by_uuid:
            conditions[rel.start][relation[rel.type]].append(fact_of(by_uuid[rel.end]))
    steps = sorted((stored_step(by_uuid[s], {f: tuple(sorted(v)) for f, v in conditions[s].items()})
                    for s in step_ids), key=lambda s: s.step.index)
    index = {step_uuid(plan_id, s.step.index): s.step.index for s in steps}
    precedes = sorted((index[r.start], index[r.end]) for r in rels
                      if r.type == PRECEDES and r.start in index and r.end in index)
    return StoredPlan(header, tuple(steps), tuple(precedes))


def plan_headers(nodes: Iterable[NodeRecord]) -> tuple[PlanHeader, ...]:
    """The headers of the Plan nodes among ``nodes``, in their order."""
    return tuple(plan_header(n) for n in nodes if PLAN in n.labels)
