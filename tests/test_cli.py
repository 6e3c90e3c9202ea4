"""The `logos` command line as a user meets it: help everywhere, one-line errors, meaningful exit codes."""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import free_port

COMMANDS = ["up", "status", "down", "schema", "ontology", "demo", "goal", "plan", "why", "state", "plans",
            "scene", "query"]


def logos(tmp_path, *args):
    env = dict(os.environ, LOGOS_HOME=str(tmp_path), LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}")
    return subprocess.run([sys.executable, "-m", "logos_apollo.cli", *args], env=env, capture_output=True,
                          text=True, timeout=60)


def test_every_command_has_help(tmp_path):
    listing = logos(tmp_path, "--help")
    assert listing.returncode == 0
    for command in COMMANDS:
        assert command in listing.stdout
    why = logos(tmp_path, "why", "--help")
    assert why.returncode == 0 and "--before STEP_B" in why.stdout and "plan id" in why.stdout


def test_down_with_nothing_running_stops_nothing(tmp_path):
    result = logos(tmp_path, "down")
    assert result.returncode == 0 and "nothing to stop" in result.stdout


def test_demo_knows_its_scenarios(tmp_path):
    result = logos(tmp_path, "demo", "--scenario", "teleport")
    assert result.returncode == 2
    for name in ("pick-and-place", "obstacle", "surprise", "impossible", "service-down"):
        assert name in result.stderr


def test_plan_needs_a_request_or_pddl(tmp_path):
    result = logos(tmp_path, "plan")
    assert result.returncode == 2 and "--pddl DOMAIN PROBLEM" in result.stderr
    missing = logos(tmp_path, "plan", "--pddl", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"))
    assert missing.returncode == 2 and f"cannot read {tmp_path / 'd.pddl'}" in missing.stderr


def test_schema_goes_to_standard_output(tmp_path):
    import json

    result = logos(tmp_path, "schema")
    assert result.returncode == 0
    keys = {e["key"] for e in json.loads(result.stdout)["x-endpoints"]}
    assert {"logos/sophia/achieve", "logos/hermes/parse", "logos/talos/observe"} <= keys


def test_debug_shows_the_traceback(tmp_path):
    plain = logos(tmp_path, "state")
    debug = logos(tmp_path, "--debug", "state")
    assert plain.returncode == 3 and "Traceback" not in plain.stderr
    assert debug.returncode != 0 and "Traceback (most recent call last)" in debug.stderr
    assert "Unavailable" in debug.stderr and "logos up" in debug.stderr


def test_nothing_running_is_exit_3_with_one_clear_line(tmp_path):
    for args in (("state",), ("plans",), ("goal", "--formal", "in(red_block, target_bin)")):
        result = logos(tmp_path, *args)
        assert result.returncode == 3, (args, result.stderr)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and "logos up" in lines[0] and "Traceback" not in result.stderr
    assert logos(tmp_path, "status").returncode == 3


def test_bad_arguments_are_usage_errors(tmp_path):
    result = logos(tmp_path, "goal", "--formal", "in(red_block")
    assert result.returncode == 2 and "not a fact" in result.stderr and "Traceback" not in result.stderr
    missing = logos(tmp_path, "scene", "load", str(tmp_path / "nope.toml"))
    assert missing.returncode == 2 and "cannot read the scene" in missing.stderr
    assert logos(tmp_path, "frobnicate").returncode == 2


def test_json_errors_are_machine_readable(tmp_path):
    import json

    result = logos(tmp_path, "--json", "state")
    assert result.returncode == 3
    error = json.loads(result.stdout)
    assert error["type"] == "error" and error["code"] == "unavailable" and "logos up" in error["message"]


def test_json_goes_anywhere_on_the_line_and_writes_one_document(tmp_path):
    import json

    for args in (("status", "--json"), ("--json", "status"), ("state", "red_block", "--json"),
                 ("plans", "--json"), ("ontology", "load", "--json")):
        result = logos(tmp_path, *args)
        assert result.returncode == 3, (args, result.stdout, result.stderr)
        lines = result.stdout.strip().splitlines()
        assert len(lines) == 1 and result.stderr == "", (args, result.stdout, result.stderr)
        json.loads(lines[0])
    goal = logos(tmp_path, "goal", "--formal", "in(red_block, target_bin)", "--json")
    assert goal.returncode == 3
    last = json.loads(goal.stdout.strip().splitlines()[-1])
    assert last["type"] == "result" and last["ok"] is False and last["outcome"] == "error"
    assert last["error"]["code"] == "unavailable" and last["goal"]["facts"] == [
        {"predicate": "in", "args": ["red_block", "target_bin"]}]


def test_a_usage_error_with_json_is_a_typed_document_and_exit_2(tmp_path):
    import json

    result = logos(tmp_path, "why", "--json")
    assert result.returncode == 2 and result.stderr == ""
    error = json.loads(result.stdout)
    assert error["type"] == "error" and error["code"] == "usage" and "plan" in error["message"]
    bad_goal = json.loads(logos(tmp_path, "goal", "--formal", "in(red_block", "--json").stdout)
    assert bad_goal["type"] == "error" and bad_goal["code"] == "usage" and "not a fact" in bad_goal["message"]
