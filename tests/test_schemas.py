"""Contract tests of the message schemas: tagging, strictness, errors that name fields, JSON Schema."""

from __future__ import annotations

import json
import subprocess
import sys

import msgspec
import pytest

from logos_shared.errors import BadRequest, NotFound, decode_failure, raise_error
from logos_shared.messages import endpoints, json_schema
from logos_shared.messages.base import SCHEMA_VERSION, Error, ErrorCode, HealthReply, HealthRequest


SERVICES = {"hcg-store", "validator", "sophia", "talos", "hermes", "dashboard"}
"""Every process but apollo (the command line) is a service on the bus."""

ENDPOINT_KEYS = {
    "logos/dashboard/health",
    "logos/hcg-store/commit", "logos/hcg-store/find_causes", "logos/hcg-store/get_current_state",
    "logos/hcg-store/get_concepts", "logos/hcg-store/get_domain_model", "logos/hcg-store/get_entities",
    "logos/hcg-store/get_neighbourhood",
    "logos/hcg-store/get_node", "logos/hcg-store/get_plan", "logos/hcg-store/get_requirements",
    "logos/hcg-store/health", "logos/hcg-store/list_plans", "logos/hcg-store/query", "logos/hcg-store/resync",
    "logos/hcg-store/search",
    "logos/hermes/answer", "logos/hermes/explain", "logos/hermes/health", "logos/hermes/parse",
    "logos/sophia/achieve", "logos/sophia/explain_instead", "logos/sophia/explain_no_plan",
    "logos/sophia/explain_order", "logos/sophia/explain_replan", "logos/sophia/explain_step",
    "logos/sophia/explain_what_if", "logos/sophia/get_goal",
    "logos/sophia/health", "logos/sophia/plan", "logos/sophia/plan_pddl",
    "logos/talos/check_domain", "logos/talos/disturb", "logos/talos/execute", "logos/talos/health",
    "logos/talos/load_scene", "logos/talos/observe",
    "logos/talos/push", "logos/talos/reset", "logos/talos/simulate",
    "logos/validator/health", "logos/validator/validate_change", "logos/validator/validate_plan",
}
"""The bus contract, stated: adding, renaming or dropping an endpoint is a change made here on purpose."""


def test_every_service_has_a_health_endpoint():
    from logos_shared.topology import SERVICES as TOPOLOGY

    assert {spec.name for spec in TOPOLOGY} == SERVICES
    assert {ep.service for ep in endpoints() if ep.verb == "health"} == SERVICES
    for service in SERVICES:
        health = next(ep for ep in endpoints() if ep.service == service and ep.verb == "health")
        assert health.request is HealthRequest and health.reply is HealthReply, service


def test_messages_are_tagged_and_strict():
    data = msgspec.json.encode(HealthRequest())
    assert json.loads(data) == {"type": "health_request"}
    with pytest.raises(msgspec.ValidationError, match="Object contains unknown field `extra`"):
        msgspec.json.decode(b'{"type": "health_request", "extra": 1}', type=HealthRequest)
    with pytest.raises(msgspec.ValidationError, match="Invalid value 'nope'"):
        msgspec.json.decode(b'{"type": "nope"}', type=HealthRequest | Error)


def test_decode_failure_names_the_field():
    raw = msgspec.msgpack.encode({"type": "health_reply", "service": "x", "instance": 3, "version": "1",
                                  "uptime_s": 1.0})
    with pytest.raises(msgspec.ValidationError) as info:
        msgspec.msgpack.decode(raw, type=HealthReply)
    failure = decode_failure(info.value)
    assert isinstance(failure, BadRequest)
    assert failure.detail == {"path": "$.instance"}


def test_error_replies_raise_their_own_class():
    with pytest.raises(NotFound) as info:
        raise_error(Error(code=ErrorCode.NOT_FOUND, message="no node abc", detail={"uuid": "abc"}))
    assert info.value.remote and info.value.detail == {"uuid": "abc"}


def test_json_schema_covers_every_endpoint():
    schema = json_schema()
    assert schema["x-schema-version"] == SCHEMA_VERSION
    assert {e["key"] for e in schema["x-endpoints"]} == ENDPOINT_KEYS
    assert {f"logos/{ep.service}/{ep.verb}" for ep in endpoints()} == ENDPOINT_KEYS
    for name in ("Error", "HealthRequest", "HealthReply"):
        assert name in schema["$defs"]
    assert schema["$defs"]["Error"]["properties"]["code"]["$ref"] == "#/$defs/ErrorCode"


def test_logos_schema_command_writes_the_document(tmp_path):
    out = tmp_path / "schema.json"
    result = subprocess.run([sys.executable, "-m", "logos_apollo.cli", "schema", "-o", str(out)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert json.loads(out.read_text())["$defs"]["HealthReply"]["required"]
