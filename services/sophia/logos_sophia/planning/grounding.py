"""Model checking and grounding: from a typed lifted ``DomainModel`` to an integer STRIPS task.

Grounding instantiates every schema with the entities of matching types, but only where its
positive preconditions can be met in the *relaxed* problem (delete effects ignored): a semi-naive
fixpoint joins each schema's preconditions against the facts reached so far, seeded by the facts
that were new in the previous round. Static predicates (never caused or deleted by any schema) are
checked during the join and then dropped from the ground actions. Negative preconditions on fluent
facts are compiled into positive "not" facts so the search and its heuristic see plain STRIPS.

Facts of the resulting ``Task`` are small integers; states are frozensets of them.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterable

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing at start-up

from logos_sophia.planning.errors import PlanningModelError

if TYPE_CHECKING:  # the command line grounds light stand-ins (see ``_lite``) and skips these imports
    from logos_shared.domain import DomainModel, Goal, Schema
    from logos_shared.facts import Fact


# --------------------------------------------------------------------------------------------
# Model index and checks
# --------------------------------------------------------------------------------------------


class ModelIndex:
    """Checked lookup tables over a domain model (types, entities, predicates)."""

    def __init__(self, model: DomainModel) -> None:
        self.model = model
        parents: dict[str, str | None] = {}
        for t in model.types:
            if t.name in parents and parents[t.name] != t.parent:
                raise PlanningModelError(f"type {t.name!r} is declared twice with different parents")
            parents[t.name] = t.parent
        for t in model.types:
            if t.parent is not None and t.parent not in parents:
                raise PlanningModelError(f"type {t.name!r} has unknown parent type {t.parent!r}")
        self.parents = parents
        # ancestors (including the type itself); detects cycles
        self.ancestors: dict[str, tuple[str, ...]] = {}
        for name in parents:
            chain = [name]
            seen = {name}
            cur = parents[name]
            while cur is not None:
                if cur in seen:
                    raise PlanningModelError(f"type hierarchy has a cycle through {cur!r}")
                seen.add(cur)
                chain.append(cur)
                cur = parents[cur]
            self.ancestors[name] = tuple(chain)

        self.entity_type: dict[str, str] = {}
        for e in model.entities:
            if e.type not in parents:
                raise PlanningModelError(f"entity {e.name!r} has unknown type {e.type!r}")
            if e.name in self.entity_type and self.entity_type[e.name] != e.type:
                raise PlanningModelError(f"entity {e.name!r} is declared twice with different types")
            if e.name.startswith("?"):
                raise PlanningModelError(f"entity name {e.name!r} must not start with '?'")
            self.entity_type[e.name] = e.type
        # entities of each type, subtypes included, in declaration order
        members: dict[str, list[str]] = {name: [] for name in parents}
        for ent, typ in self.entity_type.items():
            for anc in self.ancestors[typ]:
                members[anc].append(ent)
        self.members: dict[str, tuple[str, ...]] = {k: tuple(v) for k, v in members.items()}
        self.member_sets: dict[str, frozenset[str]] = {k: frozenset(v) for k, v in members.items()}

        self.arity: dict[str, int] = {}
        for p in model.predicates:
            for par in p.parameters:
                self._check_type(par.type, f"predicate {p.name!r}")
            if p.name in self.arity and self.arity[p.name] != p.arity:
                raise PlanningModelError(f"predicate {p.name!r} is declared twice with different arity")
            self.arity[p.name] = p.arity

        self.schemas: dict[str, Schema] = {}
        for s in model.schemas:
            # a PDDL action with a disjunctive precondition is one schema per disjunct (``variant``)
            if s.name in self.schemas and not getattr(s, "variant", 0):
                raise PlanningModelError(f"schema {s.name!r} is declared twice")
            self._check_schema(s)
            self.schemas.setdefault(s.name, s)
            for rule in getattr(s, "conditional", ()):
                self._check_schema(rule)
        for rule in getattr(model, "axioms", ()):
            self._check_schema(rule)

        for f in model.facts:
            self.check_ground_fact(f, "initial state")

    def is_subtype(self, sub: str, sup: str) -> bool:
        return sup in self.ancestors.get(sub, ())

    def _check_type(self, typ: str, where: str) -> None:
        if typ not in self.parents:
            raise PlanningModelError(f"{where}: unknown type {typ!r}")

    def _check_fact_shape(self, f: Fact, where: str) -> None:
        if f.predicate not in self.arity:
            raise PlanningModelError(f"{where}: unknown predicate {f.predicate!r} in {f}")
        if len(f.args) != self.arity[f.predicate]:
            raise PlanningModelError(
                f"{where}: {f} has {len(f.args)} arguments, predicate {f.predicate!r} takes "
                f"{self.arity[f.predicate]}"
            )

    def check_ground_fact(self, f: Fact, where: str) -> None:
        self._check_fact_shape(f, where)
        for a in f.args:
            if a not in self.entity_type:
                raise PlanningModelError(f"{where}: {f} refers to unknown entity {a!r}")

    def _check_schema(self, s: Schema) -> None:
        where = f"schema {s.name!r}"
        names = set()
        for par in s.parameters:
            if par.name in names:
                raise PlanningModelError(f"{where}: parameter {par.name!r} is declared twice")
            names.add(par.name)
            self._check_type(par.type, where)

        def check_arg(a: str, ctx: str) -> None:
            if a.startswith("?"):
                if a not in names:
                    raise PlanningModelError(f"{where}: {ctx} uses undeclared parameter {a!r}")
            elif a not in self.entity_type:
                raise PlanningModelError(f"{where}: {ctx} refers to unknown entity {a!r}")

        for group in (s.requires, s.requires_not, s.causes, s.deletes):
            for f in group:
                self._check_fact_shape(f, where)
                for a in f.args:
                    check_arg(a, str(f))
        for label, pairs in (("distinct", s.distinct), ("equal", s.equal)):
            for pair in pairs:
                if len(pair) != 2:
                    raise PlanningModelError(f"{where}: {label} constraint {pair!r} is not a pair")
                for a in pair:
                    check_arg(a, f"{label} constraint {pair!r}")

    def check_goal(self, goal: Goal) -> None:
        for f in goal.facts:
            self.check_ground_fact(f, "goal")
        for f in goal.facts_not:
            self.check_ground_fact(f, "goal (negated)")


# --------------------------------------------------------------------------------------------
# Ground task
# --------------------------------------------------------------------------------------------


class Task:
    """A grounded task over integer facts.

    ``facts[i]`` is ``(Fact, positive)``: ``positive=False`` marks the compiled "not" fact that
    stands for a fact being false (used by negative preconditions and negative goals).
    Operator ``o`` has ``names[o]`` (schema name), ``args[o]`` (the arguments a plan prints),
    ``costs[o]`` and integer sets ``pre[o]``, ``add[o]``, ``dele[o]`` (``dele`` never overlaps
    ``add``).

    A task compiled from ADL is ``general``: ``cond[o]`` lists operator ``o``'s conditional
    effects as ``(condition, add, delete)`` sets (they fire where the condition holds in the state
    the operator is applied in; an add wins over a delete of the same fact), and ``axioms``
    derives the derived facts (``derived``: their ids and those of their "not" facts) of each
    state. ``successor`` applies an operator under these semantics.
    """

    __slots__ = ("facts", "init", "goal", "names", "args", "costs", "pre", "add", "dele", "schema_of", "stats",
                 "cond", "conflicts", "axioms", "derived", "neg_of", "general")

    def __init__(self, facts, init, goal, names, args, costs, pre, add, dele, schema_of, stats=None,
                 cond=None, conflicts=None, axioms=None, derived=frozenset(), neg_of=None) -> None:
        self.facts: list[tuple[Fact, bool]] = facts
        self.init: frozenset[int] = init
        self.goal: frozenset[int] = goal
        self.names: list[str] = names
        self.args: list[tuple[str, ...]] = args
        self.costs: list[float] = costs
        self.pre: list[frozenset[int]] = pre
        self.add: list[frozenset[int]] = add
        self.dele: list[frozenset[int]] = dele
        self.schema_of: list[Schema] = schema_of
        self.stats: dict[str, float] = {} if stats is None else stats
        self.cond: list[tuple] | None = cond
        self.conflicts: list[tuple] | None = conflicts
        self.axioms: AxiomEvaluator | None = axioms
        self.derived: frozenset[int] = derived
        self.neg_of: dict[int, int] = {} if neg_of is None else neg_of  # fact -> its "not" fact
        self.general = cond is not None or axioms is not None

    @property
    def num_ops(self) -> int:
        return len(self.names)

    def applicable(self, state: frozenset[int], o: int) -> bool:
        return self.pre[o] <= state

    def successor(self, state: frozenset[int], o: int) -> frozenset[int]:
        """The state reached by applying operator ``o`` in ``state``."""
        cond = self.cond[o] if self.cond is not None else ()
        if not cond:
            new = (state - self.dele[o]) | self.add[o]
        else:
            add = set(self.add[o])
            dele = set(self.dele[o])
            for c, a, d in cond:
                if c <= state:
                    add.update(a)
                    dele.update(d)
            new_set = set(state)
            new_set.difference_update(dele)
            new_set.update(add)
            for f, nf in self.conflicts[o]:  # type: ignore[index]
                if f in new_set:
                    new_set.discard(nf)
            new = frozenset(new_set)
        if self.axioms is not None:
            new = self.axioms.closure(new - self.derived)
        return new

    def signature(self, o: int) -> str:
        return f"{self.names[o]}({', '.join(self.args[o])})"


class GroundingFailure:
    """The goal cannot be reached even in the relaxed problem; ``reason`` says why."""

    __slots__ = ("reason", "unreachable", "negated")

    def __init__(self, reason: str, unreachable: tuple[Fact, ...] = (), negated: tuple[Fact, ...] = ()) -> None:
        self.reason = reason
        self.unreachable = unreachable
        self.negated = negated


def parse_signature(sig: object) -> tuple[str, tuple[str, ...]]:
    """Normalise a ground step signature: ``"Name(a, b)"``, ``(name, args)`` or a step object."""
    if isinstance(sig, str):
        from logos_shared.facts import Fact

        try:
            f = Fact.parse(sig)
        except ValueError as exc:
            raise PlanningModelError(f"not a ground step signature: {sig!r}") from exc
        return f.predicate, f.args
    if isinstance(sig, tuple) and len(sig) == 2 and isinstance(sig[0], str):
        return sig[0], tuple(sig[1])
    schema = getattr(sig, "schema", None)
    args = getattr(sig, "args", None)
    if isinstance(schema, str) and args is not None:
        return schema, tuple(args)
    raise PlanningModelError(f"not a ground step signature: {sig!r}")


class _FactStore:
    """Facts by predicate with per-position indexes; append-only."""

    __slots__ = ("lists", "members", "index")

    def __init__(self) -> None:
        self.lists: dict[str, list[tuple[str, ...]]] = {}
        self.members: dict[str, set[tuple[str, ...]]] = {}
        self.index: dict[tuple[str, int, str], list[tuple[str, ...]]] = {}

    def add(self, pred: str, args: tuple[str, ...]) -> bool:
        mem = self.members.get(pred)
        if mem is None:
            mem = self.members[pred] = set()
            self.lists[pred] = []
        if args in mem:
            return False
        mem.add(args)
        self.lists[pred].append(args)
        index = self.index
        for i, a in enumerate(args):
            key = (pred, i, a)
            lst = index.get(key)
            if lst is None:
                index[key] = [args]
            else:
                lst.append(args)
        return True

    def has(self, pred: str, args: tuple[str, ...]) -> bool:
        mem = self.members.get(pred)
        return mem is not None and args in mem


_EMPTY: list = []


class _SchemaGrounder:
    """Join plan for one schema: compiled literal steps, one ordering per seed literal."""

    def __init__(self, schema: Schema, index: ModelIndex, static_preds: set[str]) -> None:
        self.schema = schema
        self.number = 0
        params = [p.name for p in schema.parameters]
        self.params = params
        self.pidx = {p: i for i, p in enumerate(params)}
        self.domains = [index.member_sets[p.type] for p in schema.parameters]
        self.domain_lists = [index.members[p.type] for p in schema.parameters]
        pos = list(dict.fromkeys(schema.requires))
        self.literals = pos
        self.fluent_positions = [i for i, f in enumerate(pos) if f.predicate not in static_preds]
        self.static_preds = static_preds
        self.bound_by_pre = set()
        for f in pos:
            for a in f.args:
                if a.startswith("?"):
                    self.bound_by_pre.add(self.pidx[a])
        self.free = [i for i in range(len(params)) if i not in self.bound_by_pre]
        self.constraints_distinct = [tuple(self._term(a) for a in pair) for pair in schema.distinct]
        self.constraints_equal = [tuple(self._term(a) for a in pair) for pair in schema.equal]
        self.neg_static = [
            (f.predicate, tuple(self._term(a) for a in f.args))
            for f in schema.requires_not
            if f.predicate in static_preds
        ]
        self._orders: dict[int | None, list] = {}

    def _term(self, a: str) -> tuple[bool, object]:
        return (True, self.pidx[a]) if a.startswith("?") else (False, a)

    def order(self, seed: int | None) -> list:
        """Compile the join steps with literal ``seed`` first (``None``: greedy from scratch)."""
        cached = self._orders.get(seed)
        if cached is not None:
            return cached
        remaining = list(range(len(self.literals)))
        bound: set[int] = set()
        steps = []
        if seed is not None:
            remaining.remove(seed)
            steps.append(self._compile(seed, bound))
        while remaining:
            def score(i: int) -> tuple:
                f = self.literals[i]
                args = f.args
                nb = sum(1 for a in args if not a.startswith("?") or self.pidx[a] in bound)
                full = nb == len(args)
                return (not full, -nb, f.predicate not in self.static_preds, i)

            best = min(remaining, key=score)
            remaining.remove(best)
            steps.append(self._compile(best, bound))
        self._orders[seed] = steps
        return steps

    def _compile(self, li: int, bound: set[int]) -> tuple:
        f = self.literals[li]
        checks = []  # (pos, kind, value): kind 0 constant, 1 bound param, 2 bind param
        full = True
        key_pos = -1
        before = set(bound)
        for pos_i, a in enumerate(f.args):
            if not a.startswith("?"):
                checks.append((pos_i, 0, a))
                if key_pos < 0:
                    key_pos = pos_i
            else:
                pi = self.pidx[a]
                if pi in bound:
                    checks.append((pos_i, 1, pi))
                    if key_pos < 0 and pi in before:
                        key_pos = pos_i
                else:
                    full = False
                    checks.append((pos_i, 2, pi))
                    bound.add(pi)  # later occurrences in the same literal become checks
        # a parameter repeated within the literal is bound by its first occurrence, checked after
        return (f.predicate, tuple(checks), full, key_pos)

    def ground(self, store: _FactStore, seed: int | None, seed_facts: list, emit) -> None:
        steps = self.order(seed)
        binding: list = [None] * len(self.params)
        n = len(steps)
        domains = self.domains

        def rec(k: int) -> None:
            if k == n:
                self._finish(binding, emit)
                return
            pred, checks, full, key_pos = steps[k]
            if full:
                tup = tuple(val if kind == 0 else binding[val] for _, kind, val in checks)
                if store.has(pred, tup):
                    rec(k + 1)
                return
            if k == 0 and seed is not None:
                cands = seed_facts
            elif key_pos >= 0:
                kind, val = checks[key_pos][1], checks[key_pos][2]
                v = val if kind == 0 else binding[val]
                cands = store.index.get((pred, key_pos, v), _EMPTY)
            else:
                cands = store.lists.get(pred, _EMPTY)
            newly: list[int] = []
            for tup in cands:
                ok = True
                for pos_i, kind, val in checks:
                    x = tup[pos_i]
                    if kind == 0:
                        if x != val:
                            ok = False
                            break
                    elif kind == 1:
                        if binding[val] != x:
                            ok = False
                            break
                    else:
                        if x not in domains[val]:
                            ok = False
                            break
                        binding[val] = x
                        newly.append(val)
                if ok:
                    rec(k + 1)
                for pi in newly:
                    binding[pi] = None
                newly.clear()

        rec(0)

    def _finish(self, binding: list, emit) -> None:
        if self.free:
            choices = [self.domain_lists[i] for i in self.free]
            for combo in itertools.product(*choices):
                for i, v in zip(self.free, combo):
                    binding[i] = v
                self._check_emit(binding, emit)
            for i in self.free:
                binding[i] = None
        else:
            self._check_emit(binding, emit)

    def _check_emit(self, binding: list, emit) -> None:
        for (pa, a), (pb, b) in self.constraints_distinct:
            va = binding[a] if pa else a
            vb = binding[b] if pb else b
            if va == vb:
                return
        for (pa, a), (pb, b) in self.constraints_equal:
            va = binding[a] if pa else a
            vb = binding[b] if pb else b
            if va != vb:
                return
        emit(self, tuple(binding))

    def neg_static_ok(self, args: tuple[str, ...], static: _FactStore) -> bool:
        for pred, terms in self.neg_static:
            tup = tuple(args[v] if p else v for p, v in terms)
            if static.has(pred, tup):
                return False
        return True


def _inst(f: Fact, pidx: dict[str, int], args: tuple[str, ...]) -> Fact:
    return f.__class__(f.predicate, tuple(args[pidx[a]] if a.startswith("?") else a for a in f.args))


def ground(
    model: DomainModel,
    goal: Goal,
    *,
    exclude_actions: Iterable[object] = (),
    exclude_schemas: Iterable[str] = (),
    index: ModelIndex | None = None,
    deadline: float | None = None,
) -> Task | GroundingFailure:
    """Check the model and goal, then ground them into a ``Task`` (or say why the goal is
    relaxed-unreachable). Raises ``PlanningModelError`` on a malformed model or goal, and
    ``GroundingInterrupted`` once ``time.perf_counter()`` passes ``deadline``."""
    idx = index if index is not None else ModelIndex(model)
    idx.check_goal(goal)
    excluded_schemas = set(exclude_schemas)
    for name in excluded_schemas:
        if name not in idx.schemas:
            raise PlanningModelError(f"cannot exclude unknown schema {name!r}")
    excluded_actions = {parse_signature(s) for s in exclude_actions}
    schemas = [s for s in model.schemas if s.name not in excluded_schemas]
    # conditional effects and axioms are grounded like schemas; ``owner`` links an effect rule
    # to the schema it belongs to
    effect_rules = [(e, i) for i, s in enumerate(schemas) for e in getattr(s, "conditional", ())]
    axiom_rules = list(getattr(model, "axioms", ()))
    general = bool(effect_rules or axiom_rules)
    rules = schemas + [e for e, _ in effect_rules] + axiom_rules
    owner = [i for _, i in effect_rules]

    fluent_preds: set[str] = set()
    for s in rules:
        for f in s.causes:
            fluent_preds.add(f.predicate)
        for f in s.deletes:
            fluent_preds.add(f.predicate)
    static_preds = set(idx.arity) - fluent_preds

    init_facts = list(dict.fromkeys(model.facts))
    static = _FactStore()
    for f in init_facts:
        if f.predicate in static_preds:
            static.add(f.predicate, f.args)

    # ---- relaxed reachability fixpoint (semi-naive) ----
    store = _FactStore()  # every reached fact, static ones included
    for f in init_facts:
        store.add(f.predicate, f.args)
    grounders = [_SchemaGrounder(s, idx, static_preds) for s in rules]
    for i, g in enumerate(grounders):
        g.number = i
    actions: dict[tuple[int, tuple[str, ...]], None] = {}
    pending: list[tuple[str, tuple[str, ...]]] = []
    clock = time.perf_counter
    if deadline is not None and clock() > deadline:
        raise GroundingInterrupted()

    calls = [0]

    def emit(g: _SchemaGrounder, args: tuple[str, ...]) -> None:
        if deadline is not None:
            calls[0] += 1
            if not calls[0] & 1023 and clock() > deadline:
                raise GroundingInterrupted()
        key = (g.number, args)
        if key in actions:
            return
        if (g.schema.name, args) in excluded_actions:
            return
        if not g.neg_static_ok(args, static):
            return
        actions[key] = None
        pidx = g.pidx
        for f in g.schema.causes:
            fa = tuple(args[pidx[a]] if a.startswith("?") else a for a in f.args)
            if not store.has(f.predicate, fa):
                pending.append((f.predicate, fa))

    # round 0: full join against the initial state
    for g in grounders:
        g.ground(store, None, _EMPTY, emit)
    rounds = 1
    while pending:
        delta: dict[str, list[tuple[str, ...]]] = {}
        for pred, fa in pending:
            if store.add(pred, fa):
                delta.setdefault(pred, []).append(fa)
        pending = []
        if not delta:
            break
        rounds += 1
        if deadline is not None and clock() > deadline:
            raise GroundingInterrupted()
        for g in grounders:
            for li in g.fluent_positions:
                facts = delta.get(g.literals[li].predicate)
                if facts:
                    g.ground(store, li, facts, emit)

    # ---- goal reachability ----
    init_set = set(init_facts)
    unreachable = [f for f in goal.facts if not store.has(f.predicate, f.args)]
    # a negated goal fact that holds now needs a reachable action deleting it
    deletable: set[Fact] = set()
    ground_list = [(grounders[gi], args) for gi, args in actions]
    if goal.facts_not:
        for g, args in ground_list:
            if g.schema.deletes:
                causes = {_inst(f, g.pidx, args) for f in g.schema.causes}
                for f in g.schema.deletes:
                    gf = _inst(f, g.pidx, args)
                    if gf not in causes:
                        deletable.add(gf)
    undeletable = [f for f in goal.facts_not if f in init_set and f not in deletable]
    if unreachable or undeletable:
        return GroundingFailure(
            _unreachable_reason(unreachable, undeletable, idx, model, excluded_schemas, excluded_actions),
            tuple(unreachable),
            tuple(undeletable),
        )
    if general:
        n_schemas = len(schemas)
        n_effects = len(effect_rules)
        return _build_general(model, goal, grounders, list(actions), n_schemas, n_effects, owner, static_preds, store,
                              init_facts, rounds, deadline)

    # ---- build the integer task ----
    ids = _FactIds()
    fact_id, facts, fid = ids.ids, ids.facts, ids.id

    reached = lambda f: store.has(f.predicate, f.args)  # noqa: E731
    # negated fluent facts that matter: in negative preconditions (reachable fact) or negative goals
    neg_needed: dict[Fact, None] = {}  # ordered: fact ids must not depend on string hashing
    for g, args in ground_list:
        for f in g.schema.requires_not:
            if f.predicate not in static_preds:
                gf = _inst(f, g.pidx, args)
                if reached(gf):
                    neg_needed[gf] = None
    for f in goal.facts_not:
        if reached(f):
            neg_needed[f] = None

    names: list[str] = []
    oargs: list[tuple[str, ...]] = []
    costs: list[float] = []
    pres: list[frozenset[int]] = []
    adds: list[frozenset[int]] = []
    dels: list[frozenset[int]] = []
    schema_of: list[Schema] = []
    for k, (g, args) in enumerate(ground_list):
        _check_deadline(deadline, k)
        s = g.schema
        pidx = g.pidx
        pre = []
        for f in s.requires:
            if f.predicate not in static_preds:
                pre.append(fid(_inst(f, pidx, args)))
        for f in s.requires_not:
            if f.predicate not in static_preds:
                gf = _inst(f, pidx, args)
                if gf in neg_needed:
                    pre.append(fid(gf, False))
        add_f = dict.fromkeys(_inst(f, pidx, args) for f in s.causes)
        del_f = [f for f in dict.fromkeys(_inst(f, pidx, args) for f in s.deletes) if f not in add_f]
        add = {fid(f): None for f in add_f}
        dele = {}
        for f in del_f:
            if reached(f):
                dele[fid(f)] = None
            if f in neg_needed:
                add[fid(f, False)] = None
        for f in add_f:
            if f in neg_needed:
                dele[fid(f, False)] = None
        if set(add) <= set(pre) and not dele:
            continue  # changes nothing
        names.append(s.name)
        oargs.append(_out_args(s, args))
        costs.append(_cost(s, args, g.pidx, model))
        pres.append(frozenset(pre))
        adds.append(frozenset(add))
        dels.append(frozenset(dele))
        schema_of.append(s)

    init = set()
    for f in init_facts:
        if f.predicate not in static_preds:
            init.add(fid(f))
    for f in neg_needed:
        if f not in init_set:
            init.add(fid(f, False))
    goal_ids = set()
    for f in goal.facts:
        if f.predicate in static_preds:
            continue  # holds (it was reachable, so it is in the initial state)
        goal_ids.add(fid(f))
    for f in goal.facts_not:
        if f in neg_needed:
            goal_ids.add(fid(f, False))

    task = Task(
        facts=facts,
        init=frozenset(init),
        goal=frozenset(goal_ids),
        names=names,
        args=oargs,
        costs=costs,
        pre=pres,
        add=adds,
        dele=dels,
        schema_of=schema_of,
    )
    task = _prune_unreachable(task)
    if task is None:
        return GroundingFailure("the goal is unreachable even ignoring delete effects (negative preconditions block it)")
    task.stats["grounding_rounds"] = rounds
    return task


class _FactIds:
    """Integer ids of ``(fact, positive)`` pairs, in the order first asked for."""

    __slots__ = ("ids", "facts")

    def __init__(self) -> None:
        self.ids: dict[tuple[Fact, bool], int] = {}
        self.facts: list[tuple[Fact, bool]] = []

    def id(self, f: Fact, positive: bool = True) -> int:
        key = (f, positive)
        i = self.ids.get(key)
        if i is None:
            i = self.ids[key] = len(self.facts)
            self.facts.append(key)
        return i


class GroundingInterrupted(Exception):
    """Grounding passed its deadline."""


def _out_args(s: Schema, args: tuple[str, ...]) -> tuple[str, ...]:
    k = getattr(s, "out_arity", None)
    return args if k is None else args[:k]


def _cost(s: Schema, args: tuple[str, ...], pidx: dict[str, int], model: DomainModel) -> float:
    terms = getattr(s, "cost_terms", ())
    if not terms:
        return float(s.cost)
    values = model.values
    total = 0.0
    for term in terms:
        if isinstance(term, tuple):
            key = (term[0], tuple(args[pidx[a]] if a.startswith("?") else a for a in term[1]))
            value = values.get(key)
            if value is None:
                raise PlanningModelError(
                    f"action {s.name}({', '.join(_out_args(s, args))}) costs ({key[0]} {' '.join(key[1])}), "
                    "which the problem's :init does not give")
            total += value
        else:
            total += term
    return total


class AxiomEvaluator:
    """Derived facts of a state: the stratified fixpoint of the ground axioms.

    ``strata`` lists, lowest first, ``(rules, heads_of, nots)``: ``rules`` are ``(head, body)``
    pairs of fact ids, ``heads_of`` maps a fact to the rules of this stratum whose body holds it,
    and ``nots`` pairs each derived fact of the stratum with its "not" fact (for the strata above).
    """

    __slots__ = ("strata", "plans")

    def __init__(self, strata: list[tuple[list[tuple[int, tuple[int, ...]]], dict[int, list[int]], list]]) -> None:
        self.strata = strata
        # per stratum: the rules' heads, their body sizes, the rules with an empty body, and the
        # facts some body tests (only those are counted against the rules)
        self.plans = [([h for h, _ in rules], [len(b) for _, b in rules], [i for i, (_, b) in enumerate(rules) if not b],
                       frozenset(rules_of), rules_of, nots) for rules, rules_of, nots in strata]

    def closure(self, base: frozenset[int]) -> frozenset[int]:
        cur = set(base)
        for heads, sizes, empty, tested, rules_of, nots in self.plans:
            unsat = sizes.copy()
            ready = list(empty)
            for f in tested.intersection(cur):
                for i in rules_of[f]:
                    c = unsat[i] - 1
                    unsat[i] = c
                    if not c:
                        ready.append(i)
            queue = []
            for i in ready:
                head = heads[i]
                if head not in cur:
                    cur.add(head)
                    queue.append(head)
            while queue:
                f = queue.pop()
                for i in rules_of.get(f, ()):
                    c = unsat[i] - 1
                    unsat[i] = c
                    if not c:
                        head = heads[i]
                        if head not in cur:
                            cur.add(head)
                            queue.append(head)
            for f, nf in nots:
                if f not in cur:
                    cur.add(nf)
        return frozenset(cur)


def _strata(rules: list[Schema], derived: set[str]) -> dict[str, int]:
    """The stratum of each derived predicate: at least those of the derived predicates its rules
    use positively, above those they use negatively."""
    level = dict.fromkeys(derived, 0)
    for _ in range(len(derived) + 1):
        changed = False
        for r in rules:
            head = r.causes[0].predicate
            need = level[head]
            for f in r.requires:
                if f.predicate in level:
                    need = max(need, level[f.predicate])
            for f in r.requires_not:
                if f.predicate in level:
                    need = max(need, level[f.predicate] + 1)
            if need > level[head]:
                if need > len(derived):
                    raise PlanningModelError(f"the derived predicates are not stratified (through {head!r})")
                level[head] = need
                changed = True
        if not changed:
            return level
    raise PlanningModelError("the derived predicates are not stratified")


def _check_deadline(deadline: float | None, k: int) -> None:
    if deadline is not None and not k & 1023 and time.perf_counter() > deadline:
        raise GroundingInterrupted()


def _build_general(model, goal, grounders, instances, n_schemas, n_effects, owner, static_preds, store,
                   init_facts, rounds, deadline=None) -> Task | GroundingFailure:
    """The integer task of a model with conditional effects or axioms (see ``Task``)."""
    ids = _FactIds()
    fact_id, facts, fid = ids.ids, ids.facts, ids.id

    def reached(f: Fact) -> bool:
        return store.has(f.predicate, f.args)

    derived_preds = set(getattr(model, "derived", ())) | {r.schema.causes[0].predicate
                                                         for r in grounders[n_schemas + n_effects:]}
    ops: list[tuple[_SchemaGrounder, tuple[str, ...]]] = []
    effects_of: dict[tuple[int, tuple[str, ...]], list[tuple[_SchemaGrounder, tuple[str, ...]]]] = {}
    axioms: list[tuple[_SchemaGrounder, tuple[str, ...]]] = []
    for gi, args in instances:
        g = grounders[gi]
        if gi < n_schemas:
            ops.append((g, args))
        elif gi < n_schemas + n_effects:
            o = owner[gi - n_schemas]
            effects_of.setdefault((o, args[: g.schema.owner_arity]), []).append((g, args))
        else:
            axioms.append((g, args))

    # literals: a fluent fact never reached is always false; its negation always holds
    def literals(pos, neg, pidx, args) -> list[int] | None:
        out = []
        for f in pos:
            if f.predicate in static_preds:
                continue
            gf = _inst(f, pidx, args)
            if not reached(gf):
                return None
            out.append(fid(gf))
        for f in neg:
            if f.predicate in static_preds:
                continue
            gf = _inst(f, pidx, args)
            if reached(gf):
                out.append(fid(gf, False))
        return out

    # negative fluent literals get "not" facts that the operators keep up to date; those of
    # derived facts are set by the axioms
    names, oargs, costs, pres, adds, dels, schema_of, conds, conflicts = [], [], [], [], [], [], [], [], []
    built = []
    for k, (g, args) in enumerate(ops):
        _check_deadline(deadline, k)
        s = g.schema
        pre = literals(s.requires, s.requires_not, g.pidx, args)
        if pre is None:
            continue
        add = {fid(_inst(f, g.pidx, args)) for f in s.causes}
        dele = {fid(_inst(f, g.pidx, args)) for f in s.deletes if reached(_inst(f, g.pidx, args))}
        cond = []
        for e, eargs in effects_of.get((g.number, args), ()):
            r = e.schema
            c = literals(r.cond_requires, r.cond_requires_not, e.pidx, eargs)
            if c is None:
                continue
            a = {fid(_inst(f, e.pidx, eargs)) for f in r.causes}
            d = {fid(_inst(f, e.pidx, eargs)) for f in r.deletes if reached(_inst(f, e.pidx, eargs))}
            if not c:
                add |= a
                dele |= d
            else:
                cond.append((frozenset(c), a, d))
        built.append((g, args, pre, add, dele, cond))
    axiom_list = []
    for k, (g, args) in enumerate(axioms):
        _check_deadline(deadline, k)
        body = literals(g.schema.requires, g.schema.requires_not, g.pidx, args)
        if body is None:
            continue
        axiom_list.append((g, fid(_inst(g.schema.causes[0], g.pidx, args)), body))
    goal_ids = []
    for f in goal.facts:
        if f.predicate not in static_preds:
            goal_ids.append(fid(f))
    for f in goal.facts_not:
        if f.predicate not in static_preds and reached(f):
            goal_ids.append(fid(f, False))

    # every "not" fact now has an id; link fluents to them
    neg_of: dict[int, int] = {}
    for (f, positive), i in list(fact_id.items()):
        if not positive:
            neg_of[fid(f)] = i
    derived_ids = {i for i, (f, _) in enumerate(facts) if f.predicate in derived_preds}
    for k, (g, args, pre, add, dele, cond) in enumerate(built):
        _check_deadline(deadline, k)
        s = g.schema
        conflict_facts = set(add) & set(dele)
        for c, a, d in cond:
            conflict_facts |= (a | add) & (d | dele)
        for c, a, d in cond:
            for f in list(d):
                if f in neg_of:
                    a.add(neg_of[f])
            for f in list(a):
                if f in neg_of:
                    d.add(neg_of[f])
        add_n = set(add)
        dele_n = set(dele) - add
        for f in dele_n:
            if f in neg_of:
                add_n.add(neg_of[f])
        for f in add:
            if f in neg_of:
                dele_n.add(neg_of[f])
        names.append(s.name)
        oargs.append(_out_args(s, args))
        costs.append(_cost(s, args, g.pidx, model))
        pres.append(frozenset(pre))
        adds.append(frozenset(add_n))
        dels.append(frozenset(dele_n))
        schema_of.append(s)
        conds.append(tuple((c, frozenset(a), frozenset(d)) for c, a, d in cond))
        conflicts.append(tuple((f, neg_of[f]) for f in conflict_facts if f in neg_of))

    evaluator = None
    if axiom_list:
        level = _strata([g.schema for g, _, _ in axiom_list], derived_preds)
        n_strata = max(level.values(), default=0) + 1
        strata_rules: list[list] = [[] for _ in range(n_strata)]
        for g, head, body in axiom_list:
            strata_rules[level[g.schema.causes[0].predicate]].append((head, tuple(dict.fromkeys(body))))
        strata = []
        for k, rs in enumerate(strata_rules):
            rules_of: dict[int, list[int]] = {}
            heads = set()
            for i, (head, body) in enumerate(rs):
                heads.add(head)
                for f in body:
                    rules_of.setdefault(f, []).append(i)
            nots = [(f, neg_of[f]) for f in sorted(heads) if f in neg_of]
            strata.append((rs, rules_of, nots))
        # a derived fact no rule can derive is always false
        all_heads = {head for _, head, _ in axiom_list}
        always_false = [(f, nf) for f, nf in neg_of.items() if f in derived_ids and f not in all_heads]
        if always_false:
            strata[0][2].extend(always_false)
        evaluator = AxiomEvaluator(strata)
    elif any(f in derived_ids for f in neg_of):
        evaluator = AxiomEvaluator([([], {}, [(f, nf) for f, nf in neg_of.items() if f in derived_ids])])

    init = set()
    init_set = set(init_facts)
    for f in init_facts:
        if f.predicate not in static_preds:
            init.add(fid(f))
    for f_id, nf in neg_of.items():
        if f_id not in derived_ids and facts[f_id][0] not in init_set:
            init.add(nf)
    derived_all = frozenset(derived_ids | {neg_of[f] for f in derived_ids if f in neg_of})
    init_state = frozenset(init)
    if evaluator is not None:
        init_state = evaluator.closure(init_state)
    task = Task(
        facts=facts, init=init_state, goal=frozenset(goal_ids), names=names, args=oargs, costs=costs,
        pre=pres, add=adds, dele=dels, schema_of=schema_of, cond=conds, conflicts=conflicts,
        axioms=evaluator, derived=derived_all, neg_of=neg_of,
    )
    task.stats["grounding_rounds"] = rounds
    return task


def _prune_unreachable(task: Task) -> Task | None:
    """Second relaxed reachability pass over the integer task (now including "not" facts), then
    backward relevance from the goal."""
    n = task.num_ops
    pre_of: dict[int, list[int]] = {}
    count = [len(p) for p in task.pre]
    for o in range(n):
        for f in task.pre[o]:
            pre_of.setdefault(f, []).append(o)
    reached = set(task.init)
    queue = list(reached)
    live = [o for o in range(n) if count[o] == 0]
    for o in live:
        for a in task.add[o]:
            if a not in reached:
                reached.add(a)
                queue.append(a)
    while queue:
        f = queue.pop()
        for o in pre_of.get(f, ()):
            count[o] -= 1
            if count[o] == 0:
                live.append(o)
                for a in task.add[o]:
                    if a not in reached:
                        reached.add(a)
                        queue.append(a)
    if not task.goal <= reached:
        return None
    # backward relevance: an operator adding no fact that the goal can depend on is never needed
    # (negative preconditions are compiled into "not" facts, so deletes are covered as adds)
    relevant = set(task.goal)
    add_of: dict[int, list[int]] = {}
    for o in live:
        for a in task.add[o]:
            add_of.setdefault(a, []).append(o)
    useful: set[int] = set()
    queue = list(relevant)
    while queue:
        f = queue.pop()
        for o in add_of.get(f, ()):
            if o not in useful:
                useful.add(o)
                for p in task.pre[o]:
                    if p not in relevant:
                        relevant.add(p)
                        queue.append(p)
    if len(useful) == n:
        return task
    keep = sorted(useful)
    return Task(
        facts=task.facts,
        init=task.init,
        goal=task.goal,
        names=[task.names[o] for o in keep],
        args=[task.args[o] for o in keep],
        costs=[task.costs[o] for o in keep],
        pre=[task.pre[o] for o in keep],
        add=[task.add[o] for o in keep],
        dele=[task.dele[o] for o in keep],
        schema_of=[task.schema_of[o] for o in keep],
        stats=task.stats,
    )


def _could_cause(s: Schema, f: Fact, idx: ModelIndex, negative: bool) -> bool:
    effects = s.deletes if negative else s.causes
    for e in effects:
        if e.predicate != f.predicate or len(e.args) != len(f.args):
            continue
        binding: dict[str, str] = {}
        ok = True
        for a, v in zip(e.args, f.args):
            if a.startswith("?"):
                typ = next(p.type for p in s.parameters if p.name == a)
                if v not in idx.member_sets[typ] or binding.setdefault(a, v) != v:
                    ok = False
                    break
            elif a != v:
                ok = False
                break
        if ok:
            return True
    return False


def _unreachable_reason(
    unreachable: list[Fact],
    undeletable: list[Fact],
    idx: ModelIndex,
    model: DomainModel,
    excluded_schemas: set[str],
    excluded_actions: set,
) -> str:
    parts = []
    for f, negative in [(f, False) for f in unreachable] + [(f, True) for f in undeletable]:
        causers = [s.name for s in model.schemas if _could_cause(s, f, idx, negative)]
        verb = "deletes" if negative else "causes"
        what = f"goal fact not {f} is unachievable" if negative else f"goal fact {f} is unreachable"
        if not causers:
            parts.append(f"{what}: no schema {verb} it")
        elif all(c in excluded_schemas for c in causers):
            parts.append(f"{what}: every schema that {verb} it is excluded ({', '.join(causers)})")
        else:
            live = [c for c in causers if c not in excluded_schemas]
            extra = " (some groundings are excluded)" if excluded_actions else ""
            parts.append(f"{what}: no reachable grounding of {', '.join(live)} {verb} it{extra}")
    return "; ".join(parts)
