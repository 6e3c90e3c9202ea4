"""Plans, their causal structure, planner results, and an independent plan checker.

A ``Plan`` is a sequence of ground ``PlanStep`` s together with

* its **causal links** ``producer --fact--> consumer``: for every precondition of every step (and
  every goal fact) the step that last made it true before it was needed (or ``INIT``). Links on a
  fact that must be *false* (negative preconditions, negated goals) have ``negated=True``; their
  producer is the step that last deleted it (or ``INIT`` when it was false initially).
* its **necessary orderings**: a causal link orders its producer before its consumer; a step that
  falsifies a link's fact (a *threat*) is ordered before the producer when it comes earlier in the
  sequence and after the consumer otherwise. Every linearisation of this partial order is a valid
  plan. ``orderings`` holds each forced pair with all its reasons; ``precedes`` is the transitive
  reduction (the minimal edge set with the same closure); ``ordering_closure()`` the closure.

Step indices are 0-based positions in ``steps``; ``INIT`` (-1) and ``GOAL`` (-2) stand for the
initial state and the goal.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Literal

import msgspec

from logos_shared.domain import DomainModel, Goal
from logos_shared.facts import Fact

from logos_shared.plans import (  # noqa: F401  (re-exported: the planning API names them)
    GOAL,
    INIT,
    CausalLink,
    Ordering,
    OrderingReason,
    Plan,
    PlanStep,
)
from logos_shared.plans import reachability as _reachability

class SearchStats(msgspec.Struct, frozen=True):
    """Figures from one planner call."""

    expanded: int = 0
    generated: int = 0
    ground_actions: int = 0
    ground_facts: int = 0
    initial_h: float | None = None
    raw_plan_length: int = 0
    grounding_s: float = 0.0
    search_s: float = 0.0
    total_s: float = 0.0


class PlanFound(msgspec.Struct, frozen=True):
    plan: Plan
    stats: SearchStats

    solved = True


class Unsolvable(msgspec.Struct, frozen=True):
    """No plan exists; ``reason`` says why (unreachable goal facts, or an exhausted search)."""

    reason: str
    unreachable: tuple[Fact, ...] = ()
    stats: SearchStats | None = None

    solved = False


class LimitReached(msgspec.Struct, frozen=True):
    """The search stopped at its time, node or memory budget before finding a plan."""

    which: Literal["time", "nodes", "memory"]
    stats: SearchStats

    solved = False


PlanResult = PlanFound | Unsolvable | LimitReached


# --------------------------------------------------------------------------------------------
# Causal structure
# --------------------------------------------------------------------------------------------


def causal_links(steps: Sequence[PlanStep], init: Iterable[Fact], goal: Goal) -> list[CausalLink]:
    """Links from the last producer of each precondition/goal fact, each with the condition under
    which its producer made the fact hold (the producer's ``because``); raises ValueError if the
    sequence is not executable."""
    state = set(init)
    last_true: dict[Fact, int] = {f: INIT for f in state}
    last_false: dict[Fact, int] = {}
    why = [{(b.fact, b.negated): b for b in st.because} for st in steps]
    links: list[CausalLink] = []

    def link(producer: int, f: Fact, consumer: int, negated: bool = False) -> CausalLink:
        because = why[producer].get((f, negated)) if producer >= 0 else None
        if because is None:
            return CausalLink(producer, f, consumer, negated)
        return CausalLink(producer, f, consumer, negated, because.requires, because.requires_not)

    for j, st in enumerate(steps):
        for f in dict.fromkeys(st.requires):
            if f not in state:
                raise ValueError(f"step {j} {st.signature}: precondition {f} does not hold")
            links.append(link(last_true[f], f, j))
        for f in dict.fromkeys(st.requires_not):
            if f in state:
                raise ValueError(f"step {j} {st.signature}: {f} holds but must not")
            links.append(link(last_false.get(f, INIT), f, j, True))
        causes = set(st.causes)
        for f in st.deletes:
            if f not in causes:
                state.discard(f)
                last_false[f] = j
        for f in st.causes:
            state.add(f)
            last_true[f] = j
    for f in dict.fromkeys(goal.facts):
        if f not in state:
            raise ValueError(f"goal fact {f} does not hold at the end")
        links.append(link(last_true[f], f, GOAL))
    for f in dict.fromkeys(goal.facts_not):
        if f in state:
            raise ValueError(f"goal fact not {f} does not hold at the end")
        links.append(link(last_false.get(f, INIT), f, GOAL, True))
    return links


def necessary_orderings(steps: Sequence[PlanStep], links: Sequence[CausalLink]) -> list[Ordering]:
    """Orderings forced by the causal links and by threats to them (see module docs)."""
    n = len(steps)
    deleters: dict[Fact, list[int]] = {}
    adders: dict[Fact, list[int]] = {}
    for k, st in enumerate(steps):
        causes = set(st.causes)
        for f in dict.fromkeys(st.deletes):
            if f not in causes:
                deleters.setdefault(f, []).append(k)
        for f in dict.fromkeys(st.causes):
            adders.setdefault(f, []).append(k)

    def pos(i: int) -> int:
        return -1 if i == INIT else n if i == GOAL else i

    reasons: dict[tuple[int, int], list[OrderingReason]] = {}
    for link in links:
        p, c = link.producer, link.consumer
        if p != INIT and c != GOAL:
            reasons.setdefault((p, c), []).append(OrderingReason("causal_link", link))
        threats = adders.get(link.fact, ()) if link.negated else deleters.get(link.fact, ())
        pp, pc = pos(p), pos(c)
        for k in threats:
            if k == p or k == c:
                continue
            if k < pp:
                reasons.setdefault((k, p), []).append(OrderingReason("threat", link, k))
            elif k > pc:
                reasons.setdefault((c, k), []).append(OrderingReason("threat", link, k))
            else:  # cannot happen for links computed from an executable sequence
                raise ValueError(f"step {k} falsifies {link.literal} between the ends of link {link}")
    return [
        Ordering(a, b, tuple(sorted(r, key=lambda x: x.kind != "causal_link")))
        for (a, b), r in sorted(reasons.items())
    ]


def transitive_reduction(n: int, orderings: Sequence[Ordering]) -> list[Ordering]:
    """The orderings not implied by a path through other orderings."""
    reach = _reachability(n, [(o.before, o.after) for o in orderings])
    succ: dict[int, list[int]] = {}
    for o in orderings:
        succ.setdefault(o.before, []).append(o.after)
    implied: dict[int, int] = {}
    for a, bs in succ.items():
        bits = 0
        for b in bs:
            bits |= reach[b]
        implied[a] = bits
    return [o for o in orderings if not (implied[o.before] >> o.after) & 1]


def build_plan(steps: Sequence[PlanStep], init: Iterable[Fact], goal: Goal) -> Plan:
    """Attach causal links, necessary orderings and their transitive reduction to a sequence."""
    steps = tuple(steps)
    links = causal_links(steps, init, goal)
    orderings = necessary_orderings(steps, links)
    precedes = transitive_reduction(len(steps), orderings)
    return Plan(
        steps=steps,
        causal_links=tuple(links),
        orderings=tuple(orderings),
        precedes=tuple(precedes),
        cost=float(sum(s.cost for s in steps)),
    )


# --------------------------------------------------------------------------------------------
# Independent checker
# --------------------------------------------------------------------------------------------


class ValidationReport(msgspec.Struct, frozen=True):
    """Outcome of simulating a plan: ``valid``, the failing step (or None) and a message."""

    valid: bool
    message: str = ""
    failed_step: int | None = None
    final_state: tuple[Fact, ...] = ()

    def __bool__(self) -> bool:
        return self.valid


def validate(steps: object, model: DomainModel, goal: Goal | None = None) -> ValidationReport:
    """Simulate ``steps`` (a Plan, PlanSteps, ``(schema, args)`` pairs or signatures) from the
    model's state using the model's schemas directly; check every binding, precondition (negative
    ones included) and, if given, the goal."""
    from logos_sophia.planning.grounding import ModelIndex, parse_signature

    idx = ModelIndex(model)
    seq = steps.steps if isinstance(steps, Plan) else steps
    state = set(model.facts)
    for i, st in enumerate(seq):
        name, args = parse_signature(st)
        schema = idx.schemas.get(name)
        if schema is None:
            return ValidationReport(False, f"step {i}: unknown schema {name!r}", i)
        if len(args) != len(schema.parameters):
            return ValidationReport(
                False, f"step {i}: {name} takes {len(schema.parameters)} arguments, got {len(args)}", i
            )
        binding: dict[str, str] = {}
        for par, a in zip(schema.parameters, args):
            typ = idx.entity_type.get(a)
            if typ is None:
                return ValidationReport(False, f"step {i}: unknown entity {a!r}", i)
            if not idx.is_subtype(typ, par.type):
                return ValidationReport(False, f"step {i}: {a} is a {typ}, not a {par.type} ({par.name})", i)
            binding[par.name] = a

        def val(x: str) -> str:
            return binding.get(x, x)

        for x, y in schema.distinct:
            if val(x) == val(y):
                return ValidationReport(False, f"step {i}: {x} and {y} must differ", i)
        for x, y in schema.equal:
            if val(x) != val(y):
                return ValidationReport(False, f"step {i}: {x} and {y} must be equal", i)
        for f in schema.requires:
            g = f.substitute(binding)
            if g not in state:
                return ValidationReport(False, f"step {i} {name}{args}: precondition {g} does not hold", i)
        for f in schema.requires_not:
            g = f.substitute(binding)
            if g in state:
                return ValidationReport(False, f"step {i} {name}{args}: {g} holds but must not", i)
        for f in schema.deletes:
            state.discard(f.substitute(binding))
        for f in schema.causes:
            state.add(f.substitute(binding))
    final = tuple(sorted(state))
    if goal is not None:
        for f in goal.facts:
            if f not in state:
                return ValidationReport(False, f"goal fact {f} does not hold at the end", None, final)
        for f in goal.facts_not:
            if f in state:
                return ValidationReport(False, f"goal fact not {f} does not hold at the end", None, final)
    return ValidationReport(True, "plan valid", None, final)
