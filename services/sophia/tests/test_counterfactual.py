"""Explanations that plan again under a supposition, on the pick-and-place domain from its files and
the real planner: why this step rather than that one, why no plan, why replanned, what if."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared import records
from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.plans import AlternativeComparison, NoPlanExplanation, PlanExists
from logos_shared.records import PlanHeader, StoredPlan, StoredStep
from logos_sophia import counterfactual as cf
from logos_shared.world import Collision
from logos_sophia.planning import solve

F = Fact.parse
IN_BIN = Goal(facts=(F("in(red_block, target_bin)"),))


@pytest.fixture(scope="module")
def world():
    change = load_domain(default_domain_path())
    model = records.domain_model(change.upsert_nodes, change.upsert_rels)
    uuids = records.domain_uuids(change.upsert_nodes)
    return model, cf.Citer(uuids, (s.name for s in model.schemas))


@pytest.fixture(scope="module")
def plan(world):
    model, _ = world
    return solve(model, IN_BIN, quality="small-optimal").plan


PLAN_ID = "8c7a4d0e-0000-4000-8000-000000000001"


def compare(world, plan, step: int, signature: str) -> AlternativeComparison:
    model, citer = world
    return cf.compare_alternative(model, IN_BIN, plan, step, cf.ground_step(model, signature), plan_id=PLAN_ID,
                                  citer=citer)


def test_the_plan_is_the_four_steps(plan):
    assert plan.signatures == ["MoveToPreGrasp(gripper, home, red_block)", "Grasp(gripper, red_block, table)",
                               "MoveToPlace(gripper, red_block, red_block, target_bin)",
                               "Release(gripper, red_block, target_bin)"]


def test_a_dearer_schema_is_costlier(world, plan):
    answer = compare(world, plan, 2, "MoveToPlaceViaWaypoint(gripper, red_block, red_block, target_bin)")
    assert answer.verdict == "costlier" and answer.alternative_cost == plan.cost + 0.5
    assert answer.lost_links == ()  # it makes the same facts true, it only costs more
    assert records.step_uuid(PLAN_ID, 2) in {c.uuid for c in answer.cites}


def test_going_to_another_block_loses_the_causal_link(world, plan):
    answer = compare(world, plan, 0, "MoveToPreGrasp(gripper, home, blue_block)")
    assert answer.verdict == "costlier" and answer.alternative_cost == plan.cost + 1
    assert {(l.fact, l.consumer) for l in answer.lost_links} == {(F("arm_at(gripper, red_block)"), 1),
                                                                  (F("arm_at(gripper, red_block)"), 2)}
    assert "MoveToPreGrasp(gripper, home, red_block)" not in answer.alternative_steps
    cited = {c.uuid for c in answer.cites}
    assert records.state_uuid(F("arm_at(gripper, red_block)")) in cited
    assert {records.step_uuid(PLAN_ID, 0), records.step_uuid(PLAN_ID, 1)} <= cited


def test_an_alternative_that_cannot_lead_to_the_goal_is_infeasible(world, plan):
    model, citer = world
    # without the firm grasp, the replaced grasp of the red block was the only way to pick it up
    no_firm = msgspec.structs.replace(model, schemas=tuple(s for s in model.schemas if s.name != "GraspFirmly"))
    answer = cf.compare_alternative(no_firm, IN_BIN, plan, 1, cf.ground_step(no_firm, "Grasp(gripper, blue_block, table)"),
                                    plan_id=PLAN_ID, citer=citer)
    assert answer.verdict == "infeasible" and answer.alternative_cost is None
    assert "goal cannot be reached" in answer.reason
    assert answer.not_ready == (F("arm_at(gripper, blue_block)"),)
    # with it, the red block is picked up firmly after the blue one is put away
    answer = compare(world, plan, 1, "Grasp(gripper, blue_block, table)")
    assert answer.verdict == "costlier" and "GraspFirmly(gripper, red_block, table)" in answer.alternative_steps


def test_the_same_step_is_as_good(world, plan):
    assert compare(world, plan, 1, "Grasp(gripper, red_block, table)").verdict == "as_good"


@pytest.mark.parametrize(("signature", "says"), [
    ("Fly(gripper)", "no schema 'Fly'"),
    ("Grasp(gripper, red_block)", "takes 3 arguments"),
    ("Grasp(gripper, red_block, target_bin)", "must be a Surface"),
    ("Grasp(gripper, nosuch, table)", "no entity 'nosuch'"),
    ("put it there", "not a step signature"),
])
def test_a_bad_alternative_is_named(world, signature, says):
    with pytest.raises(ValueError, match=says):
        cf.ground_step(world[0], signature)


def test_facts_name_the_step_that_can_start_there(world, plan):
    model, _ = world
    assert cf.alternative_for(model, plan, 0, [F("arm_at(gripper, blue_block)")]).signature == \
        "MoveToPreGrasp(gripper, home, blue_block)"
    with pytest.raises(ValueError, match="no step of the domain"):
        cf.alternative_for(model, plan, 0, [F("clear(table)")])


def test_no_plan_names_the_core_and_the_relaxation(world):
    model, citer = world
    both = cf.explain_no_plan(model, Goal(facts=(F("in(red_block, target_bin)"), F("holding(gripper, red_block)"),
                                                 F("on(green_block, table)"))), citer=citer)
    assert isinstance(both, NoPlanExplanation)
    assert set(both.core) == {F("in(red_block, target_bin)"), F("holding(gripper, red_block)")}
    assert len(both.relaxation) == 1 and both.relaxed_steps and both.uncaused == ()
    assert records.state_uuid(F("holding(gripper, red_block)")) in {c.uuid for c in both.cites}
    uncaused = cf.explain_no_plan(model, Goal(facts=(F("in(table, target_bin)"),)), citer=citer)
    assert uncaused.uncaused == (F("in(table, target_bin)"),) and uncaused.relaxation == ()
    fine = cf.explain_no_plan(model, IN_BIN, citer=citer)
    assert isinstance(fine, PlanExists) and len(fine.steps) == 4


def test_what_if_plans_on_a_copy_of_the_state(world):
    model, citer = world
    all_in = Goal(facts=(F("in(red_block, target_bin)"), F("in(blue_block, target_bin)")))
    before = msgspec.json.encode(model)
    answer = cf.what_if(model, all_in, [F("in(blue_block, target_bin)")], [F("on(blue_block, table)")], citer=citer)
    assert answer.feasible and answer.current_feasible and answer.cost == 4 and answer.current_cost == 8
    assert msgspec.json.encode(model) == before
    unchanged = cf.what_if(model, all_in, [F("clear(table)")], [], citer=citer)
    assert unchanged.cost == answer.current_cost  # a change that does not matter changes nothing
    with pytest.raises(ValueError, match="no entity 'nosuch'"):
        cf.what_if(model, all_in, [F("in(nosuch, target_bin)")], [], citer=citer)


def _stored(plan_id, plan, status, steps, **header) -> StoredPlan:
    """``steps``: (status, description) or (status, description, typed failure) per step."""
    return StoredPlan(PlanHeader(plan_id, IN_BIN, status, goal_id="g1", **header),
                      tuple(StoredStep(s, *how) for s, how in zip(plan.steps, steps)))


def test_replanning_is_explained_by_the_link_the_observation_contradicted(world, plan):
    _, citer = world
    first, second, third = (f"8c7a4d0e-0000-4000-8000-00000000001{i}" for i in range(3))
    planned = [("planned", "")] * 4
    hit = Collision("pillar", 1.2, (0.1, 0.0, 0.5))
    rehearsed = _stored(first, plan, "failed", [("planned", ""), ("planned", ""),
                                                ("failed", "something else", hit, "rehearsal"),
                                                ("planned", "")])
    pushed = _stored(second, plan, "failed", [("done", "")] + planned[1:],
                     contradicted=(F("on(red_block, table)"),), unexpected=(F("on(red_block, elsewhere)"),))
    done = _stored(third, plan, "done", [("done", "")] * 4)
    answer = cf.explain_replan("g1", [(rehearsed, plan), (pushed, plan), (done, plan)], citer)
    assert [r.kind for r in answer.replacements] == ["rehearsal", "observation"]
    imagined, observed = answer.replacements
    assert imagined.step == 2 and imagined.failure == hit and imagined.replaced_by == second
    assert observed.step == 0 and observed.contradicted == (F("on(red_block, table)"),)
    assert [(l.producer, l.fact, l.consumer) for l in observed.links] == [(-1, F("on(red_block, table)"), 1)]
    assert records.step_uuid(second, 1) in {c.uuid for c in answer.cites}
    kept = cf.explain_replan("g1", [(done, plan)], citer)
    assert kept.replacements == () and kept.plans == (third,)
