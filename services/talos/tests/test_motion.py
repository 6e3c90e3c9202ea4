"""A step's motion for recordings: every body's boxes, and the moving ones' poses at the frame rate."""

from __future__ import annotations

import math

import pytest

from logos_talos.motion import MotionSampler
from logos_talos.scenarios import pick_and_place
from logos_talos.world import World


def test_a_step_has_a_frame_each_control_period_of_every_moving_body_and_the_tool_path():
    world = World()
    physics = world.scene.physics
    period = physics.timestep * physics.control_every
    sampler = MotionSampler(world.layout)
    sampler.sample(world.data)
    start = world.time
    outcome = world.execute(pick_and_place()[0], tick=sampler.tick)
    motion = sampler.cut(-math.inf, math.inf)
    assert outcome.success
    assert {"red_block", "blue_block", "gripper", "gripper_left_finger", "gripper_right_finger"} <= set(motion.bodies)
    assert "table" not in motion.bodies and "target_bin" not in motion.bodies
    shapes = {s.name: s for s in motion.shapes}
    assert not shapes["table"].moving and len(shapes["target_bin"].boxes) == 5 and shapes["gripper_left_finger"].moving
    assert motion.times[0] == start and motion.times[-1] <= world.time
    expected = outcome.sim_duration / period + 1
    assert abs(len(motion.times) - expected) <= 1, (len(motion.times), expected)
    gaps = [b - a for a, b in zip(motion.times, motion.times[1:])]
    assert max(gaps) == pytest.approx(period) and min(gaps) == pytest.approx(period)
    assert all(len(frame) == len(motion.bodies) for frame in motion.frames) and len(motion.tool) == len(motion.times)
    assert math.dist(motion.tool[0], motion.tool[-1]) > 0.05  # the gripper moved to the block
    # cut at a step boundary: the frames of one window only
    half = motion.times[len(motion.times) // 2]
    assert sampler.cut(-math.inf, half).times[-1] == half and sampler.cut(half, math.inf).times[0] == half


def test_a_push_through_the_physics_is_in_the_motion():
    world = World()
    sampler = MotionSampler(world.layout)
    sampler.sample(world.data)
    world.apply_push("red_block", displacement=(0.06, 0.0), tick=sampler.tick)
    motion = sampler.cut(-math.inf, math.inf)
    block = motion.bodies.index("red_block")
    assert len(motion.times) > 10
    assert motion.frames[-1][block].position[0] - motion.frames[0][block].position[0] > 0.04
