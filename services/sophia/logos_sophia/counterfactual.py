"""Answers that plan again under a supposition: why this step rather than that one, why there is no
plan, why a goal was replanned, and what if the state were different.

Pure logic over the domain model and the planner (no transport): the node passes the model read from
the HCG and the plans stored there, and nothing here writes anywhere. Every answer cites the HCG nodes
it rests on by uuid (`Citer`: the records' own uuid rules for steps and states, the model's uuids
for entities and schemas).
"""

from __future__ import annotations

import itertools
import re
import time
from collections.abc import Iterable, Mapping, Sequence

import msgspec

from logos_shared import records
from logos_shared.domain import DomainModel, Goal
from logos_shared.facts import Fact
from logos_shared.plans import (
    INIT,
    AlternativeComparison,
    Citation,
    NoPlanExplanation,
    Plan,
    PlanExists,
    PlanStep,
    Replacement,
    ReplanExplanation,
    WhatIf,
)
from logos_shared.records import StoredPlan
from logos_sophia.planning import LimitReached, PlanFound, Unsolvable, solve, validate

TIME_LIMIT_S = 5.0
"""Per planner call of an explanation (several calls make one answer)."""
BUDGET_CALLS = 8
"""An answer about a goal takes at most this many planner calls' time limits in all."""
MAX_CORE_FACTS = 12
"""Goals with more facts are not searched for a minimal core (the whole goal is reported)."""

_SIGNATURE = re.compile(r"\s*([A-Za-z_][\w-]*)\s*\(\s*([^()]*)\)\s*")


class Citer:
    """Citations of HCG nodes: a plan's steps, State nodes of facts, entities and schemas by name."""

    def __init__(self, uuids: Mapping[str, str], schemas: Iterable[str] = (), scope: str = "") -> None:
        self.uuids = uuids
        self.schemas = frozenset(schemas)
        self.scope = scope

    def step(self, plan_id: str, plan: Plan, i: int) -> Citation:
        return Citation(records.step_uuid(plan_id, i), f"step {i} {plan.steps[i].signature} of plan {plan_id}")

    def plan(self, plan_id: str) -> Citation:
        return Citation(plan_id, f"plan {plan_id}")

    def fact(self, fact: Fact) -> Citation:
        return Citation(records.state_uuid(fact, self.scope), f"state {fact}")

    def names(self, names: Iterable[str]) -> list[Citation]:
        return [Citation(self.uuids[n], f"{'schema' if n in self.schemas else 'entity'} {n}")
                for n in dict.fromkeys(names) if n in self.uuids]

    def facts(self, facts: Iterable[Fact]) -> list[Citation]:
        facts = list(dict.fromkeys(facts))
        return [self.fact(f) for f in facts] + self.names(a for f in facts for a in f.args)


def _cites(items: Iterable[Citation]) -> tuple[Citation, ...]:
    return tuple(dict.fromkeys(items))


def _solve(model: DomainModel, facts: Iterable[Fact], goal: Goal, time_limit: float,
           exclude: Iterable[str] = ()):
    return solve(msgspec.structs.replace(model, facts=tuple(sorted(set(facts)))), goal, time_limit=time_limit,
                 exclude_actions=tuple(exclude), quality="small-optimal")


def _apply(facts: frozenset[Fact], step: PlanStep) -> frozenset[Fact]:
    return (facts - set(step.deletes)) | set(step.causes)


def _holds(goal: Goal, facts: frozenset[Fact]) -> bool:
    return set(goal.facts) <= facts and not set(goal.facts_not) & facts


def _why(result) -> str:
    if isinstance(result, Unsolvable):
        return result.reason
    if isinstance(result, LimitReached):
        return f"the search stopped at its {result.which} limit"
    return ""


def initial_state(plan: Plan, current: Iterable[Fact]) -> frozenset[Fact]:
    """The state the plan was made from: what its steps found holding (the facts they needed and did
    not make, and the facts they deleted before making them), and every current fact no step makes."""
    caused = {f for s in plan.steps for f in s.causes}
    found: set[Fact] = set()
    made: set[Fact] = set()
    for step in plan.steps:
        found |= (set(step.requires) | set(step.deletes)) - made
        made |= set(step.causes)
    return frozenset({f for f in current if f not in caused} | found)


def ground_step(model: DomainModel, signature: str) -> PlanStep:
    """The ground step ``Schema(arg, …)`` of the model; ValueError naming what does not fit."""
    m = _SIGNATURE.fullmatch(signature)
    if m is None:
        raise ValueError(f"{signature!r} is not a step signature such as Grasp(gripper, red_block, table)")
    name, args = m.group(1), tuple(a.strip() for a in m.group(2).split(",") if a.strip())
    schema = next((s for s in model.schemas if s.name == name), None)
    if schema is None:
        raise ValueError(f"no schema {name!r}: the domain has {', '.join(sorted(s.name for s in model.schemas))}")
    if len(args) != len(schema.parameters):
        raise ValueError(f"{name} takes {len(schema.parameters)} arguments "
                         f"({', '.join(p.name for p in schema.parameters)}), not {len(args)}")
    types = {e.name: e.type for e in model.entities}
    parents = {t.name: t.parent for t in model.types}

    def is_a(kind: str | None, wanted: str) -> bool:
        seen = set()
        while kind and kind not in seen:
            if kind == wanted:
                return True
            seen.add(kind)
            kind = parents.get(kind)
        return False

    for param, arg in zip(schema.parameters, args):
        if arg not in types:
            raise ValueError(f"{signature}: no entity {arg!r}")
        if not is_a(types[arg], param.type):
            raise ValueError(f"{signature}: {arg} is a {types[arg]}, and {param.name} of {name} must be a {param.type}")
    binding = {p.name: a for p, a in zip(schema.parameters, args)}
    for a, b in schema.distinct:
        if binding.get(a, a) == binding.get(b, b):
            raise ValueError(f"{signature}: {a} and {b} of {name} must differ")
    sub = lambda facts: tuple(f.substitute(binding) for f in facts)  # noqa: E731
    return PlanStep(index=0, schema=name, args=args, cost=schema.cost, requires=sub(schema.requires),
                    requires_not=sub(schema.requires_not), causes=sub(schema.causes), deletes=sub(schema.deletes))


def check_facts(model: DomainModel, facts: Iterable[Fact]) -> None:
    """ValueError naming a fact whose predicate the domain lacks, or whose arguments are no entities."""
    arity = {p.name: len(p.parameters) for p in model.predicates}
    entities = {e.name for e in model.entities}
    for f in facts:
        if f.predicate not in arity:
            raise ValueError(f"{f}: the domain has no predicate {f.predicate!r}")
        if len(f.args) != arity[f.predicate]:
            raise ValueError(f"{f}: {f.predicate} takes {arity[f.predicate]} arguments")
        unknown = [a for a in f.args if a not in entities]
        if unknown:
            raise ValueError(f"{f}: no entity {', '.join(map(repr, unknown))}")


def steps_achieving(model: DomainModel, facts: Sequence[Fact]) -> list[PlanStep]:
    """Every ground step of the model that makes all of ``facts`` true (the steps a sentence such as
    "go straight to the red block" can name), cheapest first."""
    types = {e.name: e.type for e in model.entities}
    parents = {t.name: t.parent for t in model.types}

    def fits(kind: str | None, wanted: str) -> bool:
        while kind:
            if kind == wanted:
                return True
            kind = parents.get(kind)
        return False

    found: dict[str, PlanStep] = {}
    for schema in model.schemas:
        for template in schema.causes:
            if template.predicate != facts[0].predicate or len(template.args) != len(facts[0].args):
                continue
            bound = dict(zip(template.args, facts[0].args))
            free = [p for p in schema.parameters if p.name not in bound]
            pools = [[n for n, t in types.items() if fits(t, p.type)] for p in free]
            for combo in itertools.product(*pools):
                binding = {**bound, **{p.name: a for p, a in zip(free, combo)}}
                args = [binding.get(p.name) for p in schema.parameters]
                if None in args:
                    continue
                try:
                    step = ground_step(model, f"{schema.name}({', '.join(args)})")
                except ValueError:
                    continue
                if set(facts) <= set(step.causes):
                    found[step.signature] = step
    return sorted(found.values(), key=lambda s: (s.cost, s.signature))


def state_before(plan: Plan, step: int, current: Iterable[Fact]) -> frozenset[Fact]:
    """The state the plan expects just before its step ``step``."""
    state = initial_state(plan, current)
    for s in plan.steps[:step]:
        state = _apply(state, s)
    return state


def alternative_for(model: DomainModel, plan: Plan, step: int, facts: Sequence[Fact]) -> PlanStep:
    """The step meant by "instead, make ``facts`` true" at step ``step``: of the steps that do, one
    that can start there, else the cheapest; ValueError when no step of the domain does."""
    check_facts(model, facts)
    candidates = steps_achieving(model, facts) if facts else []
    if not candidates:
        raise ValueError(f"no step of the domain makes {', '.join(map(str, facts)) or 'nothing'} true")
    before = state_before(plan, step, model.facts)
    ready = [c for c in candidates if set(c.requires) <= before and not set(c.requires_not) & before]
    return (ready or candidates)[0]


# why A rather than B --------------------------------------------------------------------------------
def compare_alternative(model: DomainModel, goal: Goal, plan: Plan, step: int, alternative: PlanStep, *,
                        plan_id: str, citer: Citer, time_limit: float = TIME_LIMIT_S) -> AlternativeComparison:
    """Plan the goal again with ``alternative`` in place of the plan's step ``step``: the steps before
    it kept, the alternative's preconditions reached and the alternative taken there, then the goal
    reached, the replaced step forbidden throughout; the plan so made is validated step by step from
    the initial state, then compared by feasibility and cost."""
    chosen = plan.steps[step]
    start = initial_state(plan, model.facts)
    before = state_before(plan, step, model.facts)
    not_ready = tuple(sorted([f for f in alternative.requires if f not in before]
                             + [f for f in alternative.requires_not if f in before]))
    lost = tuple(l for l in plan.causal_links if l.producer == step
                 and (l.fact not in alternative.causes if not l.negated else l.fact not in alternative.deletes))
    cites = [citer.step(plan_id, plan, step)] + [citer.step(plan_id, plan, l.consumer) for l in lost
                                                 if l.consumer >= 0]
    cites += citer.facts([l.fact for l in lost] + list(not_ready)) + citer.names([alternative.schema, chosen.schema])
    base = dict(step=step, chosen=chosen.signature, alternative=alternative.signature, cost=float(plan.cost),
                lost_links=lost, not_ready=not_ready)
    if alternative.signature == chosen.signature:
        return AlternativeComparison(verdict="as_good", alternative_cost=float(plan.cost),
                                     alternative_steps=tuple(plan.signatures), cites=_cites(cites), **base)
    # the steps before the chosen one stay; from there the alternative is reached and taken, and the
    # goal reached after it, never with the chosen step (it is the one replaced)
    forbidden = (chosen.signature,)
    ready = Goal(facts=alternative.requires, facts_not=alternative.requires_not)
    prefix = list(plan.steps[:step])
    if not _holds(ready, before):
        found = _solve(model, before, ready, time_limit, forbidden)
        if not isinstance(found, PlanFound):
            missing = tuple(getattr(found, "unreachable", ())) or not_ready
            return AlternativeComparison(verdict="infeasible", missing=missing, cites=_cites(cites + citer.facts(missing)),
                                         reason=f"its preconditions cannot be reached: {_why(found)}", **base)
        prefix += list(found.plan.steps)
    state = start
    for s in prefix:
        state = _apply(state, s)
    state = _apply(state, alternative)
    suffix = [] if _holds(goal, state) else None
    if suffix is None:
        found = _solve(model, state, goal, time_limit, forbidden)
        if not isinstance(found, PlanFound):
            return AlternativeComparison(
                verdict="infeasible", cites=_cites(cites),
                reason=f"after {alternative.signature} the goal cannot be reached: {_why(found)}", **base)
        suffix = list(found.plan.steps)
    steps = prefix + [alternative] + suffix
    report = validate(steps, msgspec.structs.replace(model, facts=tuple(sorted(start))), goal)
    if not report.valid:
        return AlternativeComparison(verdict="infeasible", cites=_cites(cites),
                                     reason=f"the plan with it does not validate: {report.message}", **base)
    cost = float(sum(s.cost for s in steps))
    verdict = "costlier" if cost > plan.cost + 1e-9 else "cheaper" if cost < plan.cost - 1e-9 else "as_good"
    return AlternativeComparison(verdict=verdict, alternative_cost=cost, alternative_steps=tuple(s.signature for s in steps),
                                 cites=_cites(cites), **base)


# why is there no plan -------------------------------------------------------------------------------
def explain_no_plan(model: DomainModel, goal: Goal, *, citer: Citer,
                    time_limit: float = TIME_LIMIT_S) -> NoPlanExplanation | PlanExists:
    """A minimal set of goal facts no plan reaches together (deletion filter: a fact stays in the core
    only if without it the rest has a plan), the facts no action causes, and the fewest facts to give
    up for a plan to exist."""
    facts = list(goal.facts)
    whole = _solve(model, model.facts, goal, time_limit)
    if isinstance(whole, PlanFound):
        steps = tuple(whole.plan.signatures)
        return PlanExists(goal_facts=goal.facts, steps=steps, cost=float(whole.plan.cost),
                          cites=_cites(citer.facts(goal.facts) + citer.names(s.schema for s in whole.plan.steps)))
    uncaused = tuple(getattr(whole, "unreachable", ()))

    deadline = time.monotonic() + BUDGET_CALLS * time_limit

    def solvable(part: Sequence[Fact]) -> PlanFound | None:
        result = _solve(model, model.facts, Goal(facts=tuple(part), facts_not=goal.facts_not), time_limit)
        return result if isinstance(result, PlanFound) else None

    core = list(facts)
    if len(facts) <= MAX_CORE_FACTS:
        for f in facts:
            rest = [g for g in core if g != f]
            if time.monotonic() < deadline and rest and solvable(rest) is None:
                core = rest
    relaxation: tuple[Fact, ...] = ()
    relaxed = None
    subsets = (d for size in range(1, min(len(core), 3) + 1) for d in itertools.combinations(core, size))
    for dropped in subsets:
        kept = [f for f in facts if f not in dropped]
        if kept and time.monotonic() < deadline and (relaxed := solvable(kept)) is not None:
            relaxation = dropped
            break
    reason = _why(whole) + (" (the search for a smaller core or a relaxation stopped at its time budget)"
                            if time.monotonic() >= deadline else "")
    cites = citer.facts(list(core) + list(uncaused))
    return NoPlanExplanation(
        goal_facts=goal.facts, core=tuple(core), reason=reason, uncaused=uncaused, relaxation=relaxation,
        relaxed_steps=tuple(relaxed.plan.signatures) if relaxed else (),
        relaxed_cost=float(relaxed.plan.cost) if relaxed else None, cites=_cites(cites))


# what if ---------------------------------------------------------------------------------------------
def what_if(model: DomainModel, goal: Goal, added: Sequence[Fact], removed: Sequence[Fact], *, citer: Citer,
            time_limit: float = TIME_LIMIT_S) -> WhatIf:
    """The plan for ``goal`` from the current state changed by ``added`` / ``removed``, beside the plan
    from the current state. Only the planner's copy of the state changes."""
    check_facts(model, list(added) + list(removed))
    now = frozenset(model.facts)
    supposed = (now - set(removed)) | set(added)
    current = _solve(model, now, goal, time_limit) if not _holds(goal, now) else None
    then = _solve(model, supposed, goal, time_limit) if not _holds(goal, supposed) else None
    cites = citer.facts(list(added) + list(removed) + list(goal.facts))

    def described(result) -> tuple[bool, tuple[str, ...], float | None, str]:
        if result is None:
            return True, (), 0.0, ""
        if isinstance(result, PlanFound):
            return True, tuple(result.plan.signatures), float(result.plan.cost), ""
        return False, (), None, _why(result)

    ok, steps, cost, reason = described(then)
    now_ok, now_steps, now_cost, _ = described(current)
    return WhatIf(added=tuple(added), removed=tuple(removed), goal_facts=goal.facts, feasible=ok, steps=steps,
                  cost=cost, reason=reason, current_feasible=now_ok, current_steps=now_steps, current_cost=now_cost,
                  cites=_cites(cites))


# why did you replan ---------------------------------------------------------------------------------
def explain_replan(goal_id: str, plans: Sequence[tuple[StoredPlan, Plan]], citer: Citer) -> ReplanExplanation:
    """Why each plan of a goal (oldest first) gave way to the next: the step whose rehearsal failed, or
    the observed facts that contradicted causal links of the plan, from the step that made them to a
    step not yet done that needed them."""
    replacements: list[Replacement] = []
    cites: list[Citation] = [citer.plan(stored.header.plan_id) for stored, _ in plans]
    for (stored, plan), (nxt, _) in zip(plans, plans[1:]):
        plan_id = stored.header.plan_id
        imagined = next((s for s in stored.steps if s.status == "failed" and s.failed_in == "rehearsal"), None)
        if imagined is not None:
            i = imagined.step.index
            replacements.append(Replacement(
                plan_id=plan_id, replaced_by=nxt.header.plan_id, kind="rehearsal", step=i,
                signature=imagined.step.signature, failure=imagined.failure,
                steps=tuple(plan.signatures)))
            cites.append(citer.step(plan_id, plan, i))
            continue
        done = {s.step.index for s in stored.steps if s.status == "done"}
        contradicted = set(stored.header.contradicted)
        links = tuple(l for l in plan.causal_links if l.fact in contradicted and not l.negated
                      and (l.producer == INIT or l.producer in done) and l.consumer not in done)
        replacements.append(Replacement(
            plan_id=plan_id, replaced_by=nxt.header.plan_id, kind="observation",
            step=max(done) if done else None, contradicted=stored.header.contradicted,
            unexpected=stored.header.unexpected, links=links, steps=tuple(plan.signatures)))
        cites += [citer.step(plan_id, plan, i) for l in links for i in (l.producer, l.consumer) if i >= 0]
        cites += citer.facts(list(stored.header.contradicted) + list(stored.header.unexpected))
    return ReplanExplanation(goal_id=goal_id, plans=tuple(s.header.plan_id for s, _ in plans),
                             replacements=tuple(replacements), cites=_cites(cites))
