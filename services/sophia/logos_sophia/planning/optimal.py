"""Optimal search: A* with the admissible h-max heuristic over a grounded ``Task``.

``hmax(state)`` is the cost of the most expensive goal fact when every fact costs the cheapest
achiever's cost plus the *maximum* of its preconditions' costs (delete effects ignored); it never
overestimates, so the first goal state A* takes from its open list ends a cheapest plan. The
search is meant for small tasks (the agent's own goals); large tasks use ``greedy_search``.
"""

from __future__ import annotations

import heapq

from logos_sophia.planning.grounding import Task
from logos_sophia.planning.limits import Limits
from logos_sophia.planning.search import SearchOutcome, extract_plan


class HMax:
    """The h-max heuristic; ``None`` where the goal is unreachable even ignoring deletes."""

    def __init__(self, task: Task) -> None:
        pre_of: list[list[int]] = [[] for _ in task.facts]
        for o in range(task.num_ops):
            for f in task.pre[o]:
                pre_of[f].append(o)
        self.pre_of = pre_of
        self.pre_count = [len(p) for p in task.pre]
        self.no_pre = [o for o in range(task.num_ops) if not task.pre[o]]
        self.add = [tuple(a) for a in task.add]
        self.costs = task.costs
        self.goal = task.goal

    def __call__(self, state: frozenset[int]) -> float | None:
        goal = self.goal
        remaining = len(goal - state)
        if not remaining:
            return 0.0
        cost: dict[int, float] = dict.fromkeys(state, 0.0)
        unsat = self.pre_count.copy()
        heap = [(0.0, f) for f in state]
        heapq.heapify(heap)
        done: set[int] = set()
        pre_of, add, costs = self.pre_of, self.add, self.costs

        def fire(o: int, c: float) -> None:
            oc = c + costs[o]
            for a in add[o]:
                old = cost.get(a)
                if old is None or oc < old:
                    cost[a] = oc
                    heapq.heappush(heap, (oc, a))

        for o in self.no_pre:
            fire(o, 0.0)
        while heap:
            c, f = heapq.heappop(heap)
            if f in done or c > cost[f]:
                continue
            done.add(f)
            if f in goal:
                remaining -= 1
                if not remaining:
                    return c  # facts settle in cost order: this goal fact is the most expensive
            for o in pre_of[f]:
                unsat[o] -= 1
                if not unsat[o]:
                    fire(o, c)  # the last precondition settled is the most expensive one
        return None


def astar_search(task: Task, *, deadline: float | None = None, node_limit: int | None = None,
                 memory_limit: int | None = None) -> SearchOutcome:
    """A* with h-max: a cheapest plan ('found'), or 'exhausted', 'time' or 'nodes'.

    On a general task (conditional effects, axioms) the heuristic is blind (0), still admissible."""
    h = HMax(task) if not task.general else (lambda state: 0.0)
    pre, add, dele, costs, goal = task.pre, task.add, task.dele, task.costs, task.goal
    successor = task.successor if task.general else None
    init = task.init
    h0 = h(init)
    if h0 is None:
        return SearchOutcome("exhausted", [], 1, 0, None)
    best_g: dict[frozenset[int], float] = {init: 0.0}
    parents: dict[frozenset[int], tuple | None] = {init: None}
    closed: set[frozenset[int]] = set()
    heap = [(h0, h0, 0, 0.0, init)]
    counter = 0
    expanded = generated = 0
    ops = range(task.num_ops)
    limits = Limits(deadline, memory_limit)
    while heap:
        _, _, _, g, state = heapq.heappop(heap)
        if state in closed or g > best_g[state]:
            continue
        if goal <= state:
            return SearchOutcome("found", extract_plan(parents, state), expanded, generated, h0)
        closed.add(state)
        expanded += 1
        if node_limit is not None and expanded > node_limit:
            return SearchOutcome("nodes", [], expanded - 1, generated, h0)
        stop = limits.reached(expanded)
        if stop is not None:
            return SearchOutcome(stop, [], expanded, generated, h0)
        for o in ops:
            if not pre[o] <= state:
                continue
            nxt = (state - dele[o]) | add[o] if successor is None else successor(state, o)
            ng = g + costs[o]
            old = best_g.get(nxt)
            if old is not None and old <= ng:
                continue
            hn = h(nxt)
            generated += 1
            if hn is None:
                continue
            best_g[nxt] = ng
            parents[nxt] = (state, o)
            counter += 1
            heapq.heappush(heap, (ng + hn, hn, counter, ng, nxt))
    return SearchOutcome("exhausted", [], expanded, generated, h0)
