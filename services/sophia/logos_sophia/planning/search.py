"""Heuristic search over a grounded ``Task``.

* ``RelaxedPlanHeuristic``: the FF heuristic. One layered relaxed exploration from the state gives
  the applicable operators (the first layer), a relaxed plan (extracted backwards from the goals
  through first achievers, the cheapest within a layer) whose cost is the heuristic value, and the
  preferred operators (relaxed-plan operators applicable in the state, FF's helpful actions).
* ``greedy_search``: lazy greedy best-first search with two open lists (all successors and the
  preferred ones), alternated with a priority boost for the preferred list whenever the best
  heuristic value improves (as in LAMA). Successors inherit their parent's value and are evaluated
  only when expanded. States are never reopened; the search is complete on finite tasks (dead
  ends are pruned only when the relaxed goal is unreachable, which is safe).
* ``shorten``: plan post-processing that cuts state loops and greedily eliminates actions whose
  removal (with the steps that then become inapplicable) still reaches the goal.
"""

from __future__ import annotations

import heapq
import time

from logos_sophia.planning.grounding import Task


class RelaxedPlanHeuristic:
    """FF heuristic with preferred operators over an integer task."""

    def __init__(self, task: Task) -> None:
        n = task.num_ops
        nf = len(task.facts)
        self.pre_count = [len(p) for p in task.pre]
        pre_of: list[list[int]] = [[] for _ in range(nf)]
        for o in range(n):
            for f in task.pre[o]:
                pre_of[f].append(o)
        self.pre_of = [tuple(x) for x in pre_of]
        self.add_lists = [tuple(sorted(a)) for a in task.add]
        self.pre_lists = [tuple(p) for p in task.pre]
        self.no_pre = tuple(o for o in range(n) if not task.pre[o])
        self.goal = task.goal
        self.costs = task.costs
        self.unit = all(c == 1.0 for c in task.costs)

    def evaluate(self, state: frozenset[int]):
        """Return ``(h, preferred, applicable)``; ``h`` is None at a (relaxed) dead end."""
        goal = self.goal
        pre_of = self.pre_of
        add_lists = self.add_lists
        unsat = self.pre_count.copy()
        reached = dict.fromkeys(state, -1)
        remaining = len(goal - state)
        layer = state
        triggered = list(self.no_pre)
        for f in layer:
            for o in pre_of[f]:
                c = unsat[o]
                if c == 1:
                    triggered.append(o)
                unsat[o] = c - 1
        applicable = triggered
        if remaining == 0:
            return 0, (), applicable
        unit = self.unit
        costs = self.costs
        while True:
            if not triggered:
                return None, (), applicable
            new = []
            if unit:
                for o in triggered:
                    for a in add_lists[o]:
                        if a not in reached:
                            reached[a] = o
                            new.append(a)
            else:
                fresh: set[int] = set()
                for o in triggered:
                    for a in add_lists[o]:
                        if a not in reached:
                            reached[a] = o
                            new.append(a)
                            fresh.add(a)
                        elif a in fresh and costs[o] < costs[reached[a]]:
                            reached[a] = o
            for a in new:
                if a in goal:
                    remaining -= 1
            if remaining == 0:
                break
            triggered = []
            for f in new:
                for o in pre_of[f]:
                    c = unsat[o]
                    if c == 1:
                        triggered.append(o)
                    unsat[o] = c - 1
        # extract the relaxed plan
        pre_lists = self.pre_lists
        marked: set[int] = set()
        stack = [g for g in goal if reached[g] >= 0]
        while stack:
            o = reached[stack.pop()]
            if o >= 0 and o not in marked:
                marked.add(o)
                stack.extend(pre_lists[o])
        app = set(applicable)
        preferred = [o for o in marked if o in app]
        if unit:
            return len(marked), preferred, applicable
        return sum(costs[o] for o in marked), preferred, applicable


class SearchOutcome:
    """``status`` is 'found', 'exhausted', 'time' or 'nodes'; ``plan`` holds operator ids."""

    __slots__ = ("status", "plan", "expanded", "generated", "initial_h")

    def __init__(self, status: str, plan: list[int], expanded: int, generated: int, initial_h: float | None) -> None:
        self.status = status
        self.plan = plan
        self.expanded = expanded
        self.generated = generated
        self.initial_h = initial_h


def greedy_search(
    task: Task,
    *,
    deadline: float | None = None,
    node_limit: int | None = None,
    boost: int = 1000,
) -> SearchOutcome:
    """Lazy GBFS with FF heuristic and preferred operators (dual queue with boosting)."""
    heur = RelaxedPlanHeuristic(task)
    evaluate = heur.evaluate
    pre = task.pre
    add = task.add
    dele = task.dele
    goal = task.goal
    costs = task.costs
    unit = heur.unit
    init = task.init
    parents: dict[frozenset[int], tuple | None] = {init: None}
    h0, pref0, app0 = evaluate(init)
    if goal <= init:
        return SearchOutcome("found", [], 1, 0, h0)
    if h0 is None:
        return SearchOutcome("exhausted", [], 1, 0, None)

    reg: list = []
    prf: list = []
    push = heapq.heappush
    pop = heapq.heappop
    counter = 0

    def order(ops):
        # cheaper operators first among equal keys (only matters with non-unit costs)
        return ops if unit else sorted(ops, key=lambda o: (costs[o], o))

    def enqueue(state, h, applicable, preferred):
        nonlocal counter
        for o in order(applicable):
            counter += 1
            push(reg, (h, counter, state, o))
        for o in order(preferred):
            counter += 1
            push(prf, (h, counter, state, o))

    enqueue(init, h0, app0, pref0)
    generated = len(app0)
    best_h = h0
    prio_reg = 0
    prio_prf = 0
    expanded = 1
    now = time.perf_counter
    while reg or prf:
        if prf and (not reg or prio_prf < prio_reg):
            _, _, parent, o = pop(prf)
            prio_prf += 1
        else:
            _, _, parent, o = pop(reg)
            prio_reg += 1
        state = (parent - dele[o]) | add[o]
        if state in parents:
            continue
        parents[state] = (parent, o)
        if goal <= state:
            return SearchOutcome("found", _extract(parents, state), expanded, generated, h0)
        expanded += 1
        if node_limit is not None and expanded > node_limit:
            return SearchOutcome("nodes", [], expanded - 1, generated, h0)
        if deadline is not None and not expanded & 63 and now() > deadline:
            return SearchOutcome("time", [], expanded, generated, h0)
        h, preferred, applicable = evaluate(state)
        if h is None:
            continue
        if h < best_h:
            best_h = h
            prio_prf -= boost
        generated += len(applicable)
        enqueue(state, h, applicable, preferred)
    return SearchOutcome("exhausted", [], expanded, generated, h0)


def _extract(parents: dict, state) -> list[int]:
    plan = []
    entry = parents[state]
    while entry is not None:
        parent, o = entry
        plan.append(o)
        entry = parents[parent]
    plan.reverse()
    return plan


def shorten(task: Task, plan: list[int]) -> list[int]:
    """Remove state loops, then greedily eliminate redundant actions; the result stays valid."""
    pre, add, dele, goal = task.pre, task.add, task.dele, task.goal

    def states_of(p: list[int]) -> list[frozenset[int]]:
        s = task.init
        out = [s]
        for o in p:
            s = (s - dele[o]) | add[o]
            out.append(s)
        return out

    # cut loops: whenever a state repeats, drop the steps in between
    states = states_of(plan)
    first: dict[frozenset[int], int] = {}
    out: list[int] = []
    out_states = [states[0]]
    first[states[0]] = 0
    for i, o in enumerate(plan):
        s = states[i + 1]
        if s in first:
            k = first[s]
            for st in out_states[k + 1 :]:
                first.pop(st, None)
            del out[k:]
            del out_states[k + 1 :]
        else:
            out.append(o)
            out_states.append(s)
            first[s] = len(out)
    plan = out

    # greedy action elimination
    states = states_of(plan)
    i = 0
    while i < len(plan):
        s = states[i]
        kept = []
        for j in range(i + 1, len(plan)):
            o = plan[j]
            if pre[o] <= s:
                s = (s - dele[o]) | add[o]
                kept.append(o)
        if goal <= s:
            plan = plan[:i] + kept
            states = states_of(plan)
        else:
            i += 1
    return plan
