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
    Overloaded,
    Slipped,
    StepTimeout,
    Pose,
    Step,
    UnknownEntity,
    Unreachable,
)
from logos_talos.controllers import SLIP_TOLERANCE
from logos_talos.scenarios import default_scene, pick_and_place, variant_scene, wall_scene, with_block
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


def test_a_slippery_block_slips_out_of_a_normal_grasp_and_is_held_by_a_firm_one():
    world = World(variant_scene("slippery"))
    start = world.snapshot()
    normal = world.simulate(pick_and_place())
    assert not normal.success and normal.first_failure_index == 1
    slip = normal.outcomes[1].failure
    assert isinstance(slip, Slipped) and slip.body == "red_block", slip
    assert slip.distance > slip.tolerance == SLIP_TOLERANCE
    assert 0 < slip.into_step_s <= normal.outcomes[1].sim_duration
    assert Fact("holding", ("gripper", "red_block")) not in normal.outcomes[1].observed.facts
    firm = world.simulate(pick_and_place(grasp="GraspFirmly"))
    assert firm.success, [o.failure for o in firm.outcomes]
    assert Fact("in", ("red_block", "target_bin")) in firm.outcomes[-1].observed.facts
    assert world.snapshot() == start


def test_a_heavy_block_slips_in_a_fast_carry_and_not_in_a_slow_one():
    world = World(variant_scene("heavy"))
    fast = world.simulate(pick_and_place())
    assert not fast.success and fast.first_failure_index == 2
    slip = fast.outcomes[2].failure
    assert isinstance(slip, Slipped) and slip.distance > SLIP_TOLERANCE, slip
    assert slip.tool_speed > world.scene.gripper.slow_carry_speed
    assert slip.at_time > fast.outcomes[1].observed.time
    slow = world.simulate(pick_and_place(move="MoveToPlaceSlowly"))
    assert slow.success, [o.failure for o in slow.outcomes]
    assert Fact("in", ("red_block", "target_bin")) in slow.outcomes[-1].observed.facts


@pytest.mark.parametrize("grasp", ["Grasp", "GraspFirmly"])
def test_a_block_above_the_payload_rating_overloads_the_lift_in_either_grasp(grasp):
    world = World(variant_scene("too-heavy"))
    result = world.simulate(pick_and_place(grasp=grasp))
    assert not result.success and result.first_failure_index == 1
    failure = result.outcomes[1].failure
    assert isinstance(failure, Overloaded), failure
    assert failure.actuator == "gripper_az" and failure.rating == "payload"
    assert failure.limit == pytest.approx(world.scene.gripper.payload * 9.81)
    assert failure.excess > 0
    assert Fact("gripper_empty", ("gripper",)) in result.outcomes[1].observed.facts


def test_a_block_within_the_rating_does_not_overload():
    world = World(with_block(default_scene(), "red_block", mass=0.8))
    assert world.simulate(pick_and_place()).success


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
    with pytest.raises(ValueError, match="red_block .* is out of the gripper's reach"):
        World(with_block(scene, "red_block", pose=Pose((0.38, 0.05, top + 0.02))))  # refused as a scene
    world = World(scene)  # a block that got there (slid, pushed) is unreachable for the step
    info = world.layout.blocks["red_block"]
    world.data.qpos[info.qpos:info.qpos + 3] = (0.38, 0.05, top + 0.02)
    world.restore(world.snapshot())
    before = world.snapshot()
    outcome = world.execute(pick_and_place()[0])
    assert isinstance(outcome.failure, Unreachable)
    assert outcome.failure.target == "red_block"
    assert outcome.failure.position[0] == pytest.approx(0.38, abs=1e-3)
    assert outcome.failure.limits[0] == (-0.35, 0.35)
    assert (outcome.failure.joint, outcome.failure.bound, outcome.failure.limit) == ("gripper_x", "max", 0.35)
    assert outcome.failure.excess == pytest.approx(0.03, abs=1e-3)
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


def test_without_physical_sensing_the_slip_goes_unnoticed():
    """The switch the benchmark measures the sensing's cost with: off, no slip or overload is reported."""
    world = World(variant_scene("heavy"))
    world.layout.sense_physics = False
    result = world.simulate(pick_and_place())
    assert not any(isinstance(o.failure, (Slipped, Overloaded)) for o in result.outcomes)
