"""The cognitive loop's typed progress: a `rehearsed` stage, the step's schema and arguments on every
event about a step, and plans linked to their goal by ``goal_id``.

The world here is symbolic (pure logic: a step applies its schema's effects); the physics and the bus
are exercised end to end in tests/test_demo.py."""

from __future__ import annotations

import pytest

from logos_shared import records
from logos_shared.domain import DomainModel, Goal
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange
from logos_shared.messages.sophia import Progress
from logos_shared.plans import PlanStep
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.world import (Collision, Failure, ObservedState, Overloaded, RolloutResult, Slipped, Step,
                                StepOutcome)
from logos_sophia.loop import GoalRecord, GoalRunner, instead_of

GOAL = Goal(facts=(Fact("in", ("red_block", "target_bin")),))
COLLISION = Collision(with_body="pillar", at_time=0.0, position=(0.0, 0.0, 0.0))
SLIP = Slipped(body="red_block", distance=0.0184, tolerance=0.005, at_time=5.24, into_step_s=0.16, tool_speed=1.2)
OVERLOAD = Overloaded(actuator="gripper_az", rating="payload", limit=9.81, force=9.92, at_time=3.72)


class Graph:
    """The domain model of the pick-and-place file; commits are kept, current states follow them."""

    def __init__(self) -> None:
        change = load_domain(default_domain_path())
        self.model = records.domain_model(change.upsert_nodes, change.upsert_rels)
        self.uuids = records.domain_uuids(change.upsert_nodes)
        self.commits: list[GraphChange] = []

    def domain(self) -> tuple[DomainModel, dict[str, str]]:
        return self.model, self.uuids

    def commit(self, change: GraphChange, reason: str) -> None:
        self.commits.append(change)


class World:
    """Steps apply their schema's effects to a set of facts; rehearsals of ``fails`` collide."""

    def __init__(self, model: DomainModel, fails: str | tuple[str, ...] = "", failure: Failure = COLLISION) -> None:
        self.schemas = {s.name: s for s in model.schemas}
        self.facts = frozenset(model.facts)
        self.fails = (fails,) if isinstance(fails, str) else fails
        self.failure = failure

    def _state(self, facts) -> ObservedState:
        return ObservedState(time=0.0, facts=tuple(sorted(facts)), poses={}, gripper_opening=0.0, contacts=(),
                             tool_position=(0.0, 0.0, 0.0))

    def _apply(self, facts, step: Step):
        schema = self.schemas[step.schema]
        binding = {p.name: a for p, a in zip(schema.parameters, step.args)}
        return (facts - {f.substitute(binding) for f in schema.deletes}) | {f.substitute(binding) for f in schema.causes}

    def observe(self) -> ObservedState:
        return self._state(self.facts)

    def simulate(self, steps, rollout_id: str) -> RolloutResult:
        facts, outcomes = self.facts, []
        for i, step in enumerate(steps):
            if step.schema in self.fails:
                outcomes.append(StepOutcome(step, False, self.failure, self._state(facts), 0.0))
                return RolloutResult(tuple(outcomes), False, i, rollout_id)
            facts = self._apply(facts, step)
            outcomes.append(StepOutcome(step, True, None, self._state(facts), 0.0))
        return RolloutResult(tuple(outcomes), True, None, rollout_id)

    def execute(self, step: Step) -> StepOutcome:
        self.facts = self._apply(self.facts, step)
        return StepOutcome(step, True, None, self._state(self.facts), 0.0)


def run(execute: bool, fails: str | tuple[str, ...] = "", failure: Failure = COLLISION
        ) -> tuple[GoalRecord, list[Progress], Graph]:
    graph = Graph()
    events: list[Progress] = []
    record = GoalRecord("goal-1", GOAL)
    GoalRunner(graph, World(graph.model, fails, failure), events.append).run(record, execute=execute)
    return record, events, graph


def test_a_rehearsed_plan_is_a_typed_stage_and_steps_carry_schema_and_args():
    record, events, graph = run(execute=True)
    assert record.status == "achieved"
    stages = [e.stage for e in events]
    assert "rehearsed" in stages and "imagined" not in stages
    assert stages.index("rehearsed") < stages.index("executing")
    plan = record.attempts[-1].plan
    for stage in ("executing", "executed"):
        about = [(e.step, e.schema, e.args) for e in events if e.stage == stage]
        assert about == [(s.index, s.schema, s.args) for s in plan.steps]
    assert all(e.schema == "" and e.args == () for e in events if e.stage in ("planned", "rehearsed"))


def test_plans_are_linked_to_their_goal_by_goal_id():
    record, _, graph = run(execute=False)
    assert record.status == "rehearsed"
    headers = [records.plan_header(n) for c in graph.commits for n in c.upsert_nodes if "Plan" in n.labels]
    assert headers and {h.goal_id for h in headers} == {"goal-1"}
    assert {h.plan_id for h in headers} == {a.plan_id for a in record.attempts}


@pytest.mark.parametrize("fails", ["MoveToPlace"])
def test_a_failed_rehearsal_names_the_step_by_its_typed_fields(fails):
    record, events, _ = run(execute=False, fails=fails)
    imagined = [e for e in events if e.stage == "imagined"]
    assert imagined and imagined[0].schema == fails and imagined[0].failure.startswith("collided with pillar")
    failed = record.attempts[0].plan.steps[imagined[0].step]
    assert (failed.schema, failed.args) == (imagined[0].schema, imagined[0].args)
    assert record.status == "rehearsed"  # replanned over the waypoint, and that rehearsal succeeded
    assert [e.stage for e in events].count("rehearsed") == 1
    # A collision rules out the slow carry on the same path with it: one failed rehearsal, not two.
    assert len(imagined) == 1
    assert "MoveToPlaceViaWaypoint" in [s.schema for s in record.attempts[-1].plan.steps]


def stored_plans(graph: Graph) -> list[records.StoredPlan]:
    """Every plan as the commits left it (each node's last version, their relationships)."""
    nodes: dict[str, object] = {}
    rels = []
    for change in graph.commits:
        nodes.update({n.uuid: n for n in change.upsert_nodes})
        rels += change.upsert_rels
    return [records.stored_plan(n.uuid, nodes.values(), rels) for n in nodes.values() if "Plan" in n.labels]


def test_a_slip_in_the_fast_carry_is_recorded_with_its_numbers_and_the_slow_carry_replaces_it():
    record, events, graph = run(execute=False, fails="MoveToPlace", failure=SLIP)
    assert record.status == "rehearsed"
    assert [e.measured for e in events if e.stage == "imagined"] == [SLIP]
    final = record.attempts[-1].plan
    assert "MoveToPlaceSlowly" in [s.schema for s in final.steps]  # the cheapest variant left (1.3 < 1.5)
    plans = {p.header.plan_id: p for p in stored_plans(graph)}
    failed = plans[record.attempts[0].plan_id]
    [step] = [s for s in failed.steps if s.status == "failed"]
    assert step.step.schema == "MoveToPlace" and step.failure == SLIP
    chosen = plans[record.attempts[-1].plan_id]
    slow = next(s.step.index for s in chosen.steps if s.step.schema == "MoveToPlaceSlowly")
    [why] = instead_of(chosen, slow, plans.values())
    assert (why.plan_id, why.step, why.failure) == (failed.header.plan_id, step.step.index, SLIP)
    assert "18.4 mm" in str(why) and "MoveToPlace(" in str(why)
    release = next(s.step.index for s in chosen.steps if s.step.schema == "Release")
    assert instead_of(chosen, release, plans.values()) == ()  # no alternative of the release failed


def test_an_overload_rules_out_every_grasp_variant_no_plan_with_the_figures_and_nothing_executed():
    record, events, _ = run(execute=True, fails=("Grasp", "GraspFirmly"), failure=OVERLOAD)
    assert record.status == "failed" and record.detail.startswith("no plan")
    assert not [e for e in events if e.stage in ("executing", "executed")]
    assert [e.schema for e in events if e.stage == "imagined"] == ["Grasp"]  # the firm grasp lifts the same load
    [failed] = [e for e in events if e.stage == "failed"]
    assert [(r.signature, r.failure) for r in failed.ruled_out] == [
        ("Grasp(gripper, red_block, table)", OVERLOAD)]
    assert "9.92 N" in str(failed.ruled_out[0])


def test_a_slip_rules_out_only_the_variant_that_slipped():
    from logos_sophia.loop import ruled_out_by

    model = Graph().model
    grasp = next(s for s in model.schemas if s.name == "Grasp")
    step = PlanStep(index=1, schema="Grasp", args=("gripper", "red_block", "table"))
    assert ruled_out_by(model, step, SLIP) == [("Grasp", step.args)]
    assert ruled_out_by(model, step, OVERLOAD) == [("Grasp", step.args), ("GraspFirmly", step.args)]
    assert grasp.family == "Grasp" and next(s for s in model.schemas if s.name == "GraspFirmly").family == "Grasp"
