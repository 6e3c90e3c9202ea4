"""What sophia writes to the HCG: plan records conform to the shapes; state moves flip `current`."""

from __future__ import annotations

import pytest

from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_shared.graph import Neighbourhood
from logos_shared import records
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.records import PlanHeader, state_uuid
from logos_sophia.loop import backward_chain
from logos_sophia.planning import PlanFound, solve
from logos_validator.engine import ShapeValidator

GOAL = Goal(facts=(Fact("in", ("red_block", "target_bin")),))


@pytest.fixture(scope="module")
def domain():
    change = load_domain(default_domain_path())
    model = records.domain_model(change.upsert_nodes, change.upsert_rels)
    uuids = records.domain_uuids(change.upsert_nodes)
    return change, model, uuids


@pytest.fixture(scope="module")
def plan(domain):
    _, model, _ = domain
    result = solve(model, GOAL)
    assert isinstance(result, PlanFound)
    return result.plan


def test_plan_records_conform_and_precedes_is_the_reduced_order(domain, plan):
    change, model, uuids = domain
    plan_id = records.new_id()
    records_ = records.plan_change(PlanHeader.new(plan_id, plan, GOAL), plan, model, uuids)
    report = ShapeValidator().validate(records_, Neighbourhood(nodes=change.upsert_nodes, rels=change.upsert_rels))
    assert report.conforms, report.violations
    index = {records.step_uuid(plan_id, s.index): s.index for s in plan.steps}
    precedes = {(index[r.start], index[r.end]) for r in records_.upsert_rels if r.type == "PRECEDES"}
    assert precedes == {(o.before, o.after) for o in plan.precedes}
    performed = {r.end for r in records_.upsert_rels if r.type == "PERFORMED_BY"}
    assert performed == {uuids["gripper"]}


def test_plan_records_never_reset_a_current_state(domain, plan):
    _, model, uuids = domain
    records_ = records.plan_change(PlanHeader.new(records.new_id(), plan, GOAL), plan, model, uuids)
    flags = {r.end: r.properties["current"] for r in records_.upsert_rels if r.type == "HAS_STATE"}
    for fact in model.facts:
        assert state_uuid(fact) not in flags
    assert flags[state_uuid(Fact("in", ("red_block", "target_bin")))] is False


def test_state_move_flips_current(domain):
    _, _, uuids = domain
    before = [Fact("on", ("red_block", "table")), Fact("gripper_empty", ("gripper",))]
    after = [Fact("holding", ("gripper", "red_block")), Fact("gripper_empty", ("gripper",))]
    change = records.state_move(before, after, uuids)
    flags = {(r.start, r.end): r.properties["current"] for r in change.upsert_rels}
    assert flags == {
        (uuids["gripper"], state_uuid(after[0])): True,
        (uuids["red_block"], state_uuid(before[0])): False,
    }
    with pytest.raises(records.InvalidRecord, match="unicorn.*no entity of that name owns the state"):
        records.state_move([], [Fact("on", ("unicorn", "table"))], uuids)


def test_backward_chain_reads_from_the_goal_back_to_now(plan):
    lines = backward_chain(plan)
    assert lines[0].strip() == "in(red_block, target_bin) ← Release(gripper, red_block, target_bin)"
    text = "\n".join(lines)
    assert "holding(gripper, red_block) ← Grasp(gripper, red_block, table)" in text
    assert "← MoveToPreGrasp(gripper, " in text and "holds now" in text
    assert len(lines) == len(set(lines))
