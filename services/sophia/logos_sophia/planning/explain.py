"""Explanations over a plan's causal structure.

* ``explain_step(plan, i)``: why step ``i`` is in the plan, as the shortest chain of causal links
  from it to the goal (``step i produces F used by step j, which produces G ... used by GOAL``).
* ``explain_order(plan, a, b)``: why step ``a`` must precede step ``b``: the forced ordering
  (causal link or threat) or the shortest chain of forced orderings through intermediate steps;
  ``NotOrdered`` when nothing forces it (some valid linearisation runs ``b`` first).
"""

from __future__ import annotations

from collections import deque

from logos_shared.plans import (
    GOAL,
    INIT,
    CausalLink,
    NotOrdered,
    Ordering,
    OrderingExplanation,
    Plan,
    StepJustification,
    StepNotNeeded,
    step_label,
)


def _name(plan: Plan, i: int) -> str:
    if i in (INIT, GOAL):
        return step_label(i)
    return f"{step_label(i)} {plan.steps[i].signature}"


def _check_index(plan: Plan, i: int) -> None:
    if not isinstance(i, int) or not 0 <= i < len(plan.steps):
        raise IndexError(f"plan has no step {i!r} (it has {len(plan.steps)} steps)")


def explain_step(plan: Plan, i: int) -> StepJustification | StepNotNeeded:
    """Why step ``i`` is in the plan: the shortest causal chain from it to the goal."""
    _check_index(plan, i)
    out: dict[int, list[CausalLink]] = {}
    for link in plan.causal_links:
        out.setdefault(link.producer, []).append(link)
    prev: dict[int, CausalLink | None] = {i: None}
    queue = deque([i])
    while queue:
        node = queue.popleft()
        if node == GOAL:
            chain = []
            while prev[node] is not None:
                link = prev[node]
                chain.append(link)
                node = link.producer
            chain.reverse()
            labels = [_name(plan, chain[0].producer)] + [_name(plan, lk.consumer) for lk in chain]
            return StepJustification(i, tuple(chain), tuple(labels))
        for link in out.get(node, ()):
            if link.consumer not in prev:
                prev[link.consumer] = link
                queue.append(link.consumer)
    return StepNotNeeded(i, _name(plan, i))


def explain_order(plan: Plan, a: int, b: int) -> OrderingExplanation | NotOrdered:
    """Why step ``a`` must precede step ``b`` (shortest chain of forced orderings), or not."""
    _check_index(plan, a)
    _check_index(plan, b)
    if a == b:
        raise ValueError("a step is not ordered with itself")
    succ: dict[int, list[Ordering]] = {}
    for o in plan.orderings:
        succ.setdefault(o.before, []).append(o)
    prev: dict[int, Ordering | None] = {a: None}
    queue = deque([a])
    while queue:
        node = queue.popleft()
        if node == b:
            chain = []
            while prev[node] is not None:
                o = prev[node]
                chain.append(o)
                node = o.before
            chain.reverse()
            labels = [_name(plan, a)] + [_name(plan, o.after) for o in chain]
            return OrderingExplanation(a, b, tuple(chain), tuple(labels))
        for o in succ.get(node, ()):
            if o.after not in prev:
                prev[o.after] = o
                queue.append(o.after)
    return NotOrdered(a, b, (_name(plan, a), _name(plan, b)))
