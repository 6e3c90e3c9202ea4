"""Loading the drawer domain after pick-and-place leaves only the drawer scene's states current; bad
drawer scenes are refused by name before anything is written: a domain folder whose scene puts a block
where the drawer opens, and a scene file with a body of a kind its domain lacks. The real
hcg-store, validator and talos as separate processes, on the real Neo4j."""

from __future__ import annotations

import shutil
import subprocess
import sys

import neo4j
import pytest

from conftest import HARNESS
from logos_shared import records
from logos_shared.bus import Bus
from logos_shared.graph import GraphChange, RelRecord
from logos_shared.messages import hcg_store as hcg
from logos_shared.ontology import default_domain_path, load_domain


@pytest.fixture()
def stack(hcg_services, talos_proc):
    return hcg_services


@pytest.fixture(scope="module", autouse=True)
def pick_and_place_after(config, hcg_services, talos_proc):
    """Leaves the shared stack as the modules after this one expect it: the nodes only the drawer domain
    has removed through the gated commit, and pick-and-place loaded."""
    yield
    drawer_only = sorted({n.uuid for n in load_domain(default_domain_path("drawer")).upsert_nodes}
                         - {n.uuid for n in load_domain(default_domain_path()).upsert_nodes})
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        rows, _, _ = driver.execute_query(
            "MATCH (a:Node)-[r]->(b:Node) WHERE a.uuid IN $u OR b.uuid IN $u RETURN type(r) AS t, a.uuid AS a, b.uuid AS b",
            u=drawer_only)
    change = GraphChange(delete_nodes=tuple(drawer_only), delete_rels=tuple(RelRecord(r["t"], r["a"], r["b"]) for r in rows))
    with Bus(config.bus, role=HARNESS) as bus:
        assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=change), timeout=120), hcg.Committed)
    result = logos("ontology", "load", "--domain", "pick_and_place")
    assert result.returncode == 0, result.stdout + result.stderr


def logos(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "logos_apollo.cli", *args], capture_output=True, text=True,
                          timeout=180)


def node_count(config) -> int:
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        records, _, _ = driver.execute_query("MATCH (n) RETURN count(n) AS c")
        return records[0]["c"]


def test_the_drawer_domain_is_checked_then_loaded(stack):
    result = logos("ontology", "load", "--domain", "drawer")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "checked drawer against talos: 13 skills, 9 sensors" in result.stdout


def current_states(config) -> set[str]:
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        rows, _, _ = driver.execute_query(
            "MATCH (:Entity)-[:HAS_STATE {current: true}]->(s:State) WHERE s.scope IS NULL RETURN s.name AS name")
        return {r["name"] for r in rows}


def test_loading_a_domain_replaces_the_current_states_of_the_one_before(stack, config):
    drawer = load_domain(default_domain_path("drawer"))
    drawer_facts = {str(f) for f in records.current_facts(drawer.upsert_nodes, drawer.upsert_rels)}
    result = logos("ontology", "load", "--domain", "pick_and_place")
    assert result.returncode == 0, result.stdout + result.stderr
    before = current_states(config)
    assert "on(green_block, table)" in before and "on(green_block, table)" not in drawer_facts
    result = logos("ontology", "load", "--domain", "drawer")
    assert result.returncode == 0, result.stdout + result.stderr
    assert current_states(config) == drawer_facts


def test_a_block_where_the_drawer_opens_is_refused_and_nothing_is_loaded(stack, config, tmp_path):
    for name in ("pick_and_place", "drawer"):  # the drawer imports pick_and_place from beside it
        shutil.copytree(default_domain_path(name), tmp_path / name)
    scene = tmp_path / "drawer" / "scene.ttl"
    text = scene.read_text()
    blue = "logos:position_x 0.0 ; logos:position_y 0.15 ; logos:position_z 0.42"
    assert text.count(blue) == 1
    scene.write_text(text.replace(blue, "logos:position_x -0.1 ; logos:position_y -0.17 ; logos:position_z 0.42"))
    before = node_count(config)
    result = logos("ontology", "load", "--domain", str(tmp_path / "drawer"))
    assert result.returncode == 1, result.stdout + result.stderr
    assert f"{scene}: block blue_block and drawer drawer are in one place (around (-0.1, -0.17, " in result.stderr
    assert node_count(config) == before


def test_a_scene_file_with_a_body_its_domain_cannot_build_is_refused(stack, tmp_path):
    bad = tmp_path / "piano.toml"
    bad.write_text("""
domain = "drawer"

[[bodies]]
kind = "Piano"
name = "piano"
pose = { position = [-0.25, -0.17, 0.45] }
size = [0.16, 0.18, 0.10]
""")
    result = logos("scene", "load", str(bad))
    assert result.returncode == 1, result.stdout + result.stderr
    assert f"{bad}:" in result.stderr
    assert "body piano is a Piano, which logos_talos.skills.drawer has no body kind for" in result.stderr
    assert "nothing loaded" in result.stderr
