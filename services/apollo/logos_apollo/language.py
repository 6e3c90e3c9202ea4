"""Apollo's use of hermes: requests become goals (asking when unsure), answers become sentences."""

from __future__ import annotations

import sys

from logos_apollo.output import Output
from logos_shared.bus import Bus
from logos_shared.domain import Goal
from logos_shared.messages import hermes
from logos_shared.plans import Explanation, Plan

PARSE_TIMEOUT_S = 30.0
"""The first parse after the HCG changed reads hermes's world again from hcg-store."""


def understand(bus: Bus, text: str, out: Output, assume_yes: bool = False) -> Goal | None:
    """The goal a request asks for; None (with the reason printed) when hermes asks, declines or
    finds nothing. Below hermes's confidence threshold the user confirms, unless `assume_yes`."""
    reply = bus.call(hermes.PARSE, hermes.Parse(utterance=text), timeout=PARSE_TIMEOUT_S)
    out.data(reply)
    if isinstance(reply, hermes.ParsedGoal):
        grounded = ", ".join(f"'{e.words}' → {e.node}" for e in reply.evidence if not e.node.startswith("template:"))
        out.say(f"goal: [bold]{reply.text}[/] (confidence {reply.confidence:.2f}; {grounded})")
        for note in reply.notes:
            out.say(f"  note: {note}")
        if reply.needs_confirmation and not assume_yes:
            if not sys.stdin.isatty():
                out.error(f"not sure the request means {reply.text}; confirm with --yes or rephrase it")
                return None
            answer = input(f"Did you mean {reply.text}? [y/N] ").strip().lower()
            if answer not in ("y", "yes"):
                out.say("cancelled")
                return None
        return reply.goal
    if isinstance(reply, hermes.Clarification):
        out.error(f"{reply.question} (candidates: {', '.join(reply.candidates)})")
    elif isinstance(reply, hermes.NotFoundInWorld):
        out.error(reply.message)
    else:
        out.error(f"declined ({reply.reason}): {reply.message}")
    return None


def render(bus: Bus, plan: Plan, answer: Explanation) -> list[str]:
    """Sentences for an explanation: from hermes when it runs, else the structured answer's own text."""
    if bus.alive("hermes"):
        return list(bus.call(hermes.EXPLAIN, hermes.Explain(plan=plan, answer=answer)).sentences)
    return str(answer).splitlines()
