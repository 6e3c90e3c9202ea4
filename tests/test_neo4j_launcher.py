"""The Neo4j launcher runs the real engine: Bolt writes, auth, clean SIGTERM, durable data."""

from __future__ import annotations

import http.server
import os
import signal
import threading
from pathlib import Path

import neo4j
import pytest

from logos_apollo.supervisor import is_running, start_neo4j
from logos_shared.config import load_config

from conftest import free_port
from support.sockets import LOOPBACK, listening_addresses
from support.waiting import wait_until


@pytest.fixture()
def private_neo4j(tmp_path, monkeypatch):
    monkeypatch.setenv("LOGOS_HOME", str(tmp_path))
    monkeypatch.setenv("LOGOS_NEO4J_PORT", str(free_port()))
    return load_config()


def _stop(comp) -> None:
    os.kill(comp.pid, signal.SIGTERM)
    wait_until(lambda: not is_running(comp.pid, comp.marker), 60, "neo4j stopped on SIGTERM")


def test_write_stop_restart_keeps_data(private_neo4j):
    config = private_neo4j
    log = Path(config.home) / "neo4j.log"
    comp = start_neo4j(config, log)
    try:
        addresses = listening_addresses(config.neo4j.port)
        assert addresses and addresses <= LOOPBACK, addresses
        with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
            driver.execute_query("CREATE (:Probe {uuid: $uuid, n: $n})", uuid="p-1", n=42)
    finally:
        _stop(comp)
    assert "neo4j stopped" in log.read_text()
    assert not (config.neo4j_data / "ready").exists()

    comp = start_neo4j(config, log)
    try:
        with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
            records, _, _ = driver.execute_query("MATCH (p:Probe {uuid: $uuid}) RETURN p.n AS n", uuid="p-1")
            assert [r["n"] for r in records] == [42]
            with pytest.raises(neo4j.exceptions.AuthError):
                with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=("neo4j", "wrong")) as bad:
                    bad.verify_connectivity()
    finally:
        _stop(comp)
    secret = config.neo4j_data / "auth" / "password"
    assert oct(secret.stat().st_mode & 0o777) == "0o600"


def test_cypher_can_read_no_file_and_fetch_no_url(private_neo4j, tmp_path):
    """Even a client past hcg-store's read gate (Bolt with the password) gets no file and no URL."""
    config = private_neo4j
    secret_file = tmp_path / "secret.csv"
    secret_file.write_text("top,secret\n")
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    comp = start_neo4j(config, Path(config.home) / "neo4j.log")
    try:
        with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
            for url in (secret_file.as_uri(), "file:///etc/passwd", f"http://127.0.0.1:{server.server_port}/",
                        f"http://localhost:{server.server_port}/", f"http://[::1]:{server.server_port}/"):
                with pytest.raises(neo4j.exceptions.ClientError) as caught:
                    driver.execute_query("LOAD CSV FROM $url AS row RETURN row", url=url)
                assert caught.value.code == "Neo.ClientError.Statement.ExternalResourceFailed", url
    finally:
        server.shutdown()
        _stop(comp)


def test_failed_logins_of_another_process_do_not_lock_the_store_out(private_neo4j):
    config = private_neo4j
    comp = start_neo4j(config, Path(config.home) / "neo4j.log")
    try:
        for _ in range(10):  # Neo4j's default locks the user for 5 s after 3 failures
            with pytest.raises(neo4j.exceptions.AuthError):
                with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=("neo4j", "guess")) as bad:
                    bad.verify_connectivity()
        with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
            driver.verify_connectivity()
            assert driver.execute_query("RETURN 1 AS one")[0][0]["one"] == 1
    finally:
        _stop(comp)
