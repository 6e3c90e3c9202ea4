"""Skills registered per domain, and the consistency check of every domain against its skills."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared import records
from logos_shared.domain import Parameter, Schema
from logos_shared.domains import domain_names
from logos_shared.facts import Fact
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.world import InvalidStep, Step
from logos_talos import World
from logos_talos.skills import NoSkills, SkillSet, check_domain, domain_modules, skills_for


def model_of(name: str):
    change = load_domain(default_domain_path(name))
    return records.domain_model(change.upsert_nodes, change.upsert_rels, name)


@pytest.mark.parametrize("name", domain_names())
def test_every_domain_matches_its_skills(name):
    model = model_of(name)
    skills = skills_for(name)
    assert model.schemas and skills.skills
    assert check_domain(model, skills) == []
    assert {s.name for s in model.schemas} == set(skills.skills)


def test_every_skill_module_has_a_domain():
    assert set(domain_modules()) == set(domain_names())


def test_move_to_home_is_gone_with_its_missing_schema():
    assert "MoveToHome" not in skills_for("pick_and_place").skills
    world = World()
    outcome = world.execute(Step("MoveToHome", ("gripper",)))
    assert isinstance(outcome.failure, InvalidStep) and "unknown schema 'MoveToHome'" in outcome.failure.reason


def test_a_schema_without_a_skill_is_named_with_both_sides():
    model = model_of("pick_and_place")
    extra = Schema("Teleport", (Parameter("?b", "Block"),), causes=(Fact("on", ("?b", "table")),))
    bad = msgspec.structs.replace(model, schemas=(*model.schemas, extra))
    problems = check_domain(bad, skills_for("pick_and_place"), "ontology/domains/pick_and_place")
    assert problems == ["schema Teleport of ontology/domains/pick_and_place has no skill in "
                        "logos_talos.skills.pick_and_place"]


def test_a_skill_without_a_schema_is_named_with_its_module():
    model = model_of("pick_and_place")
    bad = msgspec.structs.replace(model, schemas=tuple(s for s in model.schemas if s.name != "Release"))
    problems = check_domain(bad, skills_for("pick_and_place"), "the folder")
    assert problems == ["skill Release in logos_talos.skills.pick_and_place has no schema in the folder"]


def test_a_predicate_without_a_sensor_is_named():
    model = model_of("pick_and_place")
    grasp = next(s for s in model.schemas if s.name == "Grasp")
    glued = msgspec.structs.replace(grasp, requires_not=(*grasp.requires_not, Fact("glued", ("?b",))))
    bad = msgspec.structs.replace(model, schemas=tuple(glued if s.name == "Grasp" else s for s in model.schemas))
    problems = check_domain(bad, skills_for("pick_and_place"), "the folder")
    assert problems == ["predicate glued of the folder has no sensor in logos_talos.skills.pick_and_place"]


def test_parameter_types_must_agree():
    model = model_of("pick_and_place")
    release = next(s for s in model.schemas if s.name == "Release")
    typed = msgspec.structs.replace(release, parameters=(*release.parameters[:2], Parameter("?c", "Block")))
    bad = msgspec.structs.replace(model, schemas=tuple(typed if s.name == "Release" else s for s in model.schemas))
    (problem,) = check_domain(bad, skills_for("pick_and_place"), "the folder")
    assert problem.startswith("schema Release of the folder takes (Gripper, Block, Block) but its skill in "
                              "logos_talos.skills.pick_and_place takes (Gripper, Block, Bin)")


def test_a_schema_registered_twice_is_refused():
    skills = SkillSet("twice_test")

    @skills.skill("Grasp", params=("Gripper",), budget=1.0)
    def one(run, step):
        pass

    with pytest.raises(ValueError, match="schema 'Grasp' has two skills"):
        @skills.skill("Grasp", params=("Gripper",), budget=1.0)
        def two(run, step):
            pass


def test_imported_skills_come_along_and_own_ones_win():
    base = skills_for("pick_and_place")
    child = SkillSet("child_test", imports=(base,))

    @child.sensor("open")
    def sense_open(p):
        return []

    assert set(base.skills) <= set(child.skills)
    assert set(child.sensors) == set(base.sensors) | {"open"}
    assert child.accepts("Place", "Bin") and not child.accepts("Bin", "Block")


def test_a_domain_without_a_skill_module_is_a_clear_error():
    with pytest.raises(NoSkills, match="no skill module for the domain 'nowhere'"):
        skills_for("nowhere")


@pytest.mark.parametrize("name", domain_names())
def test_every_domains_default_scene_builds_in_its_state(name):
    """The scene of each domain builds with every entity simulated, nothing in one place, and the physics
    senses exactly the initial state the domain's scene declares."""
    from logos_talos.placement import placement_problems
    from logos_talos.scene_from_graph import graph_scene

    change = load_domain(default_domain_path(name))
    built = graph_scene(change.upsert_nodes, change.upsert_rels)
    assert built.scene.domain == name and built.ignored == ()
    assert placement_problems(built.scene) == []
    model = records.domain_model(change.upsert_nodes, change.upsert_rels, name)
    assert set(World(built.scene).observe().facts) == set(model.facts)
