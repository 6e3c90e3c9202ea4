"""ADL, derived predicates and action costs: the command line's plans checked by VAL, and the
compilation's semantics on small hand-written domains."""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from logos_sophia.planning import PddlError, PlanningModelError
from logos_sophia.planning.grounding import GroundingInterrupted, ground
from logos_sophia.planning.pddl import loads
from logos_sophia.planning.search import greedy_search

ADL_DIR = Path(__file__).resolve().parents[3] / "tests" / "data" / "pddl-adl"

SELECTION = [
    ("elevators-sat08-strips", "p01", True),
    ("transport-sat08-strips", "p01", True),
    ("miconic-simpleadl", "s2-2", False),
    ("psr-middle", "p01-s17-n2-l2-f30", False),
    ("openstacks-sat08-adl", "p01", True),
    ("caldera-sat18-adl", "p01", False),
    ("assembly", "prob01", False),
]


def run_cli(domain: Path, problem: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "logos_sophia.planning", str(domain), str(problem), "--out", str(out),
                           "--time-limit", "60", *extra], capture_output=True, text=True, timeout=120)


def val(validate_bin, domain: Path, problem: Path, plan: Path) -> str:
    out = subprocess.run([str(validate_bin), str(domain), str(problem), str(plan)], capture_output=True, text=True,
                         timeout=60)
    return out.stdout + out.stderr


@pytest.mark.parametrize("dom, prob, costs", SELECTION)
def test_cli_plans_adl_and_cost_domains_valid_by_val(dom, prob, costs, validate_bin, tmp_path):
    domain, problem = ADL_DIR / dom / "domain.pddl", ADL_DIR / dom / f"{prob}.pddl"
    out = tmp_path / "plan"
    proc = run_cli(domain, problem, out)
    assert proc.returncode == 0, proc.stderr
    report = val(validate_bin, domain, problem, out)
    assert "Plan valid" in report, report
    last = out.read_text().splitlines()[-1]
    if costs:
        # the cost line agrees with VAL's value of the metric
        value = re.search(r"Final value: (\d+)", report).group(1)
        assert last == f"; cost = {value} (general cost)"
    else:
        steps = len(out.read_text().splitlines()) - 1
        assert last == f"; cost = {steps} (unit cost)"


def plan_text(domain: str, problem: str, tmp_path: Path, validate_bin) -> list[str]:
    # (VAL reads only actions that have a :precondition, empty or not; it cannot type-check
    # ``either`` parameters, so ``validate_bin=None`` skips it)
    (tmp_path / "d.pddl").write_text(domain)
    (tmp_path / "p.pddl").write_text(problem)
    proc = run_cli(tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "plan")
    assert proc.returncode == 0, proc.stderr
    if validate_bin is None:
        return (tmp_path / "plan").read_text().splitlines()
    report = val(validate_bin, tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "plan")
    assert "Plan valid" in report, report
    return (tmp_path / "plan").read_text().splitlines()


LAMPS = """(define (domain lamps) (:requirements :adl :typing :derived-predicates)
  (:types lamp switch)
  (:predicates (on ?l - lamp) (controls ?s - switch ?l - lamp) (all-on) (dark) (broken ?l - lamp))
  (:derived (all-on) (forall (?l - lamp) (or (on ?l) (broken ?l))))
  (:derived (dark) (not (exists (?l - lamp) (on ?l))))
  (:action toggle :parameters (?s - switch) :precondition (and)
     :effect (forall (?l - lamp) (and (when (and (controls ?s ?l) (on ?l)) (not (on ?l)))
                                      (when (and (controls ?s ?l) (not (on ?l))) (on ?l)))))
  (:action fix :parameters (?l - lamp) :precondition (and (broken ?l) (dark)) :effect (not (broken ?l))))"""


def test_conditional_effects_quantifiers_and_derived_predicates(tmp_path, validate_bin):
    problem = """(define (problem p) (:domain lamps) (:objects a b c - lamp s1 s2 - switch)
      (:init (controls s1 a) (controls s1 b) (controls s2 c) (on a) (on b) (broken c))
      (:goal (and (all-on) (not (broken c)))))"""
    lines = plan_text(LAMPS, problem, tmp_path, validate_bin)
    # c can only be fixed while every lamp is off (derived 'dark'), so s1 turns a and b off first
    assert lines[:-1] == ["(toggle s1)", "(fix c)", "(toggle s1)", "(toggle s2)"] or \
        lines[:-1] == ["(toggle s1)", "(fix c)", "(toggle s2)", "(toggle s1)"]


def test_add_wins_over_delete_in_one_step():
    dom = """(define (domain d) (:requirements :adl) (:predicates (p) (q))
      (:action a :parameters () :effect (and (when (p) (not (p))) (p) (q))))"""
    model, goal = loads(dom, "(define (problem x) (:domain d) (:init (p)) (:goal (and (p) (q))))", lite=True)
    task = ground(model, goal)
    state = task.successor(task.init, 0)
    assert task.goal <= state


def test_existential_parameters_are_not_printed(tmp_path, validate_bin):
    dom = """(define (domain d) (:requirements :adl) (:predicates (key ?k) (open ?d) (fits ?k ?d))
      (:action unlock :parameters (?d) :precondition (or (exists (?k) (and (key ?k) (fits ?k ?d))) (open ?d))
         :effect (open ?d)))"""
    problem = "(define (problem x) (:domain d) (:objects d1 k1 k2) (:init (key k2) (fits k2 d1)) (:goal (open d1)))"
    assert plan_text(dom, problem, tmp_path, validate_bin)[:-1] == ["(unlock d1)"]


def test_either_types_in_quantifiers(tmp_path):
    dom = """(define (domain d) (:requirements :adl :typing) (:types cat dog rock)
      (:predicates (fed ?x) (done))
      (:action feed :parameters (?x - (either cat dog)) :precondition (and) :effect (fed ?x))
      (:action finish :parameters () :precondition (forall (?x - (either cat dog)) (fed ?x)) :effect (done)))"""
    problem = "(define (problem x) (:domain d) (:objects c - cat g - dog r - rock) (:init) (:goal (done)))"
    lines = plan_text(dom, problem, tmp_path, None)
    assert sorted(lines[:-2]) == ["(feed c)", "(feed g)"] and lines[-2] == "(finish)"


ROADS = """(define (domain roads) (:requirements :typing :action-costs)
  (:types place) (:predicates (at ?p - place) (road ?a ?b - place))
  (:functions (total-cost) - number (length ?a ?b - place) - number)
  (:action drive :parameters (?a ?b - place) :precondition (and (at ?a) (road ?a ?b))
     :effect (and (not (at ?a)) (at ?b) (increase (total-cost) (length ?a ?b)))))"""
ROADS_PROBLEM = """(define (problem r) (:domain roads) (:objects s m t - place)
  (:init (at s) (road s t) (road s m) (road m t) (= (length s t) 10) (= (length s m) 2) (= (length m t) 3)
         (= (total-cost) 0))
  (:goal (at t)) (:metric minimize (total-cost)))"""


def test_cost_functions_give_the_general_cost_line(tmp_path, validate_bin):
    lines = plan_text(ROADS, ROADS_PROBLEM, tmp_path, validate_bin)
    cost = {"(drive s t)": 10, "(drive s m)": 2, "(drive m t)": 3}
    assert lines[-1] == f"; cost = {sum(cost[x] for x in lines[:-1])} (general cost)"


def test_missing_cost_value_is_named():
    model, goal = loads(ROADS, ROADS_PROBLEM.replace("(= (length m t) 3)", ""), lite=True)
    with pytest.raises(PlanningModelError, match=r"\(length m t\)"):
        ground(model, goal)


def test_unstratified_derived_predicates_are_refused():
    dom = """(define (domain d) (:requirements :adl :derived-predicates) (:predicates (p) (q) (r))
      (:derived (p) (not (q))) (:derived (q) (not (p)))
      (:action a :parameters () :effect (r)))"""
    model, goal = loads(dom, "(define (problem x) (:domain d) (:init) (:goal (and (r) (p))))", lite=True)
    with pytest.raises(PlanningModelError, match="stratified"):
        ground(model, goal)


def test_derived_predicate_in_an_effect_is_refused():
    dom = """(define (domain d) (:requirements :adl :derived-predicates) (:predicates (p) (q))
      (:derived (p) (q)) (:action a :parameters () :effect (p)))"""
    with pytest.raises(PddlError, match="derived predicate 'p'"):
        loads(dom, "(define (problem x) (:domain d) (:init) (:goal (p)))", lite=True)


def test_disjunctive_goal_and_unsolvable_adl(tmp_path):
    dom = """(define (domain d) (:requirements :adl) (:predicates (p) (q) (r))
      (:action a :parameters () :precondition (not (r)) :effect (p))
      (:action b :parameters () :precondition (p) :effect (and (r) (not (p)))))"""
    model, goal = loads(dom, "(define (problem x) (:domain d) (:init) (:goal (or (q) (and (r) (p)))))", lite=True)
    task = ground(model, goal)
    assert greedy_search(task).status == "exhausted"
    model, goal = loads(dom, "(define (problem x) (:domain d) (:init) (:goal (or (q) (r))))", lite=True)
    task = ground(model, goal)
    outcome = greedy_search(task)
    assert [task.names[o] for o in outcome.plan] == ["a", "b"]


def test_grounding_stops_at_its_deadline():
    model, goal = loads(LAMPS, "(define (problem p) (:domain lamps) (:objects a - lamp s - switch) "
                               "(:init (controls s a)) (:goal (all-on)))", lite=True)
    with pytest.raises(GroundingInterrupted):
        ground(model, goal, deadline=time.perf_counter() - 1.0)


def test_anytime_improves_on_the_first_plan(tmp_path, validate_bin):
    # the first plan drives s -> t (10); the improving searches find s -> m -> t (5)
    (tmp_path / "d.pddl").write_text(ROADS)
    (tmp_path / "p.pddl").write_text(ROADS_PROBLEM)
    first = run_cli(tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "first")
    assert first.returncode == 0, first.stderr
    assert (tmp_path / "first").read_text().splitlines() == ["(drive s t)", "; cost = 10 (general cost)"]
    better = run_cli(tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "better", "--anytime")
    assert better.returncode == 0, better.stderr
    assert (tmp_path / "better").read_text().splitlines() == ["(drive s m)", "(drive m t)", "; cost = 5 (general cost)"]
    assert "Plan valid" in val(validate_bin, tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "better")


def test_optimal_cli_on_a_cost_domain(tmp_path, validate_bin):
    (tmp_path / "d.pddl").write_text(ROADS)
    (tmp_path / "p.pddl").write_text(ROADS_PROBLEM)
    proc = run_cli(tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "plan", "--optimal")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "plan").read_text().splitlines()[-1] == "; cost = 5 (general cost)"
    assert "Plan valid" in val(validate_bin, tmp_path / "d.pddl", tmp_path / "p.pddl", tmp_path / "plan")


def test_memory_limit_stops_the_search(tmp_path):
    domain, problem = ADL_DIR / "psr-middle" / "domain.pddl", ADL_DIR / "psr-middle" / "p01-s17-n2-l2-f30.pddl"
    proc = run_cli(domain, problem, tmp_path / "plan", "--memory-limit", "1")
    assert proc.returncode == 2 and "limit reached: memory" in proc.stderr
    assert not (tmp_path / "plan").exists()


def test_causal_links_name_fired_conditions_and_derived_facts(tmp_path):
    from logos_shared.facts import Fact
    from logos_sophia.planning import GOAL, INIT, explain_order, explain_step, solve_pddl

    (tmp_path / "d.pddl").write_text(LAMPS)
    (tmp_path / "p.pddl").write_text("""(define (problem p) (:domain lamps) (:objects a b c - lamp s1 s2 - switch)
      (:init (controls s1 a) (controls s1 b) (controls s2 c) (on a) (on b) (broken c))
      (:goal (and (all-on) (not (broken c)))))""")
    plan = solve_pddl(tmp_path / "d.pddl", tmp_path / "p.pddl").plan
    assert [s.signature for s in plan.steps[:2]] == ["toggle(s1)", "fix(c)"]
    first = plan.steps[0]
    # the conditions under which toggle's effects fired are its requirements; it deletes on(a)
    # and on(b) and so causes the derived fact dark()
    assert {Fact("on", ("a",)), Fact("on", ("b",))} <= set(first.requires)
    assert Fact("dark", ()) in first.causes and Fact("on", ("a",)) in first.deletes
    links = {(lk.producer, str(lk.fact), lk.consumer) for lk in plan.causal_links}
    assert (INIT, "on(a)", 0) in links and (0, "dark()", 1) in links
    # the link says why: the derived fact holds as no lamp is on; on(a) went off as it was on
    dark = next(lk for lk in plan.causal_links if str(lk.fact) == "dark()")
    assert not dark.condition and {str(f) for f in dark.condition_not} == {"on(a)", "on(b)", "on(c)"}
    off = next(lk for lk in plan.causal_links if lk.producer == 0 and str(lk.fact) == "on(a)" and lk.negated)
    assert [str(f) for f in off.condition] == ["on(a)"]
    assert "produces dark() (as not on(a), not on(b), not on(c)) used by step 1 fix(c)" in str(explain_step(plan, 0))
    assert "dark() (as not on(a)" in str(explain_order(plan, 0, 1))
    # a plain effect's link has no condition
    fixed = next(lk for lk in plan.causal_links if str(lk.fact) == "broken(c)" and lk.consumer == GOAL)
    assert not fixed.condition and not fixed.condition_not and fixed.produced == "not broken(c)"
