"""Pick-and-place: the 4-step plan, exclusion and replanning, causal links and explanations."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_sophia.planning import (
    GOAL,
    INIT,
    NotOrdered,
    OrderingExplanation,
    PlanFound,
    PlanningModelError,
    StepJustification,
    explain_order,
    explain_step,
    solve,
    validate,
)



def goal_of(*facts: str) -> Goal:
    return Goal(tuple(Fact.parse(f) for f in facts))


GOAL_RED = goal_of("in(red_block, target_bin)")


def test_pick_and_place_four_step_plan(pick_place):
    result = solve(pick_place, GOAL_RED)
    assert isinstance(result, PlanFound)
    assert result.plan.signatures == [
        "MoveToPreGrasp(gripper, home, red_block)",
        "Grasp(gripper, red_block, table)",
        "MoveToPlace(gripper, red_block, red_block, target_bin)",
        "Release(gripper, red_block, target_bin)",
    ]
    assert result.plan.cost == 4.0
    assert validate(result.plan, pick_place, GOAL_RED).valid


def test_plan_is_totally_ordered_chain_with_reasons(pick_place):
    plan = solve(pick_place, GOAL_RED).plan
    assert [(o.before, o.after) for o in plan.precedes] == [(0, 1), (1, 2), (2, 3)]
    closure = plan.ordering_closure()
    assert (0, 3) in closure and (3, 0) not in closure
    first = next(o for o in plan.orderings if (o.before, o.after) == (0, 1))
    assert any(r.kind == "causal_link" and r.link.fact == Fact.parse("arm_at(gripper, red_block)")
               for r in first.reasons)


def test_exclusion_of_ground_action_picks_waypoint_alternative(pick_place):
    failed = "MoveToPlace(gripper, red_block, red_block, target_bin)"
    result = solve(pick_place, GOAL_RED, exclude_actions=[failed])
    assert isinstance(result, PlanFound)
    sigs = result.plan.signatures
    assert failed not in sigs
    assert "MoveToPlaceViaWaypoint(gripper, red_block, red_block, target_bin)" in sigs
    assert len(sigs) == 4
    assert result.plan.cost == 4.5
    assert validate(result.plan, pick_place, GOAL_RED).valid


def test_exclusion_accepts_steps_and_pairs(pick_place):
    first = solve(pick_place, GOAL_RED).plan
    again = solve(pick_place, GOAL_RED, exclude_actions=[first.steps[2]])
    assert first.steps[2].signature not in again.plan.signatures
    again2 = solve(pick_place, GOAL_RED, exclude_actions=[("MoveToPlace", first.steps[2].args)])
    assert again2.plan.signatures == again.plan.signatures


def test_exclusion_of_schema(pick_place):
    result = solve(pick_place, GOAL_RED, exclude_schemas={"MoveToPlace"})
    assert [s.schema for s in result.plan.steps] == ["MoveToPreGrasp", "Grasp", "MoveToPlaceViaWaypoint", "Release"]
    both = solve(pick_place, GOAL_RED, exclude_schemas={"MoveToPlace", "MoveToPlaceViaWaypoint"})
    assert not both.solved
    assert "in(red_block, target_bin)" in both.reason
    with pytest.raises(PlanningModelError):
        solve(pick_place, GOAL_RED, exclude_schemas={"Teleport"})


def test_all_three_blocks(pick_place):
    goal = goal_of("in(red_block, target_bin)", "in(blue_block, target_bin)", "in(green_block, target_bin)")
    result = solve(pick_place, goal)
    assert isinstance(result, PlanFound)
    assert len(result.plan) == 12
    assert validate(result.plan, pick_place, goal).valid
    assert all(s.schema != "MoveToPlaceViaWaypoint" for s in result.plan.steps)


def test_causal_links_cover_every_precondition(pick_place):
    plan = solve(pick_place, GOAL_RED).plan
    by_consumer = {}
    for link in plan.causal_links:
        by_consumer.setdefault(link.consumer, set()).add(link.fact)
    for i, step in enumerate(plan.steps):
        assert set(step.requires) <= by_consumer.get(i, set())
    assert by_consumer[GOAL] == {Fact.parse("in(red_block, target_bin)")}
    init_links = [lk for lk in plan.causal_links if lk.producer == INIT]
    assert {lk.fact for lk in init_links} == {
        Fact.parse("arm_at(gripper, home)"), Fact.parse("gripper_empty(gripper)"), Fact.parse("on(red_block, table)")
    }


def test_explain_step_chain_to_goal(pick_place):
    plan = solve(pick_place, GOAL_RED).plan
    why = explain_step(plan, 0)
    assert isinstance(why, StepJustification)
    assert [lk.producer for lk in why.chain] == [0, 1, 2, 3] or why.chain[-1].consumer == GOAL
    assert why.chain[0].producer == 0 and why.chain[-1].consumer == GOAL
    for a, b in zip(why.chain, why.chain[1:]):
        assert a.consumer == b.producer
    text = str(why)
    assert text.startswith("step 0 MoveToPreGrasp(gripper, home, red_block) produces arm_at(gripper, red_block)")
    assert text.endswith("used by GOAL")
    last = explain_step(plan, 3)
    assert [(lk.producer, str(lk.fact), lk.consumer) for lk in last.chain] == [(3, "in(red_block, target_bin)", GOAL)]
    with pytest.raises(IndexError):
        explain_step(plan, 4)


def test_explain_order_direct_chain_and_not_ordered(pick_place):
    goal = goal_of("in(red_block, target_bin)", "in(blue_block, target_bin)")
    plan = solve(pick_place, goal).plan
    direct = explain_order(plan, 0, 1)
    assert isinstance(direct, OrderingExplanation) and direct.direct
    assert direct.chain[0].reasons[0].kind == "causal_link"
    far = explain_order(plan, 0, len(plan) - 1)
    assert isinstance(far, OrderingExplanation)
    assert far.chain[0].before == 0 and far.chain[-1].after == len(plan) - 1
    for a, b in zip(far.chain, far.chain[1:]):
        assert a.after == b.before
    back = explain_order(plan, len(plan) - 1, 0)
    assert isinstance(back, NotOrdered)
    assert "need not precede" in str(back)


def test_threat_ordering_reason(pick_place):
    # the second pick-up must wait for the first release: the gripper is busy (gripper_empty is
    # deleted by the second grasp, and the first release needs holding/arm_at ...)
    goal = goal_of("in(red_block, target_bin)", "in(blue_block, target_bin)")
    plan = solve(pick_place, goal).plan
    kinds = {r.kind for o in plan.orderings for r in o.reasons}
    assert kinds == {"causal_link", "threat"}
    for o in plan.orderings:
        for r in o.reasons:
            if r.kind == "threat":
                k = r.threat
                assert k in (o.before, o.after)
                step = plan.steps[k]
                assert r.link.fact in step.deletes and r.link.fact not in step.causes
                assert "threat: step" in str(r)


def test_plan_result_roundtrips_through_msgspec(pick_place):
    result = solve(pick_place, GOAL_RED)
    data = msgspec.json.encode(result)
    back = msgspec.json.decode(data, type=PlanFound)
    assert back.plan == result.plan


def test_model_errors_are_typed(pick_place):
    with pytest.raises(PlanningModelError, match="unknown entity 'bin9'"):
        solve(pick_place, goal_of("in(red_block, bin9)"))
    with pytest.raises(PlanningModelError, match="unknown predicate"):
        solve(pick_place, goal_of("inside(red_block, target_bin)"))
    with pytest.raises(PlanningModelError, match="arguments"):
        solve(pick_place, goal_of("in(red_block)"))
    bad_type = msgspec.structs.replace(
        pick_place,
        schemas=pick_place.schemas + (msgspec.structs.replace(pick_place.schemas[0], name="Bad",
                                                              parameters=(pick_place.schemas[0].parameters[0],)),),
    )
    with pytest.raises(PlanningModelError, match="undeclared parameter"):
        solve(bad_type, GOAL_RED)
    from logos_shared.domain import Entity
    unknown_type = msgspec.structs.replace(pick_place, entities=pick_place.entities + (Entity("x", "Nothing"),))
    with pytest.raises(PlanningModelError, match="unknown type 'Nothing'"):
        solve(unknown_type, GOAL_RED)
    assert issubclass(PlanningModelError, ValueError)


def test_goal_as_fact_list(pick_place):
    result = solve(pick_place, [Fact.parse("in(blue_block, target_bin)")])
    assert result.solved and result.plan.steps[-1].signature == "Release(gripper, blue_block, target_bin)"


def test_deterministic(pick_place):
    goal = goal_of("in(red_block, target_bin)", "in(blue_block, target_bin)", "in(green_block, target_bin)")
    runs = {tuple(solve(pick_place, goal).plan.signatures) for _ in range(3)}
    assert len(runs) == 1


@pytest.mark.parametrize("blocks", [("blue_block", "red_block", "green_block"), ("green_block", "blue_block", "red_block")])
def test_small_optimal_plan_takes_no_detour(make_pick_place, blocks):
    # with another block declared first, the greedy search's first plan visits it on the way
    model = make_pick_place(blocks)
    first = solve(model, GOAL_RED, quality="first")
    assert first.plan.cost == 5.0
    for quality in ("small-optimal", "optimal"):
        result = solve(model, GOAL_RED, quality=quality)
        assert result.plan.signatures == [
            "MoveToPreGrasp(gripper, home, red_block)",
            "Grasp(gripper, red_block, table)",
            "MoveToPlace(gripper, red_block, red_block, target_bin)",
            "Release(gripper, red_block, target_bin)",
        ]
        assert validate(result.plan, model, GOAL_RED).valid


def test_optimal_plan_prefers_cheaper_schema(pick_place):
    # MoveToPlaceViaWaypoint costs 1.5: the optimal search never picks it while MoveToPlace applies
    result = solve(pick_place, goal_of("in(red_block, target_bin)", "in(blue_block, target_bin)"), quality="optimal")
    assert result.plan.cost == 8.0
    assert "MoveToPlaceViaWaypoint" not in [s.schema for s in result.plan.steps]


def test_unknown_quality_is_refused(pick_place):
    with pytest.raises(ValueError, match="quality"):
        solve(pick_place, GOAL_RED, quality="best")


def test_demo_domain_from_the_ontology_plans_four_steps_for_the_agent():
    # the demo's model as the HCG gives it (entities in name order: blue_block first)
    from logos_shared import records
    from logos_shared.ontology import default_domain_path, load_domain

    change = load_domain(default_domain_path())
    model = records.domain_model(change.upsert_nodes, change.upsert_rels)
    assert len(solve(model, GOAL_RED, quality="first").plan.steps) == 5  # the greedy detour
    plan = solve(model, GOAL_RED, quality="small-optimal").plan  # what sophia's loop and node ask for
    assert plan.signatures == [
        "MoveToPreGrasp(gripper, home, red_block)",
        "Grasp(gripper, red_block, table)",
        "MoveToPlace(gripper, red_block, red_block, target_bin)",
        "Release(gripper, red_block, target_bin)",
    ]
    assert validate(plan, model, GOAL_RED).valid
