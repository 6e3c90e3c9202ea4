"""Plans and sophia's explanations in English: one sentence per causal link, naming the entities.

``Grasp(gripper, red_block, table) makes the gripper hold the red block, which
Release(gripper, red_block, target_bin) needs.`` Facts read through the domain's predicate phrasings
(its ``words.toml``); a predicate without one reads as ``pred(a, b) holds``.
"""

from __future__ import annotations

from collections.abc import Callable

from logos_shared.domains import PredicateWords, domain_words
from logos_shared.facts import Fact
from logos_shared.plans import (
    GOAL,
    INIT,
    CausalLink,
    Explanation,
    NotOrdered,
    Ordering,
    OrderingExplanation,
    OrderingReason,
    Plan,
    StepJustification,
    StepNotNeeded,
)

Namer = Callable[[str], str]


def default_namer(name: str) -> str:
    """``red_block`` -> ``the red block``; ``home`` -> ``the home pose``."""
    words = name.replace("_", " ")
    return "the home pose" if name == "home" else f"the {words}"


class Renderer:
    """Renders facts, steps and links of one plan; ``namer`` names entities (a `World` knows types)."""

    def __init__(self, plan: Plan, namer: Namer = default_namer,
                 said: dict[str, PredicateWords] | None = None) -> None:
        self.plan = plan
        self.namer = namer
        self.said = said if said is not None else domain_words().predicates

    def step(self, i: int) -> str:
        if i == INIT:
            return "the initial state"
        if i == GOAL:
            return "the goal"
        if 0 <= i < len(self.plan.steps):
            return self.plan.steps[i].signature
        return f"step {i}"

    def _args(self, fact: Fact) -> list[str]:
        return [self.namer(a) for a in fact.args]

    def achieves(self, fact: Fact, negated: bool = False) -> str:
        """What a step does: ``makes the gripper hold the red block``."""
        if negated:
            return f"makes it false that {self.state(fact)}"
        phrase = self.said.get(fact.predicate)
        if phrase is None or phrase.achieves.count("{") != len(fact.args):
            return f"makes {fact} true"
        return phrase.achieves.format(*self._args(fact))

    def state(self, fact: Fact) -> str:
        """The fact as a state: ``the gripper holds the red block``."""
        phrase = self.said.get(fact.predicate)
        if phrase is None or phrase.state.count("{") != len(fact.args):
            return f"{fact} holds"
        return phrase.state.format(*self._args(fact))

    def not_state(self, fact: Fact) -> str:
        """The fact as false: the domain's negated phrasing, else ``it is not the case that …``."""
        phrase = self.said.get(fact.predicate)
        if phrase is not None and phrase.negated and phrase.negated.count("{") == len(fact.args):
            return phrase.negated.format(*self._args(fact))
        return f"it is not the case that {self.state(fact)}"

    def link(self, link: CausalLink) -> str:
        """One sentence for one causal link."""
        need = "the goal requires" if link.consumer == GOAL else f"{self.step(link.consumer)} needs"
        if link.producer == INIT:
            state = self.not_state(link.fact) if link.negated else self.state(link.fact)
            return _sentence(f"initially {state}, which {need}")
        return _sentence(f"{self.step(link.producer)} {self.achieves(link.fact, link.negated)}, which {need}")

    def reason(self, before: int, after: int, reason: OrderingReason) -> str:
        if reason.kind == "causal_link":
            return self.link(reason.link)
        link, threat = reason.link, reason.threat
        state = self.state(link.fact)
        undo = f"makes it true that {state}" if link.negated else f"makes it false that {state}"
        consumer = "the goal" if link.consumer == GOAL else self.step(link.consumer)
        producer = "the initial state" if link.producer == INIT else self.step(link.producer)
        if threat == before:
            when = f"so it must come before {self.step(after)}"
        else:
            when = f"so it must come after {self.step(before)}"
        return _sentence(f"{self.step(threat)} {undo}, which {consumer} needs from {producer}, {when}")

    def ordering(self, o: Ordering) -> list[str]:
        lead = f"{self.step(o.before)} must come before {self.step(o.after)}"
        if not o.reasons:
            return [_sentence(lead)]
        out = [_sentence(f"{lead} because {self._because(o.before, o.after, o.reasons[0])}")]
        out += [self.reason(o.before, o.after, r) for r in o.reasons[1:]]
        return out

    def _because(self, before: int, after: int, r: OrderingReason) -> str:
        text = self.reason(before, after, r).rstrip(".")
        first = text.split(" ", 1)[0]
        return text if "(" in first else text[:1].lower() + text[1:]


def _sentence(text: str) -> str:
    text = text.strip()
    return (text[0].upper() + text[1:] + ("" if text.endswith(".") else ".")) if text else text


Said = dict[str, PredicateWords]


def explain_plan(plan: Plan, namer: Namer = default_namer, said: Said | None = None) -> list[str]:
    """One sentence per causal link of the plan, in plan order of the consumers."""
    r = Renderer(plan, namer, said)
    order = sorted(plan.causal_links, key=lambda l: (l.consumer if l.consumer >= 0 else len(plan.steps) + 1,
                                                      l.producer))
    return [r.link(link) for link in order]


def explain_answer(plan: Plan, answer: Explanation, namer: Namer = default_namer,
                   said: Said | None = None) -> list[str]:
    """Sentences for one of sophia's answers about the plan (one per causal link of a justification)."""
    r = Renderer(plan, namer, said)
    if isinstance(answer, StepJustification):
        return [r.link(link) for link in answer.chain]
    if isinstance(answer, StepNotNeeded):
        return [_sentence(f"{r.step(answer.step)} is not needed: nothing the goal depends on comes from it")]
    if isinstance(answer, OrderingExplanation):
        return [s for o in answer.chain for s in r.ordering(o)]
    if isinstance(answer, NotOrdered):
        return [_sentence(f"{r.step(answer.before)} need not precede {r.step(answer.after)}: no causal link or "
                          "threat forces that order")]
    raise TypeError(f"not an explanation: {type(answer).__name__}")


def explain(plan: Plan, answer: Explanation | None = None, namer: Namer = default_namer,
            said: Said | None = None) -> list[str]:
    """The plan's causal links in English, or one answer about it; ``said``: the predicates' phrasings
    (default: every domain's words)."""
    return explain_plan(plan, namer, said) if answer is None else explain_answer(plan, answer, namer, said)
