"""`scripts/setup` as a user runs it: it names what is missing, and a second run only checks."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SETUP = ROOT / "scripts" / "setup"
BASH = shutil.which("bash")


def setup(env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run([BASH, str(SETUP)], env=env, capture_output=True, text=True, timeout=1800)


def toolbox(tmp_path: Path, *tools: str) -> str:
    """A PATH holding only the named tools (and the shell utilities the script needs)."""
    box = tmp_path / "bin"
    box.mkdir()
    base = sys._base_executable if hasattr(sys, "_base_executable") else sys.executable
    (box / "python3").symlink_to(os.path.realpath(base))
    for tool in ("dirname", "sed", "cat", "sha256sum", "cut", "find", *tools):
        found = shutil.which(tool)
        assert found, tool
        (box / tool).symlink_to(found)
    return str(box)


def test_a_missing_python_is_named(tmp_path):
    result = setup({**os.environ, "PYTHON": str(tmp_path / "python3.99")})
    assert result.returncode == 1
    assert f"Python 3.11+ is required but '{tmp_path / 'python3.99'}' was not found" in result.stderr


def test_an_old_python_is_named(tmp_path):
    old = tmp_path / "python3"
    old.write_text("#!/bin/sh\n[ \"$1\" = --version ] && echo 'Python 3.8.0' && exit 0\nexit 1\n")
    old.chmod(0o755)
    result = setup({**os.environ, "PYTHON": str(old)})
    assert result.returncode == 1 and "Python 3.11+ is required; Python 3.8.0 found" in result.stderr


def test_a_missing_java_is_named(tmp_path):
    result = setup({**os.environ, "PATH": toolbox(tmp_path, "mvn"), "PYTHON": "python3"})
    assert result.returncode == 1 and "'java' was not found" in result.stderr, result.stderr


def test_a_missing_maven_is_named(tmp_path):
    result = setup({**os.environ, "PATH": toolbox(tmp_path, "java"), "PYTHON": "python3"})
    assert result.returncode == 1 and "'mvn' was not found" in result.stderr, result.stderr


def test_a_second_run_only_checks():
    first = setup(dict(os.environ))
    assert first.returncode == 0, first.stdout + first.stderr
    watched = [ROOT / ".venv" / ".logos-installed", ROOT / "deploy" / "neo4j" / "target" / "logos-neo4j-launcher.jar"]
    before = {p: p.stat().st_mtime_ns for p in watched}
    again = setup(dict(os.environ))
    assert again.returncode == 0, again.stdout + again.stderr
    assert ".venv is up to date" in again.stdout and "the Neo4j launcher is built" in again.stdout
    assert "installing" not in again.stdout and "building" not in again.stdout and "creating" not in again.stdout
    assert {p: p.stat().st_mtime_ns for p in watched} == before
