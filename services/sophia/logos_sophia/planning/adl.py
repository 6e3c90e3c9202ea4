"""Parsed PDDL as the HCG's typed domain model, and back.

``hcg_model`` keeps every construct as written, in its order: a precondition that is a conjunction
of literals becomes ``requires``/``requires_not``/``equal``/``distinct``, any other the schema's
``precondition`` formula; unconditional effects become ``causes``/``deletes``, the
``forall``/``when`` blocks ``ConditionalEffect`` s; ``(:derived ...)`` rules become ``Axiom`` s; a goal beyond a
conjunction of literals becomes the axiom of ``GOAL_PREDICATE``. ``pddl_of`` writes such a model
back as parsed PDDL, which ``normalize`` compiles exactly as it compiles the file read directly.
"""

from __future__ import annotations

from logos_shared.domain import (
    And,
    Atom,
    Axiom,
    Condition,
    ConditionalEffect,
    DomainModel,
    Entity,
    Equals,
    Exists,
    Forall,
    FunctionValue,
    Goal,
    Imply,
    Not,
    Or,
    Parameter,
    Predicate,
    Schema,
    TypeDef,
)
from logos_shared.facts import Fact
from logos_shared.records import WORLD
from logos_shared.records.schemas import WORLD_TYPE

from logos_sophia.planning.errors import PddlError, PddlUnsupported
from logos_sophia.planning.normalize import GOAL_PREDICATE, compile_model
from logos_sophia.planning.pddl import ROOT_TYPE, PddlAction, PddlDerived, PddlDomain, PddlProblem, has_action_costs

HIDDEN = frozenset({WORLD, WORLD_TYPE})
"""What the HCG adds to an imported scope (the entity owning facts without arguments, and its type)."""


# ------------------------------------------------------------------------------------ PDDL -> model
def _parameters(params) -> tuple[Parameter, ...]:
    out = []
    for name, typ in params:
        if isinstance(typ, tuple) and len(typ) > 1:
            out.append(Parameter(name, ROOT_TYPE, either=tuple(sorted(set(typ)))))
        else:
            out.append(Parameter(name, typ if isinstance(typ, str) else typ[0]))
    return tuple(out)


def _condition(c: tuple) -> Condition:
    k = c[0]
    if k == "atom":
        return Atom(c[1], tuple(c[2]))
    if k == "=":
        return Equals(c[1], c[2])
    if k == "not":
        return Not(_condition(c[1]))
    if k == "and":
        return And(tuple(_condition(x) for x in c[1]))
    if k == "or":
        return Or(tuple(_condition(x) for x in c[1]))
    if k == "imply":
        return Imply(_condition(c[1]), _condition(c[2]))
    quantifier = Exists if k == "exists" else Forall
    return quantifier(_parameters(c[1]), _condition(c[2]))


def _conjuncts(c: tuple) -> list[tuple]:
    return [y for x in c[1] for y in _conjuncts(x)] if c[0] == "and" else [c]


def _precondition(c: tuple) -> dict:
    """A conjunction of literals as lists; anything else as one formula, kept as written (its order
    is the order the compilation meets its literals in)."""
    requires, requires_not, equal, distinct, rest = [], [], [], [], []
    for x in _conjuncts(c):
        if x[0] == "atom":
            requires.append(Fact(x[1], tuple(x[2])))
        elif x[0] == "=":
            equal.append((x[1], x[2]))
        elif x[0] == "not" and x[1][0] == "atom":
            requires_not.append(Fact(x[1][1], tuple(x[1][2])))
        elif x[0] == "not" and x[1][0] == "=":
            distinct.append((x[1][1], x[1][2]))
        else:
            rest.append(_condition(x))
    if rest:
        return dict(precondition=_condition(c))
    return dict(requires=tuple(dict.fromkeys(requires)), requires_not=tuple(dict.fromkeys(requires_not)),
                equal=tuple(equal), distinct=tuple(distinct), precondition=None)


def _effect_block(e: tuple, variables: tuple[Parameter, ...], condition: Condition | None) -> ConditionalEffect:
    causes, deletes, nested = [], [], []
    for x in _conjuncts(e):
        if x[0] == "atom":
            causes.append(Fact(x[1], tuple(x[2])))
        elif x[0] == "not":
            deletes.append(Fact(x[1][1], tuple(x[1][2])))
        elif x[0] == "forall":
            nested.append(_effect_block(x[2], _parameters(x[1]), None))
        elif x[0] == "when":
            nested.append(_effect_block(x[2], (), _condition(x[1])))
    return ConditionalEffect(variables=variables, condition=condition, causes=tuple(dict.fromkeys(causes)),
                             deletes=tuple(dict.fromkeys(deletes)), effects=tuple(nested))


def _schema(act: PddlAction, action_costs: bool) -> Schema:
    top = _effect_block(act.effect, (), None)
    cost, functions = 0.0, []
    for x in _conjuncts(act.effect):
        if x[0] == "cost":
            if isinstance(x[1], tuple):
                functions.append(Fact(x[1][0], tuple(x[1][1])))
            else:
                cost += x[1]
    if len(functions) > 1:
        raise PddlUnsupported("several cost functions in one action", "the HCG holds one cost function term "
                              "per action", act.line, act.col)
    return Schema(name=act.name, parameters=_parameters(act.parameters), causes=top.causes, deletes=top.deletes,
                  effects=top.effects, cost=cost if action_costs else 1.0,
                  cost_function=functions[0] if functions else None, **_precondition(act.precondition))


def hcg_model(domain: PddlDomain, problem: PddlProblem) -> tuple[DomainModel, Goal]:
    """The HCG's model and goal of a parsed domain and problem; raises ``PddlError`` (as the
    command line would) on a model that does not compile."""
    compile_model(domain, problem, lite=True)
    types = {ROOT_TYPE: None} | {n: p for n, p in domain.types.items() if n != ROOT_TYPE}
    for parent in [p for p in types.values() if p is not None and p not in types]:
        types[parent] = ROOT_TYPE
    action_costs = has_action_costs(domain)
    axioms = [Axiom(d.predicate, _parameters(d.parameters), _condition(d.condition)) for d in domain.derived]
    predicates = [Predicate(n, tuple(Parameter(f"?x{i}", p.type) for i, p in enumerate(_parameters(ps))))
                  for n, ps in domain.predicates.items()]
    goal_parts = _precondition(problem.goal)
    if goal_parts["precondition"] is None and not goal_parts["equal"] and not goal_parts["distinct"]:
        goal = Goal(goal_parts["requires"], goal_parts["requires_not"])
    else:
        head = GOAL_PREDICATE
        while head in domain.predicates:
            head += "_"
        axioms.append(Axiom(head, (), _condition(problem.goal)))
        predicates.append(Predicate(head))
        goal = Goal((Fact(head),))
    model = DomainModel(
        name=domain.name,
        types=tuple(TypeDef(n, p) for n, p in types.items()),
        predicates=tuple(predicates),
        schemas=tuple(_schema(a, action_costs) for a in domain.actions),
        entities=tuple(Entity(n, t) for n, t in list(domain.constants) + list(problem.objects)),
        facts=tuple(dict.fromkeys(Fact(p, tuple(a)) for p, a in problem.init)),
        axioms=tuple(axioms),
        values=tuple(FunctionValue(Fact(f, tuple(a)), v) for (f, a), v in problem.values.items()),
        action_costs=action_costs,
    )
    return model, goal


# ------------------------------------------------------------------------------------ model -> PDDL
def _typed(params: tuple[Parameter, ...]) -> list[tuple[str, str | tuple[str, ...]]]:
    return [(p.name, p.either if p.either else p.type) for p in params]


def _tree(c: Condition) -> tuple:
    match c:
        case Atom(predicate=p, args=a):
            return ("atom", p, tuple(a))
        case Equals(left=a, right=b):
            return ("=", a, b)
        case Not(operand=x):
            return ("not", _tree(x))
        case And(operands=xs):
            return ("and", [_tree(x) for x in xs])
        case Or(operands=xs):
            return ("or", [_tree(x) for x in xs])
        case Imply(antecedent=a, consequent=b):
            return ("imply", _tree(a), _tree(b))
        case Exists(variables=vs, body=b):
            return ("exists", _typed(vs), _tree(b))
        case Forall(variables=vs, body=b):
            return ("forall", _typed(vs), _tree(b))
    raise PddlError(f"not a condition: {c!r}")


def _atoms(facts, negated: bool = False) -> list[tuple]:
    return [("not", ("atom", f.predicate, tuple(f.args))) if negated else ("atom", f.predicate, tuple(f.args))
            for f in facts]


def _effect_tree(block: ConditionalEffect) -> tuple:
    body = ("and", _atoms(block.causes) + _atoms(block.deletes, True) + [_effect_tree(e) for e in block.effects])
    if block.condition is not None:
        body = ("when", _tree(block.condition), body)
    return ("forall", _typed(block.variables), body) if block.variables else body


def _action(schema: Schema, action_costs: bool) -> PddlAction:
    act = PddlAction(schema.name, _typed(schema.parameters))
    pre = (_atoms(schema.requires) + _atoms(schema.requires_not, True) + [("=", a, b) for a, b in schema.equal]
           + [("not", ("=", a, b)) for a, b in schema.distinct])
    if schema.precondition is not None:
        pre.append(_tree(schema.precondition))
    act.precondition = pre[0] if len(pre) == 1 and schema.precondition is not None else ("and", pre)
    effect = _atoms(schema.causes) + _atoms(schema.deletes, True) + [_effect_tree(e) for e in schema.effects]
    if action_costs:
        effect.append(("cost", schema.cost, None))
    if schema.cost_function is not None:
        effect.append(("cost", (schema.cost_function.predicate, tuple(schema.cost_function.args)), None))
    act.effect = ("and", effect)
    return act


def pddl_of(model: DomainModel, goal: Goal) -> tuple[PddlDomain, PddlProblem]:
    """The parsed PDDL of an HCG model and goal (see the module's doc)."""
    domain = PddlDomain(model.name)
    domain.types = {t.name: t.parent for t in model.types if t.name not in HIDDEN}
    # only the arity of a predicate matters to the compilation (the HCG types them by first use)
    domain.predicates = {p.name: [(f"?x{i}", ROOT_TYPE) for i in range(p.arity)] for p in model.predicates}
    functions = [s.cost_function for s in model.schemas if s.cost_function is not None]
    functions += [v.function for v in model.values]
    domain.functions = {f.predicate: [(f"?x{i}", ROOT_TYPE) for i in range(len(f.args))] for f in functions}
    domain.actions = [_action(s, model.action_costs) for s in model.schemas]
    axioms = list(model.axioms)
    problem = PddlProblem(model.name, model.name)
    problem.goal = ("and", _atoms(goal.facts) + _atoms(goal.facts_not, True))
    goal_rules = [a for a in axioms if goal.facts and a.predicate == goal.facts[0].predicate]
    if (len(goal.facts) == 1 and not goal.facts_not and not goal.facts[0].args and len(goal_rules) == 1
            and goal.facts[0].predicate.startswith(GOAL_PREDICATE)):
        # the goal formula, which ``hcg_model`` named: compiled as the goal again
        problem.goal = _tree(goal_rules[0].condition)
        axioms.remove(goal_rules[0])
        del domain.predicates[goal.facts[0].predicate]
    domain.derived = [PddlDerived(a.predicate, _typed(a.parameters), _tree(a.condition)) for a in axioms]
    problem.objects = [(e.name, e.type) for e in model.entities if e.name not in HIDDEN]
    problem.init = [(f.predicate, tuple(f.args)) for f in model.facts]
    problem.values = {(v.function.predicate, tuple(v.function.args)): v.value for v in model.values}
    problem.metric = model.action_costs
    return domain, problem
