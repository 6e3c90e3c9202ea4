"""The ADL shapes: a domain with every ADL construct conforms, and each known-bad graph is refused by
the shape that guards it (FormulaShape, FormulaVariableShape, EffectVariableShape,
ConditionalEffectShape, AxiomShape, FunctionValueShape, ParameterShape)."""

from __future__ import annotations

import msgspec
import pytest

from logos_shared import records
from logos_shared.domain import (
    And,
    Atom,
    Axiom,
    ConditionalEffect,
    DomainModel,
    Entity,
    Equals,
    Exists,
    Forall,
    FunctionValue,
    Imply,
    Not,
    Or,
    Parameter,
    Schema,
    TypeDef,
)
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_validator import ShapeValidator

L = Parameter("?l", "lamp")
SWITCHES = DomainModel(
    name="switches",
    types=(TypeDef("object"), TypeDef("thing", "object"), TypeDef("switch", "thing"), TypeDef("lamp", "thing"),
           TypeDef("robot", "object")),
    schemas=(
        Schema("flip", (Parameter("?s", "switch"), Parameter("?r", "robot")),
               requires=(Fact("at", ("?r", "?s")),), causes=(Fact("on", ("?s",)),), cost=0.0,
               cost_function=Fact("effort", ("?s",)),
               precondition=And((Or((Not(Atom("on", ("?s",))), Equals("?s", "master"))),
                                 Imply(Atom("on", ("master",)), Not(Equals("?s", "master")))),),
               effects=(ConditionalEffect(variables=(L,), effects=(ConditionalEffect(
                   condition=And((Atom("linked", ("?s", "?l")), Not(Atom("broken", ("?l",))))),
                   causes=(Fact("on", ("?l",)),)),)),)),
        Schema("walk", (Parameter("?r", "robot"), Parameter("?a", "object", either=("lamp", "switch")),
                        Parameter("?b", "object", either=("lamp", "switch"))),
               requires=(Fact("at", ("?r", "?a")),), causes=(Fact("at", ("?r", "?b")),),
               deletes=(Fact("at", ("?r", "?a")),), cost=1.0,
               precondition=Forall((L,), Imply(Atom("on", ("?l",)), Not(Equals("?l", "?b"))))),
    ),
    entities=(Entity("master", "switch"), Entity("s1", "switch"), Entity("l1", "lamp"), Entity("r", "robot")),
    facts=(Fact("linked", ("s1", "l1")), Fact("at", ("r", "l1"))),
    axioms=(Axiom("lit", (), Exists((L,), And((Atom("on", ("?l",)), Not(Atom("broken", ("?l",))))))),),
    values=(FunctionValue(Fact("effort", ("s1",)), 2.0), FunctionValue(Fact("effort", ("master",)), 5.0)),
    action_costs=True,
)


def test_a_domain_with_every_adl_construct_conforms(validator, switches):
    report = validator.validate(switches)
    assert report.conforms, report.violations[:3]
    labels = {label for n in switches.upsert_nodes for label in n.labels}
    assert {"Formula", "ConditionalEffect", "Axiom", "FunctionValue"} <= labels


@pytest.fixture(scope="module")
def switches() -> GraphChange:
    change, _ = records.model_change(SWITCHES, "pddl:switches/lights")
    return change


def _violations(validator: ShapeValidator, change: GraphChange, shape: str) -> list:
    report = validator.validate(change)
    return [v for v in report.violations if v.shape == shape]


def _replace_node(change: GraphChange, pick, **properties) -> tuple[GraphChange, NodeRecord]:
    node = next(n for n in change.upsert_nodes if pick(n))
    new = NodeRecord(node.uuid, node.labels, {**node.properties, **properties})
    nodes = tuple(new if n is node else n for n in change.upsert_nodes)
    return msgspec.structs.replace(change, upsert_nodes=nodes), node


def _formula(connective):
    return lambda n: "Formula" in n.labels and n.properties.get("connective") == connective


def _drop_rels(change: GraphChange, pick) -> GraphChange:
    return msgspec.structs.replace(change, upsert_rels=tuple(r for r in change.upsert_rels if not pick(r)))


def test_a_formula_with_an_unknown_connective_is_refused(validator, switches):
    change, node = _replace_node(switches, _formula("or"), connective="xor")
    assert any(v.focus_node == node.uuid for v in _violations(validator, change, "FormulaShape"))


def test_operands_must_fit_the_connective(validator, switches):
    imply = next(n for n in switches.upsert_nodes if _formula("imply")(n))
    change = _drop_rels(switches, lambda r: r.type == "THEN" and r.start == imply.uuid)
    assert any(v.focus_node == imply.uuid for v in _violations(validator, change, "FormulaShape"))
    negation = next(n for n in switches.upsert_nodes if _formula("not")(n))
    extra = next(r.end for r in switches.upsert_rels if r.type == "OPERAND" and r.start != negation.uuid)
    change = msgspec.structs.replace(switches, upsert_rels=switches.upsert_rels + (
        RelRecord("OPERAND", negation.uuid, extra, {"position": 1}),))
    assert any(v.focus_node == negation.uuid for v in _violations(validator, change, "FormulaShape"))
    exists = next(n for n in switches.upsert_nodes if _formula("exists")(n))
    bound = [r.end for r in switches.upsert_rels if r.type == "BINDS" and r.start == exists.uuid]
    change = msgspec.structs.replace(
        _drop_rels(switches, lambda r: r.type == "BINDS" and r.start == exists.uuid),
        upsert_nodes=tuple(n for n in switches.upsert_nodes if n.uuid not in bound))
    change = _drop_rels(change, lambda r: r.start in bound)
    assert any(v.focus_node == exists.uuid for v in _violations(validator, change, "FormulaShape"))


def test_an_unbound_variable_in_a_formula_is_refused(validator, switches):
    change, node = _replace_node(switches, _formula("eq"), args=["?nobody", "master"])
    hits = _violations(validator, change, "FormulaVariableShape")
    assert hits and any(v.value == "?nobody" for v in hits)


def test_an_unbound_variable_in_a_conditional_effect_is_refused(validator, switches):
    effect = next(n for n in switches.upsert_nodes if "ConditionalEffect" in n.labels)
    bound = [r.end for r in switches.upsert_rels if r.type == "BINDS" and r.start == effect.uuid]
    change = msgspec.structs.replace(
        _drop_rels(switches, lambda r: r.start in bound or (r.type == "BINDS" and r.start == effect.uuid)),
        upsert_nodes=tuple(n for n in switches.upsert_nodes if n.uuid not in bound))
    assert any(v.value == "?l" for v in _violations(validator, change, "EffectVariableShape") + _violations(
        validator, change, "FormulaVariableShape"))


def test_an_orphan_conditional_effect_and_formula_are_refused(validator, switches):
    change = _drop_rels(switches, lambda r: r.type in ("HAS_EFFECT", "PRECONDITION"))
    assert _violations(validator, change, "ConditionalEffectShape")
    assert _violations(validator, change, "FormulaShape")


def test_an_axiom_needs_its_head_and_condition(validator, switches):
    axiom = next(n for n in switches.upsert_nodes if "Axiom" in n.labels)
    change = _drop_rels(switches, lambda r: r.start == axiom.uuid and r.type in ("DERIVES", "WHEN"))
    paths = {v.path for v in _violations(validator, change, "AxiomShape") if v.focus_node == axiom.uuid}
    assert paths == {"DERIVES", "WHEN"}


def test_a_function_value_needs_a_number(validator, switches):
    change, node = _replace_node(switches, lambda n: "FunctionValue" in n.labels, value="five")
    assert any(v.focus_node == node.uuid and v.path == "value" for v in _violations(validator, change, "FunctionValueShape"))


def test_an_either_parameter_is_a_of_each_type_and_bound_once(validator, switches):
    walk = next(n for n in switches.upsert_nodes if "ProcessSchema" in n.labels and n.properties["name"] == "walk")
    params = {r.end for r in switches.upsert_rels if r.type == "HAS_PARAMETER" and r.start == walk.uuid}
    types = [r for r in switches.upsert_rels if r.type == "IS_A" and r.start in params]
    assert len(types) == 5  # ?r, and ?a, ?b each IS_A lamp and switch
    some_param = next(iter(params))
    formula = next(n for n in switches.upsert_nodes if _formula("forall")(n))
    change = msgspec.structs.replace(switches, upsert_rels=switches.upsert_rels + (
        RelRecord("BINDS", formula.uuid, some_param),))
    assert any(v.focus_node == some_param for v in _violations(validator, change, "ParameterShape"))
