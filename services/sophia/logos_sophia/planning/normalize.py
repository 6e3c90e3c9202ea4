"""Compile parsed PDDL (``pddl``) into the planner's domain model.

Conditions are put in negation normal form, then in disjunctive normal form over literals:

* ``exists`` variables become extra parameters of the schema (the plan prints only the action's
  own parameters);
* a ``forall`` condition becomes the negation of a derived predicate over its free variables,
  defined by an axiom ``d(free) :- exists vars: not body`` (as Fast Downward does), so no
  universally quantified formula is ever expanded;
* a disjunction whose distribution would multiply the conjunctions beyond ``MAX_CONJUNCTIONS`` is
  likewise named by a derived predicate;
* an action with a disjunctive precondition becomes one schema per disjunct (``variant``).

Effects are split into blocks: the unconditional ones stay on the schema; each ``forall``/``when``
block becomes an ``EffectRule`` whose parameters are the schema's plus the block's quantified
variables, with the block's condition (in DNF, one rule per disjunct). Derived predicates
(``:derived``) become ``AxiomRule`` s. Parameters typed ``(either a b)`` are typed ``object`` and
guarded by a static predicate ``either_a_b`` that holds for the objects of those types.

A STRIPS action (a conjunction of literals, unconditional effects, a fixed cost) compiles to
exactly one ``Schema`` as before; only the light model types of ``_lite`` can carry the rest.

The compilation keeps the order of the declarations (objects, actions, initial facts, literals):
the search breaks ties by it. Effect blocks come in the order of the effect tree.
"""

from __future__ import annotations

from logos_sophia.planning.errors import PddlError, PddlUnsupported
from logos_sophia.planning.pddl import COST_FUNCTION, ROOT_TYPE, TRUE, PddlDomain, PddlProblem, has_action_costs

MAX_CONJUNCTIONS = 32
GOAL_PREDICATE = "goal-reached_"


def _vars_in(c: tuple, out: set[str]) -> None:
    k = c[0]
    if k == "lit":
        out.update(a for a in c[2] if a.startswith("?"))
    elif k == "eq":
        out.update(a for a in (c[1], c[2]) if a.startswith("?"))
    elif k in ("and", "or"):
        for x in c[1]:
            _vars_in(x, out)
    else:  # forall / exists: the bound variables are fresh names, never free outside
        _vars_in(c[2], out)


def _negate(c: tuple) -> tuple:
    """The negation of a formula in negation normal form, again in negation normal form."""
    k = c[0]
    if k == "lit":
        return ("lit", c[1], c[2], not c[3])
    if k == "eq":
        return ("eq", c[1], c[2], not c[3])
    if k == "and":
        return ("or", [_negate(x) for x in c[1]])
    if k == "or":
        return ("and", [_negate(x) for x in c[1]])
    return ("exists" if k == "forall" else "forall", c[1], _negate(c[2]))


def _subst(c: tuple, mapping: dict[str, str]) -> tuple:
    """Rename variables in a raw condition or effect tree (quantifiers shadow their variables)."""
    if not mapping:
        return c
    k = c[0]
    if k == "atom":
        return ("atom", c[1], tuple(mapping.get(a, a) for a in c[2]))
    if k == "=":
        return ("=", mapping.get(c[1], c[1]), mapping.get(c[2], c[2]))
    if k in ("and", "or"):
        return (k, [_subst(x, mapping) for x in c[1]])
    if k == "not":
        return ("not", _subst(c[1], mapping))
    if k in ("imply", "when"):
        return (k, _subst(c[1], mapping), _subst(c[2], mapping))
    if k in ("forall", "exists"):
        inner = {a: b for a, b in mapping.items() if a not in {v for v, _ in c[1]}}
        return (k, c[1], _subst(c[2], inner))
    if k == "cost":
        term = c[1]
        if isinstance(term, tuple):
            term = (term[0], tuple(mapping.get(a, a) for a in term[1]))
        return ("cost", term, c[2])
    raise AssertionError(k)


class _Block:
    __slots__ = ("variables", "condition", "adds", "dels")

    def __init__(self, variables: tuple, condition: tuple | None) -> None:
        self.variables = variables
        self.condition = condition
        self.adds: list[tuple] = []
        self.dels: list[tuple] = []


class _Compiler:
    def __init__(self, domain: PddlDomain, problem: PddlProblem, lite: bool) -> None:
        if lite:
            from logos_sophia.planning import _lite as t
            from logos_sophia.planning._lite import LiteFact as Fact
        else:
            from logos_shared import domain as t  # type: ignore[no-redef]
            from logos_shared.facts import Fact  # type: ignore[assignment]
        self.t = t
        self.Fact = Fact
        self.lite = lite
        self.domain = domain
        self.problem = problem
        self.fresh = 0
        types: dict[str, str | None] = {ROOT_TYPE: None}
        for name, parent in domain.types.items():
            if name != ROOT_TYPE:
                types[name] = parent
        for name, parent in list(types.items()):
            if parent is not None and parent not in types:
                types[parent] = ROOT_TYPE  # an undeclared parent type is a subtype of object
        self.types = types
        entities: dict[str, str] = {}
        for name, typ in list(domain.constants) + list(problem.objects):
            if typ not in types:
                raise PddlError(f"object {name!r} has undeclared type {typ!r}")
            entities[name] = typ
        self.entities = entities
        self.either: dict[str, tuple[str, ...]] = {}
        self.predicates: dict[str, tuple[str, ...]] = {}
        for name, params in domain.predicates.items():
            self.predicates[name] = tuple(self.model_type(t)[0] for _, t in params)
        self.derived = {d.predicate for d in domain.derived}
        for name in self.derived:
            if name not in self.predicates:
                raise PddlError(f"derived predicate {name!r} is not declared in :predicates")
        self.axioms: list = []
        self.hidden: set[str] = set()

    # ---- types ----
    def model_type(self, t: str | tuple[str, ...]) -> tuple[str, str | None]:
        """(type for the model, name of the either-predicate guarding it or None)."""
        if isinstance(t, str):
            return t, None
        if len(t) == 1:
            return t[0], None
        pname = "either_" + "_".join(sorted(set(t)))
        self.either[pname] = t
        return ROOT_TYPE, pname

    def typed(self, params, rename: bool) -> tuple[list[tuple[str, str]], list[tuple], dict[str, str]]:
        """Model-typed variables, their either-guards (raw atoms) and the renaming applied."""
        out, guards, mapping = [], [], {}
        seen = set()
        for name, t in params:
            if name in seen:
                raise PddlError(f"variable {name} is declared twice in one list")
            seen.add(name)
            new = name
            if rename:
                self.fresh += 1
                new = f"{name}_{self.fresh}"
                mapping[name] = new
            mt, guard = self.model_type(t)
            out.append((new, mt))
            if guard is not None:
                guards.append(("atom", guard, (new,)))
        return out, guards, mapping

    def note(self, construct: str, where: tuple) -> None:
        """A construct beyond STRIPS with a fixed cost: the HCG's domain model cannot hold it."""
        if not self.lite:
            raise PddlUnsupported(construct, "the HCG's domain model holds STRIPS schemas with a fixed cost, so "
                                  "it is not supported there; the command line (python -m logos_sophia.planning) "
                                  "plans this domain", *where)

    # ---- conditions ----
    def nnf(self, c: tuple, neg: bool = False) -> tuple:
        k = c[0]
        if k == "atom":
            return ("lit", c[1], c[2], not neg)
        if k == "=":
            return ("eq", c[1], c[2], not neg)
        if k == "not":
            return self.nnf(c[1], not neg)
        if k in ("and", "or"):
            kind = k if not neg else ("or" if k == "and" else "and")
            return (kind, [self.nnf(x, neg) for x in c[1]])
        if k == "imply":
            return self.nnf(("or", [("not", c[1]), c[2]]), neg)
        params, guards, mapping = self.typed(c[1], rename=True)
        body = _subst(c[2], mapping)
        if guards:
            body = ("imply", ("and", guards), body) if k == "forall" else ("and", [*guards, body])
        kind = k if not neg else ("exists" if k == "forall" else "forall")
        return (kind, params, self.nnf(body, neg))

    def dnf(self, c: tuple, env: dict[str, str]) -> list[tuple[tuple, tuple]]:
        """Conjunctions ``(literals, extra variables)`` whose disjunction is ``c``."""
        k = c[0]
        if k in ("lit", "eq"):
            return [((c,), ())]
        if k == "or":
            return [conj for x in c[1] for conj in self.dnf(x, env)]
        if k == "and":
            result: list[tuple[tuple, tuple]] = [((), ())]
            for x in c[1]:
                d = self.dnf(x, env)
                if len(d) > 1 and len(result) * len(d) > MAX_CONJUNCTIONS:
                    d = [((self.name_formula(x, env, "any"),), ())]
                result = [(a + b, va + vb) for a, va in result for b, vb in d]
            return result
        if k == "exists":
            inner = {**env, **dict(c[1])}
            return [(lits, tuple(c[1]) + vs) for lits, vs in self.dnf(c[2], inner)]
        # forall: not d(free), d(free) :- exists vars: not body
        return [((_negate(self.name_formula(_negate(c), env, "all")),), ())]

    def name_formula(self, c: tuple, env: dict[str, str], tag: str) -> tuple:
        """A derived predicate over the free variables of ``c`` that holds exactly where ``c``
        does; returns the positive literal."""
        used: set[str] = set()
        _vars_in(c, used)
        free = [(v, t) for v, t in env.items() if v in used]
        pred = ""
        while not pred or pred in self.predicates:  # a name the domain does not use
            self.fresh += 1
            pred = f"{tag}_{self.fresh}_"
        self.predicates[pred] = tuple(t for _, t in free)
        self.derived.add(pred)
        self.hidden.add(pred)
        self.add_axiom(pred, free, c, env)
        return ("lit", pred, tuple(v for v, _ in free), True)

    def add_axiom(self, pred: str, head: list[tuple[str, str]], body: tuple, env: dict[str, str]) -> None:
        inner = {**env, **dict(head)}
        for conj, extra in self.dnf(body, inner):
            split = self.split(conj)
            if split is None:
                continue
            pos, neg, equal, distinct = split
            params = [*head, *extra]
            self.axioms.append(self.t.AxiomRule(
                name=f"axiom:{pred}",
                parameters=tuple(self.t.Parameter(v, t) for v, t in params),
                requires=pos, requires_not=neg, equal=equal, distinct=distinct,
                causes=(self.Fact(pred, tuple(v for v, _ in head)),),
            ))

    def split(self, conj: tuple) -> tuple | None:
        """(positive facts, negative facts, equal pairs, distinct pairs) of a conjunction, or None
        when it is false (an equality between two different objects)."""
        pos, neg, equal, distinct = {}, {}, {}, {}
        for lit in conj:
            if lit[0] == "eq":
                a, b, positive = lit[1], lit[2], lit[3]
                if not a.startswith("?") and not b.startswith("?"):
                    if (a == b) != positive:
                        return None
                    continue
                (equal if positive else distinct)[(a, b)] = None
            else:
                f = self.Fact(lit[1], lit[2])
                (pos if lit[3] else neg)[f] = None
        if set(pos) & set(neg):
            return None
        return tuple(pos), tuple(neg), tuple(equal), tuple(distinct)

    # ---- effects ----
    @staticmethod
    def open_block(variables: tuple, cond: tuple | None, out: dict) -> _Block:
        """The block of effects under ``variables`` and ``cond``, made where its ``forall`` or
        ``when`` begins (so blocks keep the order of the effect tree, whatever order its atoms
        and nested blocks are written in)."""
        key = (variables, id(cond))
        block = out.get(key)
        if block is None:
            block = out[key] = _Block(variables, cond)
        return block

    def blocks(self, e: tuple, variables: tuple, cond: tuple | None, out: dict, costs: list) -> None:
        k = e[0]
        if k == "and":
            for x in e[1]:
                self.blocks(x, variables, cond, out, costs)
        elif k in ("atom", "not"):
            block = self.open_block(variables, cond, out)
            atom = e if k == "atom" else e[1]
            if atom[1] in self.derived:
                raise PddlError(f"derived predicate {atom[1]!r} cannot be changed by an effect")
            (block.adds if k == "atom" else block.dels).append(atom)
        elif k == "forall":
            params, guards, mapping = self.typed(e[1], rename=True)
            body = _subst(e[2], mapping)
            if guards:
                cond = ("and", [*guards] + ([cond] if cond is not None else []))
            self.open_block(variables + tuple(params), cond, out)
            self.blocks(body, variables + tuple(params), cond, out, costs)
        elif k == "when":
            both = e[1] if cond is None else ("and", [cond, e[1]])
            self.open_block(variables, both, out)
            self.blocks(e[2], variables, both, out, costs)
        elif k == "cost":
            costs.append(e)

    # ---- actions ----
    def actions(self, general_cost: bool) -> list:
        t = self.t
        schemas = []
        names = set()
        for act in self.domain.actions:
            if act.name in names:
                raise PddlError(f"action {act.name!r} is declared twice")
            names.add(act.name)
            params, guards, _ = self.typed(act.parameters, rename=False)
            env = dict(params)
            pre = self.nnf(("and", [*guards, act.precondition]))
            axioms_before = len(self.axioms)
            conjs = self.dnf(pre, env)
            if len(self.axioms) > axioms_before:
                self.note("universal precondition", (act.line, act.col))
            raw_blocks: dict = {}
            costs: list = []
            self.open_block((), None, raw_blocks)
            self.blocks(act.effect, (), None, raw_blocks, costs)
            terms = []
            for _, term, _place in costs:
                if isinstance(term, tuple):
                    _check_function(self.domain, term, act.name)
                terms.append(term)
            plain = [b for b in raw_blocks.values() if not b.variables and b.condition is None]
            adds = [self.Fact(a[1], a[2]) for b in plain for a in b.adds]
            dels = [self.Fact(a[1], a[2]) for b in plain for a in b.dels]
            quantified = [b for b in raw_blocks.values() if (b.variables or b.condition is not None)
                          and (b.adds or b.dels)]
            fixed = all(not isinstance(x, tuple) for x in terms)
            cost = float(sum(terms)) if fixed and general_cost else (1.0 if not general_cost else 0.0)
            if len(conjs) > 1:
                self.note("disjunctive precondition", (act.line, act.col))
            if quantified:
                self.note("conditional or quantified effect", (act.line, act.col))
            if not fixed:
                self.note("action cost from a function", (act.line, act.col))
            for variant, (conj, extra) in enumerate(conjs):
                split = self.split(conj)
                if split is None:
                    continue
                if extra:
                    self.note("existential precondition", (act.line, act.col))
                pos, neg, equal, distinct = split
                rule_params = [*params, *extra]
                kw = {}
                if self.lite:
                    kw = dict(out_arity=len(params), variant=variant, cost_terms=tuple(terms) if not fixed else (),
                              conditional=self.effect_rules(act.name, rule_params, pos, neg, equal, distinct,
                                                            quantified))
                schemas.append(t.Schema(
                    name=act.name,
                    parameters=tuple(t.Parameter(v, ty) for v, ty in rule_params),
                    requires=pos, requires_not=neg,
                    causes=tuple(dict.fromkeys(adds)), deletes=tuple(dict.fromkeys(dels)),
                    distinct=distinct, equal=equal, cost=cost, **kw,
                ))
        return schemas

    def effect_rules(self, name, rule_params, pos, neg, equal, distinct, blocks) -> tuple:
        t = self.t
        rules = []
        for block in blocks:
            env = {**dict(rule_params), **dict(block.variables)}
            cond = self.nnf(block.condition) if block.condition is not None else TRUE
            for conj, extra in self.dnf(cond, env):
                split = self.split(conj)
                if split is None:
                    continue
                cpos, cneg, cequal, cdistinct = split
                params = [*rule_params, *block.variables, *extra]
                rules.append(t.EffectRule(
                    name=f"{name}:effect",
                    parameters=tuple(t.Parameter(v, ty) for v, ty in params),
                    requires=tuple(dict.fromkeys(pos + cpos)),
                    requires_not=tuple(dict.fromkeys(neg + cneg)),
                    distinct=tuple(dict.fromkeys(distinct + cdistinct)),
                    equal=tuple(dict.fromkeys(equal + cequal)),
                    cond_requires=cpos, cond_requires_not=cneg,
                    causes=tuple(dict.fromkeys(self.Fact(a[1], a[2]) for a in block.adds)),
                    deletes=tuple(dict.fromkeys(self.Fact(a[1], a[2]) for a in block.dels)),
                    owner_arity=len(rule_params),
                ))
        return tuple(rules)

    # ---- the whole model ----
    def compile(self):
        t, Fact = self.t, self.Fact
        general_cost = has_action_costs(self.domain)
        for d in self.domain.derived:
            self.note("derived predicate", (d.line, d.col))
            head, guards, _ = self.typed(d.parameters, rename=False)
            if len(head) != len(self.predicates[d.predicate]):
                raise PddlError(f"derived predicate {d.predicate!r} has {len(head)} parameters, "
                                f"its declaration {len(self.predicates[d.predicate])}")
            body = self.nnf(("and", [*guards, d.condition]))
            self.add_axiom(d.predicate, head, body, {})
        schemas = self.actions(general_cost)

        goal_tree = self.nnf(self.problem.goal)
        goal_conjs = self.dnf(goal_tree, {})
        goal_pos: tuple = ()
        goal_neg: tuple = ()
        split = self.split(goal_conjs[0][0]) if len(goal_conjs) == 1 and not goal_conjs[0][1] else None
        if split is not None:
            goal_pos, goal_neg, _, _ = split
        else:
            self.note("disjunctive or quantified goal", (None, None))
            head = GOAL_PREDICATE
            while head in self.predicates:
                head += "_"
            self.predicates[head] = ()
            self.derived.add(head)
            self.hidden.add(head)
            self.add_axiom(head, [], goal_tree, {})
            goal_pos, goal_neg = (Fact(head, ()),), ()
        if self.axioms:
            self.note("quantified goal", (None, None))

        for pred, _ in self.problem.init:
            if pred in self.derived:
                raise PddlError(f"derived predicate {pred!r} cannot be given in :init")
        facts = list(dict.fromkeys(Fact(p, a) for p, a in self.problem.init))
        predicates = [t.Predicate(n, tuple(t.Parameter(f"?a{k}", ty) for k, ty in enumerate(ps)))
                      for n, ps in self.predicates.items()]
        ancestors = self.ancestors()
        for pname, members in self.either.items():
            if pname in self.predicates:
                raise PddlError(f"predicate name {pname!r} clashes with the compiled (either ...) type")
            predicates.append(t.Predicate(pname, (t.Parameter("?x", ROOT_TYPE),)))
            wanted = set(members)
            for ent, typ in self.entities.items():
                if wanted & set(ancestors(typ)):
                    facts.append(Fact(pname, (ent,)))
        common = dict(
            name=self.domain.name,
            types=tuple(t.TypeDef(n, p) for n, p in self.types.items()),
            predicates=tuple(predicates),
            schemas=tuple(schemas),
            entities=tuple(t.Entity(n, ty) for n, ty in self.entities.items()),
            facts=tuple(dict.fromkeys(facts)),
        )
        if self.lite:
            model = t.DomainModel(**common, axioms=tuple(self.axioms), derived=frozenset(self.derived),
                                  hidden=frozenset(self.hidden), values=dict(self.problem.values),
                                  general_cost=general_cost)
        else:
            model = t.DomainModel(**common)
        goal = t.Goal(tuple(dict.fromkeys(goal_pos)), tuple(dict.fromkeys(goal_neg)))
        return model, goal

    def ancestors(self):
        types = self.types

        def chain(ty: str) -> list[str]:
            out, seen = [], set()
            cur: str | None = ty
            while cur is not None and cur not in seen:
                seen.add(cur)
                out.append(cur)
                cur = types.get(cur)
            return out

        return chain


def _check_function(domain: PddlDomain, term: tuple, action: str) -> None:
    name, args = term
    if name == COST_FUNCTION:
        raise PddlError(f"action {action!r}: (total-cost) cannot be a cost")
    if name not in domain.functions:
        raise PddlError(f"action {action!r}: unknown cost function {name!r}")
    if len(args) != len(domain.functions[name]):
        raise PddlError(f"action {action!r}: cost function {name!r} takes {len(domain.functions[name])} arguments")


def compile_model(domain: PddlDomain, problem: PddlProblem, *, lite: bool = False):
    """The ``DomainModel`` and ``Goal`` of a parsed domain and problem (see the module's doc)."""
    if problem.domain and problem.domain != domain.name:
        raise PddlError(f"problem {problem.name!r} is for domain {problem.domain!r}, not {domain.name!r}")
    return _Compiler(domain, problem, lite).compile()
