"""The `logos` command line as a user meets it: help everywhere, one-line errors, meaningful exit codes."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from conftest import free_port

COMMANDS = ["up", "status", "down", "schema", "ontology", "demo", "goal", "plan", "why", "state", "plans",
            "scene", "query"]


def logos(tmp_path, *args):
    env = dict(os.environ, LOGOS_HOME=str(tmp_path), LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}")
    return subprocess.run([sys.executable, "-m", "logos_apollo.cli", *args], env=env, capture_output=True,
                          text=True, timeout=60)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(tmp_path, command):
    result = logos(tmp_path, command, "--help")
    assert result.returncode == 0 and "usage: logos" in result.stdout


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
    assert "logos up" in json.loads(result.stdout)["error"]
