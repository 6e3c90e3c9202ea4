"""The planner entry point: ground, search, shorten, and attach the causal structure."""

from __future__ import annotations

import time
from collections.abc import Iterable

from logos_shared.domain import DomainModel, Goal
from logos_shared.facts import Fact
from logos_shared.plans import Because

from logos_sophia.planning.errors import PddlError, PlanningModelError
from logos_sophia.planning.grounding import GroundingFailure, GroundingInterrupted, Task, ground
from logos_sophia.planning.plan import (
    LimitReached,
    PlanFound,
    PlanResult,
    PlanStep,
    SearchStats,
    Unsolvable,
    build_plan,
)
from logos_sophia.planning.anytime import improve
from logos_sophia.planning.optimal import astar_search
from logos_sophia.planning.search import greedy_search, shorten

# ``quality="small-optimal"``: tasks up to this many ground actions get an A* search first, for at
# most this many expansions; beyond either bound the greedy search's first plan is taken
SMALL_TASK_OPS = 2000
SMALL_TASK_EXPANSIONS = 20000
SMALL_TASK_SECONDS = 2.0
SMALL_TASK_SHARE = 0.5
QUALITIES = ("first", "anytime", "optimal", "small-optimal")


def solve(
    model: DomainModel,
    goal: Goal | Iterable[Fact],
    *,
    time_limit: float | None = 60.0,
    node_limit: int | None = None,
    exclude_actions: Iterable[object] = (),
    exclude_schemas: Iterable[str] = (),
    shorten_plan: bool = True,
    quality: str = "first",
    memory_limit_mb: float | None = None,
) -> PlanResult:
    """Plan from the model's current facts to ``goal``.

    ``time_limit`` (seconds, wall clock, grounding included) and ``node_limit`` (expanded states)
    bound the search; ``None`` means unbounded. ``exclude_actions`` lists ground actions the plan
    must not use (signatures like ``"MoveToPlace(gripper, red_block, red_block, target_bin)"``,
    ``(schema, args)`` pairs or plan steps); ``exclude_schemas`` lists schema names to leave out.

    ``quality`` picks the search: ``"first"`` the greedy search's first plan (fast, not
    necessarily cheapest); ``"anytime"`` that plan improved until ``time_limit`` by weighted A*
    searches of falling weight (the cheapest found); ``"optimal"`` A* with an admissible heuristic (a cheapest plan, or a
    limit); ``"small-optimal"`` a cheapest plan when the task is small enough for A* to settle it
    quickly (``SMALL_TASK_OPS``, ``SMALL_TASK_EXPANSIONS``, ``SMALL_TASK_SECONDS``), else the first
    plan. The agent plans
    its own goals with ``"small-optimal"``.

    ``memory_limit_mb`` bounds the process's resident memory during the search (checked every
    few hundred expansions): past it the result is ``LimitReached("memory")``.

    A model beyond STRIPS (``DomainModel.is_strips`` false: ADL formulas, conditional effects,
    axioms, general costs) is compiled as ``solve_pddl`` compiles PDDL, and its plan's steps carry
    what ``solve_pddl`` says they carry.

    Returns ``PlanFound``, ``Unsolvable`` (with a reason) or ``LimitReached``; raises
    ``PlanningModelError`` on a malformed model or goal.
    """
    if quality not in QUALITIES:
        raise ValueError(f"quality must be one of {', '.join(QUALITIES)}, not {quality!r}")
    memory_limit = None if memory_limit_mb is None else int(memory_limit_mb * 2**20)
    t0 = time.perf_counter()
    if not isinstance(goal, Goal):
        goal = Goal(facts=tuple(goal))
    deadline = None if time_limit is None else t0 + time_limit
    if not model.is_strips:
        from logos_sophia.planning.adl import pddl_of
        from logos_sophia.planning.normalize import compile_model

        try:
            compiled, compiled_goal = compile_model(*pddl_of(model, goal), lite=True)
        except PddlError as exc:
            raise PlanningModelError(str(exc)) from exc
        return _solve_compiled(compiled, compiled_goal, t0, deadline, node_limit, quality, memory_limit,
                               exclude_actions, exclude_schemas)
    try:
        task = ground(model, goal, exclude_actions=exclude_actions, exclude_schemas=exclude_schemas,
                      deadline=deadline)
    except GroundingInterrupted:
        t1 = time.perf_counter()
        return LimitReached("time", SearchStats(grounding_s=t1 - t0, total_s=t1 - t0))
    t1 = time.perf_counter()
    if isinstance(task, GroundingFailure):
        stats = SearchStats(grounding_s=t1 - t0, total_s=t1 - t0)
        return Unsolvable(task.reason, task.unreachable + task.negated, stats)
    if deadline is not None and t1 > deadline:
        return LimitReached("time", _stats(task, None, t0, t1, t1))
    outcome = _search(task, quality, deadline, node_limit, memory_limit, unit_costs=False)
    t2 = time.perf_counter()
    if outcome.status == "exhausted":
        return Unsolvable(
            f"search space exhausted ({outcome.expanded} states): no sequence of actions reaches "
            "the goal",
            (),
            _stats(task, outcome, t0, t1, t2),
        )
    if outcome.status in ("time", "nodes", "memory"):
        return LimitReached(outcome.status, _stats(task, outcome, t0, t1, t2))
    ops = shorten(task, outcome.plan) if shorten_plan else outcome.plan
    if quality == "anytime":
        ops = improve(task, ops, deadline=deadline, memory_limit=memory_limit)
    steps = [_step(task, i, o) for i, o in enumerate(ops)]
    plan = build_plan(steps, model.facts, goal)
    t3 = time.perf_counter()
    return PlanFound(plan, _stats(task, outcome, t0, t1, t3))


def solve_pddl(
    domain_path: str,
    problem_path: str,
    *,
    time_limit: float | None = 60.0,
    node_limit: int | None = None,
    quality: str = "first",
    memory_limit_mb: float | None = None,
) -> PlanResult:
    """Plan a PDDL domain and problem read directly (every construct the reader accepts: ADL,
    derived predicates, action costs) and return the plan with its causal structure.

    Each step's ``requires`` and ``requires_not`` hold its precondition *and the conditions of
    the conditional effects that fired*; its ``causes`` and ``deletes`` are what changed in the
    state, derived facts included (a step causes the derived facts that hold after it and not
    before). So a causal link names the step whose effect, under its condition, or whose change
    to an axiom's body made a fact true for its consumer. Static facts (never changed) are left
    out of the links. Raises ``PddlError`` or ``PlanningModelError`` on bad input.
    """
    from logos_sophia.planning.pddl import load

    if quality not in QUALITIES:
        raise ValueError(f"quality must be one of {', '.join(QUALITIES)}, not {quality!r}")
    memory_limit = None if memory_limit_mb is None else int(memory_limit_mb * 2**20)
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + time_limit
    model, lite_goal = load(domain_path, problem_path, lite=True)
    return _solve_compiled(model, lite_goal, t0, deadline, node_limit, quality, memory_limit)


def _solve_compiled(model, lite_goal, t0: float, deadline: float | None, node_limit: int | None, quality: str,
                    memory_limit: int | None, exclude_actions: Iterable[object] = (),
                    exclude_schemas: Iterable[str] = ()) -> PlanResult:
    """Ground, search and explain a model compiled from PDDL (see ``solve_pddl``)."""
    try:
        task = ground(model, lite_goal, exclude_actions=exclude_actions, exclude_schemas=exclude_schemas,
                      deadline=deadline)
    except GroundingInterrupted:
        t1 = time.perf_counter()
        return LimitReached("time", SearchStats(grounding_s=t1 - t0, total_s=t1 - t0))
    t1 = time.perf_counter()
    if isinstance(task, GroundingFailure):
        return Unsolvable(task.reason, tuple(Fact(f.predicate, f.args) for f in task.unreachable + task.negated),
                          SearchStats(grounding_s=t1 - t0, total_s=t1 - t0))
    outcome = _search(task, quality, deadline, node_limit, memory_limit, unit_costs=model.general_cost)
    t2 = time.perf_counter()
    if outcome.status == "exhausted":
        return Unsolvable(f"search space exhausted ({outcome.expanded} states): no sequence of actions reaches "
                          "the goal", (), _stats(task, outcome, t0, t1, t2))
    if outcome.status != "found":
        return LimitReached(outcome.status, _stats(task, outcome, t0, t1, t2))
    ops = shorten(task, outcome.plan)
    if quality == "anytime":
        ops = improve(task, ops, deadline=deadline, memory_limit=memory_limit)
    steps, init, goal = _task_steps(task, ops, model.hidden)
    plan = build_plan(steps, init, goal)
    return PlanFound(plan, _stats(task, outcome, t0, t1, time.perf_counter()))


def _search(task: Task, quality: str, deadline: float | None, node_limit: int | None, memory_limit: int | None,
            unit_costs: bool):
    """The search ``quality`` asks for (see ``solve``). With ``"small-optimal"``, A* may spend at
    most ``SMALL_TASK_EXPANSIONS`` expansions and ``SMALL_TASK_SHARE`` of the remaining time (at
    most ``SMALL_TASK_SECONDS``); past either, the greedy search runs with what is left."""
    if quality == "optimal":
        return astar_search(task, deadline=deadline, node_limit=node_limit, memory_limit=memory_limit)
    if quality == "small-optimal" and task.num_ops <= SMALL_TASK_OPS:
        budget = SMALL_TASK_EXPANSIONS if node_limit is None else min(node_limit, SMALL_TASK_EXPANSIONS)
        now = time.perf_counter()
        share = SMALL_TASK_SECONDS if deadline is None else min(SMALL_TASK_SECONDS, (deadline - now) * SMALL_TASK_SHARE)
        outcome = astar_search(task, deadline=now + share, node_limit=budget, memory_limit=memory_limit)
        if outcome.status not in ("nodes", "time") or (deadline is not None and time.perf_counter() > deadline):
            return outcome
    return greedy_search(task, deadline=deadline, node_limit=node_limit, memory_limit=memory_limit,
                         unit_costs=unit_costs)


def _task_steps(task: Task, ops: list[int], hidden: frozenset[str]) -> tuple[list[PlanStep], list[Fact], Goal]:
    """Plan steps of a grounded task's plan, with the effects that fired and why (see ``solve_pddl``);
    ``hidden`` names the derived predicates the compilation made, explained by their own supports."""
    facts = [Fact(f.predicate, f.args) for f, _ in task.facts]
    positive = [p for _, p in task.facts]
    not_of = {nf: f for f, nf in (task.neg_of or {}).items()}
    rules: dict[int, list[tuple[int, ...]]] = {}
    for stratum, _, _ in (task.axioms.strata if task.axioms is not None else ()):
        for head, body in stratum:
            rules.setdefault(head, []).append(body)

    def split(ids) -> tuple[tuple[Fact, ...], tuple[Fact, ...]]:
        pos = tuple(sorted(facts[i] for i in ids if positive[i]))
        neg = tuple(sorted(facts[i] for i in ids if not positive[i]))
        return pos, neg

    def support(ids, state, depth: int = 0) -> set[int]:
        """The literals (fact ids, "not" ids for false facts) behind ``ids`` in ``state``, with the
        compiled derived facts among them replaced by what made them hold or fail."""
        out: set[int] = set()
        for i in ids:
            base = i if positive[i] else not_of.get(i, i)
            if facts[base].predicate not in hidden or depth > 8:
                out.add(i)
            elif positive[i]:  # a compiled fact that holds: the body of a rule that derives it
                body = next((b for b in rules.get(i, ()) if all(x in state for x in b)), ())
                out |= support(body, state, depth + 1)
            else:  # it fails: in each of its rules, a literal that does not hold
                for body in rules.get(base, ()):
                    x = next((x for x in body if x not in state), None)
                    if x is not None:
                        opposite = (task.neg_of or {}).get(x) if positive[x] else not_of.get(x)
                        out |= support((opposite,), state, depth + 1) if opposite is not None else set()
        return out

    steps = []
    state = task.init
    for k, o in enumerate(ops):
        cond = set(task.pre[o])
        fired = [(c, a, d) for c, a, d in (task.cond[o] if task.cond is not None else ()) if c <= state]
        for c, _, _ in fired:
            cond |= c
        nxt = task.successor(state, o)
        because = {}
        for c, a, d in fired:
            requires, requires_not = split(support(c, state))
            for i in a & nxt - state:
                if positive[i]:
                    because[(facts[i], False)] = Because(facts[i], False, requires, requires_not)
            for i in d & state - nxt:
                if positive[i]:
                    because[(facts[i], True)] = Because(facts[i], True, requires, requires_not)
        for i in nxt - state:
            if positive[i] and i in task.derived:
                body = next((b for b in rules.get(i, ()) if all(x in nxt for x in b)), ())
                requires, requires_not = split(support(body, nxt))
                because[(facts[i], False)] = Because(facts[i], False, requires, requires_not, derived=True)
        requires, requires_not = split(cond)
        steps.append(PlanStep(
            index=k, schema=task.names[o], args=task.args[o], cost=float(task.costs[o]),
            requires=requires, requires_not=requires_not,
            causes=tuple(sorted(facts[i] for i in nxt - state if positive[i])),
            deletes=tuple(sorted(facts[i] for i in state - nxt if positive[i])),
            because=tuple(because[key] for key in sorted(because)),
        ))
        state = nxt
    init = [facts[i] for i in task.init if positive[i]]
    goal_pos, goal_neg = split(task.goal)
    return steps, init, Goal(goal_pos, goal_neg)


def _stats(task: Task, outcome, t0: float, t1: float, t2: float) -> SearchStats:
    return SearchStats(
        expanded=outcome.expanded if outcome else 0,
        generated=outcome.generated if outcome else 0,
        ground_actions=task.num_ops,
        ground_facts=len(task.facts),
        initial_h=outcome.initial_h if outcome else None,
        raw_plan_length=len(outcome.plan) if outcome else 0,
        grounding_s=t1 - t0,
        search_s=t2 - t1,
        total_s=t2 - t0,
    )


def _step(task: Task, index: int, o: int) -> PlanStep:
    schema = task.schema_of[o]
    args = task.args[o]
    binding = {p.name: a for p, a in zip(schema.parameters, args)}
    return PlanStep(
        index=index,
        schema=schema.name,
        args=args,
        cost=float(schema.cost),
        requires=tuple(f.substitute(binding) for f in schema.requires),
        requires_not=tuple(f.substitute(binding) for f in schema.requires_not),
        causes=tuple(f.substitute(binding) for f in schema.causes),
        deletes=tuple(f.substitute(binding) for f in schema.deletes),
    )
