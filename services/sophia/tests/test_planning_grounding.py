"""Grounding: type hierarchy, binding constraints, static facts and reachability pruning."""

from __future__ import annotations

from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_sophia.planning import pddl
from logos_sophia.planning.grounding import GroundingFailure, Task, ground

F = Fact.parse


def _sigs(task: Task) -> set[str]:
    return {task.signature(o) for o in range(task.num_ops)}


def test_supertype_parameters_bind_subtype_entities(make_pick_place):
    model = make_pick_place(blocks=("red_block", "blue_block"))
    task = ground(model, Goal((F("in(red_block, target_bin)"), F("in(blue_block, target_bin)"))))
    assert isinstance(task, Task)
    sigs = _sigs(task)
    # ?from - Place binds the home Pose, blocks and the bin
    assert "MoveToPreGrasp(gripper, home, red_block)" in sigs
    assert "MoveToPreGrasp(gripper, target_bin, blue_block)" in sigs
    assert "MoveToPreGrasp(gripper, blue_block, red_block)" in sigs
    # distinct(?from, ?b) and distinct(?from, ?c)
    assert not any(s.startswith("MoveToPreGrasp(gripper, red_block, red_block") for s in sigs)
    assert "MoveToPlace(gripper, red_block, target_bin, target_bin)" not in sigs
    # ?s - Surface never binds a block; ?b - Block never binds the bin
    assert not any(s.startswith("Grasp(gripper, target_bin") for s in sigs)


def test_reachability_prunes_unreachable_actions(make_pick_place):
    model = make_pick_place(on_table=("red_block",))  # blue and green are not graspable
    task = ground(model, Goal((F("in(red_block, target_bin)"),)))
    sigs = _sigs(task)
    assert "Grasp(gripper, red_block, table)" in sigs
    held = {task.args[o][1] for o in range(task.num_ops) if task.names[o] in ("Grasp", "Release", "MoveToPlace")}
    assert held == {"red_block"}
    facts = {str(f) for f, positive in task.facts}
    assert "holding(gripper, blue_block)" not in facts


def test_static_facts_are_compiled_away(bench_dir):
    model, goal = pddl.load(bench_dir / "logistics00" / "domain.pddl",
                            bench_dir / "logistics00" / "probLOGISTICS-4-0.pddl")
    task = ground(model, goal)
    preds = {f.predicate for f, _ in task.facts}
    assert preds <= {"at", "in"}  # in-city, truck, package, ... are static
    city = {f.args[0]: f.args[1] for f in model.facts if f.predicate == "in-city"}
    for o in range(task.num_ops):
        if task.names[o] == "drive-truck":
            _, a, b, c = task.args[o]
            assert city[a] == city[b] == c


def test_relaxed_unreachable_goal_reports_failure(make_pick_place):
    model = make_pick_place(on_table=())
    result = ground(model, Goal((F("in(red_block, target_bin)"),)))
    assert isinstance(result, GroundingFailure)
    assert result.unreachable == (F("in(red_block, target_bin)"),)


def test_excluded_actions_are_not_grounded(pick_place):
    goal = Goal((F("in(red_block, target_bin)"),))
    task = ground(pick_place, goal, exclude_actions=["Grasp(gripper, red_block, table)"])
    assert isinstance(task, GroundingFailure)
    assert "some groundings are excluded" in task.reason
