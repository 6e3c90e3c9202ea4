"""PDDL reading and writing: supported subset, typed errors, IPC plan output."""

from __future__ import annotations

import pytest

from logos_shared.facts import Fact
from logos_sophia.planning import PddlSyntaxError, PddlUnsupported, PlanFound, PlanningModelError, solve, validate
from logos_sophia.planning.pddl import loads, parse_domain, parse_ipc_plan, parse_problem, plan_to_ipc

DOMAIN = """
; a small typed domain with negative preconditions and equality
(define (domain Shuttle)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types room vehicle - object car van - vehicle crate)
  (:constants depot - room)
  (:predicates (at ?v - vehicle ?r - room) (loaded ?v - vehicle ?c - crate) (in ?c - crate ?r - room)
               (busy ?v - vehicle) (link ?a ?b - room))
  (:action drive
    :parameters (?v - vehicle ?from ?to - room)
    :precondition (and (at ?v ?from) (link ?from ?to) (not (= ?from ?to)))
    :effect (and (at ?v ?to) (not (at ?v ?from))))
  (:action load
    :parameters (?v - (either car van) ?c - crate ?r - room)
    :precondition (and (at ?v ?r) (in ?c ?r) (not (busy ?v)))
    :effect (and (loaded ?v ?c) (busy ?v) (not (in ?c ?r))))
  (:action unload
    :parameters (?v - vehicle ?c - crate ?r - room)
    :precondition (and (at ?v ?r) (loaded ?v ?c))
    :effect (and (in ?c ?r) (not (busy ?v)) (not (loaded ?v ?c)))))
"""

PROBLEM = """
(define (problem move-two) (:domain SHUTTLE)
  (:objects r1 r2 - room c1 - car v1 - van x y - crate)
  (:INIT (AT c1 depot) (at v1 r1) (in x r1) (in y r1)
         (link depot r1) (link r1 depot) (link r1 r2) (link r2 r1))
  (:goal (AND (in x r2) (in y depot) (not (busy v1)))))
"""


def test_parse_typed_domain_with_either_and_constants():
    dom = parse_domain(DOMAIN)
    assert dom.name == "shuttle"
    assert dom.types["car"] == "vehicle" and dom.types["crate"] == "object"
    assert dom.constants == [("depot", "room")]
    drive = dom.actions[0]
    assert drive.distinct == [("?from", "?to")]
    load = dom.actions[1]
    assert load.parameters[0] == ("?v", ("car", "van"))
    assert load.pre_neg == [Fact("busy", ("?v",))]


def test_loads_and_solves_with_negative_preconditions():
    model, goal = loads(DOMAIN, PROBLEM)
    assert goal.facts_not == (Fact("busy", ("v1",)),)
    load = next(s for s in model.schemas if s.name == "load")
    assert Fact("either_car_van", ("?v",)) in load.requires
    assert Fact("either_car_van", ("c1",)) in model.facts
    result = solve(model, goal)
    assert isinstance(result, PlanFound)
    assert validate(result.plan, model, goal).valid
    text = plan_to_ipc(result.plan)
    lines = text.splitlines()
    assert lines[-1] == f"; cost = {len(result.plan)} (unit cost)"
    assert all(line.startswith("(") and line.endswith(")") for line in lines[:-1])
    assert parse_ipc_plan(text) == [(s.schema, s.args) for s in result.plan.steps]


def test_case_insensitive_and_repeated_predicate_parameters():
    dom = parse_domain("(DEFINE (DOMAIN L) (:PREDICATES (IN ?OBJ ?OBJ) (P)) "
                       "(:ACTION A :PARAMETERS (?X ?Y) :PRECONDITION (AND (P)) :EFFECT (IN ?X ?Y)))")
    assert dom.predicates["in"] == [("?obj", "object"), ("?obj", "object")]
    prob = parse_problem("(define (problem q) (:domain l) (:objects a b) (:init (P)) (:goal (in a b)))")
    model, goal = loads("(define (domain l) (:predicates (in ?obj ?obj) (p)) (:action a :parameters (?x ?y) "
                        ":precondition (p) :effect (in ?x ?y)))", "(define (problem q) (:domain l) (:objects a b) "
                        "(:init (p)) (:goal (in a b)))")
    assert prob.goal_pos == [Fact("in", ("a", "b"))]
    assert solve(model, goal).plan.signatures == ["a(a, b)"]


@pytest.mark.parametrize(
    "text, line, fragment",
    [
        ("(define (domain d)\n(:predicates (p))\n(:action a :parameters (?x) :effect (p))", 3, "not closed"),
        ("(define (domain d))\n)", 2, "unbalanced"),
        ("(define (domain d)\n (:predicates (p))\n (:bogus))", 3, "unknown domain section"),
        ("(define (domain d)\n (:action a\n :parameters (x) :effect (p)))", 3, "must start with '?'"),
        ("(define (domain d)\n (:predicates (p ?x - ))\n)", 2, "followed by a type"),
        ("", 1, "empty input"),
        ("(define (domain d)\n (:action a :parameters () :preconditions (p)))", 2, "unknown action keyword"),
    ],
)
def test_syntax_errors_carry_line_numbers(text, line, fragment):
    with pytest.raises(PddlSyntaxError) as info:
        parse_domain(text)
    assert info.value.line == line
    assert fragment in str(info.value)
    assert str(info.value).startswith(f"line {line}:")


@pytest.mark.parametrize(
    "text, construct",
    [
        ("(define (domain d) (:requirements :strips :conditional-effects))", "requirement :conditional-effects"),
        ("(define (domain d) (:requirements :adl))", "requirement :adl"),
        ("(define (domain d) (:requirements :fluents))", "requirement :fluents"),
        ("(define (domain d) (:requirements :durative-actions))", "requirement :durative-actions"),
        ("(define (domain d) (:requirements :derived-predicates))", "requirement :derived-predicates"),
        ("(define (domain d) (:requirements :disjunctive-preconditions))", "requirement :disjunctive-preconditions"),
        ("(define (domain d) (:requirements :universal-preconditions))", "requirement :universal-preconditions"),
        ("(define (domain d) (:predicates (p) (q)) (:action a :parameters () :precondition (p) "
         ":effect (when (p) (q))))", "'when'"),
        ("(define (domain d) (:predicates (p ?x)) (:action a :parameters () :precondition (forall (?x) (p ?x)) "
         ":effect (p ?x)))", "'forall'"),
        ("(define (domain d) (:predicates (p) (q)) (:action a :parameters () :precondition (or (p) (q)) "
         ":effect (q)))", "'or'"),
        ("(define (domain d) (:predicates (p ?x)) (:action a :parameters () :precondition (exists (?x) (p ?x)) "
         ":effect (p a)))", "'exists'"),
        ("(define (domain d) (:functions (fuel)) )", "section :functions"),
        ("(define (domain d) (:derived (p) (q)))", "section :derived"),
        ("(define (domain d) (:durative-action a :parameters ()))", "section :durative-action"),
        ("(define (domain d) (:predicates (p)) (:action a :parameters () :precondition (p) "
         ":effect (increase (fuel) 1)))", "'increase'"),
    ],
)
def test_unsupported_constructs_are_rejected(text, construct):
    with pytest.raises(PddlUnsupported) as info:
        parse_domain(text)
    assert info.value.construct == construct
    assert "not supported" in str(info.value)


def test_unsupported_in_problem():
    with pytest.raises(PddlUnsupported, match=":metric"):
        parse_problem("(define (problem p) (:domain d) (:init) (:goal (p)) (:metric minimize (total-cost)))")
    with pytest.raises(PddlUnsupported, match="numeric"):
        parse_problem("(define (problem p) (:domain d) (:init (= (fuel) 3)) (:goal (p)))")
    with pytest.raises(PddlSyntaxError, match="no :goal"):
        parse_problem("(define (problem p) (:domain d) (:init))")


def test_problem_referencing_unknown_names_is_a_model_error():
    dom = "(define (domain d) (:predicates (p ?x)) (:action a :parameters (?x) :precondition () :effect (p ?x)))"
    with pytest.raises(PlanningModelError, match="unknown entity 'zz'"):
        model, goal = loads(dom, "(define (problem q) (:domain d) (:objects a) (:init) (:goal (p zz)))")
        solve(model, goal)
    with pytest.raises(PlanningModelError, match="unknown predicate"):
        model, goal = loads(dom, "(define (problem q) (:domain d) (:objects a) (:init (r a)) (:goal (p a)))")
        solve(model, goal)


def test_negative_preconditions_plan_accepted_by_val(tmp_path, validate_bin):
    import subprocess

    model, goal = loads(DOMAIN, PROBLEM)
    result = solve(model, goal)
    (tmp_path / "d.pddl").write_text(DOMAIN)
    (tmp_path / "p.pddl").write_text(PROBLEM)
    (tmp_path / "plan").write_text(plan_to_ipc(result.plan))
    out = subprocess.run([str(validate_bin), str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"), str(tmp_path / "plan")],
                         capture_output=True, text=True, timeout=60)
    assert "Plan valid" in out.stdout, out.stdout


def test_results_do_not_depend_on_string_hashing(tmp_path):
    import subprocess
    import sys

    (tmp_path / "d.pddl").write_text(DOMAIN)
    (tmp_path / "p.pddl").write_text(PROBLEM)
    plans = set()
    for seed in ("1", "2", "3"):
        env = {**__import__("os").environ, "PYTHONHASHSEED": seed}
        out = subprocess.run([sys.executable, "-m", "logos_sophia.planning", str(tmp_path / "d.pddl"),
                              str(tmp_path / "p.pddl")], capture_output=True, text=True, timeout=60, env=env)
        assert out.returncode == 0, out.stderr
        plans.add(out.stdout)
    assert len(plans) == 1


def test_lite_load_grounds_like_the_model_types():
    from logos_sophia.planning.grounding import ground
    from logos_sophia.planning.search import greedy_search

    model, goal = loads(DOMAIN, PROBLEM)
    lmodel, lgoal = loads(DOMAIN, PROBLEM, lite=True)
    def pairs(facts):
        return [(f.predicate, f.args) for f in facts]

    assert pairs(lmodel.facts) == pairs(model.facts) and pairs(lgoal.facts_not) == pairs(goal.facts_not)
    task, ltask = ground(model, goal), ground(lmodel, lgoal)
    assert [task.signature(o) for o in range(task.num_ops)] == [ltask.signature(o) for o in range(ltask.num_ops)]
    assert greedy_search(task).plan == greedy_search(ltask).plan


def test_cli_writes_a_valid_plan_without_importing_the_bus_types(tmp_path):
    import subprocess
    import sys

    (tmp_path / "d.pddl").write_text(DOMAIN)
    (tmp_path / "p.pddl").write_text(PROBLEM)
    code = (
        "import sys, runpy\n"
        "sys.argv = ['x', 'd.pddl', 'p.pddl', '--out', 'plan']\n"
        "try:\n    runpy.run_module('logos_sophia.planning', run_name='__main__')\n"
        "except SystemExit as e:\n    assert e.code == 0, e.code\n"
        "assert 'msgspec' not in sys.modules and 'logos_shared.domain' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, check=True)
    model, goal = loads(DOMAIN, PROBLEM)
    steps = parse_ipc_plan((tmp_path / "plan").read_text())
    assert steps and validate([f"{n}({', '.join(a)})" for n, a in steps], model, goal).valid
