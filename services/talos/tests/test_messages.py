"""The world messages round-trip through msgpack and reject what a scene cannot be."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared.facts import Fact
from logos_talos.scenarios import default_scene
from logos_shared.world import (
    BlockSpec,
    Collision,
    InvalidStep,
    ObservedState,
    Pose,
    RolloutResult,
    Step,
    StepOutcome,
    encode,
    failure_decoder,
    outcome_decoder,
    rollout_decoder,
    scene_decoder,
    validated,
)


def test_default_scene_round_trips_and_has_the_vocabulary():
    scene = default_scene()
    assert scene_decoder.decode(encode(scene)) == scene
    types = scene.entity_types()
    assert types["gripper"] == "Gripper" and types["table"] == "Surface" and types["home"] == "Pose"
    assert {n for n, t in types.items() if t == "Block"} == {"red_block", "blue_block", "green_block"}
    assert types["target_bin"] == "Bin"
    assert scene.table.size[:2] == (0.8, 0.8)
    for b in scene.blocks:
        assert b.size == (0.04, 0.04, 0.04) and b.mass == 0.05


@pytest.mark.parametrize("friction", [0.0, -0.5, 5.5])
def test_a_friction_outside_its_range_is_rejected_naming_it(friction):
    bad = msgspec.to_builtins(default_scene())
    bad["blocks"][0]["friction"] = [friction, 0.01, 0.0001]
    with pytest.raises(msgspec.ValidationError, match=r"\$\.blocks\[0\]\.friction\[0\]"):
        scene_decoder.decode(msgspec.msgpack.encode(bad))


def test_a_zero_payload_rating_is_rejected_naming_it():
    bad = msgspec.to_builtins(default_scene())
    bad["gripper"]["payload"] = 0.0
    with pytest.raises(msgspec.ValidationError, match=r"\$\.gripper\.payload"):
        scene_decoder.decode(msgspec.msgpack.encode(bad))


def test_non_positive_mass_or_size_is_rejected():
    bad = msgspec.to_builtins(default_scene())
    bad["blocks"][0]["mass"] = 0.0
    with pytest.raises(msgspec.ValidationError, match="mass"):
        scene_decoder.decode(msgspec.msgpack.encode(bad))
    scene = default_scene()
    negative = msgspec.structs.replace(scene, blocks=(BlockSpec(name="b", pose=Pose((0, 0, 0.5)), size=(0.04, -0.04, 0.04)),))
    with pytest.raises(msgspec.ValidationError, match="size"):
        validated(negative)


def test_duplicate_and_reserved_names_are_rejected():
    scene = default_scene()
    red = next(b for b in scene.blocks if b.name == "red_block")
    with pytest.raises(ValueError, match="red_block"):
        msgspec.structs.replace(scene, blocks=scene.blocks + (red,))
    with pytest.raises(ValueError, match="elsewhere"):
        msgspec.structs.replace(scene, blocks=(BlockSpec(name="elsewhere", pose=Pose((0, 0, 0.42))),))
    # The same check runs when a scene arrives from the bus.
    raw = msgspec.to_builtins(scene)
    raw["bins"][0]["name"] = "red_block"
    with pytest.raises(msgspec.ValidationError, match="red_block"):
        scene_decoder.decode(msgspec.msgpack.encode(raw))


def test_failures_are_a_tagged_union():
    failure = Collision(with_body="wall", at_time=1.5, position=(0.0, 0.1, 0.6))
    raw = encode(failure)
    assert msgspec.msgpack.decode(raw)["kind"] == "collision"
    assert failure_decoder.decode(raw) == failure
    with pytest.raises(msgspec.ValidationError, match="kind"):
        failure_decoder.decode(msgspec.msgpack.encode({"kind": "meteor"}))


def test_outcomes_and_rollouts_round_trip():
    observed = ObservedState(
        time=0.0, facts=(Fact("gripper_empty", ("gripper",)),), poses={}, gripper_opening=0.08,
        contacts=(("red_block", "table"),), tool_position=(0.0, 0.0, 0.7),
    )
    outcome = StepOutcome(step=Step("Grasp", ("gripper", "red_block", "table")), success=False,
                          failure=InvalidStep("not at the block"), observed=observed, sim_duration=0.0)
    assert outcome_decoder.decode(encode(outcome)) == outcome
    rollout = RolloutResult(outcomes=(outcome,), success=False, first_failure_index=0, rollout_id="r1")
    assert rollout_decoder.decode(encode(rollout)) == rollout
