"""Goals run one at a time, in order, each told how many are ahead; a crash's leftovers are marked."""

from __future__ import annotations

import threading

from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_shared.plans import PlanStep
from logos_shared.records import PlanHeader, StoredPlan, StoredStep, plan_header, step_uuid
from logos_sophia.goals import GoalQueue
from logos_sophia.recovery import interrupted_change

PLAN = "11111111-1111-4111-8111-111111111111"


def test_goals_run_in_order_one_at_a_time_with_their_positions():
    release = threading.Event()
    log: list[tuple[str, str]] = []
    finished = threading.Event()
    running = 0
    overlap = []

    def run(goal: str) -> None:
        nonlocal running
        running += 1
        overlap.append(running)
        log.append(("start", goal))
        if goal == "a":
            release.wait(30)
        log.append(("end", goal))
        running -= 1
        if goal == "d":
            finished.set()

    positions: list[tuple[str, int]] = []
    queue = GoalQueue(run, lambda goal, ahead: positions.append((goal, ahead)), before_each=lambda: log.append(("prep", "")))
    try:
        assert queue.submit("a") == 0
        while ("start", "a") not in log:  # "a" holds the world
            threading.Event().wait(0.01)
        assert [queue.submit(g) for g in "bcd"] == [1, 2, 3]
        release.set()
        assert finished.wait(30)
    finally:
        queue.close()
    assert [e for e in log if e[0] != "prep"] == [(k, g) for g in "abcd" for k in ("start", "end")]
    assert log[0] == ("prep", "")
    assert log.count(("prep", "")) == 5 and max(overlap) == 1  # once at the start, then before each goal
    assert positions[:3] == [("b", 1), ("c", 2), ("d", 3)]  # on arrival
    assert ("c", 1) in positions and ("d", 2) in positions and ("d", 1) in positions  # as the queue moves
    assert not any(goal == "a" for goal, _ in positions)


def test_a_crashing_goal_does_not_stop_the_queue():
    done = threading.Event()

    def run(goal: str) -> None:
        if goal == "bad":
            raise RuntimeError("boom")
        done.set()

    queue = GoalQueue(run, lambda *_: None)
    try:
        queue.submit("bad")
        queue.submit("good")
        assert done.wait(30)
    finally:
        queue.close()


def test_what_a_crash_left_running_is_marked_interrupted_with_the_reason():
    running = PlanStep(index=1, schema="Grasp", args=("gripper", "red_block"))
    done = PlanStep(index=0, schema="MoveToPreGrasp", args=("gripper", "red_block"))
    header = PlanHeader(PLAN, Goal(facts=(Fact("holding", ("gripper", "red_block")),)), "running",
                        goal_id="g-1", description="executing")
    stored = StoredPlan(header, (StoredStep(done, "done"), StoredStep(running, "running")))
    change = interrupted_change(stored, "sophia stopped")
    back = {n.uuid: n for n in change.upsert_nodes}
    assert set(back) == {PLAN, step_uuid(PLAN, 1)}  # the done step is left as it is
    plan = plan_header(back[PLAN])
    assert plan.status == "interrupted" and plan.goal_id == "g-1"
    assert plan.description == "executing; interrupted: sophia stopped"
    step = back[step_uuid(PLAN, 1)]
    assert step.properties["status"] == "interrupted" and "interrupted: sophia stopped" in step.properties["description"]


def test_recent_keeps_only_the_most_recently_used_values():
    from logos_sophia.goals import Recent

    recent: Recent[str, int] = Recent(2)
    recent["a"], recent["b"] = 1, 2
    assert recent.get("a") == 1  # a read keeps "a": "b" is now the oldest
    recent["c"] = 3
    assert (recent.get("a"), recent.get("b"), recent.get("c"), len(recent)) == (1, None, 3, 2)
