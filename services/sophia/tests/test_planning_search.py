"""Search internals: landmarks, heuristic values, both search configurations, plan shortening."""

from __future__ import annotations

from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_sophia.planning import pddl
from logos_sophia.planning.grounding import ground
from logos_sophia.planning.search import LandmarkCountHeuristic, RelaxedPlanHeuristic, greedy_search, shorten

F = Fact.parse


def test_landmarks_of_pick_and_place(pick_place):
    task = ground(pick_place, Goal((F("in(red_block, target_bin)"),)))
    lm = LandmarkCountHeuristic(task)
    names = {str(task.facts[fact][0]): (bit, parents) for bit, fact, parents in lm.table}
    for f in ("in(red_block, target_bin)", "holding(gripper, red_block)", "arm_at(gripper, red_block)",
              "arm_at(gripper, target_bin)", "gripper_empty(gripper)", "on(red_block, table)"):
        assert f in names, f
    bit_holding = names["holding(gripper, red_block)"][0]
    assert names["in(red_block, target_bin)"][1] & bit_holding  # holding is ordered before in
    acc = lm.initial(task.init)
    h, _ = lm.evaluate(task.init, acc, [])
    assert h == 4  # in, holding, arm_at(red_block), arm_at(target_bin) still to achieve


def test_ff_heuristic_values(pick_place):
    task = ground(pick_place, Goal((F("in(red_block, target_bin)"),)))
    h, preferred, applicable = RelaxedPlanHeuristic(task).evaluate(task.init)
    assert h == 4
    assert [task.signature(o) for o in preferred] == ["MoveToPreGrasp(gripper, home, red_block)"]
    assert len(applicable) == 3  # a pre-grasp move to each block


def test_both_configurations_solve_and_shorten_keeps_validity(bench_dir):
    model, goal = pddl.load(bench_dir / "depot" / "domain.pddl", bench_dir / "depot" / "p03.pddl")
    task = ground(model, goal)
    for landmarks in (True, False):
        out = greedy_search(task, landmarks=landmarks)
        assert out.status == "found"
        short = shorten(task, out.plan)
        assert len(short) <= len(out.plan)
        state = task.init
        for o in short:
            assert task.pre[o] <= state
            state = (state - task.dele[o]) | task.add[o]
        assert task.goal <= state


def test_additive_relaxed_plan_values(pick_place):
    task = ground(pick_place, Goal((F("in(red_block, target_bin)"),)))
    h, preferred, applicable = RelaxedPlanHeuristic(task, additive=True).evaluate(task.init)
    assert h == 4
    assert [task.signature(o) for o in preferred] == ["MoveToPreGrasp(gripper, home, red_block)"]
    assert len(applicable) == 3


def test_second_phase_with_lookahead_finds_valid_plans(bench_dir, monkeypatch):
    from logos_sophia.planning import search

    monkeypatch.setattr(search, "FIRST_PHASE_EXPANSIONS", 1)
    model, goal = pddl.load(bench_dir / "depot" / "domain.pddl", bench_dir / "depot" / "p03.pddl")
    task = ground(model, goal)
    for landmarks in (True, False):
        out = greedy_search(task, landmarks=landmarks)
        assert out.status == "found"
        assert out.expanded > 1
        for plan in (out.plan, shorten(task, out.plan)):
            state = task.init
            for o in plan:
                assert task.pre[o] <= state
                state = (state - task.dele[o]) | task.add[o]
            assert task.goal <= state


def test_optimal_search_solves_sussman_in_six(make_blocks):
    from logos_shared.domain import Goal
    from logos_shared.facts import Fact
    from logos_sophia.planning import solve, validate

    model = make_blocks([["A", "C"], ["B"]])
    goal = Goal((Fact.parse("on(A, B)"), Fact.parse("on(B, C)")))
    result = solve(model, goal, quality="optimal")
    assert len(result.plan.steps) == 6
    assert validate(result.plan, model, goal).valid


def test_memory_limit_is_a_typed_limit(make_blocks):
    from logos_shared.domain import Goal
    from logos_shared.facts import Fact
    from logos_sophia.planning import LimitReached, solve

    model = make_blocks([["A", "C"], ["B"]])
    goal = Goal((Fact.parse("on(A, B)"), Fact.parse("on(B, C)")))
    for quality in ("first", "optimal"):
        result = solve(model, goal, quality=quality, memory_limit_mb=1)
        assert isinstance(result, LimitReached) and result.which == "memory"
    assert solve(model, goal, memory_limit_mb=4096).solved


def test_small_optimal_falls_back_to_the_greedy_search(make_blocks, monkeypatch):
    from logos_shared.domain import Goal
    from logos_shared.facts import Fact
    from logos_sophia.planning import planner, solve, validate

    model = make_blocks([["A", "B", "C", "D", "E"]])
    goal = Goal(tuple(Fact.parse(f) for f in ("on(D, E)", "on(C, D)", "on(B, C)", "on(A, B)")))
    monkeypatch.setattr(planner, "SMALL_TASK_EXPANSIONS", 1)  # A* gives up at once
    result = solve(model, goal, quality="small-optimal")
    assert result.solved and validate(result.plan, model, goal).valid
    monkeypatch.setattr(planner, "SMALL_TASK_SECONDS", 0.0)
    assert solve(model, goal, quality="small-optimal").solved
