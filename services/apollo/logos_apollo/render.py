"""Progress and results as people read them: a stage column, the text beside it, details indented below.

Everything is decided on the events' typed fields; sophia's message text is shown, never parsed.
"""

from __future__ import annotations

from collections.abc import Iterable

from rich.markup import escape

from logos_shared.facts import Fact
from logos_shared.messages import sophia

STAGE_WIDTH = 10
INDENT = " " * (STAGE_WIDTH + 4)
"""Where the lines under a stage start: two columns in from its text."""
WIDTH = 110

STAGE_STYLE = {"failed": "bold red", "mismatch": "yellow", "achieved": "bold green", "imagined": "cyan",
               "rehearsed": "cyan", "recorded": "dim"}

SHORT_ID = 8
"""Characters of a plan id shown in tables and progress (any unique prefix is accepted back)."""


def short_id(plan_id: str) -> str:
    return plan_id[:SHORT_ID]


def seconds(value: float) -> str:
    """A duration rounded for reading: 0.042 s, 1.3 s, 27 s."""
    if value < 0.1:
        return f"{value:.3f} s"
    if value < 10:
        return f"{value:.1f} s"
    return f"{value:.0f} s"


def _facts(label: str, facts: Iterable[Fact]) -> list[str]:
    """``label`` and the facts, as lines that fit below a stage; a fact is never split across lines
    (sophia's sentences are left whole)."""
    width = WIDTH - len(INDENT)
    lines, line = [], label
    for fact in facts:
        item = str(fact) + ","
        if line and len(line) + 1 + len(item) > width and line != label:
            lines.append(line)
            line = item
        else:
            line = f"{line} {item}" if line else item
    lines.append(line.rstrip(",") if line != label else f"{label} nothing".strip())
    return lines


def _step(event: sophia.Progress) -> str:
    return f"step {event.step} {event.schema}({', '.join(event.args)})"


def stage_text(event: sophia.Progress) -> tuple[str, list[str]]:
    """The text beside the stage word and the detail lines below it."""
    match event.stage:
        case "queued":
            ahead = event.queue_position or 0
            return f"waiting for the world: {ahead} goal{'s' if ahead != 1 else ''} ahead", []
        case "state":
            return "current state in the HCG:", _facts("", event.facts)
        case "chain":
            head, *rest = event.message.splitlines() or [""]
            return head, rest
        case "planned":
            return (f"plan {short_id(event.plan_id)} in {seconds(event.duration_s)}:",
                    event.message.splitlines())
        case "imagined":
            measured = [event.measured.explain()] if event.measured is not None else []
            return f"{_step(event)} fails in rehearsal", [event.failure or event.message] + measured
        case "rehearsed" | "validated":
            return f"{event.message}; {seconds(event.duration_s)}", []
        case "executing":
            return _step(event), []
        case "executed":
            done = (f"{_step(event)} done in {seconds(event.duration_s)}" if not event.failure
                    else f"{_step(event)} failed")
            details = [f"why: {event.failure}"] if event.failure else []
            return done, details + _facts("observed:", event.facts)
        case "mismatch":
            return "the observed state differs from what the plan caused", event.message.splitlines()
        case "achieved":
            return "the physics shows the goal", _facts("observed:", event.facts)
        case "failed":
            head, *rest = event.message.splitlines() or [""]
            return head, rest + [f"ruled out: {r}" for r in event.ruled_out]
        case "recorded":
            return event.recording or "no recording was made", []
        case _:
            head, *rest = event.message.splitlines() or [""]
            return head, rest


def progress_lines(event: sophia.Progress) -> list[str]:
    """One event as rich-markup lines: the stage right-aligned in its column, details indented."""
    head, details = stage_text(event)
    colour = STAGE_STYLE.get(event.stage, "white")
    lines = [f"[{colour}]{event.stage:>{STAGE_WIDTH}}[/]  {escape(head)}"]
    lines.extend(INDENT + escape(line) for line in details)
    return lines
