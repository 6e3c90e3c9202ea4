"""Checking parse results against expected outcomes (the request sets of the tests and benchmark)."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from logos_shared.facts import Fact
from logos_shared.messages.hermes import Clarification, Declined, NotFoundInWorld, ParsedGoal

OUTCOMES = {"goal": ParsedGoal, "clarification": Clarification, "not_found": NotFoundInWorld, "declined": Declined}


def load_requests(path: str | Path) -> list[dict[str, Any]]:
    """The ``[[request]]`` entries of a TOML file; each needs ``text`` and an expected outcome."""
    entries = tomllib.loads(Path(path).read_text())["request"]
    for e in entries:
        outcome = e.setdefault("outcome", "goal")
        if outcome not in OUTCOMES:
            raise ValueError(f"{e['text']!r}: unknown outcome {outcome!r}")
        if outcome == "goal" and not e.get("goal"):
            raise ValueError(f"{e['text']!r}: a goal outcome needs the goal facts")
    return entries


def check(entry: dict[str, Any], result: object) -> str | None:
    """None when the result is what the entry expects, else what is wrong."""
    want = OUTCOMES[entry["outcome"]]
    if not isinstance(result, want):
        return f"expected {entry['outcome']}, got {describe(result)}"
    if isinstance(result, ParsedGoal):
        facts = {Fact.parse(f) for f in entry["goal"]}
        if set(result.goal.facts) != facts or result.goal.facts_not:
            return f"expected goal {sorted(map(str, facts))}, got {result.text}"
        if result.needs_confirmation != entry.get("confirm", False):
            return f"needs_confirmation is {result.needs_confirmation} (confidence {result.confidence})"
    if isinstance(result, Clarification) and "candidates" in entry:
        if set(result.candidates) != set(entry["candidates"]):
            return f"expected candidates {sorted(entry['candidates'])}, got {sorted(result.candidates)}"
    if isinstance(result, Declined) and "reason" in entry and result.reason != entry["reason"]:
        return f"expected declined/{entry['reason']}, got declined/{result.reason}: {result.message}"
    return None


def describe(result: object) -> str:
    if isinstance(result, ParsedGoal):
        return f"goal {result.text} (confidence {result.confidence})"
    if isinstance(result, Clarification):
        return f"clarification {result.question!r}"
    if isinstance(result, NotFoundInWorld):
        return f"not_found {result.message!r}"
    if isinstance(result, Declined):
        return f"declined/{result.reason} {result.message!r}"
    return type(result).__name__
