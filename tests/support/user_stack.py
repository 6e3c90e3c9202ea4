"""What the end-to-end tests of a user's own stack share: the `logos` command run as that user, its
read-only query, and a bus opened to the stack once the demo has started it."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable, Iterator

from logos_shared.bus import Bus
from logos_shared.config import load_config


def logos(env: dict[str, str], *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """Runs `logos ARGS` with the user's environment."""
    return subprocess.run([sys.executable, "-m", "logos_apollo.cli", *args], env=env, capture_output=True,
                          text=True, timeout=timeout)


def query(env: dict[str, str], cypher: str) -> list[list]:
    """The rows of a `logos query`, each value decoded from its JSON."""
    result = logos(env, "--json", "query", cypher, timeout=60)
    assert result.returncode == 0, result.stderr
    return [[json.loads(v) for v in row] for row in json.loads(result.stdout)["rows"]]


def lazy_bus(user: dict[str, str], monkeypatch) -> Iterator[Callable[[], Bus]]:
    """For a fixture: yields a function that opens a bus to the user's stack when first called."""
    for key, value in user.items():
        if key.startswith("LOGOS_"):
            monkeypatch.setenv(key, value)
    opened: list[Bus] = []

    def connect() -> Bus:
        if not opened:
            opened.append(Bus(load_config().bus).open())
        return opened[0]

    yield connect
    for b in opened:
        b.close()
