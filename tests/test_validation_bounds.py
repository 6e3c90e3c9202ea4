"""Validation is bounded in time and memory: a change too large to check is stopped at the bound, named
in the typed error, its worker killed, and other commits go through meanwhile.

The attack: a change of 20 000 nodes (the most a change may hold) took the validator over half a
minute on one core and, while it ran, every other commit waited behind it and timed out.
"""

from __future__ import annotations

import threading
import uuid as uuid_mod
from pathlib import Path

import neo4j
import pytest

from conftest import HARNESS, ServiceProcess, _wait_present, free_port
from logos_apollo.supervisor import start_router, stop_pid
from logos_shared.bus import Bus
from logos_shared.config import load_config
from logos_shared.errors import BadRequest, LogosError
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import validator
from logos_shared.messages.base import health_endpoint
from support.waiting import wait_until

TIME_LIMIT_S = 8
"""The validator's time bound here: well under what checking 20 000 nodes in a chain of IS_A takes (about
a quarter of a minute on an idle core, over a minute on a loaded one), and well over what a one-node
commit takes (tens of milliseconds to validate, a second or two end to end on a loaded machine)."""


def concepts(n: int, tag: str) -> GraphChange:
    """`n` new concepts, each a kind of the one before."""
    nodes = tuple(NodeRecord(str(uuid_mod.uuid4()), ("Concept",), {"name": f"{tag}{i}"}) for i in range(n))
    return GraphChange(upsert_nodes=nodes,
                       upsert_rels=tuple(RelRecord("IS_A", nodes[i].uuid, nodes[i - 1].uuid) for i in range(1, n)))


@pytest.fixture()
def private_bus(config, neo4j_server, monkeypatch, tmp_path):
    """A private router; ``start(module, service, **env)`` starts a service on it with extra settings."""
    monkeypatch.setenv("LOGOS_ZENOH_ENDPOINT", f"tcp/127.0.0.1:{free_port()}")
    monkeypatch.setenv("LOGOS_MILVUS_URI", str(tmp_path / "milvus.db"))
    private = load_config()
    router = start_router(private, tmp_path / "router.log")
    started: list[ServiceProcess] = []

    def start(module: str, service: str, **env: str) -> ServiceProcess:
        with monkeypatch.context() as extra:
            for name, value in env.items():
                extra.setenv(name, value)
            proc = ServiceProcess(["-m", module], tmp_path / f"{service}.log")
        started.append(proc)
        _wait_present(private, service, proc, 180)
        return proc

    with Bus(private.bus, role=HARNESS) as bus:
        yield start, bus
    for proc in reversed(started):
        proc.stop()
    stop_pid(router.pid, router.marker)


def _health(bus: Bus) -> dict[str, str]:
    return bus.call(health_endpoint("validator"), health_endpoint("validator").request(), timeout=30).detail


def _count(config, uuids: list[str]) -> int:
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        records, _, _ = driver.execute_query("MATCH (n:Node) WHERE n.uuid IN $u RETURN count(n) AS c", u=uuids)
        return records[0]["c"]


def test_a_change_past_the_time_bound_is_stopped_and_other_commits_go_through(config, private_bus):
    start, bus = private_bus
    start("logos_validator.node", "validator", LOGOS_VALIDATOR_TIME_LIMIT=str(TIME_LIMIT_S))
    start("logos_hcg_store.node", "hcg-store")
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=concepts(2, "Warm")), timeout=120), hcg.Committed)
    before = _health(bus)
    assert before["idle"] == "2" and before["stopped_past_bounds"] == "0", before

    big = concepts(20_000, "Huge")
    outcome: list = []

    def commit_big() -> None:
        try:
            outcome.append(bus.call(hcg.COMMIT, hcg.Commit(change=big), timeout=120))
        except LogosError as exc:
            outcome.append(exc)

    writer = threading.Thread(target=commit_big)
    writer.start()
    try:
        wait_until(lambda: _health(bus)["idle"] == "1", 120, "the large change being validated",
                   abort=lambda: outcome and f"it ended first: {outcome}")
        small = concepts(1, "Small")
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=small), timeout=60)
        assert isinstance(reply, hcg.Committed), reply
        assert not outcome, f"the small commit waited until the large one ended: {outcome}"
    finally:
        writer.join()
    error = outcome[0]
    assert isinstance(error, BadRequest), error
    assert error.detail["limit"] == "validator.time_limit_s" and "validator.time_limit_s" in str(error)
    assert _count(config, [n.uuid for n in big.upsert_nodes]) == 0
    assert _count(config, [small.upsert_nodes[0].uuid]) == 1

    after = wait_until(lambda: (h := _health(bus))["idle"] == "2" and h, 180, "a fresh worker in the stopped one's place")
    assert after["stopped_past_bounds"] == "1"
    killed = set(before["workers"].split(",")) - set(after["workers"].split(","))
    assert len(killed) == 1 and not Path(f"/proc/{killed.pop()}").exists()
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=concepts(1, "After")), timeout=60), hcg.Committed)


def test_a_change_past_the_memory_bound_is_stopped_naming_it(private_bus):
    start, bus = private_bus
    start("logos_validator.node", "validator", LOGOS_VALIDATOR_MEMORY_LIMIT="100", LOGOS_VALIDATOR_TIME_LIMIT="600",
          LOGOS_VALIDATOR_WORKERS="1")
    with pytest.raises(BadRequest, match="validator.memory_limit_mb") as info:
        bus.call(validator.VALIDATE_CHANGE, validator.ValidateChange(change=concepts(20_000, "Big")), timeout=600)
    assert info.value.detail == {"limit": "validator.memory_limit_mb", "max": "100"}
    wait_until(lambda: _health(bus)["idle"] == "1", 180, "a fresh worker in the stopped one's place")
    report = bus.call(validator.VALIDATE_CHANGE, validator.ValidateChange(change=concepts(3, "Fine")), timeout=60).report
    assert report.conforms
