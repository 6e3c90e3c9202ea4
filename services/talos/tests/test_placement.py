"""Scenes are checked for bodies sharing one place and bodies out of reach before a world is built."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared.world import BlockSpec, ObstacleSpec, Pose
from logos_talos.placement import placement_problems
from logos_talos.scenarios import default_scene, sussman_scene, with_block
from logos_talos.world import World


def test_the_default_scenes_are_sound():
    assert placement_problems(default_scene()) == []
    assert placement_problems(sussman_scene()) == []  # a block resting on another shares no place


def test_two_blocks_in_one_place_are_named_and_no_world_is_built():
    scene = with_block(default_scene(), "blue_block", pose=Pose((-0.14, 0.15, 0.42)))
    (problem,) = placement_problems(scene)
    assert problem.startswith("block blue_block and block red_block are in one place")
    with pytest.raises(ValueError, match="blue_block and block red_block"):
        World(scene)


def test_a_block_in_a_bin_is_in_it_but_a_block_in_its_wall_is_not():
    scene = default_scene()
    b = scene.bins[0]
    x, y, _ = b.pose.position
    inside = with_block(scene, "blue_block", pose=Pose((x, y, b.floor_top_z + 0.02)))
    assert placement_problems(inside) == []
    in_wall = with_block(scene, "blue_block", pose=Pose((x + b.size[0] / 2, y, b.floor_top_z + 0.02)))
    assert any("blue_block and bin target_bin" in p for p in placement_problems(in_wall))


def test_bodies_out_of_reach_or_in_the_table_are_named():
    scene = default_scene()
    far = with_block(scene, "green_block", pose=Pose((0.39, 0.0, 0.42)))
    assert any("green_block at (0.39, 0.0, 0.42) is out of the gripper's reach" in p for p in placement_problems(far))
    sunk = with_block(scene, "green_block", pose=Pose((0.1, 0.1, 0.39)))
    assert any("green_block reaches" in p and "into the table" in p for p in placement_problems(sunk))
    post = ObstacleSpec(name="post", pose=Pose((-0.15, 0.15, 0.5)), size=(0.02, 0.02, 0.2))
    crowded = msgspec.structs.replace(scene, obstacles=(post,))
    assert any("obstacle post and block red_block" in p for p in placement_problems(crowded))
    extra = BlockSpec(name="spare", pose=Pose((0.0, 0.0, 0.42)))
    assert placement_problems(msgspec.structs.replace(scene, blocks=(*scene.blocks, extra))) == []
