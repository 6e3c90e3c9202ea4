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
    assert drive.precondition[0] == "and" and ("not", ("=", "?from", "?to")) in drive.precondition[1]
    load = dom.actions[1]
    assert load.parameters[0] == ("?v", ("car", "van"))
    assert ("not", ("atom", "busy", ("?v",))) in load.precondition[1]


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
    assert prob.goal == ("atom", "in", ("a", "b"))
    assert goal.facts == (Fact("in", ("a", "b")),)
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
    assert str(info.value).startswith(f"line {line}, column {info.value.column}:")


def test_syntax_error_names_the_column():
    with pytest.raises(PddlSyntaxError) as info:
        parse_domain("(define (domain d)\n  (:predicates (p))\n  (:action a :parameters (?x)\n     :bogus (p)))")
    assert (info.value.line, info.value.column) == (4, 6)
    with pytest.raises(PddlSyntaxError) as info:
        parse_problem("(define (problem q) (:domain d)\n (:init (p ?x)) (:goal (p)))")
    assert (info.value.line, info.value.column) == (2, 9) and "ground" in str(info.value)


def test_tokens_follow_the_grammar():
    from logos_sophia.planning.pddl import tokenize

    assert tokenize("(aircraft?a) ;(ignored)\n(AT?x?y)") == ["(", "aircraft", "?a", ")", "(", "at", "?x", "?y", ")"]
    toks = tokenize("(a\n  ?Bb)")
    assert [(t, t.line, t.col) for t in toks] == [("(", 1, 1), ("a", 1, 2), ("?bb", 2, 3), (")", 2, 6)]
    dom = parse_domain("(define (domain z) (:predicates (aircraft?a)(at?a?c))"
                       "(:action fly :parameters(?a?c) :precondition(aircraft?a) :effect(at?a?c)))")
    assert dom.predicates["at"] == [("?a", "object"), ("?c", "object")]
    assert dom.actions[0].parameters == [("?a", "object"), ("?c", "object")]


@pytest.mark.parametrize(
    "text, construct, at",
    [
        ("(define (domain d)\n (:requirements :strips :fluents))", "requirement :fluents", ":fluents"),
        ("(define (domain d) (:requirements :durative-actions))", "requirement :durative-actions", ":durative-actions"),
        ("(define (domain d) (:requirements :numeric-fluents))", "requirement :numeric-fluents", ":numeric"),
        ("(define (domain d) (:requirements :timed-initial-literals))", "requirement :timed-initial-literals", ":timed"),
        ("(define (domain d) (:durative-action a :parameters ()))", "section :durative-action", "(:durative"),
        ("(define (domain d) (:predicates (p)) (:action a :parameters () :precondition (p) "
         ":effect (increase (fuel) 1)))", "'increase'", "(increase"),
        ("(define (domain d) (:predicates (p)) (:action a :parameters () :precondition (p) "
         ":effect (decrease (total-cost) 1)))", "'decrease'", "(decrease"),
        ("(define (domain d) (:predicates (p)) (:action a :parameters () :precondition (< (fuel) 2) "
         ":effect (p)))", "'<'", "(< "),
        ("(define (domain d) (:predicates (p ?x)) (:action a :parameters () :precondition () "
         ":effect (forall (?x) (when (p ?x) (increase (total-cost) 1)))))", "conditional action cost", "(increase"),
        ("(define (domain d) (:functions (loc ?x) - place))", "object fluents", "place"),
    ],
)
def test_unsupported_constructs_are_refused_by_name_and_place(text, construct, at):
    before = text[: text.index(at)]
    place = (before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1)
    with pytest.raises(PddlUnsupported) as info:
        parse_domain(text)
    assert info.value.construct == construct
    assert (info.value.line, info.value.column) == place
    assert "not supported" in str(info.value) and f"line {place[0]}, column {place[1]}" in str(info.value)


def test_unsupported_in_problem():
    with pytest.raises(PddlUnsupported, match=":metric"):
        parse_problem("(define (problem p) (:domain d) (:init) (:goal (p)) (:metric maximize (total-cost)))")
    with pytest.raises(PddlUnsupported, match="timed initial literals"):
        parse_problem("(define (problem p) (:domain d) (:init (at 10 (p))) (:goal (p)))")
    with pytest.raises(PddlUnsupported, match="cost functions"):
        parse_problem("(define (problem p) (:domain d) (:init (= (fuel) (f))) (:goal (p)))")
    with pytest.raises(PddlSyntaxError, match="no :goal"):
        parse_problem("(define (problem p) (:domain d) (:init))")
    prob = parse_problem("(define (problem p) (:domain d) (:init (= (total-cost) 0) (= (len a b) 7)) (:goal (p)) "
                         "(:metric minimize (total-cost)))")
    assert prob.metric and prob.values == {("total-cost", ()): 0.0, ("len", ("a", "b")): 7.0}


ADL_DOMAIN = """(define (domain lamps) (:requirements :adl :derived-predicates)
  (:predicates (on ?l) (lit) (wired ?l))
  (:derived (lit) (exists (?l) (on ?l)))
  (:action flip :parameters (?l) :precondition (wired ?l)
     :effect (and (when (on ?l) (not (on ?l))) (when (not (on ?l)) (on ?l)))))"""


def test_hcg_model_refuses_adl_by_name_and_place():
    problem = "(define (problem p) (:domain lamps) (:objects a) (:init (wired a)) (:goal (lit)))"
    with pytest.raises(PddlUnsupported) as info:
        loads(ADL_DOMAIN, problem)
    assert info.value.construct == "derived predicate" and info.value.line == 3
    model, goal = loads(ADL_DOMAIN, problem, lite=True)
    assert [s.name for s in model.schemas] == ["flip"] and len(model.axioms) == 1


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
        "import sys\n"
        "from logos_sophia.planning.__main__ import main\n"
        "assert main(['d.pddl', 'p.pddl', '--out', 'plan']) == 0\n"
        "assert 'msgspec' not in sys.modules and 'logos_shared.domain' not in sys.modules\n"
        "print('checked')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, check=True, capture_output=True, text=True)
    assert out.stdout.strip() == "checked"
    model, goal = loads(DOMAIN, PROBLEM)
    steps = parse_ipc_plan((tmp_path / "plan").read_text())
    assert steps and validate([f"{n}({', '.join(a)})" for n, a in steps], model, goal).valid


def test_fixed_action_costs_reach_the_domain_model_and_the_cost_line():
    from logos_sophia.planning.pddl import has_action_costs

    dom = """(define (domain c) (:requirements :action-costs) (:predicates (p) (q))
      (:functions (total-cost) - number)
      (:action a :parameters () :precondition (p) :effect (and (q) (increase (total-cost) 3)))
      (:action b :parameters () :precondition (p) :effect (q)))"""
    model, goal = loads(dom, "(define (problem x) (:domain c) (:init (p)) (:goal (q)) (:metric minimize (total-cost)))")
    assert {s.name: s.cost for s in model.schemas} == {"a": 3.0, "b": 0.0}
    assert has_action_costs(parse_domain(dom)) and not has_action_costs(parse_domain(DOMAIN))
    result = solve(model, goal, quality="optimal")
    assert result.plan.signatures == ["b()"]
    assert plan_to_ipc(result.plan, cost=result.plan.cost).splitlines()[-1] == "; cost = 0 (general cost)"
