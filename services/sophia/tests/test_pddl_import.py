"""PDDL problems as HCG knowledge: the records conform to the shapes and read back as the same model."""

from __future__ import annotations

from pathlib import Path

import pytest

from logos_shared.records import domain_model
from logos_shared.graph import NodeRecord
from logos_sophia import pddl_import
from logos_sophia.planning import PddlUnsupported, pddl
from logos_validator.engine import ShapeValidator

SUITE = Path(__file__).resolve().parents[3] / "tests" / "data" / "pddl"
PROBLEMS = [("blocks", "probBLOCKS-4-0"), ("gripper", "prob01"), ("logistics00", "probLOGISTICS-4-0"),
            ("depot", "p01"), ("satellite", "p01-pfile1")]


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


def test_an_action_without_add_effects_is_refused():
    domain = """(define (domain d) (:requirements :strips) (:predicates (p ?x) (q ?x))
      (:action wipe :parameters (?x) :precondition (p ?x) :effect (not (p ?x))))"""
    problem = "(define (problem p1) (:domain d) (:objects a) (:init (p a)) (:goal (q a)))"
    model, goal = pddl.loads(domain, problem)
    with pytest.raises(PddlUnsupported, match="action wipe.*no positive precondition or no add effect"):
        pddl_import.import_change(model, goal, pddl_import.scope_of(model, "p1"))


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
