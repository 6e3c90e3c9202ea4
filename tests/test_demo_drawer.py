"""The drawer domain end to end, on a stack the demo starts itself: the drawer opened by a first goal
stays open in the HCG, the second goal puts the red block in it and closes it; outcomes are read back
from talos's observation and the HCG, not from the narration."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from logos_shared.facts import Fact
from logos_shared.messages import talos

from conftest import user_env
from support.user_stack import lazy_bus, logos, query

SCENE = Path(__file__).resolve().parents[1] / "deploy" / "scenes" / "drawer_and_two_blocks.toml"


@pytest.fixture(scope="module")
def user(tmp_path_factory):
    """Environment of a user with a fresh home; the stack is stopped at the end."""
    env = user_env(tmp_path_factory.mktemp("drawer-home"), LOGOS_TALOS_RECORD="0")
    yield env
    logos(env, "down")


@pytest.fixture()
def bus(user, monkeypatch):
    """Opens a bus to the user's stack when first called (the demo starts the stack)."""
    yield from lazy_bus(user, monkeypatch)


def done_plan_steps(env, goal_fact: str) -> list[str]:
    rows = query(env, f"MATCH (p:Plan {{status: 'done'}})-[:HAS_STEP]->(s) WHERE '{goal_fact}' IN p.goal "
                      "RETURN s.index, s.action ORDER BY s.index")
    return [action for _, action in rows]


def test_drawer_demo_opens_then_fills_and_closes_the_drawer_in_the_physics(user, bus):
    result = logos(user, "demo", "--scenario", "drawer")
    assert result.returncode == 0, result.stdout + result.stderr
    state = bus().call(talos.OBSERVE, talos.Observe(), timeout=60).state
    assert state.joints["drawer_slide"] < 0.01  # shut on its slide
    assert {Fact("closed", ("drawer",)), Fact("in_drawer", ("red_block", "drawer"))} <= set(state.facts)
    x, y, z = state.poses["red_block"].position
    cx, cy, cz = state.poses["drawer"].position
    assert abs(x - cx) < 0.08 and abs(y - cy) < 0.09 and abs(z - cz) < 0.05  # inside the cabinet's box
    drawer_states = {row[0] for row in query(
        user, "MATCH (:Entity {name: 'drawer'})-[:HAS_STATE {current: true}]->(s) RETURN s.name")}
    assert drawer_states == {"closed(drawer)"}
    red_states = {row[0] for row in query(
        user, "MATCH (:Entity {name: 'red_block'})-[:HAS_STATE {current: true}]->(s) RETURN s.name")}
    assert "in_drawer(red_block, drawer)" in red_states and "on(red_block, table)" not in red_states
    # the first goal opened the drawer; the second read "open" from the HCG and did not open it again
    assert done_plan_steps(user, "open(drawer)") == ["OpenDrawer"]
    assert done_plan_steps(user, "in_drawer(red_block, drawer)") == [
        "MoveToPreGrasp", "Grasp", "PlaceInDrawer", "CloseDrawer"]


def test_the_drawer_domain_and_scene_load_by_their_fixed_commands(user, bus):
    if logos(user, "status").returncode != 0:
        assert logos(user, "up").returncode == 0
    loaded = logos(user, "ontology", "load", "--domain", "drawer")
    assert loaded.returncode == 0, loaded.stdout + loaded.stderr
    assert query(user, "MATCH (:Entity {name: 'drawer'})-[:IS_A]->(c:Concept) RETURN c.name") == [["Drawer"]]
    result = logos(user, "--json", "scene", "load", str(SCENE))
    assert result.returncode == 0, result.stdout + result.stderr
    state = bus().call(talos.OBSERVE, talos.Observe(), timeout=60).state
    assert "drawer" in state.poses and state.joints == {"drawer_slide": pytest.approx(0.0, abs=1e-3)}
    assert Fact("closed", ("drawer",)) in state.facts
