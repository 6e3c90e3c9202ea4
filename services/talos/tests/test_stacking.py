"""Blocks on blocks in the physics: stacking, taking towers apart, the Sussman anomaly, a full bin, and a
tower beyond the gantry's reach."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared.facts import Fact
from logos_shared.world import BlockSpec, GripperSpec, ObjectDropped, Pose, Step, Unreachable
from logos_talos.scenarios import default_scene, fill_bin, sussman, sussman_scene, with_block
from logos_talos.world import World

G = "gripper"


def facts(state) -> set[str]:
    return {str(f) for f in state.facts}


def run(world: World, steps) -> list:
    outcomes = []
    for step in steps:
        outcome = world.execute(step)
        assert outcome.success, (step, outcome.failure)
        outcomes.append(outcome)
    return outcomes


def test_a_block_is_stacked_on_another_and_taken_off_again():
    world = World()
    stacked = run(world, [Step("MoveToPreGrasp", (G, "home", "blue_block")), Step("Grasp", (G, "blue_block", "table")),
                          Step("Stack", (G, "blue_block", "blue_block", "red_block"))])[-1].observed
    assert {"on(blue_block, red_block)", "clear(blue_block)", "gripper_empty(gripper)",
            "arm_at(gripper, elsewhere)"} <= facts(stacked)
    assert "clear(red_block)" not in facts(stacked) and "on(blue_block, table)" not in facts(stacked)
    red, blue = stacked.poses["red_block"].position, stacked.poses["blue_block"].position
    assert blue[2] == pytest.approx(red[2] + 0.04, abs=0.004)
    down = run(world, [Step("MoveToPreGrasp", (G, "elsewhere", "blue_block")),
                       Step("Unstack", (G, "blue_block", "red_block")),
                       Step("PutDown", (G, "blue_block", "blue_block", "table"))])[-1].observed
    assert {"on(blue_block, table)", "on(red_block, table)", "clear(red_block)", "clear(blue_block)"} <= facts(down)
    # set down on a free spot: clear of every other block by more than a block's width
    for other in ("red_block", "green_block"):
        gap = [abs(a - b) for a, b in zip(down.poses["blue_block"].position[:2], down.poses[other].position[:2])]
        assert max(gap) > 0.04


def test_the_sussman_anomaly_is_rehearsed_then_executed_in_the_physics():
    world = World(sussman_scene())
    start = world.observe()
    assert {"on(green_block, red_block)", "on(red_block, table)", "on(blue_block, table)"} <= facts(start)
    assert "clear(red_block)" not in facts(start)
    before = world.snapshot()
    rehearsal = world.simulate(sussman())
    assert rehearsal.success, [o.failure for o in rehearsal.outcomes]
    assert world.snapshot() == before  # the rehearsal left the world as it was
    final = run(world, sussman())[-1].observed
    assert {"on(red_block, blue_block)", "on(blue_block, green_block)", "on(green_block, table)"} <= facts(final)
    z = {b: final.poses[b].position[2] for b in ("green_block", "blue_block", "red_block")}
    assert z["blue_block"] == pytest.approx(z["green_block"] + 0.04, abs=0.005)
    assert z["red_block"] == pytest.approx(z["blue_block"] + 0.04, abs=0.005)


def test_the_bin_takes_every_block_side_by_side():
    world = World()
    outcomes = run(world, fill_bin())
    final = outcomes[-1].observed
    assert {"in(red_block, target_bin)", "in(blue_block, target_bin)", "in(green_block, target_bin)"} <= facts(final)
    assert not any(f.predicate == "on" for f in final.facts)  # none landed on another
    assert not any(isinstance(o.failure, ObjectDropped) for o in outcomes)
    floor = world.scene.bins[0].floor_top_z
    for b in ("red_block", "blue_block", "green_block"):
        assert final.poses[b].position[2] == pytest.approx(floor + 0.02, abs=0.004)


def test_a_tower_beyond_the_gantrys_reach_fails_in_rehearsal_with_the_reason():
    low = GripperSpec(home=(0.0, 0.0, 0.55), reach_max=(0.35, 0.35, 0.56))
    scene = default_scene()
    yellow = BlockSpec(name="yellow_block", pose=Pose((0.1, 0.2, scene.table.top_z + 0.02)), rgba=(0.9, 0.8, 0.1, 1.0))
    scene = msgspec.structs.replace(scene, gripper=low, blocks=(*scene.blocks, yellow))
    world = World(scene)
    tower = []
    for block, base in (("blue_block", "red_block"), ("green_block", "blue_block"), ("yellow_block", "green_block")):
        start = "home" if not tower else "elsewhere"
        tower += [Step("MoveToPreGrasp", (G, start, block)), Step("Grasp", (G, block, "table")),
                  Step("Stack", (G, block, block, base))]
    before = world.snapshot()
    result = world.simulate(tower)
    assert not result.success and result.first_failure_index == 8
    failure = result.outcomes[8].failure
    assert isinstance(failure, Unreachable) and failure.target == "green_block"
    assert failure.position[2] > low.reach_max[2]
    assert world.snapshot() == before


def test_stacking_on_a_block_that_is_not_clear_fails_typed():
    world = World(sussman_scene())
    outcomes = [world.execute(s) for s in (Step("MoveToPreGrasp", (G, "home", "blue_block")),
                                            Step("Grasp", (G, "blue_block", "table")))]
    assert all(o.success for o in outcomes)
    # red has green on it: the held block would be set down on green's top instead, not on red
    outcome = world.execute(Step("Stack", (G, "blue_block", "blue_block", "red_block")))
    assert not outcome.success
    assert Fact("on", ("blue_block", "red_block")) not in outcome.observed.facts


def test_with_block_names_a_missing_block():
    with pytest.raises(KeyError):
        with_block(default_scene(), "purple_block", mass=1.0)
