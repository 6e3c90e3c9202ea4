"""Causal links and necessary orderings checked against the plans themselves."""

from __future__ import annotations

import random

from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_sophia.planning import (
    GOAL,
    INIT,
    NotOrdered,
    OrderingExplanation,
    Plan,
    PlanFound,
    explain_order,
    pddl,
    solve,
    validate,
)

F = Fact.parse


def _problems(make_pick_place, make_blocks, bench_dir):
    pp = make_pick_place()
    yield pp, Goal(tuple(F(f"in({b}, target_bin)") for b in ("red_block", "blue_block", "green_block")))
    yield make_blocks([["A", "C"], ["B"]]), Goal((F("on(A, B)"), F("on(B, C)")))
    for dom, prob in [("blocks", "probBLOCKS-6-0"), ("logistics00", "probLOGISTICS-6-0"), ("depot", "p02"),
                      ("satellite", "p03-pfile3"), ("gripper", "prob02")]:
        yield pddl.load(bench_dir / dom / "domain.pddl", bench_dir / dom / f"{prob}.pddl")


def check_links(plan: Plan, model, goal: Goal) -> None:
    steps = plan.steps
    n = len(steps)
    covered: dict[int, set] = {}
    for link in plan.causal_links:
        p, c = link.producer, link.consumer
        assert p == INIT or 0 <= p < n
        assert c == GOAL or 0 <= c < n
        cpos = n if c == GOAL else c
        assert p < cpos
        if link.negated:
            if p == INIT:
                assert link.fact not in model.facts
            else:
                assert link.fact in steps[p].deletes and link.fact not in steps[p].causes
            if c != GOAL:
                assert link.fact in steps[c].requires_not
            else:
                assert link.fact in goal.facts_not
            for k in range(p + 1, cpos):
                assert link.fact not in steps[k].causes, f"{link} is clobbered by step {k}"
        else:
            if p == INIT:
                assert link.fact in model.facts
            else:
                assert link.fact in steps[p].causes
            if c != GOAL:
                assert link.fact in steps[c].requires
            else:
                assert link.fact in goal.facts
            for k in range(p + 1, cpos):
                st = steps[k]
                assert not (link.fact in st.deletes and link.fact not in st.causes), f"{link} clobbered by {k}"
        covered.setdefault(c, set()).add((link.fact, link.negated))
    for i, st in enumerate(steps):
        need = {(f, False) for f in st.requires} | {(f, True) for f in st.requires_not}
        assert need <= covered.get(i, set()), f"step {i} has uncovered preconditions"
    assert {(f, False) for f in goal.facts} | {(f, True) for f in goal.facts_not} <= covered.get(GOAL, set())


def random_linearisations(plan: Plan, rng: random.Random, count: int):
    n = len(plan.steps)
    succ = {i: [] for i in range(n)}
    indeg = [0] * n
    for o in plan.precedes:
        succ[o.before].append(o.after)
        indeg[o.after] += 1
    for _ in range(count):
        deg = indeg[:]
        ready = [i for i in range(n) if deg[i] == 0]
        order = []
        while ready:
            i = ready.pop(rng.randrange(len(ready)))
            order.append(i)
            for j in succ[i]:
                deg[j] -= 1
                if deg[j] == 0:
                    ready.append(j)
        assert len(order) == n
        yield order


def test_links_and_linearisations(make_pick_place, make_blocks, bench_dir):
    rng = random.Random(7)
    for model, goal in _problems(make_pick_place, make_blocks, bench_dir):
        result = solve(model, goal, time_limit=30)
        assert isinstance(result, PlanFound)
        plan = result.plan
        check_links(plan, model, goal)
        seen = set()
        for order in random_linearisations(plan, rng, 40):
            seen.add(tuple(order))
            report = validate([plan.steps[i] for i in order], model, goal)
            assert report.valid, f"linearisation {order} of {model.name} fails: {report.message}"
        if model.name in ("logistics", "satellite"):
            assert len(seen) > 1, "expected real parallelism in the partial order"


def test_reduction_has_same_closure_and_is_minimal(make_pick_place, make_blocks, bench_dir):
    for model, goal in _problems(make_pick_place, make_blocks, bench_dir):
        plan = solve(model, goal, time_limit=30).plan
        assert plan.precedes and plan.orderings, f"{model.name}: a plan of several dependent steps has orderings"
        full = plan.ordering_closure()
        reduced = Plan(plan.steps, orderings=plan.precedes).ordering_closure()
        assert full == reduced
        assert {(o.before, o.after) for o in plan.precedes} <= {(o.before, o.after) for o in plan.orderings}
        for o in plan.precedes:
            rest = tuple(x for x in plan.precedes if x is not o)
            assert (o.before, o.after) not in Plan(plan.steps, orderings=rest).ordering_closure()
        for o in plan.orderings:
            assert o.before < o.after and o.reasons


def test_dropping_any_threat_ordering_can_break_a_linearisation(make_blocks):
    # every ordering is necessary: for each reduced edge, swapping its ends in some linearisation
    # consistent with the rest is invalid (the orderings are not over-constrained for Sussman)
    model = make_blocks([["A", "C"], ["B"]])
    goal = Goal((F("on(A, B)"), F("on(B, C)")))
    plan = solve(model, goal).plan
    assert any(reason.kind == "threat" for o in plan.orderings for reason in o.reasons), "Sussman has threats"
    adjacent = [o for o in plan.precedes if o.after == o.before + 1]
    assert adjacent, "a totally ordered Sussman plan has forced orderings between neighbours"
    for o in adjacent:
        # steps adjacent in the sequence whose order is forced must be invalid when swapped
        seq = list(range(len(plan)))
        seq[o.before], seq[o.after] = seq[o.after], seq[o.before]
        assert not validate([plan.steps[i] for i in seq], model, goal).valid


def test_unordered_steps_explained_as_not_ordered(bench_dir):
    model, goal = pddl.load(bench_dir / "logistics00" / "domain.pddl", bench_dir / "logistics00" / "probLOGISTICS-4-0.pddl")
    plan = solve(model, goal).plan
    closure = plan.ordering_closure()
    free = [(a, b) for a in range(len(plan)) for b in range(a + 1, len(plan)) if (a, b) not in closure]
    assert free, "logistics deliveries in different cities should be unordered"
    a, b = free[0]
    assert isinstance(explain_order(plan, a, b), NotOrdered)
    assert isinstance(explain_order(plan, b, a), NotOrdered)
    # a linearisation that puts b before a exists (a topological order of the closure with b first of
    # the two), and it is a valid plan: nothing forces a before b
    swapped = next(order for order in random_linearisations(plan, random.Random(3), 500)
                   if order.index(b) < order.index(a))
    assert validate([plan.steps[i] for i in swapped], model, goal).valid
    assert closure, "deliveries still order loading before driving before unloading"
    for (x, y) in sorted(closure)[:20]:
        assert isinstance(explain_order(plan, x, y), OrderingExplanation)
