"""Checking parse results against expected outcomes (the request sets of the tests and benchmark).

Each request belongs to one split: ``tuning`` (the parser is developed against it) or ``held_back``
(written apart and never tuned on; its score says how the parser does on phrasings it has not seen).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from logos_shared.facts import Fact
from logos_shared.messages.hermes import Clarification, Declined, NotFoundInWorld, ParsedGoal

OUTCOMES = {"goal": ParsedGoal, "clarification": Clarification, "not_found": NotFoundInWorld, "declined": Declined}
SPLITS = ("tuning", "held_back")


def load_requests(path: str | Path, split: str | None = None, domain: str = "pick_and_place") -> list[dict[str, Any]]:
    """The ``[[request]]`` entries of a TOML file for one domain (of one split, or all); each needs
    ``text`` and an expected outcome, and says its ``domain`` when it is not pick-and-place."""
    entries = tomllib.loads(Path(path).read_text())["request"]
    for e in entries:
        outcome = e.setdefault("outcome", "goal")
        if outcome not in OUTCOMES:
            raise ValueError(f"{e['text']!r}: unknown outcome {outcome!r}")
        if outcome == "goal" and not (e.get("goal") or e.get("goal_not")):
            raise ValueError(f"{e['text']!r}: a goal outcome needs the goal facts")
        if e.setdefault("split", "tuning") not in SPLITS:
            raise ValueError(f"{e['text']!r}: unknown split {e['split']!r}")
        e.setdefault("domain", "pick_and_place")
    return [e for e in entries if (split is None or e["split"] == split) and e["domain"] == domain]


def score(entries: list[dict[str, Any]], parse) -> tuple[int, dict[str, str]]:
    """How many entries ``parse`` gets right, and what is wrong with each other one (by text)."""
    failures = {e["text"]: p for e in entries if (p := check(e, parse(e["text"])))}
    return len(entries) - len(failures), failures


def check(entry: dict[str, Any], result: object) -> str | None:
    """None when the result is what the entry expects, else what is wrong."""
    want = OUTCOMES[entry["outcome"]]
    if not isinstance(result, want):
        return f"expected {entry['outcome']}, got {describe(result)}"
    if isinstance(result, ParsedGoal):
        facts = {Fact.parse(f) for f in entry.get("goal", ())}
        facts_not = {Fact.parse(f) for f in entry.get("goal_not", ())}
        if set(result.goal.facts) != facts or set(result.goal.facts_not) != facts_not:
            want = sorted(map(str, facts)) + sorted(f"not {f}" for f in facts_not)
            return f"expected goal {want}, got {result.text}"
        if result.needs_confirmation != entry.get("confirm", False):
            return f"needs_confirmation is {result.needs_confirmation} (confidence {result.confidence})"
    if isinstance(result, Clarification) and "candidates" in entry:
        if set(result.candidates) != set(entry["candidates"]):
            return f"expected candidates {sorted(entry['candidates'])}, got {sorted(result.candidates)}"
    if isinstance(result, Declined) and "reason" in entry and result.reason != entry["reason"]:
        return f"expected declined/{entry['reason']}, got declined/{result.reason}: {result.message}"
    if isinstance(result, NotFoundInWorld) and "closest" in entry:
        closest = {c for m in result.missing for c in m.closest}
        if closest != set(entry["closest"]):
            return f"expected the nearest {sorted(entry['closest'])}, got {sorted(closest)}"
    if "corrected" in entry:
        made = {f"{c.typed}->{c.read}" for c in getattr(result, "corrections", ())}
        if made != set(entry["corrected"]):
            return f"expected corrections {sorted(entry['corrected'])}, got {sorted(made)}"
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
