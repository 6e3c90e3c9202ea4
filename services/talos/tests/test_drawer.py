"""The drawer domain's skills in the physics: the drawer opens and closes on its slide by its knob, and a
block goes into the drawer only while it is open, and stays in it when the drawer is closed."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared.facts import Fact
from logos_shared.world import BlockSpec, InvalidStep, Pose, Step
from logos_talos.placement import placement_problems
from logos_talos.scenarios import domain_scene
from logos_talos.world import World

G = "gripper"


def run(world: World, *steps: tuple[str, tuple[str, ...]]):
    outcome = None
    for schema, args in steps:
        outcome = world.execute(Step(schema, args))
        assert outcome.success, (schema, outcome.failure)
    return outcome.observed


def inside_cabinet(world: World, block: str) -> bool:
    drawer = next(b for b in world.scene.bodies if b.name == "drawer")
    pos = world.observe().poses[block].position
    return all(abs(p - c) < s / 2 for p, c, s in zip(pos, drawer.pose.position, drawer.size))


@pytest.fixture()
def world() -> World:
    return World(domain_scene("drawer"))


def test_the_drawer_scene_starts_closed_with_its_state_sensed(world):
    state = world.observe()
    assert state.joints["drawer_slide"] == pytest.approx(0.0, abs=1e-3)
    assert Fact("closed", ("drawer",)) in state.facts and Fact("open", ("drawer",)) not in state.facts


def test_a_block_goes_into_the_open_drawer_and_stays_in_it_when_it_is_closed(world):
    opened = run(world, ("OpenDrawer", (G, "home", "drawer")))
    assert opened.joints["drawer_slide"] > 0.1
    assert {Fact("open", ("drawer",)), Fact("arm_at", (G, "elsewhere")), Fact("gripper_empty", (G,))} <= set(opened.facts)
    assert Fact("closed", ("drawer",)) not in opened.facts
    placed = run(world, ("MoveToPreGrasp", (G, "elsewhere", "red_block")), ("Grasp", (G, "red_block", "table")),
                 ("PlaceInDrawer", (G, "red_block", "red_block", "drawer")))
    assert Fact("in_drawer", ("red_block", "drawer")) in placed.facts
    assert not any(f.predicate == "on" and f.args[0] == "red_block" for f in placed.facts)
    assert not inside_cabinet(world, "red_block")  # in the tray, out in front of the cabinet
    closed = run(world, ("CloseDrawer", (G, "elsewhere", "drawer")))
    assert closed.joints["drawer_slide"] < 0.01
    assert {Fact("closed", ("drawer",)), Fact("in_drawer", ("red_block", "drawer"))} <= set(closed.facts)
    assert inside_cabinet(world, "red_block")  # went in with the drawer


def test_a_block_cannot_go_into_the_closed_drawer(world):
    run(world, ("MoveToPreGrasp", (G, "home", "red_block")), ("Grasp", (G, "red_block", "table")))
    before = world.snapshot()
    outcome = world.execute(Step("PlaceInDrawer", (G, "red_block", "red_block", "drawer")))
    assert not outcome.success and isinstance(outcome.failure, InvalidStep)
    assert "drawer is not open" in outcome.failure.reason
    assert world.snapshot() == before  # refused before anything moved
    assert Fact("holding", (G, "red_block")) in outcome.observed.facts


def test_nothing_may_stand_where_the_drawer_opens():
    scene = domain_scene("drawer")
    in_the_way = BlockSpec(name="green_block", pose=Pose((-0.1, -0.17, 0.42)))
    problems = placement_problems(msgspec.structs.replace(scene, blocks=(*scene.blocks, in_the_way)))
    assert len(problems) == 1 and problems[0].startswith("drawer drawer and block green_block are in one place")
    far = msgspec.structs.replace(scene.bodies[0], pose=Pose((0.25, -0.17, 0.45)))  # its open knob out of reach
    problems = placement_problems(msgspec.structs.replace(scene, bodies=(far,)))
    assert any(p.startswith("drawer drawer needs the gripper at") and "out of its reach" in p for p in problems)


def test_a_cabinet_too_small_for_its_drawer_is_refused_by_name():
    scene = domain_scene("drawer")
    tiny = msgspec.structs.replace(scene.bodies[0], size=(0.05, 0.18, 0.10))
    (problem,) = placement_problems(msgspec.structs.replace(scene, bodies=(tiny,)))
    assert problem.startswith("drawer drawer: size (0.05, 0.18, 0.1) is too small for a drawer")
    far = msgspec.structs.replace(scene.bodies[0], settings={"travel": 0.3})
    (problem,) = placement_problems(msgspec.structs.replace(scene, bodies=(far,)))
    assert problem.startswith("drawer drawer: travel 0.3 is more than its tray is deep")
    with pytest.raises(ValueError, match="too small for a drawer"):
        World(msgspec.structs.replace(scene, bodies=(tiny,)))
