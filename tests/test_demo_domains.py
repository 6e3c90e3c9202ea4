"""The grown-up pick-and-place world end to end, on a stack the demo starts itself: towers (the Sussman
anomaly), a full bin, and stacking asked for in English. Outcomes are read back from talos's observation
and the HCG, not from the narration."""

from __future__ import annotations

import json

import pytest

from logos_shared.facts import Fact
from logos_shared.messages import talos

from conftest import user_env
from support.user_stack import lazy_bus, logos


@pytest.fixture(scope="module")
def user(tmp_path_factory):
    """Environment of a user with a fresh home; the stack is stopped at the end."""
    env = user_env(tmp_path_factory.mktemp("domains-home"), LOGOS_TALOS_RECORD="0")
    yield env
    logos(env, "down")


@pytest.fixture()
def bus(user, monkeypatch):
    """Opens a bus to the user's stack when first called (the demo starts the stack)."""
    yield from lazy_bus(user, monkeypatch)


def current_states(env, entity: str) -> set[str]:
    result = logos(env, "--json", "query",
                   f"MATCH (:Entity {{name: '{entity}'}})-[:HAS_STATE {{current: true}}]->(s) RETURN s.name",
                   timeout=60)
    assert result.returncode == 0, result.stderr
    return {json.loads(row[0]) for row in json.loads(result.stdout)["rows"]}


def observed(bus) -> talos.Observation:
    return bus().call(talos.OBSERVE, talos.Observe(), timeout=60)


def test_tower_demo_builds_the_sussman_tower_in_the_physics(user, bus):
    result = logos(user, "demo", "--scenario", "tower")
    assert result.returncode == 0, result.stdout + result.stderr
    state = observed(bus).state
    assert {Fact("on", ("red_block", "blue_block")), Fact("on", ("blue_block", "green_block")),
            Fact("on", ("green_block", "table"))} <= set(state.facts)
    z = {b: state.poses[b].position[2] for b in ("green_block", "blue_block", "red_block")}
    assert z["green_block"] < z["blue_block"] < z["red_block"]
    assert z["red_block"] - z["green_block"] == pytest.approx(0.08, abs=0.01)
    assert "on(red_block, blue_block)" in current_states(user, "red_block")
    assert "on(blue_block, green_block)" in current_states(user, "blue_block")
    assert "on(green_block, red_block)" not in current_states(user, "green_block")  # the set-up tower is gone


def test_fill_bin_demo_puts_every_block_in_the_bin_side_by_side(user, bus):
    result = logos(user, "demo", "--scenario", "fill-bin")
    assert result.returncode == 0, result.stdout + result.stderr
    state = observed(bus).state
    blocks = ("red_block", "blue_block", "green_block")
    assert {Fact("in", (b, "target_bin")) for b in blocks} <= set(state.facts)
    assert not any(f.predicate == "on" for f in state.facts)  # none landed on another
    heights = [state.poses[b].position[2] for b in blocks]
    assert max(heights) - min(heights) < 0.005
    for b in blocks:
        assert f"in({b}, target_bin)" in current_states(user, b)


def test_stacking_request_plans_with_the_stacking_goal(user, bus):
    if logos(user, "status").returncode != 0:
        assert logos(user, "up").returncode == 0
    assert logos(user, "ontology", "load").returncode == 0
    bus().call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
    result = logos(user, "--json", "plan", "stack the blue block on the red block")
    assert result.returncode == 0, result.stdout + result.stderr
    lines = [json.loads(line) for line in result.stdout.splitlines() if line.startswith("{")]
    goals = [line["goal"] for line in lines if isinstance(line.get("goal"), dict)]
    assert goals and goals[0]["facts"] == [{"predicate": "on", "args": ["blue_block", "red_block"]}]
    # a plan only: nothing moved
    assert Fact("on", ("blue_block", "table")) in observed(bus).state.facts
