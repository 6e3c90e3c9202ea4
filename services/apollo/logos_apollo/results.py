"""The typed documents the command line writes with ``--json`` beside the bus messages it passes on."""

from __future__ import annotations

from typing import Any, Literal

import msgspec

from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_shared.messages import hermes
from logos_shared.records import StoredPlan

Outcome = Literal["achieved", "rehearsed", "failed", "clarification", "not_found_in_world", "declined",
                  "unconfirmed", "error"]
"""How a goal ended: sophia's final stage, or why it never reached sophia (hermes's answer, the user's
"no", a failure of the command itself)."""


class CommandError(msgspec.Struct, frozen=True, kw_only=True, tag_field="type", tag="error"):
    """A command that failed: ``code`` is the bus's error code (``unavailable``, ``not_found``, …),
    ``usage`` for bad arguments, or ``failed``; ``detail`` says more (candidates, violations, …)."""

    code: str
    message: str
    detail: dict[str, Any] = {}


class GoalResult(msgspec.Struct, frozen=True, kw_only=True, tag_field="type", tag="result"):
    """The last JSON line of ``logos goal``, ``logos plan`` and ``logos demo``."""

    command: Literal["goal", "plan", "demo"]
    ok: bool
    """The command succeeded (its exit status is 0)."""
    outcome: Outcome
    goal_id: str = ""
    goal: Goal | None = None
    """The goal's facts (that must hold, and must not)."""
    facts: tuple[Fact, ...] = ()
    """The state observed at the end (the goal's last ``state``, ``achieved`` or ``mismatch`` event)."""
    plan_id: str = ""
    plan: StoredPlan | None = None
    """The last plan tried, read back from the HCG: its steps with their status, and their order."""
    failure: str = ""
    """Why the goal failed, in English."""
    parse: hermes.ParseReply | None = None
    """hermes's reading of the request, when it came in words."""
    recording: str = ""
    """The goal's Rerun recording (``rerun FILE.rrd`` opens it)."""
    scenario: str = ""
    """``logos demo``: the scenario run."""
    error: CommandError | None = None
    """``outcome == "error"``: what stopped the command."""
