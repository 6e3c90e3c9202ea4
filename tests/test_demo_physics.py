"""Imagination that knows physics, end to end on a stack the demo starts itself: a heavy block that slips
in the fast carry, a block above the payload rating, a slippery block. Outcomes are read back from
talos's observation and the HCG's records (the typed failure on the failed step), not from the narration."""

from __future__ import annotations

import json
import subprocess

import msgspec
import pytest

from logos_shared.facts import Fact
from logos_shared.messages import talos
from logos_shared.world import AnyFailure, Overloaded, Slipped

from conftest import user_env
from support.user_stack import lazy_bus, logos, query

_failure = msgspec.json.Decoder(AnyFailure)


@pytest.fixture(scope="module")
def user(tmp_path_factory):
    """Environment of a user with a fresh home; the stack is stopped at the end."""
    env = user_env(tmp_path_factory.mktemp("physics-home"), LOGOS_TALOS_RECORD="0", LOGOS_CALL_TIMEOUT="30")
    yield env
    logos(env, "down")


@pytest.fixture()
def bus(user, monkeypatch):
    """Opens a bus to the user's stack when first called (the demo starts the stack)."""
    yield from lazy_bus(user, monkeypatch)


def failed_steps(env, goal_id: str) -> list[tuple[str, AnyFailure]]:
    """The imagined failures recorded for a goal: (action, typed failure), oldest plan first."""
    rows = query(env, "MATCH (p:Plan {goal_id: $g})-[:HAS_STEP]->(s:PlanStep {status: 'failed', failed_in: 'rehearsal'}) "
                      "RETURN s.action, s.failure ORDER BY p.created_at"
                      .replace("$g", json.dumps(goal_id)))
    return [(action, _failure.decode(failure)) for action, failure in rows]


def demo(env, scenario: str) -> tuple[subprocess.CompletedProcess, str]:
    result = logos(env, "--json", "demo", "--scenario", scenario)
    ids = [json.loads(line)["goal_id"] for line in result.stdout.splitlines()
           if line.startswith("{") and '"goal_id"' in line and '"stage"' not in line]
    return result, ids[-1] if ids else ""


def test_heavy_block_slips_in_the_fast_carry_and_the_slow_carry_succeeds(user, bus):
    result, goal_id = demo(user, "heavy")
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr
    [(action, slip)] = failed_steps(user, goal_id)
    assert action == "MoveToPlace" and isinstance(slip, Slipped), slip
    assert slip.body == "red_block" and slip.distance > slip.tolerance
    state = bus().call(talos.OBSERVE, talos.Observe(), timeout=60).state
    assert Fact("in", ("red_block", "target_bin")) in state.facts
    [[plan_id, index]] = query(user, "MATCH (p:Plan {status: 'done'})-[:HAS_STEP]->(s:PlanStep "
                                     "{action: 'MoveToPlaceSlowly'}) RETURN p.uuid, s.index")
    why = logos(user, "--json", "why", plan_id, str(index), timeout=120)
    assert why.returncode == 0, why.stdout + why.stderr
    answer = json.loads(why.stdout)
    [instead] = answer["instead_of"]
    assert instead["signature"].startswith("MoveToPlace(") and instead["failure"]["kind"] == "slipped"
    assert instead["failure"]["distance"] == pytest.approx(slip.distance)
    assert f"{slip.distance * 1000:.1f} mm" in " ".join(answer["sentences"])


def test_too_heavy_block_overloads_the_lift_and_nothing_is_executed(user, bus):
    result, goal_id = demo(user, "too-heavy")
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr
    [(action, overload)] = failed_steps(user, goal_id)  # the overload rules out the firm grasp as well
    assert action == "Grasp" and isinstance(overload, Overloaded), overload
    assert overload.force > overload.limit == pytest.approx(9.81)
    events = [json.loads(line) for line in result.stdout.splitlines() if line.startswith("{") and '"stage"' in line]
    failed = [e for e in events if e.get("stage") == "failed"]
    assert failed and failed[-1]["message"].startswith("no plan")
    assert {r["failure"]["kind"] for r in failed[-1]["ruled_out"]} == {"overloaded"}
    assert not [e for e in events if e.get("stage") in ("executing", "executed")]
    state = bus().call(talos.OBSERVE, talos.Observe(), timeout=60).state
    assert Fact("on", ("red_block", "table")) in state.facts


def test_slippery_block_needs_the_firm_grasp(user, bus):
    result, goal_id = demo(user, "slippery")
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr
    [(action, slip)] = failed_steps(user, goal_id)
    assert action == "Grasp" and isinstance(slip, Slipped), slip
    assert query(user, "MATCH (p:Plan {status: 'done', goal_id: $g})-[:HAS_STEP]->(s:PlanStep) RETURN s.action"
                       .replace("$g", json.dumps(goal_id))).count(["GraspFirmly"]) == 1
    state = bus().call(talos.OBSERVE, talos.Observe(), timeout=60).state
    assert Fact("in", ("red_block", "target_bin")) in state.facts
