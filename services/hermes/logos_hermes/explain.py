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
    AlternativeComparison,
    CausalLink,
    Citation,
    Explanation,
    NoPlanExplanation,
    NotOrdered,
    Ordering,
    OrderingExplanation,
    OrderingReason,
    Plan,
    PlanExists,
    Replacement,
    ReplanExplanation,
    StepJustification,
    StepNotNeeded,
    WhatIf,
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


def _cost(value: float | None) -> str:
    return "?" if value is None else f"{value:g}"


def _and(parts: list[str]) -> str:
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]


def _steps(steps: tuple[str, ...]) -> str:
    return f"{len(steps)} step{'s' if len(steps) != 1 else ''} ({'; '.join(steps)})" if steps else "no step"


def _citations(cites: tuple[Citation, ...]) -> list[str]:
    if not cites:
        return []
    return [_sentence("It rests on the HCG nodes " + "; ".join(f"{c.node} [{c.uuid}]" for c in cites))]


def _alternative(r: Renderer, a: AlternativeComparison) -> list[str]:
    if a.verdict == "infeasible":
        out = [_sentence(f"{a.alternative} cannot take the place of {a.chosen}: {a.reason}")]
    elif a.verdict == "as_good":
        out = [_sentence(f"{a.alternative} would do as well as {a.chosen}: the plan costs {_cost(a.cost)} either way")]
    else:
        than = "more" if a.verdict == "costlier" else "less"
        out = [_sentence(f"{a.chosen} rather than {a.alternative}: with {a.alternative} in its place the plan "
                         f"takes {_steps(a.alternative_steps)} and costs {_cost(a.alternative_cost)}, {than} than "
                         f"{_cost(a.cost)}")]
    for link in a.lost_links:
        out.append(_sentence(f"{a.chosen} {r.achieves(link.fact, link.negated)}, which "
                             f"{'the goal requires' if link.consumer == GOAL else r.step(link.consumer) + ' needs'}; "
                             f"{a.alternative} does not"))
    if a.not_ready:
        out.append(_sentence(f"At that point {a.alternative} cannot start: it needs that "
                             f"{_and([r.state(f) for f in a.not_ready])}"))
    if a.failure:
        out.append(_sentence(f"Its rehearsal in the physics failed before: {a.failure}"))
    return out


def _no_plan(r: Renderer, n: NoPlanExplanation) -> list[str]:
    together = " together" if len(n.core) > 1 else ""
    out = [_sentence(f"No plan reaches a state where {_and([r.state(f) for f in n.core])}{together}: {n.reason}")]
    out += [_sentence(f"No action of the domain makes it true that {r.state(f)}") for f in n.uncaused]
    if n.relaxation:
        out.append(_sentence(f"Giving up that {_and([r.state(f) for f in n.relaxation])}, a plan of "
                             f"{_steps(n.relaxed_steps)} exists (cost {_cost(n.relaxed_cost)})"))
    elif len(n.goal_facts) > 1:
        out.append(_sentence("Giving up one, two or three of the goal's facts does not make a plan possible"))
    return out


def _replacement(r: Renderer, x: Replacement) -> list[str]:
    def name(i: int) -> str:
        return "the start" if i == INIT else "the goal" if i == GOAL else x.steps[i] if 0 <= i < len(x.steps) else f"step {i}"

    head = f"Plan {x.plan_id[:8]} gave way to plan {x.replaced_by[:8]}"
    if x.kind == "rehearsal":
        return [_sentence(f"{head} because the rehearsal of {x.signature} failed in the physics: {x.failure.explain() if x.failure else 'no account'}; "
                          "the next plan does without that step")]
    after = f"after {name(x.step)}" if x.step is not None else "before its first step"
    out = [_sentence(f"{head} because {after} the world showed that {r.not_state(f)}") for f in x.contradicted]
    if not out:
        out = [_sentence(f"{head} because {after} the observed state differed from what the plan caused")]
    for link in x.links:
        made = "held at the start" if link.producer == INIT else f"{name(link.producer)} had made it true"
        out.append(_sentence(f"That contradicts the causal link on {link.literal}: {made}, and "
                             f"{name(link.consumer)} {'requires' if link.consumer == GOAL else 'needs'} it"))
    if x.unexpected:
        out.append(_sentence(f"Unexpectedly, {_and([r.state(f) for f in x.unexpected])}"))
    return out


def _what_if(r: Renderer, w: WhatIf) -> list[str]:
    change = _and([r.state(f) for f in w.added] + [r.not_state(f) for f in w.removed])
    then = (f"the plan would take {_steps(w.steps)} and cost {_cost(w.cost)}" if w.feasible
            else f"there would be no plan: {w.reason}")
    now = (f"from the current state it takes {len(w.current_steps)} steps and costs {_cost(w.current_cost)}"
           if w.current_feasible else "from the current state there is no plan")
    return [_sentence(f"If {change}, {then}"), _sentence(f"{now[:1].upper()}{now[1:]}; nothing was executed or "
                                                         "written")]


def explain_answer(plan: Plan | None, answer: Explanation, namer: Namer = default_namer,
                   said: Said | None = None) -> list[str]:
    """Sentences for one of sophia's answers (one per causal link of a justification); answers that
    rest on HCG nodes end with the nodes' uuids."""
    r = Renderer(plan if plan is not None else Plan(steps=()), namer, said)
    if isinstance(answer, AlternativeComparison):
        return _alternative(r, answer) + _citations(answer.cites)
    if isinstance(answer, NoPlanExplanation):
        return _no_plan(r, answer) + _citations(answer.cites)
    if isinstance(answer, PlanExists):
        return [_sentence(f"There is a plan: {_steps(answer.steps)}, cost {_cost(answer.cost)}")] + _citations(answer.cites)
    if isinstance(answer, ReplanExplanation):
        if not answer.replacements:
            return [_sentence("The goal was not replanned: its first plan was kept")] + _citations(answer.cites)
        return [s for x in answer.replacements for s in _replacement(r, x)] + _citations(answer.cites)
    if isinstance(answer, WhatIf):
        return _what_if(r, answer) + _citations(answer.cites)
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


def explain(plan: Plan | None, answer: Explanation | None = None, namer: Namer = default_namer,
            said: Said | None = None) -> list[str]:
    """The plan's causal links in English, or one answer about it; ``said``: the predicates' phrasings
    (default: every domain's words)."""
    if answer is None:
        return explain_plan(plan if plan is not None else Plan(steps=()), namer, said)
    return explain_answer(plan, answer, namer, said)
