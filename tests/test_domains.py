"""`logos ontology load` checks a domain folder against talos's skills before anything is written:
the real hcg-store, validator and talos as separate processes, on the real Neo4j."""

from __future__ import annotations

import shutil
import subprocess
import sys

import neo4j
import pytest

from logos_shared.ontology import default_domain_path


@pytest.fixture()
def stack(hcg_services, talos_proc):
    return hcg_services


def load(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "logos_apollo.cli", "ontology", "load", *args],
                          capture_output=True, text=True, timeout=180)


def node_count(config) -> int:
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        records, _, _ = driver.execute_query("MATCH (n) RETURN count(n) AS c")
        return records[0]["c"]


def test_a_consistent_domain_is_checked_then_loaded(stack):
    result = load("--domain", "pick_and_place")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "checked pick_and_place against talos: 10 skills, 6 sensors" in result.stdout


TELEPORT = """
pp:Teleport a logos:ProcessSchema ; logos:name "Teleport" ; logos:action "Teleport" ; logos:cost 1.0 ;
    logos:HAS_PARAMETER pp:Teleport_b ; logos:CAUSES pp:Teleport_on .
pp:Teleport_b a logos:Parameter ; logos:name "?b" ; logos:index 0 ; logos:IS_A pp:Block .
pp:Teleport_on a logos:StateTemplate ; logos:name "on(?b, table)" ; logos:predicate "on" ; logos:args ( "?b" "table" ) .
"""

GLUED = """
pp:Grasp logos:REQUIRES_NOT pp:Grasp_glued .
pp:Grasp_glued a logos:StateTemplate ; logos:name "glued(?b)" ; logos:predicate "glued" ; logos:args ( "?b" ) .
"""


def _without_release(text: str) -> str:
    return text[: text.index("# Release(")]


@pytest.mark.parametrize(("edit", "expected"), [
    (lambda text: text + TELEPORT, "schema Teleport of {folder} has no skill in logos_talos.skills.pick_and_place"),
    (_without_release, "skill Release in logos_talos.skills.pick_and_place has no schema in {folder}"),
    (lambda text: text + GLUED, "predicate glued of {folder} has no sensor in logos_talos.skills.pick_and_place"),
], ids=["schema-without-skill", "skill-without-schema", "predicate-without-sensor"])
def test_a_mismatched_domain_is_refused_and_nothing_is_loaded(stack, config, tmp_path, edit, expected):
    folder = tmp_path / "pick_and_place"
    shutil.copytree(default_domain_path(), folder)
    schemas = folder / "schemas.ttl"
    schemas.write_text(edit(schemas.read_text()))
    scene = folder / "scene.ttl"  # a new entity too: it must not be written either
    scene.write_text(scene.read_text().replace('logos:name "red_block"', 'logos:name "spare_red_block"'))
    before = node_count(config)
    result = load("--domain", str(folder))
    assert result.returncode == 1, result.stdout + result.stderr
    assert expected.format(folder=folder) in result.stderr + result.stdout
    assert "nothing loaded" in result.stderr + result.stdout
    assert node_count(config) == before


@pytest.mark.parametrize(("position", "expected"), [
    ("logos:position_x -0.15 ; logos:position_y 0.15 ; logos:position_z 0.42",
     "block blue_block and block red_block are in one place"),
    ("logos:position_x 0.39 ; logos:position_y 0.15 ; logos:position_z 0.42",
     "block blue_block at (0.39, 0.15, 0.42) is out of the gripper's reach"),
], ids=["two-bodies-in-one-place", "unreachable-placement"])
def test_a_domain_scene_that_cannot_be_built_is_refused(stack, config, tmp_path, position, expected):
    folder = tmp_path / "pick_and_place"
    shutil.copytree(default_domain_path(), folder)
    scene = folder / "scene.ttl"
    text = scene.read_text()
    blue = "logos:position_x 0.0 ; logos:position_y 0.15 ; logos:position_z 0.42"
    assert text.count(blue) == 1
    scene.write_text(text.replace(blue, position))
    before = node_count(config)
    result = load("--domain", str(folder))
    assert result.returncode == 1, result.stdout + result.stderr
    assert f"{scene}: {expected}" in result.stderr
    assert node_count(config) == before


def test_a_scene_file_with_two_bodies_in_one_place_is_refused(stack, tmp_path):
    bad = tmp_path / "crowded.toml"
    bad.write_text("""
[[blocks]]
name = "red_block"
pose = { position = [-0.15, 0.10, 0.42] }

[[blocks]]
name = "blue_block"
pose = { position = [-0.14, 0.11, 0.42] }
""")
    result = subprocess.run([sys.executable, "-m", "logos_apollo.cli", "scene", "load", str(bad)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 1, result.stdout + result.stderr
    assert f"{bad}:" in result.stderr and "block blue_block and block red_block are in one place" in result.stderr
    assert "nothing loaded" in result.stderr


def test_an_unknown_domain_names_the_known_ones(stack):
    result = load("--domain", "no_such_domain")
    assert result.returncode == 2
    assert "no domain here" in result.stderr and "pick_and_place" in result.stderr
