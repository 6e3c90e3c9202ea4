"""PDDL in and out: read a domain and problem into a ``DomainModel`` and ``Goal``; write plans.

Supported: ``:strips``, ``:typing`` (including ``either``), ``:negative-preconditions`` and
``:equality``. Everything else that changes the semantics (conditional effects, quantifiers,
disjunctive preconditions, derived predicates, numeric fluents, durative actions, ...) is rejected
with ``PddlUnsupported``; malformed text raises ``PddlSyntaxError`` with a line number. PDDL is
case-insensitive, so all names are lower-cased.

A parameter typed ``(either a b)`` becomes a parameter of type ``object`` constrained by a static
predicate ``either_a_b`` that holds for the entities of those types.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing at start-up

from logos_sophia.planning._lite import LiteFact
from logos_sophia.planning.errors import PddlError, PddlSyntaxError, PddlUnsupported

if TYPE_CHECKING:
    from logos_shared.domain import DomainModel, Goal
    from logos_shared.facts import Fact

ROOT_TYPE = "object"

SUPPORTED_REQUIREMENTS = {":strips", ":typing", ":negative-preconditions", ":equality"}
UNSUPPORTED_REQUIREMENTS = {
    ":disjunctive-preconditions": "disjunctive preconditions (or/imply) are not supported",
    ":existential-preconditions": "quantified preconditions (exists) are not supported",
    ":universal-preconditions": "quantified preconditions (forall) are not supported",
    ":quantified-preconditions": "quantified preconditions (exists/forall) are not supported",
    ":conditional-effects": "conditional effects (when/forall in effects) are not supported",
    ":adl": "ADL implies conditional effects, quantifiers and disjunctions, which are not supported",
    ":derived-predicates": "derived predicates (axioms) are not supported",
    ":numeric-fluents": "numeric fluents are not supported",
    ":fluents": "numeric fluents are not supported",
    ":object-fluents": "object fluents are not supported",
    ":action-costs": "action costs need numeric fluents (total-cost), which are not supported",
    ":durative-actions": "durative actions (temporal planning) are not supported",
    ":duration-inequalities": "durative actions (temporal planning) are not supported",
    ":continuous-effects": "continuous effects are not supported",
    ":timed-initial-literals": "timed initial literals are not supported",
    ":preferences": "preferences are not supported",
    ":constraints": "trajectory constraints are not supported",
}
_UNSUPPORTED_CONDITIONS = {
    "or": "disjunctive preconditions",
    "imply": "disjunctive preconditions (imply)",
    "exists": "existential quantifiers",
    "forall": "universal quantifiers",
    "when": "conditional effects",
    "preference": "preferences",
}
_NUMERIC = {"increase", "decrease", "assign", "scale-up", "scale-down", "<", ">", "<=", ">="}


# --------------------------------------------------------------------------------------------
# Tokens and s-expressions
# --------------------------------------------------------------------------------------------


class Sym(str):
    """A lower-cased symbol with the line it came from."""

    line: int

    def __new__(cls, text: str, line: int) -> Sym:
        obj = super().__new__(cls, text)
        obj.line = line
        return obj


class SList(list):
    """A parenthesised list with the line of its opening parenthesis."""

    def __init__(self, line: int) -> None:
        super().__init__()
        self.line = line


def tokenize(text: str) -> list[Sym]:
    tokens: list[Sym] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        cut = line.find(";")
        if cut >= 0:
            line = line[:cut]
        line = line.replace("(", " ( ").replace(")", " ) ")
        for tok in line.split():
            tokens.append(Sym(tok.lower(), lineno))
    return tokens


def parse_sexpr(text: str) -> SList:
    """Parse exactly one top-level s-expression."""
    tokens = tokenize(text)
    if not tokens:
        raise PddlSyntaxError("empty input: expected '(define ...)'", 1)
    stack: list[SList] = []
    result: SList | None = None
    for tok in tokens:
        if tok == "(":
            node = SList(tok.line)
            if stack:
                stack[-1].append(node)
            elif result is not None:
                raise PddlSyntaxError("unexpected text after the closing parenthesis of the definition", tok.line)
            stack.append(node)
        elif tok == ")":
            if not stack:
                raise PddlSyntaxError("unbalanced ')'", tok.line)
            node = stack.pop()
            if not stack:
                result = node
        else:
            if not stack:
                raise PddlSyntaxError(f"unexpected symbol {tok!r} outside parentheses", tok.line)
            stack[-1].append(tok)
    if stack:
        raise PddlSyntaxError(f"missing ')': the list opened on line {stack[-1].line} is not closed", tokens[-1].line)
    assert result is not None
    return result


def _line(x: object, default: int | None = None) -> int | None:
    return getattr(x, "line", default)


def _sym(x: object, what: str, line: int | None) -> Sym:
    if not isinstance(x, Sym):
        raise PddlSyntaxError(f"expected {what}, found a list", _line(x, line))
    if x in ("(", ")"):
        raise PddlSyntaxError(f"expected {what}", x.line)
    return x


def _list(x: object, what: str, line: int | None) -> SList:
    if not isinstance(x, SList):
        raise PddlSyntaxError(f"expected {what} in parentheses, found {x!r}", _line(x, line))
    return x


# --------------------------------------------------------------------------------------------
# Parsed structures
# --------------------------------------------------------------------------------------------


# plain classes rather than dataclasses: class creation at import is on the start-up path


class PddlAction:
    """A parsed action: typed parameters, split preconditions and effects."""

    __slots__ = ("name", "parameters", "pre_pos", "pre_neg", "equal", "distinct", "add", "delete")

    def __init__(self, name: str, parameters: list[tuple[str, str | tuple[str, ...]]]) -> None:
        self.name = name
        self.parameters = parameters  # (?name, type or either-tuple)
        self.pre_pos: list[Fact] = []
        self.pre_neg: list[Fact] = []
        self.equal: list[tuple[str, str]] = []
        self.distinct: list[tuple[str, str]] = []
        self.add: list[Fact] = []
        self.delete: list[Fact] = []


class PddlDomain:
    """A parsed domain (names lower-cased)."""

    __slots__ = ("name", "requirements", "types", "constants", "predicates", "actions")

    def __init__(self, name: str) -> None:
        self.name = name
        self.requirements: list[str] = []
        self.types: dict[str, str | None] = {}  # type -> parent
        self.constants: list[tuple[str, str]] = []
        self.predicates: dict[str, list[tuple[str, str | tuple[str, ...]]]] = {}
        self.actions: list[PddlAction] = []


class PddlProblem:
    """A parsed problem (names lower-cased)."""

    __slots__ = ("name", "domain", "objects", "init", "goal_pos", "goal_neg")

    def __init__(self, name: str, domain: str) -> None:
        self.name = name
        self.domain = domain
        self.objects: list[tuple[str, str]] = []
        self.init: list[Fact] = []
        self.goal_pos: list[Fact] = []
        self.goal_neg: list[Fact] = []


def _typed_list(items: Sequence, line: int | None, allow_either: bool = True) -> list[tuple[str, str | tuple[str, ...]]]:
    """``a b - t c`` -> [(a, t), (b, t), (c, object)]."""
    out: list[tuple[str, str | tuple[str, ...]]] = []
    pending: list[Sym] = []
    i = 0
    while i < len(items):
        x = items[i]
        if isinstance(x, Sym) and x == "-":
            if i + 1 >= len(items):
                raise PddlSyntaxError("'-' must be followed by a type", x.line)
            t = items[i + 1]
            if isinstance(t, SList):
                if not t or t[0] != "either" or not allow_either:
                    raise PddlSyntaxError("expected a type name or (either ...)", t.line)
                typ: str | tuple[str, ...] = tuple(str(_sym(y, "type name", t.line)) for y in t[1:])
                if not typ:
                    raise PddlSyntaxError("(either) needs at least one type", t.line)
            else:
                typ = str(t)
            if not pending:
                raise PddlSyntaxError("'-' without names before it", x.line)
            out.extend((str(p), typ) for p in pending)
            pending = []
            i += 2
            continue
        pending.append(_sym(x, "a name", line))
        i += 1
    out.extend((str(p), ROOT_TYPE) for p in pending)
    return out


def _atom(x: SList, what: str) -> LiteFact:
    # parsing builds light facts; ``_to_facts`` turns them into ``Fact`` values unless lite=True
    if not x:
        raise PddlSyntaxError(f"empty {what}", x.line)
    head = _sym(x[0], "a predicate name", x.line)
    args = tuple(str(_sym(a, "a term", x.line)) for a in x[1:])
    return LiteFact(str(head), args)


def _to_facts(facts: list) -> list:
    from logos_shared.facts import Fact

    return [Fact(f[0], f[1]) for f in facts]


def _check_construct(head: str, line: int, where: str) -> None:
    if head in _UNSUPPORTED_CONDITIONS:
        raise PddlUnsupported(f"'{head}'", f"{_UNSUPPORTED_CONDITIONS[head]} in {where} are not supported", line)
    if head in _NUMERIC:
        raise PddlUnsupported(f"'{head}'", f"numeric expressions in {where} are not supported", line)


def _condition(x: object, act: PddlAction | None, pos: list, neg: list, where: str, line: int | None) -> None:
    x = _list(x, "a condition", line)
    if not x:
        return  # () is the empty condition
    head = x[0]
    if isinstance(head, SList):
        raise PddlSyntaxError("a condition must start with a name", x.line)
    _check_construct(head, x.line, where)
    if head == "and":
        for y in x[1:]:
            _condition(y, act, pos, neg, where, x.line)
    elif head == "not":
        if len(x) != 2:
            raise PddlSyntaxError("(not ...) takes exactly one condition", x.line)
        inner = _list(x[1], "a negated atom", x.line)
        if not inner:
            raise PddlSyntaxError("empty negated condition", x.line)
        ih = inner[0]
        if isinstance(ih, Sym):
            _check_construct(ih, inner.line, where)
            if ih in ("and", "not"):
                raise PddlUnsupported(f"'(not ({ih} ...))'", f"only negated atoms are supported in {where}", inner.line)
        if ih == "=":
            if act is None:
                raise PddlUnsupported("'='", f"equality is not supported in {where}", inner.line)
            act.distinct.append(_eq_pair(inner))
        else:
            neg.append(_atom(inner, "atom"))
    elif head == "=":
        if act is None:
            raise PddlUnsupported("'='", f"equality is not supported in {where}", x.line)
        act.equal.append(_eq_pair(x))
    else:
        pos.append(_atom(x, "atom"))


def _eq_pair(x: SList) -> tuple[str, str]:
    if len(x) != 3:
        raise PddlSyntaxError("(= a b) takes exactly two terms", x.line)
    return (str(_sym(x[1], "a term", x.line)), str(_sym(x[2], "a term", x.line)))


def _effect(x: object, act: PddlAction, line: int | None) -> None:
    x = _list(x, "an effect", line)
    if not x:
        return
    head = x[0]
    if isinstance(head, SList):
        raise PddlSyntaxError("an effect must start with a name", x.line)
    _check_construct(head, x.line, "effects")
    if head == "and":
        for y in x[1:]:
            _effect(y, act, x.line)
    elif head == "not":
        if len(x) != 2:
            raise PddlSyntaxError("(not ...) takes exactly one atom", x.line)
        inner = _list(x[1], "a deleted atom", x.line)
        if inner and isinstance(inner[0], Sym):
            _check_construct(inner[0], inner.line, "effects")
        act.delete.append(_atom(inner, "atom"))
    else:
        act.add.append(_atom(x, "atom"))


def _requirements(items: Sequence, line: int) -> list[str]:
    reqs = []
    for r in items:
        r = _sym(r, "a requirement", line)
        if r in UNSUPPORTED_REQUIREMENTS:
            raise PddlUnsupported(f"requirement {r}", UNSUPPORTED_REQUIREMENTS[r], r.line)
        if r not in SUPPORTED_REQUIREMENTS:
            raise PddlUnsupported(f"requirement {r}", "unknown requirement", r.line)
        reqs.append(str(r))
    return reqs


def _header(tree: SList, kind: str) -> str:
    if len(tree) < 2 or tree[0] != "define":
        raise PddlSyntaxError("expected '(define ...)'", tree.line)
    head = _list(tree[1], f"({kind} NAME)", tree.line)
    if len(head) != 2 or head[0] != kind:
        raise PddlSyntaxError(f"expected ({kind} NAME)", head.line)
    return str(_sym(head[1], f"the {kind} name", head.line))


def parse_domain(text: str, *, lite: bool = False) -> PddlDomain:
    """Parse a PDDL domain definition (``lite``: facts as ``LiteFact``, for the command line)."""
    tree = parse_sexpr(text)
    dom = PddlDomain(_header(tree, "domain"))
    for sec in tree[2:]:
        sec = _list(sec, "a domain section", tree.line)
        if not sec or not isinstance(sec[0], Sym):
            raise PddlSyntaxError("expected a section keyword such as :predicates", sec.line)
        key = sec[0]
        if key == ":requirements":
            dom.requirements += _requirements(sec[1:], sec.line)
        elif key == ":types":
            for name, parent in _typed_list(sec[1:], sec.line, allow_either=False):
                dom.types[name] = None if name == ROOT_TYPE else parent
        elif key == ":constants":
            dom.constants += _typed_list(sec[1:], sec.line, allow_either=False)  # type: ignore[arg-type]
        elif key == ":predicates":
            for p in sec[1:]:
                p = _list(p, "a predicate declaration", sec.line)
                if not p:
                    raise PddlSyntaxError("empty predicate declaration", p.line)
                name = str(_sym(p[0], "a predicate name", p.line))
                dom.predicates[name] = _typed_list(p[1:], p.line)
        elif key == ":action":
            dom.actions.append(_action(sec))
        elif key == ":functions":
            raise PddlUnsupported("section :functions", "numeric fluents are not supported", sec.line)
        elif key == ":derived":
            raise PddlUnsupported("section :derived", "derived predicates (axioms) are not supported", sec.line)
        elif key == ":durative-action":
            raise PddlUnsupported("section :durative-action", "durative actions (temporal planning) are not supported", sec.line)
        elif key == ":constraints":
            raise PddlUnsupported("section :constraints", "trajectory constraints are not supported", sec.line)
        else:
            raise PddlSyntaxError(f"unknown domain section {key!r}", key.line)
    if not lite:
        for act in dom.actions:
            act.pre_pos = _to_facts(act.pre_pos)
            act.pre_neg = _to_facts(act.pre_neg)
            act.add = _to_facts(act.add)
            act.delete = _to_facts(act.delete)
    return dom


def _action(sec: SList) -> PddlAction:
    if len(sec) < 2:
        raise PddlSyntaxError(":action needs a name", sec.line)
    act = PddlAction(str(_sym(sec[1], "an action name", sec.line)), [])
    i = 2
    seen = set()
    while i < len(sec):
        key = _sym(sec[i], "an action keyword (:parameters, :precondition, :effect)", sec.line)
        if i + 1 >= len(sec):
            raise PddlSyntaxError(f"{key} needs a value", key.line)
        val = sec[i + 1]
        if key in seen:
            raise PddlSyntaxError(f"{key} given twice in action {act.name}", key.line)
        seen.add(key)
        if key == ":parameters":
            act.parameters = _typed_list(_list(val, "a parameter list", key.line), key.line)
            for pname, _ in act.parameters:
                if not pname.startswith("?"):
                    raise PddlSyntaxError(f"parameter {pname!r} must start with '?'", key.line)
        elif key == ":precondition":
            _condition(val, act, act.pre_pos, act.pre_neg, "preconditions", key.line)
        elif key == ":effect":
            _effect(val, act, key.line)
        else:
            raise PddlSyntaxError(f"unknown action keyword {key!r}", key.line)
        i += 2
    return act


def parse_problem(text: str, *, lite: bool = False) -> PddlProblem:
    """Parse a PDDL problem definition (``lite``: facts as ``LiteFact``, for the command line)."""
    tree = parse_sexpr(text)
    prob = PddlProblem(_header(tree, "problem"), "")
    has_goal = False
    for sec in tree[2:]:
        sec = _list(sec, "a problem section", tree.line)
        if not sec or not isinstance(sec[0], Sym):
            raise PddlSyntaxError("expected a section keyword such as :init", sec.line)
        key = sec[0]
        if key == ":domain":
            if len(sec) != 2:
                raise PddlSyntaxError("expected (:domain NAME)", sec.line)
            prob.domain = str(_sym(sec[1], "the domain name", sec.line))
        elif key == ":requirements":
            _requirements(sec[1:], sec.line)
        elif key == ":objects":
            prob.objects += _typed_list(sec[1:], sec.line, allow_either=False)  # type: ignore[arg-type]
        elif key == ":init":
            for x in sec[1:]:
                x = _list(x, "an initial fact", sec.line)
                if x and x[0] == "=":
                    raise PddlUnsupported("'=' in :init", "numeric fluents are not supported", x.line)
                if x and x[0] in ("not", "at"):
                    if x[0] == "not":
                        continue  # closed world: negative facts are implied
                    if len(x) == 3 and isinstance(x[1], Sym) and x[1].replace(".", "", 1).isdigit():
                        raise PddlUnsupported("timed initial literal", "timed initial literals are not supported", x.line)
                prob.init.append(_atom(x, "initial fact"))
        elif key == ":goal":
            if len(sec) != 2:
                raise PddlSyntaxError("expected (:goal CONDITION)", sec.line)
            _condition(sec[1], None, prob.goal_pos, prob.goal_neg, "the goal", sec.line)
            has_goal = True
        elif key == ":metric":
            raise PddlUnsupported("section :metric", "plan metrics need numeric fluents, which are not supported", sec.line)
        elif key == ":constraints":
            raise PddlUnsupported("section :constraints", "trajectory constraints are not supported", sec.line)
        else:
            raise PddlSyntaxError(f"unknown problem section {key!r}", key.line)
    if not has_goal:
        raise PddlSyntaxError("the problem has no :goal", tree.line)
    if not lite:
        prob.init = _to_facts(prob.init)
        prob.goal_pos = _to_facts(prob.goal_pos)
        prob.goal_neg = _to_facts(prob.goal_neg)
    return prob


# --------------------------------------------------------------------------------------------
# Conversion to the domain model
# --------------------------------------------------------------------------------------------


def to_model(domain: PddlDomain, problem: PddlProblem, *, lite: bool = False) -> tuple[DomainModel, Goal]:
    """Combine a parsed domain and problem into a ``DomainModel`` and ``Goal``.

    With ``lite`` (both parsed with ``lite=True``) the result is built from the light stand-ins of
    ``_lite``, which only the command line uses.
    """
    if lite:
        from logos_sophia.planning._lite import DomainModel, Entity, Goal, Parameter, Predicate, Schema, TypeDef
        from logos_sophia.planning._lite import LiteFact as Fact
    else:
        from logos_shared.domain import DomainModel, Entity, Goal, Parameter, Predicate, Schema, TypeDef
        from logos_shared.facts import Fact
    if problem.domain and problem.domain != domain.name:
        raise PddlError(f"problem {problem.name!r} is for domain {problem.domain!r}, not {domain.name!r}")
    types: dict[str, str | None] = {ROOT_TYPE: None}
    for name, parent in domain.types.items():
        if name != ROOT_TYPE:
            types[name] = parent
    for name, parent in list(types.items()):
        if parent is not None and parent not in types:
            types[parent] = ROOT_TYPE  # an undeclared parent type is a subtype of object

    entities: dict[str, str] = {}
    for name, typ in list(domain.constants) + list(problem.objects):
        if typ not in types:
            raise PddlError(f"object {name!r} has undeclared type {typ!r}")
        entities[name] = typ

    def ancestors(t: str) -> list[str]:
        out = []
        seen = set()
        while t is not None and t not in seen:
            seen.add(t)
            out.append(t)
            t = types.get(t)
        return out

    extra_preds: dict[str, tuple[str, ...]] = {}

    def param_type(t: str | tuple[str, ...]) -> tuple[str, str | None]:
        """(type for the model, name of the either-predicate or None)."""
        if isinstance(t, str):
            return t, None
        if len(t) == 1:
            return t[0], None
        pname = "either_" + "_".join(sorted(set(t)))
        extra_preds[pname] = t
        return ROOT_TYPE, pname

    predicates = []
    for name, params in domain.predicates.items():
        ps = []
        for k, (_, t) in enumerate(params):
            mt = t if isinstance(t, str) else (t[0] if len(t) == 1 else ROOT_TYPE)
            ps.append(Parameter(f"?a{k}", mt))
        predicates.append(Predicate(name, tuple(ps)))

    schemas = []
    for act in domain.actions:
        params = []
        pre = list(act.pre_pos)
        names = set()
        for pname, t in act.parameters:
            if pname in names:
                raise PddlError(f"action {act.name!r} declares parameter {pname} twice")
            names.add(pname)
            mt, either = param_type(t)
            params.append(Parameter(pname, mt))
            if either is not None:
                pre.append(Fact(either, (pname,)))
        schemas.append(
            Schema(
                name=act.name,
                parameters=tuple(params),
                requires=tuple(dict.fromkeys(pre)),
                requires_not=tuple(dict.fromkeys(act.pre_neg)),
                causes=tuple(dict.fromkeys(act.add)),
                deletes=tuple(dict.fromkeys(act.delete)),
                distinct=tuple(act.distinct),
                equal=tuple(act.equal),
            )
        )
    facts = list(dict.fromkeys(problem.init))
    for pname, members in extra_preds.items():
        if pname in domain.predicates:
            raise PddlError(f"predicate name {pname!r} clashes with the compiled (either ...) type")
        predicates.append(Predicate(pname, (Parameter("?x", ROOT_TYPE),)))
        wanted = set(members)
        for ent, typ in entities.items():
            if wanted & set(ancestors(typ)):
                facts.append(Fact(pname, (ent,)))
    model = DomainModel(
        name=domain.name,
        types=tuple(TypeDef(n, p) for n, p in types.items()),
        predicates=tuple(predicates),
        schemas=tuple(schemas),
        entities=tuple(Entity(n, t) for n, t in entities.items()),
        facts=tuple(facts),
    )
    goal = Goal(tuple(dict.fromkeys(problem.goal_pos)), tuple(dict.fromkeys(problem.goal_neg)))
    return model, goal


def loads(domain_text: str, problem_text: str, *, lite: bool = False) -> tuple[DomainModel, Goal]:
    """Parse PDDL domain and problem text into a model and goal."""
    return to_model(parse_domain(domain_text, lite=lite), parse_problem(problem_text, lite=lite), lite=lite)


def load(
    domain_path: str | os.PathLike, problem_path: str | os.PathLike, *, lite: bool = False
) -> tuple[DomainModel, Goal]:
    """Read PDDL domain and problem files into a model and goal (``lite``: see ``to_model``)."""
    with open(domain_path) as fh:
        domain_text = fh.read()
    with open(problem_path) as fh:
        problem_text = fh.read()
    return loads(domain_text, problem_text, lite=lite)


# --------------------------------------------------------------------------------------------
# Plans
# --------------------------------------------------------------------------------------------


def plan_to_ipc(steps: object) -> str:
    """IPC plan text: one ``(action arg ...)`` per line and a ``; cost = N (unit cost)`` line."""
    seq = getattr(steps, "steps", steps)
    lines = []
    for st in seq:
        parts = [st.schema, *st.args]
        lines.append("(" + " ".join(parts) + ")")
    lines.append(f"; cost = {len(lines)} (unit cost)")
    return "\n".join(lines) + "\n"


def parse_ipc_plan(text: str) -> list[tuple[str, tuple[str, ...]]]:
    """Read an IPC plan: ``(name arg ...)`` lines (``;`` comments ignored), lower-cased."""
    out = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        cut = line.find(";")
        if cut >= 0:
            line = line[:cut]
        line = line.strip()
        if not line:
            continue
        if not (line.startswith("(") and line.endswith(")")):
            raise PddlSyntaxError(f"expected '(action arg ...)', found {line!r}", lineno)
        parts = line[1:-1].lower().split()
        if not parts:
            raise PddlSyntaxError("empty action", lineno)
        out.append((parts[0], tuple(parts[1:])))
    return out
