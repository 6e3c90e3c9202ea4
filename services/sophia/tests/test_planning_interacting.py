"""Interacting goals, negative preconditions, unsolvable problems and budgets."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared.domain import DomainModel, Entity, Goal, Parameter, Predicate, Schema, TypeDef
from logos_shared.facts import Fact
from logos_sophia.planning import LimitReached, PlanFound, Unsolvable, solve, validate

F = Fact.parse


def goal_of(*facts: str, negated: tuple[str, ...] = ()) -> Goal:
    return Goal(tuple(F(f) for f in facts), tuple(F(f) for f in negated))


def test_sussman_anomaly(make_blocks):
    model = make_blocks([["A", "C"], ["B"]])  # C on A; A and B on the table
    goal = goal_of("on(A, B)", "on(B, C)")
    result = solve(model, goal)
    assert isinstance(result, PlanFound)
    assert validate(result.plan, model, goal).valid
    assert result.plan.signatures == ["unstack(C, A)", "put-down(C)", "pick-up(B)", "stack(B, C)",
                                      "pick-up(A)", "stack(A, B)"]


def test_goal_that_must_be_undone_and_redone(make_blocks):
    model = make_blocks([["B", "A"], ["C"]])  # A on B already, but B must go onto C first
    goal = goal_of("on(A, B)", "on(B, C)")
    result = solve(model, goal)
    assert isinstance(result, PlanFound)
    sigs = result.plan.signatures
    assert validate(result.plan, model, goal).valid
    assert sigs[0] == "unstack(A, B)" and sigs[-1] == "stack(A, B)"  # undone, then redone
    assert len(sigs) == 6
    # the goal link for on(A, B) comes from the final stack, not from INIT
    link = next(lk for lk in result.plan.causal_links if lk.fact == F("on(A, B)") and lk.consumer < 0)
    assert link.producer == len(sigs) - 1


def test_goal_already_true_gives_empty_plan(make_blocks):
    model = make_blocks([["A", "B"]])
    result = solve(model, goal_of("on(B, A)"))
    assert isinstance(result, PlanFound) and len(result.plan) == 0


def _door_model() -> DomainModel:
    """Negative preconditions: a door can be opened only when it is not locked and not open."""
    types = (TypeDef("Object"), TypeDef("Door", "Object"), TypeDef("Key", "Object"))
    d, k = Parameter("?d", "Door"), Parameter("?k", "Key")
    preds = (Predicate("open", (d,)), Predicate("locked", (d,)), Predicate("fits", (k, d)),
             Predicate("carrying", (k,)), Predicate("passed", (d,)))
    schemas = (
        Schema("unlock", (d, k), requires=(F("locked(?d)"), F("fits(?k, ?d)"), F("carrying(?k)")),
               deletes=(F("locked(?d)"),)),
        Schema("lock", (d, k), requires=(F("fits(?k, ?d)"), F("carrying(?k)")), requires_not=(F("open(?d)"), F("locked(?d)")),
               causes=(F("locked(?d)"),)),
        Schema("open", (d,), requires_not=(F("locked(?d)"), F("open(?d)")), causes=(F("open(?d)"),)),
        Schema("close", (d,), requires=(F("open(?d)"),), deletes=(F("open(?d)"),)),
        Schema("pass", (d,), requires=(F("open(?d)"),), causes=(F("passed(?d)"),)),
        Schema("take", (k,), requires_not=(F("carrying(?k)"),), causes=(F("carrying(?k)"),)),
    )
    ents = (Entity("door1", "Door"), Entity("door2", "Door"), Entity("key1", "Key"))
    facts = (F("locked(door1)"), F("fits(key1, door1)"), F("open(door2)"))
    return DomainModel("doors", types, preds, schemas, ents, facts)


def test_negative_preconditions_and_negative_goals():
    model = _door_model()
    goal = goal_of("passed(door1)", "locked(door1)", negated=("open(door1)", "open(door2)"))
    result = solve(model, goal)
    assert isinstance(result, PlanFound), result
    plan = result.plan
    assert validate(plan, model, goal).valid
    sigs = plan.signatures
    assert sigs.index("open(door1)") > sigs.index("unlock(door1, key1)")
    assert sigs.index("lock(door1, key1)") > sigs.index("close(door1)")
    neg = [lk for lk in plan.causal_links if lk.negated]
    assert any(lk.fact == F("open(door1)") and lk.consumer >= 0 for lk in neg)
    # lock needs "not open(door1)", produced by close; open(door1) is a threat ordered before close
    lock = sigs.index("lock(door1, key1)")
    close = sigs.index("close(door1)")
    assert any(lk.negated and lk.producer == close and lk.consumer == lock for lk in plan.causal_links)
    threat_reasons = [r for o in plan.orderings for r in o.reasons if r.kind == "threat" and r.link.negated]
    assert threat_reasons
    assert "makes true" in str(threat_reasons[0])


def test_validate_rejects_negative_precondition_violation():
    model = _door_model()
    report = validate(["open(door1)"], model)
    assert not report.valid and report.failed_step == 0 and "locked(door1) holds" in report.message
    report = validate(["take(key1)", "take(key1)"], model)
    assert not report.valid and report.failed_step == 1


def test_unsolvable_no_schema_causes_goal(pick_place):
    model = msgspec.structs.replace(pick_place, entities=pick_place.entities + (Entity("shelf", "Surface"),))
    result = solve(model, goal_of("on(red_block, shelf)"))
    assert isinstance(result, Unsolvable)
    assert result.reason == "goal fact on(red_block, shelf) is unreachable: no schema causes it"
    assert result.unreachable == (F("on(red_block, shelf)"),)


def test_unsolvable_no_grounding_reaches_goal(make_pick_place):
    model = make_pick_place(on_table=("blue_block",))  # red_block is nowhere graspable
    result = solve(model, goal_of("in(red_block, target_bin)"))
    assert isinstance(result, Unsolvable)
    assert result.reason == ("goal fact in(red_block, target_bin) is unreachable: "
                             "no reachable grounding of Release causes it")


def test_unsolvable_by_exhausted_search(make_pick_place):
    model = make_pick_place(bins=("target_bin", "other_bin"))
    goal = goal_of("in(red_block, target_bin)", "in(red_block, other_bin)")  # relaxed-reachable only
    result = solve(model, goal)
    assert isinstance(result, Unsolvable)
    assert result.reason.startswith("search space exhausted (")
    assert result.stats is not None and result.stats.expanded > 1
    n = int(result.reason.split("(")[1].split()[0])
    assert n == result.stats.expanded


def test_limit_reached_nodes_and_time(make_pick_place):
    model = make_pick_place()
    goal = goal_of("in(red_block, target_bin)", "in(blue_block, target_bin)", "in(green_block, target_bin)")
    result = solve(model, goal, node_limit=2)
    assert isinstance(result, LimitReached) and result.which == "nodes"
    assert result.stats.expanded <= 2
    result = solve(model, goal, time_limit=0.0)
    assert isinstance(result, LimitReached) and result.which == "time"
    assert solve(model, goal, node_limit=10_000).solved


def test_unreachable_negated_goal(make_blocks):
    model = make_blocks([["A"]])
    model = msgspec.structs.replace(model, predicates=model.predicates + (Predicate("heavy", (Parameter("?x", "Block"),)),),
                                    facts=model.facts + (F("heavy(A)"),))
    result = solve(model, goal_of(negated=("heavy(A)",)))
    assert isinstance(result, Unsolvable)
    assert "not heavy(A)" in result.reason and "no schema deletes it" in result.reason


@pytest.mark.parametrize("bad", ["Grasp(gripper, red_block)", "Fly(gripper)", "Grasp(gripper, table, red_block)"])
def test_validate_rejects_bad_steps(pick_place, bad):
    report = validate(["MoveToPreGrasp(gripper, home, red_block)", bad], pick_place)
    assert not report.valid and report.failed_step == 1


def test_validate_checks_distinct_and_goal(pick_place):
    report = validate(["MoveToPreGrasp(gripper, home, home)"], pick_place)
    assert not report.valid  # home is a Pose, not a Block
    report = validate(["MoveToPreGrasp(gripper, home, red_block)", "MoveToPreGrasp(gripper, red_block, red_block)"],
                      pick_place)
    assert not report.valid and "must differ" in report.message
    report = validate(["MoveToPreGrasp(gripper, home, red_block)"], pick_place, goal_of("in(red_block, target_bin)"))
    assert not report.valid and report.failed_step is None and "goal fact" in report.message
