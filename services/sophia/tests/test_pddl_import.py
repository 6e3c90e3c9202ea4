"""PDDL problems as HCG knowledge: the records conform to the shapes and read back as the same model."""

from __future__ import annotations

from pathlib import Path

import msgspec
import pytest

from logos_shared.records import domain_model
from logos_shared.graph import NodeRecord
from logos_sophia import pddl_import
from logos_sophia.planning import PddlUnsupported, pddl, solve
from logos_validator.engine import ShapeValidator

SUITE = Path(__file__).resolve().parents[3] / "tests" / "data" / "pddl"
PROBLEMS = [("blocks", "probBLOCKS-4-0"), ("gripper", "prob01"), ("logistics00", "probLOGISTICS-4-0"),
            ("depot", "p01"), ("satellite", "p01-pfile1"), ("bins", "p01")]


def _schema_key(schema):
    return (schema.parameters, set(schema.requires), set(schema.requires_not), set(schema.causes),
            set(schema.deletes), set(schema.distinct), set(schema.equal))


@pytest.mark.parametrize(("domain", "problem"), PROBLEMS)
def test_import_conforms_and_round_trips(domain, problem):
    model, goal = pddl.load(SUITE / domain / "domain.pddl", SUITE / domain / f"{problem}.pddl")
    scope = pddl_import.scope_of(model, problem)
    change, uuids = pddl_import.import_change(model, goal, scope)
    report = ShapeValidator().validate(change)
    assert report.conforms, report.violations[:3]
    assert all(n.properties.get("scope") == scope for n in change.upsert_nodes)
    back = domain_model(change.upsert_nodes, change.upsert_rels, name=model.name)
    assert sorted(back.facts) == sorted(model.facts)
    assert {e.name: e.type for e in back.entities}.items() >= {e.name: e.type for e in model.entities}.items()
    theirs = {s.name: _schema_key(s) for s in model.schemas}
    assert {s.name: _schema_key(s) for s in back.schemas} == theirs
    again, _ = pddl_import.import_change(model, goal, scope)
    assert {n.uuid for n in again.upsert_nodes} == {n.uuid for n in change.upsert_nodes}


@pytest.mark.parametrize(("domain", "problem"), PROBLEMS)
def test_the_model_read_back_plans_as_the_pddl(domain, problem):
    model, goal = pddl.load(SUITE / domain / "domain.pddl", SUITE / domain / f"{problem}.pddl")
    change, _ = pddl_import.import_change(model, goal, pddl_import.scope_of(model, problem))
    back = domain_model(change.upsert_nodes, change.upsert_rels, name=model.name)
    direct, read_back = solve(model, goal, quality="optimal"), solve(back, goal, quality="optimal")
    steps = lambda result: [(s.schema, s.args) for s in result.plan.steps]
    assert steps(direct) and direct.plan.cost == read_back.plan.cost


def test_deletes_only_and_negative_only_actions_are_imported():
    model, goal = pddl.load(SUITE / "bins" / "domain.pddl", SUITE / "bins" / "p01.pddl")
    change, _ = pddl_import.import_change(model, goal, pddl_import.scope_of(model, "p01"))
    back = domain_model(change.upsert_nodes, change.upsert_rels)
    schemas = {s.name: s for s in back.schemas}
    assert not schemas["open-bin"].requires and not schemas["open-bin"].causes
    assert [str(f) for f in schemas["open-bin"].deletes] == ["closed(?b)"]
    assert not schemas["reset"].parameters and schemas["reset"].deletes
    plan = solve(back, goal).plan
    assert ("open-bin", ("b1",)) in [(s.schema, s.args) for s in plan.steps]


def test_constants_in_action_bodies_read_back():
    domain = """(define (domain d) (:requirements :strips :typing) (:types place) (:constants home - place)
      (:predicates (at ?p - place) (visited ?p - place))
      (:action go :parameters (?p - place) :precondition (at home)
        :effect (and (at ?p) (not (at home)) (visited ?p))))"""
    problem = "(define (problem p1) (:domain d) (:objects shop - place) (:init (at home)) (:goal (visited shop)))"
    model, goal = pddl.loads(domain, problem)
    change, _ = pddl_import.import_change(model, goal, pddl_import.scope_of(model, "p1"))
    assert ShapeValidator().validate(change).conforms
    back = domain_model(change.upsert_nodes, change.upsert_rels)
    assert [(s.schema, s.args) for s in solve(back, goal).plan.steps] == [("go", ("shop",))]


def test_an_action_without_any_effect_is_refused():
    domain = """(define (domain d) (:requirements :strips) (:predicates (p ?x) (q ?x))
      (:action look :parameters (?x) :precondition (p ?x) :effect (and))
      (:action make :parameters (?x) :precondition (p ?x) :effect (q ?x)))"""
    problem = "(define (problem p1) (:domain d) (:objects a) (:init (p a)) (:goal (q a)))"
    model, goal = pddl.loads(domain, problem)
    with pytest.raises(PddlUnsupported, match="action look.*no effect"):
        pddl_import.import_change(model, goal, pddl_import.scope_of(model, "p1"))


def test_the_shapes_reject_an_import_missing_a_node():
    model, goal = pddl.load(SUITE / "bins" / "domain.pddl", SUITE / "bins" / "p01.pddl")
    change, _ = pddl_import.import_change(model, goal, pddl_import.scope_of(model, "p01"))
    template = next(n for n in change.upsert_nodes if "StateTemplate" in n.labels)
    dangling = msgspec.structs.replace(change, upsert_nodes=tuple(n for n in change.upsert_nodes if n is not template))
    report = ShapeValidator().validate(dangling)
    assert not report.conforms
    assert any("does not exist" in v.message for v in report.violations)


def test_scoped_states_do_not_collide_with_the_world():
    model, goal = pddl.load(SUITE / "blocks" / "domain.pddl", SUITE / "blocks" / "probBLOCKS-4-0.pddl")
    one, _ = pddl_import.import_change(model, goal, "pddl:blocks/a")
    two, _ = pddl_import.import_change(model, goal, "pddl:blocks/b")
    states = lambda ch: {n.uuid for n in ch.upsert_nodes if isinstance(n, NodeRecord) and "State" in n.labels}
    assert states(one) and not states(one) & states(two)


def test_a_changed_problem_replaces_the_scopes_facts():
    """Importing a changed problem under the same name: the facts it no longer states stop being current."""
    from logos_shared.records import current_facts

    domain = """(define (domain d) (:requirements :strips) (:predicates (p ?x) (q ?x))
      (:action go :parameters (?x) :precondition (p ?x) :effect (and (q ?x) (not (p ?x)))))"""
    first, goal = pddl.loads(domain, "(define (problem p1) (:domain d) (:objects a b) (:init (p a) (q b)) (:goal (q a)))")
    changed, _ = pddl.loads(domain, "(define (problem p1) (:domain d) (:objects a) (:init (p a)) (:goal (q a)))")
    scope = pddl_import.scope_of(first, "p1")
    old, _ = pddl_import.import_change(first, goal, scope)
    new, _ = pddl_import.import_change(changed, goal, scope, held=first.facts)
    graph = {n.uuid: n for n in old.upsert_nodes + new.upsert_nodes}
    rels = {r.key: r for r in old.upsert_rels + new.upsert_rels}  # the later write of a relationship wins
    assert sorted(map(str, current_facts(list(graph.values()), list(rels.values())))) == ["p(a)"]
    from logos_shared.graph import Neighbourhood

    report = ShapeValidator().validate(new, Neighbourhood(nodes=old.upsert_nodes, rels=old.upsert_rels))
    assert report.conforms, report.violations[:3]


def test_a_problem_past_the_import_limits_is_refused_naming_them():
    from logos_shared.errors import BadRequest

    domain = """(define (domain d) (:requirements :strips) (:predicates (p ?x) (q ?x))
      (:action go :parameters (?x) :precondition (p ?x) :effect (q ?x)))"""
    objects = " ".join(f"o{i}" for i in range(pddl_import.MAX_OBJECTS + 1))
    model, goal = pddl.loads(domain, f"(define (problem big) (:domain d) (:objects {objects}) (:init (p o1)) (:goal (q o1)))")
    with pytest.raises(BadRequest, match=f"at most {pddl_import.MAX_OBJECTS} can be imported") as caught:
        pddl_import.import_change(model, goal, pddl_import.scope_of(model, "big"))
    assert caught.value.detail["limit"] == "max_objects"
