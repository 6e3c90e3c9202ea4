"""Failures come from physics and are typed: collisions, slips, drops, reach, malformed steps."""

from __future__ import annotations

import numpy as np
import pytest

from logos_shared.facts import Fact
from logos_shared.world import (
    Collision,
    GraspFailed,
    InvalidStep,
    ObjectDropped,
    StepTimeout,
    Pose,
    Step,
    UnknownEntity,
    Unreachable,
)
from logos_talos.scenarios import default_scene, pick_and_place, wall_scene, with_block
from logos_talos.world import World


def test_a_wall_makes_the_direct_transfer_collide_but_not_the_waypoint():
    world = World(wall_scene())
    start = world.snapshot()
    direct = world.simulate(pick_and_place())
    assert not direct.success and direct.first_failure_index == 2
    failure = direct.outcomes[2].failure
    assert isinstance(failure, Collision) and failure.with_body == "wall"
    assert failure.at_time > direct.outcomes[1].observed.time
    # The contact is on the pillar's surface.
    wall = world.scene.obstacles[0]
    for axis in range(3):
        assert abs(failure.position[axis] - wall.pose.position[axis]) <= wall.size[axis] / 2 + 0.01
    via = world.simulate(pick_and_place(via_waypoint=True))
    assert via.success, [o.failure for o in via.outcomes]
    assert Fact("in", ("red_block", "target_bin")) in via.outcomes[-1].observed.facts
    assert world.snapshot() == start


@pytest.mark.parametrize(
    "changes",
    [
        {"friction": (0.05, 0.01, 0.0001)},  # slippery
        {"mass": 2.0},  # heavier than the grip force can hold
    ],
    ids=["slippery", "heavy"],
)
def test_a_block_the_grip_cannot_hold_fails_typed(changes):
    world = World(with_block(default_scene(), "red_block", **changes))
    result = world.simulate(pick_and_place())
    assert not result.success
    index = result.first_failure_index
    failure = result.outcomes[index].failure
    assert isinstance(failure, (GraspFailed, ObjectDropped)), failure
    assert index in (1, 2)  # at the grasp (lift) or during the transfer
    assert Fact("holding", ("gripper", "red_block")) not in result.outcomes[index].observed.facts


def test_the_same_block_with_normal_friction_and_mass_is_held():
    world = World(with_block(default_scene(), "red_block", friction=(1.5, 0.01, 0.0001), mass=0.05))
    assert world.simulate(pick_and_place()).success


def test_a_disturbance_during_transfer_is_reported_as_a_drop():
    world = World()
    plan = pick_and_place()
    for step in plan[:2]:
        assert world.execute(step).success
    body = world.model.body("red_block").id
    t0 = world.time

    def yank(data):  # an external downward pull on the block, 0.3 s into the transfer
        if 0.3 < data.time - t0 < 0.6:
            data.xfrc_applied[body, 2] = -40.0
        else:
            data.xfrc_applied[body, 2] = 0.0

    outcome = world.execute(plan[2], tick=yank)
    assert isinstance(outcome.failure, ObjectDropped), outcome.failure
    assert outcome.failure.body == "red_block"
    assert t0 + 0.3 < outcome.failure.at_time < t0 + 0.7
    assert Fact("gripper_empty", ("gripper",)) in outcome.observed.facts


def test_a_block_beyond_reach_is_unreachable_before_moving():
    scene = default_scene()
    top = scene.table.top_z
    world = World(with_block(scene, "red_block", pose=Pose((0.38, 0.05, top + 0.02))))
    before = world.snapshot()
    outcome = world.execute(pick_and_place()[0])
    assert isinstance(outcome.failure, Unreachable)
    assert outcome.failure.target == "red_block"
    assert outcome.failure.position[0] == pytest.approx(0.38, abs=1e-3)
    assert outcome.failure.limits[0] == (-0.35, 0.35)
    assert outcome.sim_duration == 0.0 and world.snapshot() == before


@pytest.mark.parametrize(
    ("step", "kind", "detail"),
    [
        (Step("Teleport", ("gripper", "red_block")), InvalidStep, "unknown schema"),
        (Step("Grasp", ("gripper", "red_block")), InvalidStep, "takes 3 arguments"),
        (Step("Grasp", ("gripper", "purple_block", "table")), UnknownEntity, "purple_block"),
        (Step("Grasp", ("gripper", "target_bin", "table")), InvalidStep, "expected a Block"),
        (Step("MoveToPreGrasp", ("table", "home", "red_block")), InvalidStep, "expected a Gripper"),
        (Step("MoveToPlace", ("gripper", "red_block", "home", "target_bin")), InvalidStep, "not holding"),
        (Step("Release", ("gripper", "red_block", "target_bin")), InvalidStep, "not holding"),
    ],
)
def test_malformed_or_impossible_steps_fail_typed_and_change_nothing(step, kind, detail):
    world = World()
    before = world.snapshot()
    observed_before = world.observe()
    outcome = world.execute(step)
    assert not outcome.success and isinstance(outcome.failure, kind)
    assert detail in outcome.failure.describe()
    assert outcome.sim_duration == 0.0
    assert world.snapshot() == before
    assert outcome.observed == observed_before
    # And the same inside a rollout: the first step fails, the world is untouched.
    result = world.simulate([step, *pick_and_place()])
    assert result.first_failure_index == 0 and len(result.outcomes) == 1
    assert world.snapshot() == before


def test_moving_to_a_block_while_holding_another_is_invalid():
    world = World()
    for step in pick_and_place()[:2]:
        world.execute(step)
    before = world.snapshot()
    outcome = world.execute(Step("MoveToPreGrasp", ("gripper", "red_block", "blue_block")))
    assert isinstance(outcome.failure, InvalidStep) and "holding red_block" in outcome.failure.reason
    assert world.snapshot() == before


def test_a_second_block_goes_into_the_bin_on_the_first():
    world = World()
    plan = pick_and_place() + pick_and_place("blue_block", start="target_bin")
    result = world.simulate(plan)
    assert result.success, [o.failure for o in result.outcomes]
    final = result.outcomes[-1].observed
    assert {Fact("in", ("red_block", "target_bin")), Fact("in", ("blue_block", "target_bin"))} <= set(final.facts)
    assert np.linalg.norm(np.array(final.poses["blue_block"].position) - final.poses["red_block"].position) > 0.03


def test_closing_on_nothing_is_a_failed_grasp_and_the_fingers_reopen():
    world = World()  # the gripper is at home, far from the block
    outcome = world.execute(Step("Grasp", ("gripper", "red_block", "table")))
    assert isinstance(outcome.failure, GraspFailed)
    assert "closed without red_block" in outcome.failure.reason
    assert outcome.observed.gripper_opening > 0.07
    assert Fact("gripper_empty", ("gripper",)) in outcome.observed.facts


def test_a_jammed_arm_times_out():
    world = World()
    assert world.execute(pick_and_place()[0]).success
    carriage = world.model.body("gripper").id

    def jam(data):  # an external force the servos cannot beat within their integral bound
        data.xfrc_applied[carriage, 0] = -60.0

    move = Step("MoveToPreGrasp", ("gripper", "red_block", "blue_block"))
    outcome = world.execute(move, tick=jam)
    assert isinstance(outcome.failure, StepTimeout), outcome.failure
    assert outcome.failure.after_s >= 8.0
    world.data.xfrc_applied[carriage] = 0.0
    again = world.execute(move)
    assert again.success and Fact("arm_at", ("gripper", "blue_block")) in again.observed.facts
