"""ADL through the HCG: every construct as graph records that conform to the shapes, read back as the
same model, planned exactly as the PDDL read directly (plans checked by VAL), with explanations that
name the conditions that fired. (The shapes' known-bad graphs: services/validator/tests.)"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from logos_shared.domain import And, Atom, Exists, Forall, Imply, Or
from logos_shared.records import domain_model
from logos_sophia import pddl_import
from logos_sophia.planning import PddlError, PlanFound, adl, pddl, solve, solve_pddl
from logos_validator.engine import ShapeValidator

ADL_DIR = Path(__file__).resolve().parents[3] / "tests" / "data" / "pddl-adl"
PROBLEMS = [("assembly", "prob01"), ("caldera-sat18-adl", "p01"), ("elevators-sat08-strips", "p01"),
            ("miconic-simpleadl", "s2-2"), ("openstacks-sat08-adl", "p01"), ("psr-middle", "p01-s17-n2-l2-f30"),
            ("transport-sat08-strips", "p01")]

SWITCHES = """(define (domain switches)
  (:requirements :adl :derived-predicates :action-costs :typing)
  (:types switch lamp - thing robot)
  (:constants master - switch)
  (:predicates (on ?x - thing) (linked ?s - switch ?l - lamp) (lit) (broken ?l - lamp) (at ?r - robot ?t - thing))
  (:functions (total-cost) - number (effort ?s - switch) - number)
  (:derived (lit) (exists (?l - lamp) (and (on ?l) (not (broken ?l)))))
  (:action flip :parameters (?s - switch ?r - robot)
    :precondition (and (at ?r ?s) (or (not (on ?s)) (= ?s master)) (imply (on master) (not (= ?s master))))
    :effect (and (on ?s) (forall (?l - lamp) (when (and (linked ?s ?l) (not (broken ?l))) (on ?l)))
                 (increase (total-cost) (effort ?s))))
  (:action walk :parameters (?r - robot ?a ?b - (either switch lamp))
    :precondition (and (at ?r ?a) (forall (?l - lamp) (imply (on ?l) (not (= ?l ?b)))))
    :effect (and (not (at ?r ?a)) (at ?r ?b) (increase (total-cost) 1)))
  (:action smash :parameters (?l - lamp) :precondition (on ?l) :effect (and (broken ?l) (increase (total-cost) 9))))"""
SWITCHES_PROBLEM = """(define (problem lights) (:domain switches)
  (:objects s1 - switch l1 l2 - lamp r - robot)
  (:init (linked s1 l1) (linked master l2) (broken l2) (at r l2) (= (effort s1) 2) (= (effort master) 5)
         (= (total-cost) 0))
  (:goal (or (lit) (and (on master) (on s1))))
  (:metric minimize (total-cost)))"""


def imported(domain_text: str, problem_text: str):
    model, goal = adl.hcg_model(pddl.parse_domain(domain_text), pddl.parse_problem(problem_text))
    change, _ = pddl_import.import_change(model, goal, pddl_import.scope_of(model, "p"))
    return model, goal, change


def read_back(model, change):
    return domain_model(change.upsert_nodes, change.upsert_rels, name=model.name)


def _set_key(schema):
    return (schema.parameters, set(schema.requires), set(schema.requires_not), set(schema.causes),
            set(schema.deletes), set(schema.distinct), set(schema.equal), schema.cost, schema.cost_function,
            schema.precondition, tuple(_effect_key(e) for e in schema.effects))


def _effect_key(effect):
    return (effect.variables, effect.condition, set(effect.causes), set(effect.deletes),
            tuple(_effect_key(e) for e in effect.effects))


def test_every_construct_is_a_graph_structure_that_reads_back():
    model, goal, change = imported(SWITCHES, SWITCHES_PROBLEM)
    report = ShapeValidator().validate(change)
    assert report.conforms, report.violations[:3]
    labels = {label for n in change.upsert_nodes for label in n.labels}
    assert {"Formula", "ConditionalEffect", "Axiom", "FunctionValue"} <= labels
    connectives = {n.properties.get("connective") for n in change.upsert_nodes if "Formula" in n.labels}
    assert {"or", "not", "eq", "imply", "exists", "forall", "and"} <= connectives
    back = read_back(model, change)
    assert {s.name: _set_key(s) for s in back.schemas} == {s.name: _set_key(s) for s in model.schemas}
    assert back.axioms == model.axioms and set(back.values) == set(model.values) and back.action_costs
    flip, walk = (next(s for s in back.schemas if s.name == n) for n in ("flip", "walk"))
    # a precondition beyond literals is kept whole, as written
    assert isinstance(flip.precondition, And) and not flip.requires
    assert [type(x) for x in flip.precondition.operands] == [Atom, Or, Imply]
    # (forall (?l - lamp) (when (and ...) (on ?l))): a quantified effect holding a conditional one
    forall, = flip.effects
    assert forall.variables[0].type == "lamp" and forall.condition is None and not forall.causes
    assert isinstance(forall.effects[0].condition, And) and [str(f) for f in forall.effects[0].causes] == ["on(?l)"]
    assert str(flip.cost_function) == "effort(?s)"
    assert walk.parameters[1].either == ("lamp", "switch")
    assert isinstance(walk.precondition, And) and isinstance(walk.precondition.operands[1], Forall)
    lit = next(a for a in back.axioms if a.predicate == "lit")
    assert isinstance(lit.condition, Exists)
    # the disjunctive goal is an axiom of the scope
    assert len(goal.facts) == 1 and any(a.predicate == goal.facts[0].predicate for a in back.axioms)


def test_the_hcg_model_plans_as_the_pddl(tmp_path):
    (tmp_path / "d.pddl").write_text(SWITCHES)
    (tmp_path / "p.pddl").write_text(SWITCHES_PROBLEM)
    model, goal, change = imported(SWITCHES, SWITCHES_PROBLEM)
    direct = solve_pddl(tmp_path / "d.pddl", tmp_path / "p.pddl", quality="optimal")
    through = solve(read_back(model, change), goal, quality="optimal")
    assert isinstance(through, PlanFound)
    steps = lambda result: [(s.schema, s.args) for s in result.plan.steps]
    assert steps(through) == steps(direct) == [("walk", ("r", "l2", "s1")), ("flip", ("s1", "r"))]
    assert through.plan.cost == direct.plan.cost == 3.0


@pytest.mark.parametrize(("domain", "problem"), PROBLEMS)
def test_ipc_adl_problems_through_the_hcg(domain, problem, tmp_path, validate_bin):
    domain_file, problem_file = ADL_DIR / domain / "domain.pddl", ADL_DIR / domain / f"{problem}.pddl"
    model, goal, change = imported(domain_file.read_text(), problem_file.read_text())
    report = ShapeValidator().validate(change)
    assert report.conforms, report.violations[:3]
    back = read_back(model, change)
    assert {s.name: _set_key(s) for s in back.schemas} == {s.name: _set_key(s) for s in model.schemas}
    assert back.axioms == model.axioms
    through = solve(back, goal, time_limit=60)
    direct = solve_pddl(domain_file, problem_file, time_limit=60)
    assert isinstance(through, PlanFound) and isinstance(direct, PlanFound)
    assert [(s.schema, s.args) for s in through.plan.steps] == [(s.schema, s.args) for s in direct.plan.steps]
    plan_file = tmp_path / "plan"
    plan_file.write_text(pddl.plan_to_ipc(through.plan.steps, through.plan.cost if model.action_costs else None))
    checked = subprocess.run([str(validate_bin), str(domain_file), str(problem_file), str(plan_file)],
                             capture_output=True, text=True, timeout=60)
    assert "Plan valid" in checked.stdout, checked.stdout + checked.stderr


def test_explanations_through_the_hcg_name_the_condition_that_fired():
    """A plan from the HCG's model: the link from a conditional effect carries its condition, the
    link from a derived fact the body of the axiom behind it."""
    from logos_sophia.planning import GOAL, explain_step

    model, goal, change = imported(SWITCHES, SWITCHES_PROBLEM)
    plan = solve(read_back(model, change), goal, quality="optimal").plan
    flip = plan.steps[1]
    assert flip.signature == "flip(s1, r)" and "on(l1)" in {str(f) for f in flip.causes}
    # the disjunctive goal holds as lit() does, and lit() as lamp l1 is on and not broken
    reached = next(lk for lk in plan.causal_links if lk.producer == 1 and lk.consumer == GOAL)
    assert [str(f) for f in reached.condition] == ["lit()"] and not reached.condition_not
    lit = next(b for b in flip.because if str(b.fact) == "lit()")
    assert lit.derived and [str(f) for f in lit.requires] == ["on(l1)"] and [str(f) for f in lit.requires_not] == ["broken(l1)"]
    fired = next(b for b in flip.because if str(b.fact) == "on(l1)")
    # (linked is static: static facts are left out of the links)
    assert not fired.requires and [str(f) for f in fired.requires_not] == ["broken(l1)"]
    assert "(as " in str(explain_step(plan, 1))


def test_a_malformed_adl_domain_is_refused_before_any_record():
    bad = SWITCHES.replace("(:derived (lit)", "(:derived (glowing)")
    with pytest.raises(PddlError, match="glowing"):
        adl.hcg_model(pddl.parse_domain(bad), pddl.parse_problem(SWITCHES_PROBLEM))
