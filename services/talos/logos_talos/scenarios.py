"""Default scenes, ready-made plans and scene variants of the pick-and-place domain (demos, tests,
benchmarks)."""

from __future__ import annotations

import functools

import msgspec

from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.scenarios import all_scenarios
from logos_shared.world import HOME, ObstacleSpec, Pose, SceneSpec, Step
from logos_talos.scene_from_graph import graph_scene


@functools.lru_cache(maxsize=8)
def domain_scene(domain: str = "pick_and_place") -> SceneSpec:
    """A domain's default scene: the entities of its ``scene.ttl``, built as talos builds the HCG's."""
    change = load_domain(default_domain_path(domain))
    return msgspec.structs.replace(graph_scene(change.upsert_nodes, change.upsert_rels).scene, domain=domain)


def default_scene(*, obstacles: tuple[ObstacleSpec, ...] = ()) -> SceneSpec:
    """The pick-and-place default scene (three 4 cm, 50 g blocks and a bin on a 0.8 m table)."""
    return msgspec.structs.replace(domain_scene(), obstacles=obstacles)


def pick_and_place(
    block: str = "red_block",
    bin_name: str = "target_bin",
    *,
    gripper: str = "gripper",
    start: str = HOME,
    surface: str = "table",
    via_waypoint: bool = False,
    move: str = "MoveToPlace",
    grasp: str = "Grasp",
) -> tuple[Step, ...]:
    """The four grounded steps that put ``block`` into ``bin_name`` (``move`` and ``grasp``: the variants)."""
    move = "MoveToPlaceViaWaypoint" if via_waypoint else move
    return (
        Step("MoveToPreGrasp", (gripper, start, block), step_id="1"),
        Step(grasp, (gripper, block, surface), step_id="2"),
        Step(move, (gripper, block, block, bin_name), step_id="3"),
        Step("Release", (gripper, block, bin_name), step_id="4"),
    )


def with_block(scene: SceneSpec, name: str, **changes) -> SceneSpec:
    """The scene with some fields of one block changed (mass=, friction=, pose=, ...)."""
    if not any(b.name == name for b in scene.blocks):
        raise KeyError(name)
    blocks = tuple(msgspec.structs.replace(b, **changes) if b.name == name else b for b in scene.blocks)
    return msgspec.structs.replace(scene, blocks=blocks)


@functools.lru_cache(maxsize=8)
def variant_scene(scenario: str) -> SceneSpec:
    """The default scene of a scenario's domain with the scenario's physical properties (heavy, too-heavy,
    slippery: its ``properties`` in ``scenarios.toml``), built from the changed entities as talos builds
    the HCG's."""
    spec = all_scenarios()[scenario]
    change = load_domain(default_domain_path(spec.domain))
    changed = {n.uuid: n for n in spec.changed_nodes(change.upsert_nodes)}
    nodes = [changed.get(n.uuid, n) for n in change.upsert_nodes]
    return msgspec.structs.replace(graph_scene(nodes, change.upsert_rels).scene, domain=spec.domain)


def wall_scene(height: float = 0.25) -> SceneSpec:
    """The default scene with a tall pillar halfway along the straight line from the red block to the bin."""
    scene = default_scene()
    red = next(b for b in scene.blocks if b.name == "red_block").pose.position
    bin_pos = scene.bins[0].pose.position
    x, y = (red[0] + bin_pos[0]) / 2, (red[1] + bin_pos[1]) / 2
    wall = ObstacleSpec(name="wall", pose=Pose((x, y, scene.table.top_z + height / 2)), size=(0.08, 0.08, height))
    return default_scene(obstacles=(wall,))


def sussman_scene() -> SceneSpec:
    """The Sussman anomaly's start: the green block (C) on the red block (A), the blue block (B) on the table."""
    scene = default_scene()
    red = next(b for b in scene.blocks if b.name == "red_block")
    x, y, z = red.pose.position
    return with_block(scene, "green_block", pose=Pose((x, y, z + red.size[2])))


def sussman(gripper: str = "gripper") -> tuple[Step, ...]:
    """The nine steps from `sussman_scene` to red (A) on blue (B) on green (C)."""
    g = gripper
    return tuple(Step(schema, args, step_id=str(i)) for i, (schema, args) in enumerate((
        ("MoveToPreGrasp", (g, HOME, "green_block")), ("Unstack", (g, "green_block", "red_block")),
        ("PutDown", (g, "green_block", "green_block", "table")),
        ("MoveToPreGrasp", (g, "elsewhere", "blue_block")), ("Grasp", (g, "blue_block", "table")),
        ("Stack", (g, "blue_block", "blue_block", "green_block")),
        ("MoveToPreGrasp", (g, "elsewhere", "red_block")), ("Grasp", (g, "red_block", "table")),
        ("Stack", (g, "red_block", "red_block", "blue_block")),
    ), start=1))


def fill_bin(blocks: tuple[str, ...] = ("red_block", "blue_block", "green_block"), bin_name: str = "target_bin",
             gripper: str = "gripper") -> tuple[Step, ...]:
    """Every block into the bin, one after the other."""
    steps: list[Step] = []
    start = HOME
    for block in blocks:
        steps += pick_and_place(block, bin_name, gripper=gripper, start=start)
        start = bin_name
    return tuple(steps)
