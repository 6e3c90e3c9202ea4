"""The scene of the graph's entities: the pick-and-place domain's records build a world that works."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared.errors import BadRequest
from logos_shared.graph import NodeRecord, RelRecord
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared import records
from logos_talos.scenarios import pick_and_place
from logos_talos.scene_from_graph import InvalidEntity, graph_scene, scene_from_records
from logos_talos.world import World


@pytest.fixture(scope="module")
def domain():
    change = load_domain(default_domain_path())
    return change.upsert_nodes, change.upsert_rels


def entity(nodes, name: str) -> NodeRecord:
    return next(n for n in nodes if "Entity" in n.labels and n.properties.get("name") == name)


def concept(nodes, name: str) -> NodeRecord:
    return next(n for n in nodes if "Concept" in n.labels and n.properties.get("name") == name)


def with_properties(nodes, entity_name: str, **changes):
    """The records with some properties of one entity changed (None removes one)."""
    out = []
    for n in nodes:
        if "Entity" in n.labels and n.properties.get("name") == entity_name:
            props = {k: v for k, v in {**n.properties, **changes}.items() if v is not None}
            n = msgspec.structs.replace(n, properties=props)
        out.append(n)
    return tuple(out)


def test_domain_records_give_the_pick_and_place_scene(domain):
    nodes, rels = domain
    built = graph_scene(nodes, rels)
    scene = built.scene
    assert built.ignored == ()
    assert scene.entity_types() == {
        "red_block": "Block", "blue_block": "Block", "green_block": "Block", "target_bin": "Bin",
        "table": "Surface", "gripper": "Gripper", "home": "Pose", "camera": "Camera",
    }
    assert scene.table.top_z == pytest.approx(0.40)
    red = next(b for b in scene.blocks if b.name == "red_block")
    assert red.pose.position == (-0.15, 0.15, 0.42)
    assert red.size == (0.04, 0.04, 0.04) and red.mass == 0.05 and red.friction[0] == 1.5
    assert red.rgba[0] > 0.5 > red.rgba[1]
    (bin_spec,) = scene.bins
    # The graph gives the bin's centre; the scene wants the underside of its floor: on the table.
    assert bin_spec.pose.position[:2] == (0.2, -0.2)
    assert bin_spec.pose.position[2] == pytest.approx(scene.table.top_z)
    assert bin_spec.size == (0.16, 0.16, 0.08)
    assert scene.gripper.home == (0.0, 0.0, 0.7)
    assert scene.camera is not None and scene.camera.position == (0.0, -0.9, 1.1)
    assert scene_from_records(nodes, rels) == scene


def test_scripted_pick_and_place_succeeds_in_the_world_of_the_graph(domain):
    world = World(scene_from_records(*domain))
    start = {str(f) for f in world.observe().facts}
    initial = {str(f) for f in records.current_facts(*domain)}
    assert start == initial  # the world of the graph starts in the graph's initial state
    for step in pick_and_place():
        outcome = world.execute(step)
        assert outcome.success, (step, outcome.failure)
    observed = outcome.observed
    assert "in(red_block, target_bin)" in {str(f) for f in observed.facts}
    bin_spec = world.scene.bins[0]
    hx, hy = bin_spec.inner_half_extents
    x, y, _ = observed.poses["red_block"].position
    assert abs(x - 0.2) < hx and abs(y + 0.2) < hy


def test_moving_an_entity_in_the_graph_moves_it_in_the_world(domain):
    nodes, rels = domain
    before = World(scene_from_records(nodes, rels)).observe().poses["blue_block"].position
    moved = with_properties(nodes, "blue_block", position_x=-0.05, position_y=-0.1)
    after = World(scene_from_records(moved, rels)).observe().poses["blue_block"].position
    assert before[:2] == pytest.approx((0.0, 0.15), abs=1e-3)
    assert after[:2] == pytest.approx((-0.05, -0.1), abs=1e-3)
    assert after[2] == pytest.approx(before[2], abs=1e-3)


def test_silent_graph_gets_defaults(domain):
    nodes, rels = domain
    quiet = with_properties(nodes, "red_block", position_z=None, size_x=None, size_y=None, size_z=None,
                            mass=None, friction=None, colour=None)
    red = next(b for b in scene_from_records(quiet, rels).blocks if b.name == "red_block")
    assert red.size == (0.04, 0.04, 0.04) and red.mass == 0.05
    assert red.pose.position == pytest.approx((-0.15, 0.15, 0.42))  # resting on the table top


def test_malformed_entities_give_a_typed_error_naming_entity_and_property(domain):
    nodes, rels = domain
    cases = [
        (with_properties(nodes, "red_block", position_x=None), "red_block", "position_x"),
        (with_properties(nodes, "red_block", mass=-1.0), "red_block", "mass"),
        (with_properties(nodes, "green_block", size_y="big"), "green_block", "size_y"),
        (with_properties(nodes, "target_bin", colour="ultraviolet"), "target_bin", "colour"),
        (with_properties(nodes, "table", friction=-0.5), "table", "friction"),
        (with_properties(nodes, "red_block", friction=0.0), "red_block", "friction"),
        (with_properties(nodes, "red_block", friction=5.5), "red_block", "friction"),
        (with_properties(nodes, "gripper", payload=0.0), "gripper", "payload"),
        (with_properties(nodes, "gripper", grip_force=-1.0), "gripper", "grip_force"),
        (with_properties(nodes, "home", position_z=2.0), "home", "position"),
        (with_properties(nodes, "blue_block", name="blue block"), "blue block", "name"),
    ]
    for records, name, prop in cases:
        with pytest.raises(InvalidEntity) as info:
            scene_from_records(records, rels)
        assert isinstance(info.value, BadRequest)
        assert (info.value.entity, info.value.property) == (name, prop), info.value
        assert info.value.detail == {"entity": name, "property": prop}
        assert name in str(info.value) and prop in str(info.value)


def test_the_grippers_ratings_come_from_the_graph(domain):
    nodes, rels = domain
    gripper = scene_from_records(with_properties(nodes, "gripper", payload=2.5, carry_speed=3.0), rels).gripper
    assert (gripper.payload, gripper.carry_speed) == (2.5, 3.0)
    assert (gripper.grip_force, gripper.firm_grip_force, gripper.slow_carry_speed) == (5.0, 15.0, 0.1)


def test_obstacles_need_a_size_and_unknown_types_are_left_out_with_a_reason(domain):
    nodes, rels = domain
    obstacle, cup = "3f0c1b8e-6a55-4c2e-9d7a-1b2c3d4e5f60", "3f0c1b8e-6a55-4c2e-9d7a-1b2c3d4e5f61"
    wall = NodeRecord(obstacle, ("Entity",), {"name": "wall", "position_x": 0.025, "position_y": -0.025,
                                             "size_x": 0.04, "size_y": 0.25, "size_z": 0.25})
    mug = NodeRecord(cup, ("Entity",), {"name": "mug", "position_x": 0.1, "position_y": 0.1})
    more_rels = rels + (RelRecord("IS_A", obstacle, concept(nodes, "Obstacle").uuid),
                        RelRecord("IS_A", cup, concept(nodes, "Cup").uuid))
    built = graph_scene(nodes + (wall, mug), more_rels)
    (spec,) = built.scene.obstacles
    assert spec.name == "wall" and spec.size == (0.04, 0.25, 0.25)
    assert spec.pose.position[2] == pytest.approx(built.scene.table.top_z + 0.125)
    assert built.ignored == ("mug: its type Cup is not simulated",)
    # The wall is in the world, and in the way of the direct move.
    world = World(built.scene)
    plan = pick_and_place()
    for step in plan[:2]:
        assert world.execute(step).success
    result = world.simulate(plan[2:])
    assert not result.success and result.outcomes[0].failure.with_body == "wall"

    flat = NodeRecord(obstacle, ("Entity",), {"name": "wall", "position_x": 0.0, "position_y": 0.0})
    with pytest.raises(InvalidEntity) as info:
        scene_from_records(nodes + (flat,), more_rels)
    assert (info.value.entity, info.value.property) == ("wall", "size_x")


def test_a_subtype_of_a_known_concept_counts_as_that_concept(domain):
    nodes, rels = domain
    cube_concept = NodeRecord("0a1b2c3d-4e5f-4a6b-8c7d-9e0f1a2b3c4d", ("Concept",), {"name": "Cube"})
    red = entity(nodes, "red_block")
    retyped = tuple(r for r in rels if not (r.type == "IS_A" and r.start == red.uuid))
    retyped += (RelRecord("IS_A", red.uuid, cube_concept.uuid),
                RelRecord("IS_A", cube_concept.uuid, concept(nodes, "Block").uuid))
    scene = scene_from_records(nodes + (cube_concept,), retyped)
    assert "red_block" in {b.name for b in scene.blocks}


def test_a_scene_written_as_entities_reads_back_as_the_same_scene(domain):
    from pathlib import Path

    from logos_shared.world import SceneSpec
    from logos_talos.scene_from_graph import scene_entities

    path = Path(__file__).resolve().parents[3] / "deploy" / "scenes" / "two_blocks_and_a_wall.toml"
    scene = World(msgspec.toml.decode(path.read_bytes(), type=SceneSpec)).scene
    concepts = records.uuids_by_name(domain[0], "Concept")
    nodes, rels = [n for n in domain[0] if "Concept" in n.labels], [r for r in domain[1] if r.type == "IS_A"]
    for i, view in enumerate(scene_entities(scene)):
        node, is_a = records.entity_records(msgspec.structs.replace(view, uuid=f"e{i}"), concepts)
        nodes.append(node)
        rels.extend(is_a)
    again = graph_scene(nodes, rels).scene
    def bodies(s):  # colours go through #rrggbb: equal to 1/255
        return {b.name: (b.pose.position, b.size, b.rgba, getattr(b, "mass", None))
                for b in (*s.blocks, *s.bins, *s.obstacles)}

    read, written = bodies(again), bodies(scene)
    assert read.keys() == written.keys() == {"red_block", "blue_block", "target_bin", "wall"}
    for name, (position, size, rgba, mass) in written.items():
        assert read[name][0] == pytest.approx(position, abs=1e-9) and read[name][1] == pytest.approx(size)
        assert read[name][2] == pytest.approx(rgba, abs=1 / 255) and read[name][3] == mass
    assert again.gripper.home == scene.gripper.home and again.table.size == scene.table.size
