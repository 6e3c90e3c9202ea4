"""How progress and failures read: stage words once, details indented, numbers rounded, English."""

from __future__ import annotations

import re

from logos_apollo.client import GoalWatch
from logos_apollo.render import INDENT, STAGE_WIDTH, progress_lines, seconds, short_id
from logos_shared.facts import Fact
from logos_shared.messages.sophia import Progress
from logos_shared.world import Collision, Failure, ObjectDropped, StepTimeout, Unreachable

PLAN = "3f2a9c1e-0000-4000-8000-000000000000"
IN_BIN = Fact("in", ("red_block", "target_bin"))


def event(stage: str, message: str = "", **fields) -> Progress:
    return Progress(goal_id="g", stage=stage, message=message, plan_id=PLAN, **fields)


def plain(lines: list[str]) -> list[str]:
    return [re.sub(r"\[/?[a-z ]*\]", "", line) for line in lines]


def test_the_stage_word_is_said_once_and_details_are_indented():
    achieved = plain(progress_lines(event("achieved", "goal achieved: observed in the physics", facts=(IN_BIN,))))
    assert achieved[0].split().count("achieved") == 1, achieved
    assert achieved[1].startswith(INDENT) and "in(red_block, target_bin)" in achieved[1]
    planned = plain(progress_lines(event("planned", "0: MoveToPreGrasp(gripper, red_block)\n1: Grasp(gripper, red_block)",
                                         duration_s=0.123456789)))
    assert planned[0] == f"{'planned':>{STAGE_WIDTH}}  plan {short_id(PLAN)} in 0.1 s:"
    assert planned[1:] == [INDENT + "0: MoveToPreGrasp(gripper, red_block)", INDENT + "1: Grasp(gripper, red_block)"]
    recorded = plain(progress_lines(event("recorded", "recording written to /r/goal.rrd", recording="/r/goal.rrd")))
    assert recorded == [f"{'recorded':>{STAGE_WIDTH}}  /r/goal.rrd"]


def test_an_executed_step_reads_with_its_rounded_time_and_observation():
    lines = plain(progress_lines(event("executed", "Grasp(gripper, red_block): done", step=1, schema="Grasp",
                                       args=("gripper", "red_block"), duration_s=1.23456789, facts=(IN_BIN,))))
    assert lines[0].endswith("step 1 Grasp(gripper, red_block) done in 1.2 s")
    assert lines[1] == INDENT + "observed: in(red_block, target_bin)"
    assert seconds(0.0123) == "0.012 s" and seconds(27.4) == "27 s"


def test_typed_failures_read_in_english_with_rounded_numbers():
    hit = Collision(with_body="pillar", at_time=1.2345678901234567, position=(0.025000000000000001, -0.1, 0.6))
    assert hit.describe() == "collided with pillar at (0.025, -0.1, 0.6) m, 1.235 s into the run"
    far = Unreachable("red_block", (0.9, 0.0, 0.4), ((-0.4, 0.4), (-0.4, 0.4), (0.4, 0.9)))
    assert far.describe() == ("red_block at (0.9, 0, 0.4) m is out of the gripper's reach "
                              "(x -0.4 to 0.4, y -0.4 to 0.4, z 0.4 to 0.9 m)")
    assert StepTimeout(12.000000001).describe() == "the step did not finish within 12 s"
    assert ObjectDropped("red_block", 2.5, (0.1, 0.2, 0.42)).describe().startswith("dropped red_block at")

    class Slipped(Failure, tag="slipped_for_test"):
        body: str
        slip_m: float

    generic = Slipped("red_block", 0.012345678).describe()
    assert generic == "Slipped: body red_block, slip m 0.012" and "(" not in generic


def test_a_failed_rehearsal_names_the_step_and_the_failure():
    why = Collision(with_body="pillar", at_time=0.5, position=(0.0, 0.0, 0.6)).describe()
    lines = plain(progress_lines(event("imagined", f"rehearsal of MoveToPlace(gripper, red_block) failed: {why}",
                                       step=2, schema="MoveToPlace", args=("gripper", "red_block"), failure=why)))
    assert lines[0].endswith("step 2 MoveToPlace(gripper, red_block) fails in rehearsal")
    assert lines[1:] == [INDENT + why]


def test_the_watch_keeps_the_outcome_the_plan_and_the_recording():
    watch = GoalWatch(execute=False)
    for e in (event("state", facts=(IN_BIN,)), event("rehearsed", "ok"),
              event("recorded", recording="/r/goal.rrd")):
        watch.see(e)
    assert (watch.outcome, watch.plan_id, watch.recording, watch.facts) == ("rehearsed", PLAN, "/r/goal.rrd", (IN_BIN,))
    failed = GoalWatch()
    for e in (event("rehearsed", "ok"), event("failed", "talos stopped")):
        failed.see(e)
    assert (failed.outcome, failed.failure) == ("failed", "talos stopped")


def test_a_plan_id_is_taken_by_any_unique_prefix_and_an_ambiguous_one_names_the_candidates():
    import pytest

    from logos_apollo.client import AmbiguousPlanId, match_prefix
    from logos_shared.errors import BadRequest, NotFound

    ids = ["3f2a9c1e-aaaa", "3f2b0000-bbbb", "9d00c0de-cccc"]
    assert match_prefix("3f2a", ids) == "3f2a9c1e-aaaa" and match_prefix("9", ids) == "9d00c0de-cccc"
    assert match_prefix("3f2b0000-bbbb", ids) == "3f2b0000-bbbb"
    with pytest.raises(AmbiguousPlanId) as ambiguous:
        match_prefix("3f2", ids)
    assert isinstance(ambiguous.value, BadRequest) and ambiguous.value.candidates == ("3f2a9c1e-aaaa", "3f2b0000-bbbb")
    assert "3f2a9c1e-aaaa" in ambiguous.value.message and "3f2b0000-bbbb" in ambiguous.value.message
    with pytest.raises(NotFound, match="logos plans"):
        match_prefix("ffff", ids)


def test_a_long_list_of_facts_wraps_between_facts_never_inside_one():
    many = tuple(Fact("on", (f"block_{i}", "table")) for i in range(12))
    lines = plain(progress_lines(event("state", facts=many)))[1:]
    assert len(lines) > 1 and all(line.startswith(INDENT) for line in lines)
    assert " ".join(line.strip() for line in lines) == ", ".join(map(str, many))
    assert all(line.endswith("),") for line in lines[:-1]) and lines[-1].endswith(")")
