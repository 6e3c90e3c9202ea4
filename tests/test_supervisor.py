"""`logos up`, `status` and `down` driven as a user would, against real processes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import free_port


def logos(env: dict[str, str], *args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "logos_apollo.cli", *args], env=env, capture_output=True, text=True, timeout=timeout
    )


@pytest.fixture()
def user_env(tmp_path, neo4j_server, config):
    """A fresh home pointed at the already running Neo4j as an external server."""
    env = dict(os.environ)
    env.update(
        LOGOS_HOME=str(tmp_path),
        LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}",
        LOGOS_NEO4J_URI=config.neo4j_uri,
        LOGOS_NEO4J_PASSWORD=config.neo4j_auth()[1],
    )
    yield env
    logos(env, "down")


def components(env) -> dict[str, dict]:
    result = logos(env, "--json", "status")
    return {c["name"]: c for c in json.loads(result.stdout)["components"]}


def test_up_status_down(user_env):
    up = logos(user_env, "up")
    assert up.returncode == 0, up.stdout + up.stderr
    status = components(user_env)
    assert status["neo4j"]["state"] == "external"
    assert status["router"]["state"] == "running"
    for service in ("hcg-store", "validator"):
        assert status[service]["state"] == "running", status[service]
        assert status[service]["version"]

    again = logos(user_env, "up")
    assert again.returncode != 0 and "already running" in again.stderr

    down = logos(user_env, "down")
    assert down.returncode == 0
    stopped = components(user_env)
    assert {stopped[s]["state"] for s in ("router", "hcg-store", "validator")} == {"stopped"}
    assert logos(user_env, "status").returncode == 3


def test_a_crashed_service_is_reported(user_env):
    assert logos(user_env, "up").returncode == 0
    victim = components(user_env)["validator"]["pid"]
    os.kill(victim, signal.SIGKILL)
    time.sleep(0.5)
    result = logos(user_env, "status")
    assert result.returncode == 1
    status = components(user_env)
    assert status["validator"]["state"] == "crashed"
    assert "is gone" in status["validator"]["detail"]
    assert status["hcg-store"]["state"] == "running"


def test_unreachable_neo4j_is_a_clear_startup_error(tmp_path):
    env = dict(os.environ)
    env.update(
        LOGOS_HOME=str(tmp_path),
        LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}",
        LOGOS_NEO4J_URI=f"bolt://127.0.0.1:{free_port()}",
        LOGOS_NEO4J_PASSWORD="unused",
    )
    result = logos(env, "up")
    assert result.returncode != 0
    assert "hcg-store exited" in result.stderr and "cannot reach Neo4j" in result.stderr
    assert "Traceback" not in result.stderr
    assert components(env)["router"]["state"] == "stopped"
