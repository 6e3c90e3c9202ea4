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
from logos_sophia.planning.limits import MEMORY_CHECK_EVERY, over
from logos_sophia.planning.search import RelaxedPlanHeuristic

WEIGHTS = (5.0, 3.0, 2.0, 1.5, 1.0)


def plan_cost(task: Task, plan: list[int]) -> float:
    return sum(task.costs[o] for o in plan)


def improve(task: Task, plan: list[int], *, deadline: float | None = None, memory_limit: int | None = None,
            weights=WEIGHTS) -> list[int]:
    """The cheapest plan found by weighted A* below the cost of ``plan`` (``plan`` itself when
    none is cheaper) before ``deadline`` and while resident memory stays below ``memory_limit``."""
    best, best_cost = plan, plan_cost(task, plan)
    heur = RelaxedPlanHeuristic(task)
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
    """A plan costing less than ``bound``, or None (none exists, or the deadline passed)."""
    evaluate = heur.evaluate
    costs, goal = task.costs, task.goal
    successor = task.successor
    init = task.init
    h0, _, app0 = evaluate(init)
    if h0 is None:
        return None
    best_g = {init: 0.0}
    parents: dict = {init: None}
    # entries carry the state's applicable operators, found when its heuristic value was
    heap = [(w * h0, h0, 0, 0.0, init, app0)]
    counter = 0
    expanded = 0
    now = time.perf_counter
    memory_check = 0
    while heap:
        _, _, _, g, state, applicable = heapq.heappop(heap)
        if g > best_g[state]:
            continue
        if goal <= state:
            return _path(parents, state)
        expanded += 1
        if deadline is not None and now() > deadline:
            return None
        if memory_limit is not None and expanded >= memory_check:
            memory_check = expanded + MEMORY_CHECK_EVERY
            if over(memory_limit):
                return None
        for o in applicable:
            ng = g + costs[o]
            if ng >= bound:
                continue
            nxt = successor(state, o)
            old = best_g.get(nxt)
            if old is not None and old <= ng:
                continue
            hn, _, app = evaluate(nxt)
            if hn is None:
                continue
            best_g[nxt] = ng
            parents[nxt] = (state, o)
            counter += 1
            heapq.heappush(heap, (ng + w * hn, hn, counter, ng, nxt, app))
    return None


def _path(parents: dict, state) -> list[int]:
    plan = []
    entry = parents[state]
    while entry is not None:
        state, o = entry
        plan.append(o)
        entry = parents[state]
    plan.reverse()
    return plan
