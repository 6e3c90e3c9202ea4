"""A goal's recording read back: both timelines at the frame rate, every body, the plan graph, a blueprint."""

from __future__ import annotations

from collections import Counter

from rerun.chunk import RrdReader

from logos_shared.facts import Fact
from logos_shared.messages.sophia import Progress
from logos_shared.plans import GOAL, CausalLink, Ordering, Plan, PlanStep
from logos_shared.world import BodyBox, BodyPose, BodyShape, Motion, ObservedState, Step, StepOutcome
from logos_sophia.recording import WORLD, GoalRecording, rehearsal_branch

PLAN = "0123abcd-0000-4000-8000-000000000000"
STILL = BodyPose((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))
BOX = BodyBox(half_size=(0.02, 0.02, 0.02), center=(0.0, 0.0, 0.0), quaternion=(1.0, 0.0, 0.0, 0.0), rgba=(1, 0, 0, 1))
SHAPES = (BodyShape("table", (BOX,), False, BodyPose((0.0, 0.0, 0.38), (1.0, 0.0, 0.0, 0.0))),
          BodyShape("target_bin", (BOX,) * 5, False, STILL),
          BodyShape("red_block", (BOX,), True, STILL),
          BodyShape("gripper_left_finger", (BOX, BOX), True, STILL))
MOVING = ("red_block", "gripper_left_finger")


def motion(start: float, frames: int) -> Motion:
    times = tuple(start + 0.02 * i for i in range(frames))
    return Motion(bodies=MOVING, times=times,
                  frames=tuple((BodyPose((0.001 * i, 0.0, 0.42), STILL.quaternion),) * 2 for i in range(frames)),
                  tool=tuple((0.001 * i, 0.0, 0.7) for i in range(frames)), shapes=SHAPES)


def outcome(start: float, frames: int) -> StepOutcome:
    end = start + 0.02 * (frames - 1)
    observed = ObservedState(time=end, facts=(Fact("holding", ("gripper", "red_block")),), poses={},
                             gripper_opening=0.04, contacts=(), tool_position=(0.0, 0.0, 0.7))
    return StepOutcome(step=Step("Grasp", ("gripper", "red_block")), success=True, failure=None, observed=observed,
                       sim_duration=end - start, motion=motion(start, frames))


def rows(path) -> Counter:
    """Rows logged per (entity, timeline); static rows under the timeline ``static``."""
    counts: Counter = Counter()
    for chunk in RrdReader(path).stream():
        for timeline in ([t for t in chunk.timeline_names if t != "log_time"] or ["static"]):
            counts[(chunk.entity_path, timeline)] += chunk.num_rows
    return counts


def test_a_goal_recording_holds_rehearsal_and_execution_on_their_own_timelines(tmp_path):
    path = tmp_path / "goal.rrd"
    recording = GoalRecording(path, "goal-1")
    steps = (PlanStep(0, "MoveToPreGrasp", ("gripper", "red_block")), PlanStep(1, "Grasp", ("gripper", "red_block")))
    held = Fact("holding", ("gripper", "red_block"))
    recording.plan(PLAN, Plan(steps=steps, causal_links=(CausalLink(1, held, GOAL),), precedes=(Ordering(0, 1),)))
    rehearsal = rehearsal_branch(PLAN)
    for index, start in enumerate((0.0, 1.0)):
        rehearsed = outcome(start, 51)
        recording.motion(rehearsal, rehearsed.motion)
        recording.step(rehearsal, rehearsed, index)
    for start in (0.0, 1.0):
        executed = outcome(start, 51)
        recording.motion(WORLD, executed.motion)
        recording.step(WORLD, executed)
    recording.progress(Progress(goal_id="goal-1", stage="achieved", message="goal achieved"))
    recording.close()

    counts = rows(path)
    for body in MOVING:
        assert counts[(f"/world/bodies/{body}", "execution")] == 102, counts
        assert counts[(f"/{rehearsal}/bodies/{body}", "rehearsal")] == 102
    assert not [key for key in counts if key[0].startswith(f"/{rehearsal}") and key[1] == "execution"]
    for body in ("table", "target_bin", "red_block", "gripper_left_finger"):
        assert counts[(f"/world/bodies/{body}", "static")] >= 1 and counts[(f"/{rehearsal}/bodies/{body}", "static")] >= 1
    assert counts[("/world/gripper_path", "execution")] == 102
    assert counts[("/world/steps", "execution")] == 4  # each step's start and end
    assert counts[(f"/plans/{PLAN[:8]}", "event")] >= 1 and counts[("/log", "execution")] == 1
    reader = RrdReader(path)
    assert [r.recording_id for r in reader.recordings()] == ["goal-1"] and reader.blueprints()
