"""Apollo's use of hermes: requests become goals (asking when unsure), answers become sentences."""

from __future__ import annotations

import sys
from dataclasses import dataclass

from rich.markup import escape

from logos_apollo.output import Output
from logos_shared.bus import Bus
from logos_shared.domain import Goal
from logos_shared.messages import hermes
from logos_shared.plans import Explanation, Plan

PARSE_TIMEOUT_S = 30.0
"""The first parse after the HCG changed reads hermes's world again from hcg-store."""


@dataclass(frozen=True)
class Understood:
    """hermes's reading of a request, and the goal to pursue (None: hermes asked or declined, or the
    user did not confirm)."""

    reply: hermes.ParseReply
    goal: Goal | None

    @property
    def outcome(self) -> str:
        """``parsed``, ``unconfirmed`` or the tag of hermes's other answers (``clarification``, …)."""
        if isinstance(self.reply, hermes.ParsedGoal):
            return "parsed" if self.goal is not None else "unconfirmed"
        return type(self.reply).__struct_config__.tag


def understand(bus: Bus, text: str, out: Output, assume_yes: bool = False) -> Understood:
    """The goal a request asks for; without one (hermes asks, declines or finds nothing) the reason is
    printed. Below hermes's confidence threshold the user confirms, unless `assume_yes`."""
    reply = bus.call(hermes.PARSE, hermes.Parse(utterance=text), timeout=PARSE_TIMEOUT_S)
    out.event(reply)
    if isinstance(reply, hermes.ParsedGoal):
        grounded = ", ".join(f"'{e.words}' → {e.node}" for e in reply.evidence if not e.node.startswith("template:"))
        out.say(f"{'goal':>10}  [bold]{escape(reply.text)}[/] (confidence {reply.confidence:.2f}; {escape(grounded)})")
        for note in reply.notes:
            out.say(f"{'':>10}  note: {escape(note)}")
        if reply.needs_confirmation and not assume_yes:
            if out.json_mode or not sys.stdin.isatty():
                out.note(f"not sure the request means {reply.text}; confirm with --yes or rephrase it")
                return Understood(reply, None)
            answer = input(f"Did you mean {reply.text}? [y/N] ").strip().lower()
            if answer not in ("y", "yes"):
                out.say("cancelled")
                return Understood(reply, None)
        return Understood(reply, reply.goal)
    if isinstance(reply, hermes.Clarification):
        out.aside(f"{'question':>10}  {escape(reply.question)}")
        for number, candidate in enumerate(reply.candidates, 1):
            out.aside(f"{'':>10}  {number}. {escape(candidate)}")
    elif isinstance(reply, hermes.NotFoundInWorld):
        out.aside(f"{'not found':>10}  {escape(reply.message)}")
    else:
        out.aside(f"{'declined':>10}  {escape(reply.message)} ({reply.reason.replace('_', ' ')})")
    return Understood(reply, None)


def render(bus: Bus, plan: Plan, answer: Explanation) -> list[str]:
    """Sentences for an explanation: from hermes when it runs, else the structured answer's own text."""
    if bus.alive("hermes"):
        return list(bus.call(hermes.EXPLAIN, hermes.Explain(plan=plan, answer=answer)).sentences)
    return str(answer).splitlines()
