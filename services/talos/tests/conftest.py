"""Fixtures of Talos's tests: real MuJoCo worlds, no stand-ins."""

from __future__ import annotations

import pytest

from logos_talos.scenarios import pick_and_place


@pytest.fixture
def plan():
    return pick_and_place()


@pytest.fixture(autouse=True)
def rerun_strict():
    """Rerun in strict mode: a malformed archetype raises instead of logging a warning."""
    import rerun as rr

    before = rr.strict_mode()
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(before)
