"""PDDL in and out: read a domain and problem into a ``DomainModel`` and ``Goal``; write plans.

The language is PDDL 2.2 level 1 with action costs, as Fast Downward reads it: ``:strips``,
``:typing`` (``either`` included), ``:negative-preconditions``, ``:equality``, disjunction,
implication, ``exists``/``forall`` in conditions, conditional and universally quantified effects
(``:adl``), derived predicates (``:derived``) and ``:action-costs`` (``(increase (total-cost) N)``
with ``N`` a number or a cost function given in the problem's ``:init``, and the metric
``(minimize (total-cost))``). Numeric fluents beyond action costs, durative actions, timed literals,
preferences and constraints are refused with ``PddlUnsupported`` naming the construct, its line and
column; malformed text raises ``PddlSyntaxError`` with the place. Tokens follow the PDDL grammar:
``;`` starts a comment, names are case-insensitive (lower-cased here), ``(`` and ``)`` delimit, and
``?`` starts a variable wherever it appears (``(at?x)`` is ``at`` then ``?x``).

Conditions and effects are read into small trees (see ``normalize``); ``to_model`` compiles them
into schemas: a STRIPS action stays one schema, an ADL action becomes one schema per disjunct of
its precondition with conditional effects beside it, and quantified conditions become axioms.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing at start-up

from logos_sophia.planning.errors import PddlError, PddlSyntaxError, PddlUnsupported

if TYPE_CHECKING:
    from logos_shared.domain import DomainModel, Goal

ROOT_TYPE = "object"
COST_FUNCTION = "total-cost"

SUPPORTED_REQUIREMENTS = {
    ":strips", ":typing", ":negative-preconditions", ":equality", ":disjunctive-preconditions",
    ":existential-preconditions", ":universal-preconditions", ":quantified-preconditions",
    ":conditional-effects", ":adl", ":derived-predicates", ":action-costs",
}
UNSUPPORTED_REQUIREMENTS = {
    ":numeric-fluents": "numeric fluents beyond action costs are not supported",
    ":fluents": "numeric fluents beyond action costs are not supported",
    ":object-fluents": "object fluents are not supported",
    ":durative-actions": "durative actions (temporal planning) are not supported",
    ":duration-inequalities": "durative actions (temporal planning) are not supported",
    ":continuous-effects": "continuous effects are not supported",
    ":timed-initial-literals": "timed initial literals are not supported",
    ":preferences": "preferences are not supported",
    ":constraints": "trajectory constraints are not supported",
}
_NUMERIC_CONDITIONS = {"<", ">", "<=", ">="}
_NUMERIC_EFFECTS = {"decrease", "assign", "scale-up", "scale-down"}


# --------------------------------------------------------------------------------------------
# Tokens and s-expressions
# --------------------------------------------------------------------------------------------


class Sym(str):
    """A lower-cased symbol with the line and column it came from."""

    line: int
    col: int

    def __new__(cls, text: str, line: int, col: int = 1) -> Sym:
        obj = super().__new__(cls, text)
        obj.line = line
        obj.col = col
        return obj


class SList(list):
    """A parenthesised list with the place of its opening parenthesis."""

    def __init__(self, line: int, col: int = 1) -> None:
        super().__init__()
        self.line = line
        self.col = col


# a parenthesis, a name, a variable ('?' starts one wherever it appears), a comment, a line break
_TOKEN = re.compile(r"[()]|\??[^\s();?]+|\?|;[^\n]*|\n")


def tokenize(text: str) -> list[Sym]:
    """Split PDDL text into symbols: parentheses, names and ``?`` variables, comments dropped."""
    tokens: list[Sym] = []
    append = tokens.append
    line = 1
    line_start = 0
    for m in _TOKEN.finditer(text):
        tok = m.group()
        c = tok[0]
        if c == "\n":
            line += 1
            line_start = m.end()
        elif c != ";":
            append(Sym(tok.lower(), line, m.start() - line_start + 1))
    return tokens


def parse_sexpr(text: str) -> SList:
    """Parse exactly one top-level s-expression."""
    tokens = tokenize(text)
    if not tokens:
        raise PddlSyntaxError("empty input: expected '(define ...)'", 1, 1)
    stack: list[SList] = []
    result: SList | None = None
    for tok in tokens:
        if tok == "(":
            node = SList(tok.line, tok.col)
            if stack:
                stack[-1].append(node)
            elif result is not None:
                raise PddlSyntaxError("unexpected text after the closing parenthesis of the definition",
                                      tok.line, tok.col)
            stack.append(node)
        elif tok == ")":
            if not stack:
                raise PddlSyntaxError("unbalanced ')'", tok.line, tok.col)
            node = stack.pop()
            if not stack:
                result = node
        else:
            if not stack:
                raise PddlSyntaxError(f"unexpected symbol {tok!r} outside parentheses", tok.line, tok.col)
            stack[-1].append(tok)
    if stack:
        raise PddlSyntaxError(
            f"missing ')': the list opened on line {stack[-1].line}, column {stack[-1].col} is not closed",
            tokens[-1].line, tokens[-1].col)
    assert result is not None
    return result


def _at(x: object, default: object = None) -> tuple[int | None, int | None]:
    if hasattr(x, "line"):
        return x.line, x.col  # type: ignore[attr-defined]
    if default is not None and hasattr(default, "line"):
        return default.line, default.col  # type: ignore[attr-defined]
    return None, None


def _sym(x: object, what: str, ctx: object) -> Sym:
    if not isinstance(x, Sym):
        raise PddlSyntaxError(f"expected {what}, found a list", *_at(x, ctx))
    return x


def _list(x: object, what: str, ctx: object) -> SList:
    if not isinstance(x, SList):
        raise PddlSyntaxError(f"expected {what} in parentheses, found {x!r}", *_at(x, ctx))
    return x


def _name(x: object, what: str, ctx: object) -> str:
    s = _sym(x, what, ctx)
    if s.startswith("?"):
        raise PddlSyntaxError(f"expected {what}, found the variable {s}", s.line, s.col)
    return str(s)


# --------------------------------------------------------------------------------------------
# Parsed structures
# --------------------------------------------------------------------------------------------

# Conditions are tuples: ("atom", pred, args), ("=", a, b), ("not", c), ("and", [c...]),
# ("or", [c...]), ("imply", c, c), ("forall" | "exists", [(var, type)], c). Effects:
# ("atom", ...), ("not", atom), ("and", [e...]), ("forall", [(var, type)], e), ("when", c, e),
# ("cost", term, place) with term a number or (function, args). Types are a name or a tuple of
# names (``either``).

TRUE = ("and", [])


class PddlAction:
    """A parsed action: typed parameters, a precondition tree and an effect tree."""

    __slots__ = ("name", "parameters", "precondition", "effect", "line", "col")

    def __init__(self, name: str, parameters: list[tuple[str, str | tuple[str, ...]]], line=None, col=None) -> None:
        self.name = name
        self.parameters = parameters  # (?name, type or either-tuple)
        self.precondition: tuple = TRUE
        self.effect: tuple = TRUE
        self.line = line
        self.col = col


class PddlDerived:
    """A parsed derived predicate rule: ``(:derived (head ?x - t ...) condition)``."""

    __slots__ = ("predicate", "parameters", "condition", "line", "col")

    def __init__(self, predicate: str, parameters, condition: tuple, line=None, col=None) -> None:
        self.predicate = predicate
        self.parameters = parameters
        self.condition = condition
        self.line = line
        self.col = col


class PddlDomain:
    """A parsed domain (names lower-cased)."""

    __slots__ = ("name", "requirements", "types", "constants", "predicates", "functions", "actions", "derived")

    def __init__(self, name: str) -> None:
        self.name = name
        self.requirements: list[str] = []
        self.types: dict[str, str | None] = {}  # type -> parent
        self.constants: list[tuple[str, str]] = []
        self.predicates: dict[str, list[tuple[str, str | tuple[str, ...]]]] = {}
        self.functions: dict[str, list[tuple[str, str | tuple[str, ...]]]] = {}
        self.actions: list[PddlAction] = []
        self.derived: list[PddlDerived] = []


class PddlProblem:
    """A parsed problem (names lower-cased); ``values`` holds the cost functions of ``:init``."""

    __slots__ = ("name", "domain", "objects", "init", "values", "goal", "metric")

    def __init__(self, name: str, domain: str) -> None:
        self.name = name
        self.domain = domain
        self.objects: list[tuple[str, str]] = []
        self.init: list[tuple[str, tuple[str, ...]]] = []
        self.values: dict[tuple[str, tuple[str, ...]], float] = {}
        self.goal: tuple = TRUE
        self.metric: bool = False  # (:metric minimize (total-cost)) given


def _type_of(t: object, ctx: object, allow_either: bool) -> str | tuple[str, ...]:
    if isinstance(t, SList):
        if not t or t[0] != "either" or not allow_either:
            raise PddlSyntaxError("expected a type name or (either ...)", t.line, t.col)
        typ = tuple(_name(y, "type name", t) for y in t[1:])
        if not typ:
            raise PddlSyntaxError("(either) needs at least one type", t.line, t.col)
        return typ
    return _name(t, "a type name", ctx)


def _typed_list(items: Sequence, ctx: object, allow_either: bool = True) -> list[tuple[str, str | tuple[str, ...]]]:
    """``a b - t c`` -> [(a, t), (b, t), (c, object)]."""
    out: list[tuple[str, str | tuple[str, ...]]] = []
    pending: list[Sym] = []
    i = 0
    while i < len(items):
        x = items[i]
        if isinstance(x, Sym) and x == "-":
            if i + 1 >= len(items):
                raise PddlSyntaxError("'-' must be followed by a type", x.line, x.col)
            typ = _type_of(items[i + 1], x, allow_either)
            if not pending:
                raise PddlSyntaxError("'-' without names before it", x.line, x.col)
            out.extend((str(p), typ) for p in pending)
            pending = []
            i += 2
            continue
        pending.append(_sym(x, "a name", ctx))
        i += 1
    out.extend((str(p), ROOT_TYPE) for p in pending)
    return out


def _variables(x: object, ctx: object) -> list[tuple[str, str | tuple[str, ...]]]:
    params = _typed_list(_list(x, "a variable list", ctx), x)
    for pname, _ in params:
        if not pname.startswith("?"):
            raise PddlSyntaxError(f"variable {pname!r} must start with '?'", *_at(x, ctx))
    return params


def _atom(x: SList, what: str) -> tuple:
    if not x:
        raise PddlSyntaxError(f"empty {what}", x.line, x.col)
    head = _name(x[0], "a predicate name", x)
    args = tuple(str(_sym(a, "a term", x)) for a in x[1:])
    return ("atom", head, args)


def _condition(x: object, ctx: object) -> tuple:
    """Read a goal description into a condition tree."""
    x = _list(x, "a condition", ctx)
    if not x:
        return TRUE
    head = x[0]
    if isinstance(head, SList):
        raise PddlSyntaxError("a condition must start with a name", x.line, x.col)
    if head in ("and", "or"):
        return (str(head), [_condition(y, x) for y in x[1:]])
    if head == "not":
        if len(x) != 2:
            raise PddlSyntaxError("(not ...) takes exactly one condition", x.line, x.col)
        return ("not", _condition(x[1], x))
    if head == "imply":
        if len(x) != 3:
            raise PddlSyntaxError("(imply A B) takes exactly two conditions", x.line, x.col)
        return ("imply", _condition(x[1], x), _condition(x[2], x))
    if head in ("forall", "exists"):
        if len(x) != 3:
            raise PddlSyntaxError(f"({head} (VARIABLES) CONDITION) takes a variable list and a condition",
                                  x.line, x.col)
        return (str(head), _variables(x[1], x), _condition(x[2], x))
    if head == "=":
        if len(x) != 3:
            raise PddlSyntaxError("(= a b) takes exactly two terms", x.line, x.col)
        a, b = x[1], x[2]
        if isinstance(a, SList) or isinstance(b, SList):
            raise PddlUnsupported("'=' on numeric expressions", "numeric fluents beyond action costs are not supported",
                                  x.line, x.col)
        return ("=", str(_sym(a, "a term", x)), str(_sym(b, "a term", x)))
    if head in _NUMERIC_CONDITIONS:
        raise PddlUnsupported(f"'{head}'", "numeric conditions are not supported", x.line, x.col)
    if head == "preference":
        raise PddlUnsupported("'preference'", "preferences are not supported", x.line, x.col)
    if head == "when":
        raise PddlSyntaxError("'when' is an effect, not a condition", x.line, x.col)
    return _atom(x, "atom")


def _effect(x: object, ctx: object, conditional: bool = False) -> tuple:
    """Read an effect into an effect tree."""
    x = _list(x, "an effect", ctx)
    if not x:
        return TRUE
    head = x[0]
    if isinstance(head, SList):
        raise PddlSyntaxError("an effect must start with a name", x.line, x.col)
    if head == "and":
        return ("and", [_effect(y, x, conditional) for y in x[1:]])
    if head == "not":
        if len(x) != 2:
            raise PddlSyntaxError("(not ...) takes exactly one atom", x.line, x.col)
        inner = _list(x[1], "a deleted atom", x)
        if inner and inner[0] in ("and", "not", "or", "when", "forall", "exists", "imply"):
            raise PddlSyntaxError(f"(not ({inner[0]} ...)) is not an effect: only atoms can be deleted",
                                  inner.line, inner.col)
        return ("not", _atom(inner, "atom"))
    if head == "forall":
        if len(x) != 3:
            raise PddlSyntaxError("(forall (VARIABLES) EFFECT) takes a variable list and an effect", x.line, x.col)
        return ("forall", _variables(x[1], x), _effect(x[2], x, True))
    if head == "when":
        if len(x) != 3:
            raise PddlSyntaxError("(when CONDITION EFFECT) takes a condition and an effect", x.line, x.col)
        return ("when", _condition(x[1], x), _effect(x[2], x, True))
    if head == "increase":
        if len(x) != 3:
            raise PddlSyntaxError("(increase (total-cost) N) takes a function and a value", x.line, x.col)
        target = x[1]
        if not (isinstance(target, SList) and len(target) == 1 and target[0] == COST_FUNCTION):
            raise PddlUnsupported("'increase'", "numeric fluents beyond action costs are not supported: only "
                                  "(increase (total-cost) ...) is", x.line, x.col)
        if conditional:
            raise PddlUnsupported("conditional action cost", "(increase (total-cost) ...) under 'when' or "
                                  "'forall' is not supported", x.line, x.col)
        return ("cost", _cost_term(x[2], x), (x.line, x.col))
    if head in _NUMERIC_EFFECTS:
        raise PddlUnsupported(f"'{head}'", "numeric effects beyond (increase (total-cost) ...) are not supported",
                              x.line, x.col)
    return _atom(x, "atom")


def _number(s: str) -> float | None:
    try:
        return float(s)
    except ValueError:
        return None


def _cost_term(t: object, ctx: object) -> float | tuple[str, tuple[str, ...]]:
    if isinstance(t, Sym):
        value = _number(t)
        if value is None:
            raise PddlSyntaxError(f"expected a number or a cost function, found {t!r}", t.line, t.col)
        if value < 0:
            raise PddlUnsupported("negative action cost", "action costs must not be negative", t.line, t.col)
        return value
    t = _list(t, "a cost", ctx)
    if not t or t[0] in ("+", "-", "*", "/"):
        raise PddlUnsupported("arithmetic in action costs", "a cost is a number or a function term", *_at(t, ctx))
    return (_name(t[0], "a function name", t), tuple(str(_sym(a, "a term", t)) for a in t[1:]))


def _requirements(items: Sequence, ctx: object) -> list[str]:
    reqs = []
    for r in items:
        r = _sym(r, "a requirement", ctx)
        if r in UNSUPPORTED_REQUIREMENTS:
            raise PddlUnsupported(f"requirement {r}", UNSUPPORTED_REQUIREMENTS[r], r.line, r.col)
        if r not in SUPPORTED_REQUIREMENTS:
            raise PddlUnsupported(f"requirement {r}", "unknown requirement", r.line, r.col)
        reqs.append(str(r))
    return reqs


def _header(tree: SList, kind: str) -> str:
    if len(tree) < 2 or tree[0] != "define":
        raise PddlSyntaxError("expected '(define ...)'", tree.line, tree.col)
    head = _list(tree[1], f"({kind} NAME)", tree)
    if len(head) != 2 or head[0] != kind:
        raise PddlSyntaxError(f"expected ({kind} NAME)", head.line, head.col)
    return _name(head[1], f"the {kind} name", head)


def parse_domain(text: str) -> PddlDomain:
    """Parse a PDDL domain definition."""
    tree = parse_sexpr(text)
    dom = PddlDomain(_header(tree, "domain"))
    for sec in tree[2:]:
        sec = _list(sec, "a domain section", tree)
        if not sec or not isinstance(sec[0], Sym):
            raise PddlSyntaxError("expected a section keyword such as :predicates", sec.line, sec.col)
        key = sec[0]
        if key == ":requirements":
            dom.requirements += _requirements(sec[1:], sec)
        elif key == ":types":
            for name, parent in _typed_list(sec[1:], sec, allow_either=False):
                dom.types[name] = None if name == ROOT_TYPE else parent  # type: ignore[assignment]
        elif key == ":constants":
            dom.constants += _typed_list(sec[1:], sec, allow_either=False)  # type: ignore[arg-type]
        elif key == ":predicates":
            for p in sec[1:]:
                p = _list(p, "a predicate declaration", sec)
                if not p:
                    raise PddlSyntaxError("empty predicate declaration", p.line, p.col)
                dom.predicates[_name(p[0], "a predicate name", p)] = _typed_list(p[1:], p)
        elif key == ":functions":
            _functions(dom, sec)
        elif key == ":action":
            dom.actions.append(_action(sec))
        elif key == ":derived":
            if len(sec) != 3:
                raise PddlSyntaxError("expected (:derived (PREDICATE ?x ...) CONDITION)", sec.line, sec.col)
            head = _list(sec[1], "the derived predicate", sec)
            if not head:
                raise PddlSyntaxError("empty derived predicate", head.line, head.col)
            params = _typed_list(head[1:], head)
            for pname, _ in params:
                if not pname.startswith("?"):
                    raise PddlSyntaxError(f"parameter {pname!r} must start with '?'", head.line, head.col)
            dom.derived.append(PddlDerived(_name(head[0], "a predicate name", head), params,
                                           _condition(sec[2], sec), sec.line, sec.col))
        elif key == ":durative-action":
            raise PddlUnsupported("section :durative-action", "durative actions (temporal planning) are not supported",
                                  sec.line, sec.col)
        elif key == ":constraints":
            raise PddlUnsupported("section :constraints", "trajectory constraints are not supported", sec.line, sec.col)
        else:
            raise PddlSyntaxError(f"unknown domain section {key!r}", key.line, key.col)
    return dom


def _functions(dom: PddlDomain, sec: SList) -> None:
    """``(:functions (total-cost) - number (road-length ?a ?b - place) - number)``."""
    items = sec[1:]
    i = 0
    while i < len(items):
        f = _list(items[i], "a function declaration", sec)
        if not f:
            raise PddlSyntaxError("empty function declaration", f.line, f.col)
        i += 1
        if i < len(items) and isinstance(items[i], Sym) and items[i] == "-":
            if i + 1 >= len(items) or items[i + 1] != "number":
                where = items[i + 1] if i + 1 < len(items) else items[i]
                raise PddlUnsupported("object fluents", "object fluents are not supported: only numeric (cost) "
                                      "functions are", *_at(where, sec))
            i += 2
        dom.functions[_name(f[0], "a function name", f)] = _typed_list(f[1:], f)


def _action(sec: SList) -> PddlAction:
    if len(sec) < 2:
        raise PddlSyntaxError(":action needs a name", sec.line, sec.col)
    act = PddlAction(_name(sec[1], "an action name", sec), [], sec.line, sec.col)
    i = 2
    seen = set()
    while i < len(sec):
        key = _sym(sec[i], "an action keyword (:parameters, :precondition, :effect)", sec)
        if i + 1 >= len(sec):
            raise PddlSyntaxError(f"{key} needs a value", key.line, key.col)
        val = sec[i + 1]
        if key in seen:
            raise PddlSyntaxError(f"{key} given twice in action {act.name}", key.line, key.col)
        seen.add(key)
        if key == ":parameters":
            act.parameters = _typed_list(_list(val, "a parameter list", key), key)
            for pname, _ in act.parameters:
                if not pname.startswith("?"):
                    raise PddlSyntaxError(f"parameter {pname!r} must start with '?'", key.line, key.col)
        elif key == ":precondition":
            act.precondition = _condition(val, key)
        elif key == ":effect":
            act.effect = _effect(val, key)
        else:
            raise PddlSyntaxError(f"unknown action keyword {key!r}", key.line, key.col)
        i += 2
    return act


def parse_problem(text: str) -> PddlProblem:
    """Parse a PDDL problem definition."""
    tree = parse_sexpr(text)
    prob = PddlProblem(_header(tree, "problem"), "")
    has_goal = False
    for sec in tree[2:]:
        sec = _list(sec, "a problem section", tree)
        if not sec or not isinstance(sec[0], Sym):
            raise PddlSyntaxError("expected a section keyword such as :init", sec.line, sec.col)
        key = sec[0]
        if key == ":domain":
            if len(sec) != 2:
                raise PddlSyntaxError("expected (:domain NAME)", sec.line, sec.col)
            prob.domain = _name(sec[1], "the domain name", sec)
        elif key == ":requirements":
            _requirements(sec[1:], sec)
        elif key == ":objects":
            prob.objects += _typed_list(sec[1:], sec, allow_either=False)  # type: ignore[arg-type]
        elif key == ":init":
            for x in sec[1:]:
                _init_entry(prob, _list(x, "an initial fact", sec))
        elif key == ":goal":
            if len(sec) != 2:
                raise PddlSyntaxError("expected (:goal CONDITION)", sec.line, sec.col)
            prob.goal = _condition(sec[1], sec)
            has_goal = True
        elif key == ":metric":
            if (len(sec) == 3 and sec[1] == "minimize" and isinstance(sec[2], SList) and len(sec[2]) == 1
                    and sec[2][0] == COST_FUNCTION):
                prob.metric = True
            else:
                raise PddlUnsupported("section :metric", "only (:metric minimize (total-cost)) is supported",
                                      sec.line, sec.col)
        elif key == ":constraints":
            raise PddlUnsupported("section :constraints", "trajectory constraints are not supported", sec.line, sec.col)
        else:
            raise PddlSyntaxError(f"unknown problem section {key!r}", key.line, key.col)
    if not has_goal:
        raise PddlSyntaxError("the problem has no :goal", tree.line, tree.col)
    return prob


def _init_entry(prob: PddlProblem, x: SList) -> None:
    if x and x[0] == "=":
        if len(x) != 3 or not isinstance(x[1], SList) or not isinstance(x[2], Sym) or _number(x[2]) is None:
            raise PddlUnsupported("'=' in :init", "only numeric values of cost functions, as (= (f a b) 5), "
                                  "are supported", x.line, x.col)
        f = x[1]
        if not f:
            raise PddlSyntaxError("empty function term", f.line, f.col)
        key = (_name(f[0], "a function name", f), tuple(_name(a, "an object", f) for a in f[1:]))
        prob.values[key] = float(_number(x[2]))  # type: ignore[arg-type]
        return
    if x and x[0] == "not":
        return  # closed world: negative facts are implied
    if x and x[0] == "at" and len(x) == 3 and isinstance(x[1], Sym) and _number(x[1]) is not None:
        raise PddlUnsupported("timed initial literal", "timed initial literals are not supported", x.line, x.col)
    atom = _atom(x, "initial fact")
    for a in atom[2]:
        if a.startswith("?"):
            raise PddlSyntaxError(f"an initial fact must be ground, found the variable {a}", x.line, x.col)
    prob.init.append((atom[1], atom[2]))


def has_action_costs(domain: PddlDomain) -> bool:
    """Whether some action of the domain increases ``(total-cost)`` (its plans have a general cost)."""

    def has(e: tuple) -> bool:
        return e[0] == "cost" or (e[0] == "and" and any(has(x) for x in e[1]))

    return any(has(a.effect) for a in domain.actions)


def to_model(domain: PddlDomain, problem: PddlProblem, *, lite: bool = False) -> tuple[DomainModel, Goal]:
    """Combine a parsed domain and problem into a ``DomainModel`` and ``Goal`` (see ``normalize``).

    With ``lite`` the result is built from the light stand-ins of ``_lite``, which the command line
    uses; those alone carry the compiled ADL constructs (conditional effects, axioms, per-action
    cost terms). Without it, a domain using them raises ``PddlUnsupported``: the domain model
    exchanged with the HCG holds STRIPS schemas with a fixed cost.
    """
    from logos_sophia.planning.normalize import compile_model

    return compile_model(domain, problem, lite=lite)


def loads(domain_text: str, problem_text: str, *, lite: bool = False) -> tuple[DomainModel, Goal]:
    """Parse PDDL domain and problem text into a model and goal."""
    return to_model(parse_domain(domain_text), parse_problem(problem_text), lite=lite)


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


def plan_to_ipc(steps: object, cost: float | None = None) -> str:
    """IPC plan text: one ``(action arg ...)`` per line, then ``; cost = N (unit cost)``, or
    ``; cost = N (general cost)`` when ``cost`` (the plan's cost under the domain's action costs)
    is given."""
    seq = getattr(steps, "steps", steps)
    lines = ["(" + " ".join((st.schema, *st.args)) + ")" for st in seq]
    lines.append(cost_line(len(lines), cost))
    return "\n".join(lines) + "\n"


def cost_line(length: int, cost: float | None = None) -> str:
    """The plan file's last line: its length as unit cost, or its general cost."""
    if cost is None:
        return f"; cost = {length} (unit cost)"
    return f"; cost = {int(cost) if float(cost).is_integer() else cost} (general cost)"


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
