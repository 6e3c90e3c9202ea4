"""Ready-made plans and scene variants of the pick-and-place domain (demos, tests, benchmarks)."""

from __future__ import annotations

import msgspec

from logos_shared.world import HOME, ObstacleSpec, Pose, SceneSpec, Step, default_scene


def pick_and_place(
    block: str = "red_block",
    bin_name: str = "target_bin",
    *,
    gripper: str = "gripper",
    start: str = HOME,
    surface: str = "table",
    via_waypoint: bool = False,
) -> tuple[Step, ...]:
    """The four grounded steps that put ``block`` into ``bin_name``."""
    move = "MoveToPlaceViaWaypoint" if via_waypoint else "MoveToPlace"
    return (
        Step("MoveToPreGrasp", (gripper, start, block), step_id="1"),
        Step("Grasp", (gripper, block, surface), step_id="2"),
        Step(move, (gripper, block, block, bin_name), step_id="3"),
        Step("Release", (gripper, block, bin_name), step_id="4"),
    )


def with_block(scene: SceneSpec, name: str, **changes) -> SceneSpec:
    """The scene with some fields of one block changed (mass=, friction=, pose=, ...)."""
    if not any(b.name == name for b in scene.blocks):
        raise KeyError(name)
    blocks = tuple(msgspec.structs.replace(b, **changes) if b.name == name else b for b in scene.blocks)
    return msgspec.structs.replace(scene, blocks=blocks)


def wall_scene(height: float = 0.25) -> SceneSpec:
    """The default scene with a tall wall across the straight line from the red block to the bin."""
    top = default_scene().table.top_z
    wall = ObstacleSpec(name="wall", pose=Pose((0.02, 0.05, top + height / 2)), size=(0.04, 0.25, height))
    return default_scene(obstacles=(wall,))
