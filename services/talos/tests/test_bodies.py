"""Body kinds a domain brings: registered on its skill set, used by the graph import, the placement
check, the model builder and the observation."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared import records
from logos_shared.domain import TypeDef
from logos_shared.graph import NodeRecord, RelRecord
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.world import BlockSpec, BodySpec, Pose
from logos_talos.bodies import BodyKind
from logos_talos.placement import placement_problems
from logos_talos.scenarios import default_scene
from logos_talos.scene_from_graph import graph_scene
from logos_talos.skills import SkillSet, check_domain, skills_for
from logos_talos.world import World

SKILLS = SkillSet("crates", imports=(skills_for("pick_and_place"),))


class CrateSettings(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    lid_travel: float = 0.03


@SKILLS.body("Crate")
class Crate(BodyKind):
    """A static open crate (floor and four walls) with a lid on a vertical slide."""

    Settings = CrateSettings
    WALL = 0.01

    def build(self, world, spec):
        sx, sy, sz = spec.size
        w = self.WALL
        body = world.add("body", name=spec.name, pos=list(spec.pose.position))
        body.add("geom", name=f"{spec.name}_floor", type="box", size=[sx / 2, sy / 2, w / 2], pos=[0, 0, -sz / 2 + w / 2])
        for i, (x, y, hx, hy) in enumerate(((sx / 2 - w / 2, 0, w / 2, sy / 2), (-sx / 2 + w / 2, 0, w / 2, sy / 2),
                                            (0, sy / 2 - w / 2, sx / 2, w / 2), (0, -sy / 2 + w / 2, sx / 2, w / 2))):
            body.add("geom", name=f"{spec.name}_wall{i}", type="box", size=[hx, hy, sz / 2], pos=[x, y, 0])
        lid = body.add("body", name=f"{spec.name}_lid", pos=[0, 0, sz / 2 + 0.01])
        lid.add("joint", name=f"{spec.name}_lid_slide", type="slide", axis=[0, 0, 1],
                range=[0, self.settings(spec).lid_travel], limited=True, damping=5)
        lid.add("geom", name=f"{spec.name}_lid_geom", type="box", size=[sx / 2, sy / 2, 0.005], mass=0.1,
                contype=0, conaffinity=0)

    def holds(self, spec):
        (x0, x1), (y0, y1), (z0, z1) = self.boxes(spec)[0]
        w = self.WALL
        return (((x0 + w, x1 - w), (y0 + w, y1 - w), (z0 + w, z1 + 1.0)),)

    def reach_points(self, spec):
        x, y, z = spec.pose.position
        return ((x, y, z + spec.size[2] / 2 + 0.05),)

    def joints(self, spec):
        return (f"{spec.name}_lid_slide",)


def crate(x=-0.2, y=-0.15, **settings) -> BodySpec:
    return BodySpec(kind="Crate", name="crate", pose=Pose((x, y, 0.45)), size=(0.12, 0.12, 0.1), settings=settings)


def crate_scene(*bodies: BodySpec):
    return msgspec.structs.replace(default_scene(), domain="crates", bodies=bodies)


def test_a_scene_with_a_body_of_a_domain_kind_builds_and_reports_it():
    world = World(crate_scene(crate()))
    state = world.observe()
    assert state.poses["crate"].position == pytest.approx((-0.2, -0.15, 0.45))
    assert state.joints == {"crate_lid_slide": pytest.approx(0.0, abs=1e-3)}
    assert world.layout.types["crate"] == "Crate"
    assert world.model.body("crate_lid").id > 0


def test_placement_checks_domain_bodies_by_their_kinds_boxes():
    assert placement_problems(crate_scene(crate())) == []
    on_red = crate(x=-0.15, y=0.15)  # where the red block stands
    (problem,) = placement_problems(crate_scene(on_red))
    assert problem.startswith("crate crate and block red_block are in one place")
    scene = crate_scene(crate())
    inside = BlockSpec(name="spare", pose=Pose((-0.2, -0.15, 0.43)))
    assert placement_problems(msgspec.structs.replace(scene, blocks=(*scene.blocks, inside))) == []
    far = crate(x=0.3, y=0.37)
    assert any("crate crate needs the gripper at" in p and "out of its reach" in p
               for p in placement_problems(crate_scene(far)))


def test_a_body_of_a_kind_the_domain_lacks_or_with_bad_settings_is_refused_by_name():
    unknown = msgspec.structs.replace(crate(), kind="Piano")
    (problem,) = placement_problems(crate_scene(unknown))
    assert problem == "body crate is a Piano, which logos_talos.skills.crates has no body kind for (known: Crate)"
    (problem,) = placement_problems(crate_scene(crate(lid_speed=1.0)))
    assert problem.startswith("crate crate: bad settings") and "lid_speed" in problem
    with pytest.raises(ValueError, match="Piano"):
        World(crate_scene(unknown))


def test_the_graph_import_makes_bodies_of_the_domains_kinds():
    change = load_domain(default_domain_path("pick_and_place"))
    nodes, rels = list(change.upsert_nodes), list(change.upsert_rels)
    crate_concept = NodeRecord("c-crate", ("Concept",), {"name": "Crate"})
    crate_entity = NodeRecord("e-crate", ("Entity",), {
        "name": "crate", "position_x": -0.2, "position_y": -0.15, "size_x": 0.12, "size_y": 0.12, "size_z": 0.1,
        "colour": "green"})
    nodes += [crate_concept, crate_entity]
    rels += [RelRecord("IS_A", "e-crate", "c-crate")]
    built = graph_scene(nodes, rels, domain="crates")
    (body,) = built.scene.bodies
    assert body.kind == "Crate" and body.pose.position == pytest.approx((-0.2, -0.15, 0.45))
    assert body.rgba[1] > 0.5 and built.scene.domain == "crates"
    # pick-and-place has no crate: the entity is left out, saying why
    plain = graph_scene(nodes, rels, domain="pick_and_place")
    assert plain.scene.bodies == () and any(line.startswith("crate:") for line in plain.ignored)


def test_the_consistency_check_names_a_body_kind_without_a_type():
    change = load_domain(default_domain_path("pick_and_place"))
    model = records.domain_model(change.upsert_nodes, change.upsert_rels, "pick_and_place")
    problems = check_domain(model, SKILLS, "the crates domain")
    assert f"body kind Crate in {__name__} is no type of the crates domain" in problems
    typed = msgspec.structs.replace(model, types=(*model.types, TypeDef("Crate", "Object")))
    assert not any("body kind" in p for p in check_domain(typed, SKILLS, "the crates domain"))
