"""`logos up`, `status` and `down` driven as a user would, against real processes."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import free_port
from support.waiting import wait_until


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
        LOGOS_UI_PORT=str(free_port()),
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
    assert again.returncode == 0 and "already running" in again.stdout

    down = logos(user_env, "down")
    assert down.returncode == 0
    stopped = components(user_env)
    assert {stopped[s]["state"] for s in ("router", "hcg-store", "validator")} == {"stopped"}
    assert logos(user_env, "status").returncode == 3


def test_a_crashed_service_is_reported_with_the_end_of_its_log(user_env):
    assert logos(user_env, "up").returncode == 0
    run = (Path(user_env["LOGOS_HOME"]) / "runs" / "current").resolve()
    assert re.fullmatch(r"\d{8}T\d{6}", run.name), run
    victim = components(user_env)["validator"]
    log = run / "validator.log"
    assert victim["pid"] and log.is_file()
    os.kill(victim["pid"], signal.SIGKILL)
    status = wait_until(lambda: (c := components(user_env))["validator"]["state"] == "crashed" and c, 30,
                        "status reporting the killed validator")
    detail = status["validator"]["detail"]
    assert f"process {victim['pid']} is gone" in detail and str(log) in detail
    last_lines = log.read_text().splitlines()[-5:]
    assert last_lines and detail.endswith("\n".join(last_lines))
    assert status["hcg-store"]["state"] == "running"
    shown = logos({**user_env, "COLUMNS": "400"}, "status")
    assert shown.returncode == 1 and "crashed" in shown.stdout
    assert last_lines[-1].strip() in shown.stdout, shown.stdout


def test_up_restarts_what_crashed(user_env):
    assert logos(user_env, "up").returncode == 0
    before = components(user_env)
    os.kill(before["validator"]["pid"], signal.SIGKILL)
    wait_until(lambda: components(user_env)["validator"]["state"] == "crashed", 30, "the killed validator")
    again = logos(user_env, "up")
    assert again.returncode == 0, again.stdout + again.stderr
    after = components(user_env)
    assert after["validator"]["state"] == "running" and after["validator"]["pid"] != before["validator"]["pid"]
    assert after["hcg-store"]["pid"] == before["hcg-store"]["pid"]  # what still ran was left alone
    assert "started validator" in again.stdout and "started hcg-store" not in again.stdout


def test_every_component_logs_into_the_run_folder(user_env):
    assert logos(user_env, "up").returncode == 0
    runs = Path(user_env["LOGOS_HOME"]) / "runs"
    run = (runs / "current").resolve()
    assert run.parent == runs.resolve()
    recorded = json.loads((run / "state.json").read_text())["components"]
    assert {c["name"] for c in recorded} >= {"router", "hcg-store", "validator"}
    for comp in recorded:
        assert Path(comp["log"]) == run / f"{comp['name']}.log"
        assert Path(comp["log"]).stat().st_size > 0, comp["name"]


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
