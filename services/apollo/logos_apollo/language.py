"""Apollo's use of hermes: requests become goals (asking when unsure), answers become sentences."""

from __future__ import annotations

import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from rich.markup import escape

from logos_apollo.output import Output
from logos_shared.bus import Bus
from logos_shared.domain import Goal
from logos_shared.errors import BadRequest
from logos_shared.facts import Fact
from logos_shared.messages import hermes
from logos_shared.plans import Explanation, Plan

STEP_SIGNATURE = re.compile(r"\s*[A-Za-z_][\w-]*\s*\([^()]*\)\s*")
"""``Schema(arg, …)``: an alternative step named by its signature rather than in words."""
PARSE_TIMEOUT_S = 30.0
"""The first parse after the HCG changed reads hermes's world again from hcg-store."""


@dataclass(frozen=True)
class Understood:
    """hermes's last answer to a request, and the goal to pursue (None: hermes asked a question nobody
    answered or declined, or the user did not confirm)."""

    reply: hermes.ParseReply
    goal: Goal | None

    @property
    def outcome(self) -> str:
        """``parsed``, ``unconfirmed`` or the tag of hermes's other answers (``clarification``, …)."""
        if isinstance(self.reply, hermes.ParsedGoal):
            return "parsed" if self.goal is not None else "unconfirmed"
        return type(self.reply).__struct_config__.tag


def understand(bus: Bus, text: str, out: Output, assume_yes: bool = False,
               choose: Sequence[str] = ()) -> Understood:
    """The goal a request asks for; without one (hermes declines or finds nothing, or asks a question
    nobody answers) the reason is printed. Each clarifying question takes the next of ``choose``
    (entity names), else, on a terminal without ``--json``, the user's pick from numbered choices; the
    answers go back to hermes as its typed follow-up (``ANSWER``). Below hermes's confidence threshold
    the user confirms, unless `assume_yes`. With ``--json`` hermes's last answer is a JSON line."""
    reply = bus.call(hermes.PARSE, hermes.Parse(utterance=text), timeout=PARSE_TIMEOUT_S)
    pending = list(choose)
    choices: list[hermes.Choice] = []
    while isinstance(reply, hermes.Clarification):
        entity = pending.pop(0) if pending else _pick(reply, out)
        if entity is None:
            break
        choices.append(hermes.Choice(words=reply.words, entity=entity))
        reply = bus.call(hermes.ANSWER, hermes.Answer(utterance=text, choices=tuple(choices)),
                         timeout=PARSE_TIMEOUT_S)
    out.event(reply)
    for c in getattr(reply, "corrections", ()):
        out.say(f"{'':>10}  read '{escape(c.typed)}' as '{escape(c.read)}'")
    if pending:
        out.aside(f"{'question':>10}  --choose {escape(' '.join(pending))}: the request asks no more questions")
        return Understood(reply, None)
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
        out.aside(f"{'':>10}  answer with --choose NAME, one of: {escape(', '.join(reply.candidates))}")
    elif isinstance(reply, hermes.NotFoundInWorld):
        out.aside(f"{'not found':>10}  {escape(reply.message)}")
    else:
        out.aside(f"{'declined':>10}  {escape(reply.message)} ({reply.reason.replace('_', ' ')})")
    return Understood(reply, None)


def _pick(question: hermes.Clarification, out: Output) -> str | None:
    """The user's choice among a question's candidates, from numbered choices on a terminal; None
    without a terminal (or with ``--json``), or when the user gives no answer."""
    if out.json_mode or not sys.stdin.isatty() or not question.candidates:
        return None
    out.say(question.question)
    for k, name in enumerate(question.candidates, 1):
        out.say(f"  {k}. {name.replace('_', ' ')}  ({name})")
    while True:
        try:
            answer = input(f"choose 1-{len(question.candidates)} (empty to cancel): ").strip()
        except EOFError:
            return None
        if not answer:
            return None
        if answer.isdigit() and 1 <= int(answer) <= len(question.candidates):
            return question.candidates[int(answer) - 1]
        if answer in question.candidates:
            return answer
        out.say(f"  {answer!r} is not one of the choices")


def _grounded(bus: Bus, text: str, what: str) -> Goal:
    """The facts hermes reads in a sentence; BadRequest with hermes's reason when it reads none."""
    reply = bus.call(hermes.PARSE, hermes.Parse(utterance=text), timeout=PARSE_TIMEOUT_S)
    if not isinstance(reply, hermes.ParsedGoal):
        why = reply.question if isinstance(reply, hermes.Clarification) else reply.message
        raise BadRequest(f"{what} {text!r} names no facts hermes can ground: {why}", field=what)
    return reply.goal


def alternative_step(bus: Bus, text: str) -> tuple[str, tuple[Fact, ...]]:
    """``--instead``: a step signature as given, or the facts a sentence's step should make true."""
    if STEP_SIGNATURE.fullmatch(text):
        return text.strip(), ()
    return "", _grounded(bus, text, "the alternative step").facts


def supposed_change(bus: Bus, text: str) -> tuple[tuple[Fact, ...], tuple[Fact, ...]]:
    """A what-if change, (facts made true, facts made false): formal facts, else a sentence through hermes."""
    from logos_apollo.client import parse_goal

    try:
        goal = parse_goal(text)
    except ValueError:
        goal = _grounded(bus, text, "the change")
    return goal.facts, goal.facts_not


def render(bus: Bus, plan: Plan | None, answer: Explanation) -> list[str]:
    """Sentences for an explanation: from hermes when it runs, else the structured answer's own text."""
    if bus.alive("hermes"):
        return list(bus.call(hermes.EXPLAIN, hermes.Explain(plan=plan, answer=answer)).sentences)
    return str(answer).splitlines()
