"""Anytime plan improvement: restarted weighted A* with falling weights (as LAMA does).

After a first plan, ``improve`` runs weighted A* searches (``f = g + w * h`` with the cost-based
FF heuristic) for the weights ``WEIGHTS`` in turn, each pruning every path whose cost reaches the
best plan's; each plan found is cheaper than the one before. It stops when the weights are used up
(the last search, with ``w = 1``, runs to completion), or at the deadline, and returns the
cheapest plan seen.
"""

from __future__ import annotations

import heapq
import time

from logos_sophia.planning.grounding import Task
from logos_sophia.planning.limits import Limits, over
from logos_sophia.planning.search import RelaxedPlanHeuristic, extract_plan

WEIGHTS = (5.0, 3.0, 2.0, 1.5, 1.0)


def plan_cost(task: Task, plan: list[int]) -> float:
    return sum(task.costs[o] for o in plan)


def improve(task: Task, plan: list[int], *, deadline: float | None = None, memory_limit: int | None = None,
            weights=WEIGHTS) -> list[int]:
    """The cheapest plan found by weighted A* below the cost of ``plan`` (``plan`` itself when
    none is cheaper) before ``deadline`` and while resident memory stays below ``memory_limit``."""
    best, best_cost = plan, plan_cost(task, plan)
    heur = RelaxedPlanHeuristic(task, additive=True)
    for w in weights:
        found = _weighted_astar(task, heur, w, best_cost, deadline, memory_limit)
        if found is None:
            if deadline is not None and time.perf_counter() > deadline or over(memory_limit):
                break
            continue
        best, best_cost = found, plan_cost(task, found)
    return best


def _weighted_astar(task: Task, heur: RelaxedPlanHeuristic, w: float, bound: float,
                    deadline: float | None, memory_limit: int | None) -> list[int] | None:
    """A plan costing less than ``bound``, or None (none exists, or a limit passed).

    Lazy (as in LAMA): a successor enters the open lists with its parent's heuristic value and is
    evaluated when taken out; preferred operators' successors also enter a second list, and the
    two lists take turns."""
    evaluate = heur.evaluate
    costs, goal = task.costs, task.goal
    successor = task.successor
    init = task.init
    h0, pref0, app0 = evaluate(init)
    if h0 is None:
        return None
    best_g = {init: 0.0}
    parents: dict = {init: None}
    closed: set = set()
    queues: list[list] = [[], []]
    counter = 0

    def push(state, g, h, applicable, preferred):
        nonlocal counter
        pref = set(preferred)
        for o in applicable:
            ng = g + costs[o]
            if ng >= bound:
                continue
            counter += 1
            entry = (ng + w * h, counter, ng, state, o)
            heapq.heappush(queues[0], entry)
            if o in pref:
                heapq.heappush(queues[1], entry)

    push(init, 0.0, h0, app0, pref0)
    turn = 0
    expanded = 0
    limits = Limits(deadline, memory_limit)
    while queues[0] or queues[1]:
        q = queues[turn] if queues[turn] else queues[1 - turn]
        turn = 1 - turn
        _, _, g, parent, o = heapq.heappop(q)
        state = successor(parent, o)
        old = best_g.get(state)
        if old is not None and old <= g:
            continue
        best_g[state] = g
        parents[state] = (parent, o)
        if goal <= state:
            return extract_plan(parents, state)
        expanded += 1
        if limits.reached(expanded) is not None:
            return None
        h, preferred, applicable = evaluate(state)
        if h is None:
            continue
        push(state, g, h, applicable, preferred)
    return None
