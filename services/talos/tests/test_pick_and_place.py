"""The scripted pick-and-place, in real physics: the block ends up in the bin, held only by friction."""

from __future__ import annotations

import numpy as np

from logos_shared.facts import Fact
from logos_shared.world import Step
from logos_talos.world import World


def facts(observed) -> set[str]:
    return {str(f) for f in observed.facts}


def test_initial_scene_facts():
    world = World()
    observed = world.observe()
    assert facts(observed) == {
        "arm_at(gripper, home)",
        "gripper_empty(gripper)",
        "on(red_block, table)",
        "on(blue_block, table)",
        "on(green_block, table)",
        "clear(red_block)",
        "clear(blue_block)",
        "clear(green_block)",
    }
    assert observed.gripper_opening > 0.07
    assert ("red_block", "table") in observed.contacts
    assert np.allclose(observed.tool_position, world.scene.gripper.home)


def test_pick_and_place_puts_the_block_in_the_bin(plan):
    world = World()
    expected_after = [
        {"arm_at(gripper, red_block)", "gripper_empty(gripper)", "on(red_block, table)"},
        {"arm_at(gripper, red_block)", "holding(gripper, red_block)"},
        {"arm_at(gripper, target_bin)", "holding(gripper, red_block)"},
        {"arm_at(gripper, target_bin)", "gripper_empty(gripper)", "in(red_block, target_bin)"},
    ]
    for step, expected in zip(plan, expected_after):
        outcome = world.execute(step)
        assert outcome.success, outcome.failure
        assert outcome.sim_duration > 0
        assert expected <= facts(outcome.observed), (step, facts(outcome.observed))
    observed = outcome.observed
    # Exactly one arm_at, and the deleted facts are gone.
    assert sum(f.predicate == "arm_at" for f in observed.facts) == 1
    assert Fact("on", ("red_block", "table")) not in observed.facts
    assert Fact("holding", ("gripper", "red_block")) not in observed.facts
    # By position: centre inside the bin's inner footprint, bottom resting on the bin floor, at rest.
    bin_spec = world.scene.bins[0]
    pos = np.array(observed.poses["red_block"].position)
    centre = np.array(bin_spec.pose.position)
    hx, hy = bin_spec.inner_half_extents
    assert abs(pos[0] - centre[0]) < hx - 0.02 and abs(pos[1] - centre[1]) < hy - 0.02
    assert abs(world.layout.block_bottom(world.data, "red_block") - bin_spec.floor_top_z) < 0.003
    assert world.layout.block_speed(world.data, "red_block") < 1e-3
    # The other blocks were not disturbed.
    for name in ("blue_block", "green_block"):
        start = next(b for b in world.scene.blocks if b.name == name).pose.position
        assert np.allclose(observed.poses[name].position, start, atol=1e-3)


def test_grasp_holds_by_contact_of_both_pads(plan):
    world = World()
    world.execute(plan[0])
    outcome = world.execute(plan[1])
    assert outcome.success
    assert ("gripper", "red_block") in outcome.observed.contacts
    assert ("red_block", "table") not in outcome.observed.contacts
    # The fingers stopped on the block: the opening is the block's width, not closed.
    assert abs(outcome.observed.gripper_opening - 0.04) < 0.003
    z = outcome.observed.poses["red_block"].position[2]
    assert z > world.scene.table.top_z + 0.02 + 0.05


def test_simulate_leaves_the_world_bit_identical(plan):
    world = World()
    world.execute(plan[0])
    before = world.snapshot()
    qpos, qvel, ctrl = world.data.qpos.copy(), world.data.qvel.copy(), world.data.ctrl.copy()
    result = world.simulate(plan[1:])
    assert result.success and result.first_failure_index is None and len(result.outcomes) == 3
    assert world.snapshot() == before
    assert world.data.qpos.tobytes() == qpos.tobytes()
    assert world.data.qvel.tobytes() == qvel.tobytes()
    assert world.data.ctrl.tobytes() == ctrl.tobytes()
    assert Fact("in", ("red_block", "target_bin")) in result.outcomes[-1].observed.facts
    assert Fact("in", ("red_block", "target_bin")) not in world.observe().facts


def test_imagination_predicts_execution_exactly(plan):
    world = World()
    imagined = world.simulate(plan)
    executed = [world.execute(s) for s in plan]
    assert list(imagined.outcomes) == executed


def test_snapshot_restore_and_copy(plan):
    world = World()
    start = world.snapshot()
    twin = world.copy()
    world.execute(plan[0])
    assert world.snapshot() != start
    assert twin.snapshot() == start  # a copy is independent
    world.restore(start)
    assert world.snapshot() == start
    assert world.observe() == twin.observe()
    world.execute(plan[0])
    world.reset()
    assert world.observe() == twin.observe()


def test_push_moves_a_block_and_observe_reflects_it(plan):
    world = World()
    world.execute(plan[0])
    assert Fact("arm_at", ("gripper", "red_block")) in world.observe().facts
    start = np.array(world.observe().poses["red_block"].position)
    observed = world.apply_push("red_block", displacement=(0.10, 0.0))
    moved = np.array(observed.poses["red_block"].position)
    assert 0.08 < moved[0] - start[0] < 0.12 and abs(moved[1] - start[1]) < 0.01
    assert Fact("arm_at", ("gripper", "elsewhere")) in observed.facts
    assert Fact("on", ("red_block", "table")) in observed.facts  # slid, not tipped
    # The plan rehearsed from here must go to the block's new place: pre-grasp from elsewhere works.
    again = world.execute(Step("MoveToPreGrasp", ("gripper", "elsewhere", "red_block")))
    assert again.success and Fact("arm_at", ("gripper", "red_block")) in again.observed.facts


def test_push_with_a_force():
    world = World()
    start = np.array(world.observe().poses["green_block"].position)
    observed = world.apply_push("green_block", force=(0.0, -1.0, 0.0), duration_s=0.15)
    moved = np.array(observed.poses["green_block"].position)
    assert moved[1] < start[1] - 0.01
    assert abs(moved[0] - start[0]) < 0.01
