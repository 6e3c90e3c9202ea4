"""Heuristic search over a grounded ``Task``.

* ``RelaxedPlanHeuristic``: the FF heuristic. One layered relaxed exploration from the state gives
  the applicable operators (the first layer), a relaxed plan (extracted backwards from the goals
  through first achievers, the cheapest within a layer) whose cost is the heuristic value, and the
  preferred operators (relaxed-plan operators applicable in the state, FF's helpful actions).
  Optionally (``additive``) the relaxed plan follows the additive heuristic's best supporters.
* ``LandmarkCountHeuristic``: counts fact landmarks (found by back-chaining from the goals) not
  yet achieved or needed again, path-dependently, with its own preferred operators.
* ``greedy_search``: lazy greedy best-first search with an open list of all successors and one of
  preferred successors per heuristic, alternated, with a priority boost for the preferred lists
  whenever the best value of a heuristic improves (as in LAMA). Successors inherit their parent's
  values and are evaluated only when expanded. States are never reopened; the search is complete on finite tasks (dead
  ends are pruned only when the relaxed goal is unreachable, which is safe). A first phase with a
  bounded number of expansions uses the layered FF heuristic; if it does not settle the task, a
  second, unbounded phase starts over with additive relaxed plans and a relaxed-plan lookahead.
* ``shorten``: plan post-processing that cuts state loops and greedily eliminates actions whose
  removal (with the steps that then become inapplicable) still reaches the goal.
"""

from __future__ import annotations

import heapq
import time

from logos_sophia.planning.grounding import Task
from logos_sophia.planning.limits import Limits


class RelaxedPlanHeuristic:
    """FF heuristic with preferred operators over an integer task.

    With ``additive`` the relaxed plan is extracted through the best supporters of the additive
    heuristic (the achiever minimising its cost plus the summed costs of its preconditions)
    instead of the first achievers of the layered exploration; this is slower per state but often
    much better informed where achievers compete (stacking, transport with several vehicles).
    After each evaluation ``last_supporter`` maps reached facts to their supporter (-1 for facts
    of the state) and ``last_plan`` holds the relaxed plan's operators.
    """

    def __init__(self, task: Task, additive: bool = False, unit_costs: bool = False) -> None:
        costs = [1.0] * task.num_ops if unit_costs else task.costs
        pre, add = task.pre, task.add
        # a general task is relaxed into unary rules: each operator, each of its conditional
        # effects (the operator's precondition plus the effect's condition) and each axiom
        # (cost 0), and the rules reaching negated derived facts (``_relax_negated_axioms``);
        # ``owner`` maps a rule to its operator (-1 for axioms). The relaxation never cuts a plan.
        self.general = task.general
        self.owner: list[int] | None = None
        self.always: frozenset[int] = frozenset()
        self.task_pre = task.pre
        nf = len(task.facts)
        self.fresh_nots: tuple[tuple[int, int], ...] = ()
        if task.general:
            rpre, radd, rcost, owner = list(pre), list(add), list(costs), list(range(task.num_ops))
            effect_dels = []
            for o, effects in enumerate(task.cond):  # type: ignore[arg-type]
                for c, a, d in effects:
                    rpre.append(pre[o] | c)
                    radd.append(a)
                    rcost.append(costs[o])
                    owner.append(o)
                    effect_dels.append(d)
            if task.axioms is not None:
                for rules, _, nots in task.axioms.strata:
                    for head, body in rules:
                        rpre.append(frozenset(body))
                        radd.append(frozenset((head,)))
                        rcost.append(0.0)
                        owner.append(-1)
                nf = _relax_negated_axioms(task, nf, rpre, radd, rcost, owner, effect_dels, self)
            pre, add, costs = rpre, radd, rcost
            self.owner = owner
            self.num_ops = task.num_ops
        n = len(pre)
        self.pre_count = [len(p) for p in pre]
        pre_of: list[list[int]] = [[] for _ in range(nf)]
        for o in range(n):
            for f in pre[o]:
                pre_of[f].append(o)
        self.pre_of = [tuple(x) for x in pre_of]
        self.add_lists = [tuple(sorted(a)) for a in add]
        self.pre_lists = [tuple(p) for p in pre]
        self.no_pre = tuple(o for o in range(n) if not pre[o])
        self.goal = task.goal
        self.costs = costs
        self.unit = all(c == 1.0 for c in costs)
        self.additive = additive
        self.last_supporter: dict[int, int] = {}
        self.last_plan: set[int] = set()

    def evaluate(self, state: frozenset[int]):
        """Return ``(h, preferred, applicable)``; ``h`` is None at a (relaxed) dead end."""
        if self.general:
            return self._evaluate_general(state)
        if self.additive:
            return self._evaluate_additive(state)
        return self._evaluate_layered(state)

    def _evaluate_general(self, state: frozenset[int]):
        relaxed = state | self.always
        if self.fresh_nots:
            relaxed = relaxed | {nf for f, nf in self.fresh_nots if f not in state}
        h, marked, triggered = (self._evaluate_additive if self.additive else self._evaluate_layered)(relaxed)
        num_ops, pre, owner = self.num_ops, self.task_pre, self.owner
        applicable = [o for o in triggered if o < num_ops and pre[o] <= state]
        if h is None or h == 0:
            return h, (), applicable
        ops = {owner[r] for r in self.last_plan if owner[r] >= 0}  # type: ignore[index]
        self.last_plan = ops
        h = len(ops) if self.unit else sum(self.costs[o] for o in ops)
        app = set(applicable)
        return h, [o for o in ops if o in app], applicable

    def _evaluate_layered(self, state: frozenset[int]):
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
        return self._relaxed_plan(reached, applicable)

    def _evaluate_additive(self, state: frozenset[int]):
        # Dijkstra-like exploration in order of additive cost: facts are settled cheapest first,
        # an operator is triggered once all its preconditions are settled (its cost is then final)
        # and offers its add effects at that cost plus its own.
        goal = self.goal
        pre_of = self.pre_of
        add_lists = self.add_lists
        pre_lists = self.pre_lists
        costs = self.costs
        unsat = self.pre_count.copy()
        cost = dict.fromkeys(state, 0)
        best = dict.fromkeys(state, -1)
        settled: set[int] = set()
        buckets: dict[float, list[int]] = {0: list(state)}
        remaining = len(goal - state)
        triggered = list(self.no_pre)
        applicable = None
        level = 0
        while True:
            bucket = buckets.pop(level, None)
            if bucket is not None:
                for f in bucket:
                    if f in settled or cost[f] != level:
                        continue
                    settled.add(f)
                    if f in goal and best[f] >= 0:
                        remaining -= 1
                    for o in pre_of[f]:
                        c = unsat[o]
                        if c == 1:
                            triggered.append(o)
                        unsat[o] = c - 1
            if applicable is None:
                applicable = triggered
                if remaining == 0:
                    return 0, (), applicable
            elif remaining == 0:
                break
            for o in triggered:
                oc = costs[o]
                for p in pre_lists[o]:
                    oc += cost[p]
                for a in add_lists[o]:
                    old = cost.get(a)
                    if old is None or oc < old:
                        cost[a] = oc
                        best[a] = o
                        b = buckets.get(oc)
                        if b is None:
                            buckets[oc] = [a]
                        else:
                            b.append(a)
            triggered = []
            if not buckets:
                return None, (), applicable
            level = min(buckets)
        return self._relaxed_plan(best, applicable)

    def _relaxed_plan(self, supporter: list[int], applicable):
        """Extract the relaxed plan by backchaining from the goal through each fact's supporter;
        (its cost, preferred operators among the applicable ones, the applicable operators)."""
        pre_lists = self.pre_lists
        marked: set[int] = set()
        stack = [g for g in self.goal if supporter[g] >= 0]
        while stack:
            o = supporter[stack.pop()]
            if o >= 0 and o not in marked:
                marked.add(o)
                stack.extend(pre_lists[o])
        self.last_supporter = supporter
        self.last_plan = marked
        app = set(applicable)
        preferred = [o for o in marked if o in app]
        if self.unit:
            return len(marked), preferred, applicable
        return sum(self.costs[o] for o in marked), preferred, applicable


def _relax_negated_axioms(task: Task, nf: int, rpre: list, radd: list, rcost: list, owner: list,
                          effect_dels: list, heur: RelaxedPlanHeuristic) -> int:
    """Relaxed rules that achieve the negation of a derived fact: ``not d`` once every rule of
    ``d`` has a false body literal (an auxiliary fact per rule, reached from the negation of any
    of its literals). Negations of fluents no operator condition mentions get fresh ids, true
    where the fluent is false and added by the operators deleting it. A derived predicate defined
    through itself (recursively) is not negated this way: its negation is taken as always
    reachable (a safe relaxation). Sets ``heur.always`` and ``heur.fresh_nots``; returns the
    number of relaxed facts."""
    facts = task.facts
    neg_of = dict(task.neg_of)
    pos_of = {n: f for f, n in neg_of.items()}
    bodies: dict[int, list[tuple[int, ...]]] = {}
    for rules, _, _ in task.axioms.strata:  # type: ignore[union-attr]
        for head, body in rules:
            bodies.setdefault(head, []).append(body)
    derived_pos = {f for f in task.derived if f not in pos_of}
    # predicates defined through themselves
    deps: dict[str, set[str]] = {}
    for head, bs in bodies.items():
        hp = facts[head][0].predicate
        d = deps.setdefault(hp, set())
        for body in bs:
            d.update(facts[f][0].predicate for f in body if f in derived_pos)
    recursive = set()
    for p in deps:
        seen, stack = set(), list(deps[p])
        while stack:
            q = stack.pop()
            if q == p:
                recursive.add(p)
                break
            if q not in seen:
                seen.add(q)
                stack.extend(deps.get(q, ()))
    always = set()
    fresh: dict[int, int] = {}
    todo = [f for f in derived_pos if f in neg_of]

    def negation(l: int) -> int:
        nonlocal nf
        if l in pos_of:
            return pos_of[l]
        if l not in neg_of:
            neg_of[l] = nf
            pos_of[nf] = l
            nf += 1
            if l in derived_pos:
                todo.append(l)
            fresh[l] = neg_of[l]
        return neg_of[l]

    done = set()
    while todo:
        d = todo.pop()
        if d in done:
            continue
        done.add(d)
        nd = neg_of[d]
        if facts[d][0].predicate in recursive:
            always.add(nd)
            continue
        aux = []
        for body in bodies.get(d, ()):
            a = nf
            nf += 1
            aux.append(a)
            for l in body:
                rpre.append(frozenset((negation(l),)))
                radd.append(frozenset((a,)))
                rcost.append(0.0)
                owner.append(-1)
        rpre.append(frozenset(aux))
        radd.append(frozenset((nd,)))
        rcost.append(0.0)
        owner.append(-1)
    # fresh negations of fluents are added by the relaxed operators deleting the fluent
    fluent_fresh = {f: n for f, n in fresh.items() if f not in derived_pos}
    if fluent_fresh:
        for r, d in enumerate([*task.dele, *effect_dels]):
            extra = [fluent_fresh[f] for f in d if f in fluent_fresh]
            if extra:
                radd[r] = radd[r] | frozenset(extra)
    heur.always = frozenset(always)
    heur.fresh_nots = tuple(fresh.items())
    return nf


def _relaxed_plan_in_order(heur: RelaxedPlanHeuristic) -> list[int]:
    """The last relaxed plan, every operator after the supporters of its preconditions."""
    supporter = heur.last_supporter
    pre_lists = heur.pre_lists
    level: dict[int, int] = {}
    for o in heur.last_plan:
        if o in level:
            continue
        # iterative depth-first walk down the supporters
        stack = [o]
        while stack:
            x = stack[-1]
            lv = 0
            pending = False
            for p in pre_lists[x]:
                s = supporter[p]
                if s < 0:
                    continue
                ls = level.get(s)
                if ls is None:
                    stack.append(s)
                    pending = True
                elif ls >= lv:
                    lv = ls + 1
            if not pending:
                level[x] = lv
                stack.pop()
    return sorted(heur.last_plan, key=lambda o: (level[o], o))


def _lookahead(task: Task, state: frozenset[int], ops: list[int]) -> tuple[frozenset[int], list[int]]:
    """Apply relaxed-plan operators, always the earliest applicable one, while one applies."""
    pre, add, dele = task.pre, task.add, task.dele
    rest = list(ops)
    path: list[int] = []
    cur = state
    moved = True
    while moved and rest:
        moved = False
        for i, o in enumerate(rest):
            if pre[o] <= cur:
                cur = (cur - dele[o]) | add[o]
                path.append(o)
                del rest[i]
                moved = True
                break
    return cur, path


class SearchOutcome:
    """``status`` is 'found', 'exhausted', 'time', 'memory' or 'nodes'; ``plan`` holds operator ids."""

    __slots__ = ("status", "plan", "expanded", "generated", "initial_h")

    def __init__(self, status: str, plan: list[int], expanded: int, generated: int, initial_h: float | None) -> None:
        self.status = status
        self.plan = plan
        self.expanded = expanded
        self.generated = generated
        self.initial_h = initial_h


class LandmarkCountHeuristic:
    """Landmark counting (as in LAMA) over fact landmarks found by back-chaining from the goals.

    A fact ``p`` is a landmark of landmark ``L`` when every possible first achiever of ``L``
    (an operator adding ``L`` whose preconditions are relaxed-reachable without ``L``) requires
    ``p``; ``p`` is then ordered (greedy-necessarily) before ``L``. Search nodes carry the bitset of
    *accepted* landmarks (reached with all their predecessors accepted); the value is the number
    not yet accepted plus the accepted ones needed again (false now, and a goal or ordered before an
    unaccepted landmark). Preferred operators achieve an unaccepted landmark whose predecessors
    are all accepted.
    """

    def __init__(self, task: Task, deadline: float | None = None) -> None:
        # the back-chaining stops at ``deadline``, keeping the landmarks found
        n = task.num_ops
        pre_of: list[list[int]] = [[] for _ in task.facts]
        for o in range(n):
            for f in task.pre[o]:
                pre_of[f].append(o)
        adders: dict[int, list[int]] = {}
        for o in range(n):
            for f in task.add[o]:
                adders.setdefault(f, []).append(o)
        facts = sorted(task.goal)
        index = {f: i for i, f in enumerate(facts)}
        orders: set[tuple[int, int]] = set()
        queue = list(facts)
        while queue:
            if deadline is not None and time.perf_counter() > deadline:
                break
            lm = queue.pop(0)
            if lm in task.init:
                continue
            reach = self._reachable_without(task, lm, pre_of)
            first = [o for o in adders.get(lm, ()) if task.pre[o] <= reach]
            if not first:
                continue
            shared = set(task.pre[first[0]])
            for o in first[1:]:
                shared &= task.pre[o]
            for p in sorted(shared):
                if p not in index:
                    index[p] = len(facts)
                    facts.append(p)
                    queue.append(p)
                orders.add((index[p], index[lm]))
        k = len(facts)
        self.size = k
        parents = [0] * k
        children: list[list[int]] = [[] for _ in range(k)]
        for x, y in sorted(orders):
            parents[y] |= 1 << x
            children[x].append(y)
        goal_mask = 0
        for g in task.goal:
            goal_mask |= 1 << index[g]
        self.table = [(1 << i, facts[i], parents[i]) for i in range(k)]
        # the mask of unaccepted landmarks an accepted landmark i is ordered before
        self.children_mask = [sum(1 << c for c in children[i]) for i in range(k)]
        self.goal_mask = goal_mask
        adds_mask = [0] * n
        for o in range(n):
            m = 0
            for f in task.add[o]:
                i = index.get(f)
                if i is not None:
                    m |= 1 << i
            adds_mask[o] = m
        self.adds_mask = adds_mask

    @staticmethod
    def _reachable_without(task: Task, banned: int, pre_of: list[list[int]]) -> set[int]:
        count = [len(p) for p in task.pre]
        reached = set(task.init)
        queue = list(reached)
        add = task.add
        for o in range(task.num_ops):
            if not count[o] and banned not in add[o]:
                for a in add[o]:
                    if a not in reached:
                        reached.add(a)
                        queue.append(a)
        while queue:
            f = queue.pop()
            for o in pre_of[f]:
                count[o] -= 1
                if not count[o] and banned not in add[o]:
                    for a in add[o]:
                        if a not in reached:
                            reached.add(a)
                            queue.append(a)
        return reached

    def initial(self, state: frozenset[int]) -> int:
        return self.accept(state, 0)

    def accept(self, state: frozenset[int], acc: int) -> int:
        """Landmarks accepted after reaching ``state`` from a node with ``acc`` accepted."""
        new = acc
        for bit, fact, parents in self.table:
            if not acc & bit and fact in state and parents & acc == parents:
                new |= bit
        return new

    def evaluate(self, state: frozenset[int], acc: int, applicable) -> tuple[int, list[int]]:
        h = self.size - acc.bit_count()
        ready = 0
        goal_mask = self.goal_mask
        children = self.children_mask
        for i, (bit, fact, parents) in enumerate(self.table):
            if acc & bit:
                if fact not in state and (goal_mask & bit or children[i] & ~acc):
                    h += 1
            elif parents & acc == parents:
                ready |= bit
        adds = self.adds_mask
        return h, [o for o in applicable if adds[o] & ready]


# expansions of the first configuration before the search starts over with the second
FIRST_PHASE_EXPANSIONS = 5000


def greedy_search(
    task: Task,
    *,
    deadline: float | None = None,
    node_limit: int | None = None,
    boost: int = 1000,
    landmarks: bool = True,
    unit_costs: bool = False,
    memory_limit: int | None = None,
) -> SearchOutcome:
    """Lazy GBFS with the FF heuristic (and, with ``landmarks``, landmark counting) and preferred
    operators: one open list of all successors and one of preferred successors per heuristic,
    alternated, with a priority boost for the preferred lists whenever a heuristic improves.

    The search runs in two phases. The first uses the layered FF heuristic for at most
    ``FIRST_PHASE_EXPANSIONS`` expansions (enough for most tasks). If that does not settle the
    task, the search starts over with the relaxed plans of the additive heuristic and a lookahead
    (as in YAHSP) that follows each evaluated state's relaxed plan as far as it applies; this
    second phase runs to completion (or the limits). Expansion counts add up over both phases.

    The status is 'memory' once the process's resident memory passes ``memory_limit`` bytes.
    ``unit_costs`` makes the heuristics count actions instead of summing costs (as LAMA's first
    search does). On a general task (conditional effects, axioms) landmarks and the lookahead
    are left out."""
    heur = RelaxedPlanHeuristic(task, unit_costs=unit_costs)
    # (on general tasks landmarks cost more than they save in the ADL suite)
    use_landmarks = landmarks and task.goal and not task.general
    lmh = LandmarkCountHeuristic(task, deadline=deadline) if use_landmarks else None
    first_limit = FIRST_PHASE_EXPANSIONS
    if node_limit is not None and node_limit <= first_limit:
        return _gbfs(task, heur, lmh, deadline, node_limit, boost, False, memory_limit)
    first = _gbfs(task, heur, lmh, deadline, first_limit, boost, False, memory_limit)
    if first.status != "nodes":
        return first
    rest = None if node_limit is None else node_limit - first.expanded
    second = _gbfs(task, RelaxedPlanHeuristic(task, additive=True, unit_costs=unit_costs), lmh, deadline, rest,
                   boost, not task.general, memory_limit)
    return SearchOutcome(
        second.status,
        second.plan,
        first.expanded + second.expanded,
        first.generated + second.generated,
        first.initial_h,
    )


def _gbfs(
    task: Task,
    heur: RelaxedPlanHeuristic,
    lmh: LandmarkCountHeuristic | None,
    deadline: float | None,
    node_limit: int | None,
    boost: int,
    lookahead: bool,
    memory_limit: int | None = None,
) -> SearchOutcome:
    evaluate = heur.evaluate
    add = task.add
    dele = task.dele
    goal = task.goal
    costs = task.costs
    unit = heur.unit
    init = task.init
    successor = task.successor if task.general else None
    parents: dict[frozenset[int], tuple | None] = {init: None}
    h0, pref0, app0 = evaluate(init)
    if goal <= init:
        return SearchOutcome("found", [], 1, 0, h0)
    if h0 is None:
        return SearchOutcome("exhausted", [], 1, 0, None)

    # queues: 0 FF all, 1 FF preferred, 2 landmarks all, 3 landmarks preferred
    nq = 4 if lmh is not None else 2
    queues: list[list] = [[] for _ in range(nq)]
    prio = [0] * nq
    push = heapq.heappush
    pop = heapq.heappop
    counter = 0

    def order(ops):
        # cheaper operators first among equal keys (only matters with non-unit costs)
        return ops if unit else sorted(ops, key=lambda o: (costs[o], o))

    def enqueue(state, acc, hf, hl, applicable, preferred):
        nonlocal counter
        q0, q1 = queues[0], queues[1]
        if nq == 2:
            for o in order(applicable):
                counter += 1
                push(q0, (hf, counter, state, o, acc))
            for o in order(preferred):
                counter += 1
                push(q1, (hf, counter, state, o, acc))
            return
        q2, q3 = queues[2], queues[3]
        for o in order(applicable):
            counter += 1
            push(q0, (hf, counter, state, o, acc))
            push(q2, (hl, counter, state, o, acc))
        for o in order(preferred):
            counter += 1
            push(q1, (hf, counter, state, o, acc))
            push(q3, (hl, counter, state, o, acc))

    acc0 = 0
    hl0 = 0
    if lmh is not None:
        acc0 = lmh.initial(init)
        hl0, lpref0 = lmh.evaluate(init, acc0, app0)
        pref0 = list(dict.fromkeys([*pref0, *lpref0]))
    enqueue(init, acc0, h0, hl0, app0, pref0)
    generated = len(app0)
    best_f = h0
    best_l = hl0
    expanded = 1
    limits = Limits(deadline, memory_limit)
    while True:
        qi = -1
        for i in range(nq):
            if queues[i] and (qi < 0 or prio[i] < prio[qi]):
                qi = i
        if qi < 0:
            break
        _, _, parent, o, pacc = pop(queues[qi])
        prio[qi] += 1
        state = (parent - dele[o]) | add[o] if successor is None else successor(parent, o)
        if state in parents:
            continue
        parents[state] = (parent, o)
        if goal <= state:
            return SearchOutcome("found", extract_plan(parents, state), expanded, generated, h0)
        expanded += 1
        if node_limit is not None and expanded > node_limit:
            return SearchOutcome("nodes", [], expanded - 1, generated, h0)
        stop = limits.reached(expanded)
        if stop is not None:
            return SearchOutcome(stop, [], expanded, generated, h0)
        h, preferred, applicable = evaluate(state)
        if h is None:
            continue
        progress = False
        if h < best_f:
            best_f = h
            progress = True
        acc = 0
        hl = 0
        if lmh is not None:
            acc = lmh.accept(state, pacc)
            hl, lpref = lmh.evaluate(state, acc, applicable)
            if lpref:
                preferred = list(dict.fromkeys([*preferred, *lpref]))
            if hl < best_l:
                best_l = hl
                progress = True
        if progress:
            prio[1] -= boost
            if nq == 4:
                prio[3] -= boost
        generated += len(applicable)
        enqueue(state, acc, h, hl, applicable, preferred)
        if not lookahead:
            continue
        # follow the relaxed plan as far as it applies, again from the state reached, as long as
        # the FF value improves; the state reached is evaluated and expanded like any other
        while True:
            nxt, path = _lookahead(task, state, _relaxed_plan_in_order(heur))
            if len(path) < 2 or nxt in parents:
                break
            parents[nxt] = (state, tuple(path))
            if goal <= nxt:
                return SearchOutcome("found", extract_plan(parents, nxt), expanded, generated, h0)
            expanded += 1
            if node_limit is not None and expanded > node_limit:
                return SearchOutcome("nodes", [], expanded - 1, generated, h0)
            h2, preferred, applicable = evaluate(nxt)
            if h2 is None:
                break
            progress = False
            if h2 < best_f:
                best_f = h2
                progress = True
            if lmh is not None:
                s = state
                for po in path:
                    s = (s - dele[po]) | add[po]
                    acc = lmh.accept(s, acc)
                hl, lpref = lmh.evaluate(nxt, acc, applicable)
                if lpref:
                    preferred = list(dict.fromkeys([*preferred, *lpref]))
                if hl < best_l:
                    best_l = hl
                    progress = True
            if progress:
                prio[1] -= boost
                if nq == 4:
                    prio[3] -= boost
            generated += len(applicable)
            enqueue(nxt, acc, h2, hl, applicable, preferred)
            if h2 >= h:
                break
            state, h = nxt, h2
    return SearchOutcome("exhausted", [], expanded, generated, h0)


def extract_plan(parents: dict, state) -> list[int]:
    """The operators on the path to ``state`` through ``parents`` (state -> (parent, operator or
    lookahead path)), in order."""
    plan = []
    entry = parents[state]
    while entry is not None:
        parent, o = entry
        if isinstance(o, tuple):  # a lookahead path
            plan.extend(reversed(o))
        else:
            plan.append(o)
        entry = parents[parent]
    plan.reverse()
    return plan


def shorten(task: Task, plan: list[int]) -> list[int]:
    """Remove state loops, then greedily eliminate redundant actions; the result stays valid."""
    pre, goal = task.pre, task.goal
    successor = task.successor

    def states_of(p: list[int]) -> list[frozenset[int]]:
        s = task.init
        out = [s]
        for o in p:
            s = successor(s, o)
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
                s = successor(s, o)
                kept.append(o)
        if goal <= s:
            plan = plan[:i] + kept
            states = states_of(plan)
        else:
            i += 1
    return plan
