"""Every size and value that crosses the bus is bounded by its schema, and the error names the limit
and the field: the inputs here once took a service down or were stored as they came."""

from __future__ import annotations

import math

import msgspec
import pytest

from logos_shared.bus import decoder_for
from logos_shared.graph import (
    MAX_CHANGE_NODES,
    MAX_NEIGHBOURHOOD_NODES,
    MAX_PROPERTY_TEXT,
    GraphChange,
    Neighbourhood,
    NodeRecord,
)
from logos_shared.messages import hcg_store, talos, validator

UUID = "0f0f0f0f-0f0f-4f0f-8f0f-0f0f0f0f0f0f"


def decode_error(kind, value) -> str:
    with pytest.raises(msgspec.ValidationError) as caught:
        decoder_for(kind).decode(msgspec.msgpack.encode(value))
    return str(caught.value)


def commit_with(properties: dict) -> dict:
    node = {"uuid": UUID, "labels": ["Concept"], "properties": properties}
    return {"type": "commit", "change": {"upsert_nodes": [node]}}


def test_a_property_text_past_the_limit_is_refused_naming_it():
    error = decode_error(hcg_store.Commit, commit_with({"name": "Huge", "description": "x" * 5_400_000}))
    assert f"length <= {MAX_PROPERTY_TEXT}" in error and "$.change.upsert_nodes[0].properties" in error
    decoder_for(hcg_store.Commit).decode(msgspec.msgpack.encode(commit_with({"description": "x" * 1000})))


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_numbers_are_refused(value):
    error = decode_error(hcg_store.Commit, commit_with({"position_x": value}))
    assert "float" in error and "$.change.upsert_nodes[0].properties" in error


def test_a_change_past_the_size_limit_is_refused():
    nodes = [{"uuid": UUID, "labels": ["Concept"]}] * (MAX_CHANGE_NODES + 1)
    error = decode_error(hcg_store.Commit, {"type": "commit", "change": {"upsert_nodes": nodes}})
    assert f"length <= {MAX_CHANGE_NODES}" in error and "$.change.upsert_nodes" in error


def test_the_validator_refuses_a_neighbourhood_past_its_limit_before_shacl():
    nodes = [{"uuid": UUID, "labels": ["Concept"]}] * (MAX_NEIGHBOURHOOD_NODES + 1)
    error = decode_error(validator.ValidateChange, {"type": "validate_change", "change": {},
                                                    "neighbourhood": {"nodes": nodes}})
    assert f"length <= {MAX_NEIGHBOURHOOD_NODES}" in error and "$.neighbourhood.nodes" in error


@pytest.mark.parametrize("physics,field", [
    ({"timestep": math.nan}, "timestep"),
    ({"timestep": math.inf}, "timestep"),
    ({"control_every": 2147483647}, "control_every"),
    ({"gravity": [0.0, 0.0, math.nan]}, "gravity"),
])
def test_scene_values_must_be_finite_and_in_range(physics, field):
    error = decode_error(talos.LoadScene, {"type": "load_scene", "scene": {"physics": physics}})
    assert f"$.scene.physics.{field}" in error


def test_scene_positions_and_sizes_are_bounded():
    block = {"name": "b", "pose": {"position": [1e308, 0.0, 0.5]}}
    assert "$.scene.blocks[0].pose.position[0]" in decode_error(
        talos.LoadScene, {"type": "load_scene", "scene": {"blocks": [block]}})
    block = {"name": "b", "pose": {"position": [0.0, 0.0, 0.5]}, "size": [0.04, math.inf, 0.04]}
    assert "$.scene.blocks[0].size[1]" in decode_error(
        talos.LoadScene, {"type": "load_scene", "scene": {"blocks": [block]}})
    too_many = [{"name": f"b{i}", "pose": {"position": [0.0, 0.0, 0.5]}} for i in range(65)]
    assert "$.scene.blocks" in decode_error(talos.LoadScene, {"type": "load_scene", "scene": {"blocks": too_many}})


def test_records_within_the_bounds_still_pass():
    change = GraphChange(upsert_nodes=(NodeRecord(UUID, ("Concept",), {"name": "Ok", "position_x": 1.5,
                                                                        "synonyms": ["a", "b"]}),))
    raw = msgspec.msgpack.encode(validator.ValidateChange(change=change, neighbourhood=Neighbourhood()))
    assert decoder_for(validator.ValidateChange).decode(raw).change == change


def test_embedded_text_is_cut_to_its_limit():
    from logos_shared.embedding import MAX_EMBEDDED_CHARS, node_text

    node = NodeRecord(UUID, ("Concept",), {"name": "Huge", "description": "word " * MAX_PROPERTY_TEXT})
    text = node_text(node)
    assert text.startswith("Huge. word") and len(text) == MAX_EMBEDDED_CHARS
