"""Validation of a change in its neighbourhood: only touched nodes are checked, the change is applied to
the snapshot, and repeated calls on the shared engine do not leak state (no timing asserted)."""

from __future__ import annotations

import uuid as uuid_mod

from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, Neighbourhood, NodeRecord, RelRecord
from logos_shared.records import fact_properties
from logos_validator import apply_change


def uid() -> str:
    return str(uuid_mod.uuid4())


def move_gripper(domain) -> GraphChange:
    """The gripper moved from home to red_block: a new current state, the old one no longer current."""
    gripper = domain.uuid("gripper")
    old = domain.current_state("gripper", Fact.parse("arm_at(gripper, home)"))
    new = NodeRecord(uid(), ("State",), fact_properties(Fact.parse("arm_at(gripper, red_block)")))
    return GraphChange(upsert_nodes=(new,), upsert_rels=(
        RelRecord("HAS_STATE", gripper, new.uuid, {"current": True}),
        RelRecord("HAS_STATE", gripper, old.uuid, {"current": False})))


def small_neighbourhood(domain, change: GraphChange) -> Neighbourhood:
    """One hop around the touched nodes, plus IS_A ancestry, as hcg-store builds it."""
    touched = change.touched()
    rels = [r for r in domain.change.upsert_rels if r.start in touched or r.end in touched]
    keep = set(touched) | {r.start for r in rels} | {r.end for r in rels}
    todo = list(keep)
    while todo:
        u = todo.pop()
        for r in domain.change.upsert_rels:
            if r.type == "IS_A" and r.start == u and r.end not in keep:
                keep.add(r.end)
                todo.append(r.end)
                rels.append(r)
    rels += [r for r in domain.change.upsert_rels if r.type == "IS_A" and r.start in keep and r not in rels]
    return Neighbourhood(nodes=tuple(n for n in domain.change.upsert_nodes if n.uuid in keep), rels=tuple(rels))


def test_state_change_in_small_neighbourhood(validator, domain):
    change = move_gripper(domain)
    hood = small_neighbourhood(domain, change)
    assert len(hood.nodes) < len(domain.change.upsert_nodes)
    report = validator.validate(change, hood)
    assert report.conforms, report.violations


def test_context_nodes_are_not_checked(validator, domain):
    """Only touched nodes are checked: a neighbour sent without its own neighbourhood is context."""
    red = domain.by_name["red_block"]
    state = domain.current_state("red_block", Fact.parse("on(red_block, table)"))
    moved = NodeRecord(red.uuid, red.labels, {**red.properties, "position_x": -0.1})
    # the state is sent with its labels only: as a focus it would fail (no predicate) ...
    bare_state = NodeRecord(state.uuid, ("State",), {})
    block = domain.by_name["Block"]
    hood = Neighbourhood(nodes=(red, bare_state, block),
                         rels=(RelRecord("HAS_STATE", red.uuid, state.uuid, {"current": True}),
                               RelRecord("IS_A", red.uuid, block.uuid)))
    report = validator.validate(GraphChange(upsert_nodes=(moved,)), hood)
    assert report.conforms, report.violations
    # ... and the same neighbour as an end of a changed relationship is checked
    touch = GraphChange(upsert_rels=(RelRecord("HAS_STATE", red.uuid, state.uuid, {"current": False}),))
    report = validator.validate(touch, hood)
    assert {(v.focus_node, v.path) for v in report.violations} == {(state.uuid, "predicate")}


def test_neighbour_types_satisfy_sh_class(validator, domain):
    """A neighbour's labels are what sh:class sees; without the neighbour the reference dangles."""
    node = NodeRecord(uid(), ("Entity",), {"name": "b"})
    concept = domain.by_name["Block"]
    change = GraphChange(upsert_nodes=(node,), upsert_rels=(RelRecord("IS_A", node.uuid, concept.uuid),))
    assert validator.validate(change, Neighbourhood(nodes=(concept,))).conforms
    report = validator.validate(change, Neighbourhood())
    assert {(v.focus_node, v.shape) for v in report.violations} >= {(concept.uuid, "ExistingNodeShape"),
                                                                    (node.uuid, "EntityShape")}


def test_apply_change_semantics(domain):
    change = move_gripper(domain)
    old_key = change.upsert_rels[1].key
    nodes, rels = apply_change(change, domain.neighbourhood)
    assert change.upsert_nodes[0].uuid in nodes
    assert rels[old_key].properties == {"current": False}
    gone = domain.by_name["red_block"].uuid
    nodes, rels = apply_change(GraphChange(delete_nodes=(gone,)), domain.neighbourhood)
    assert gone not in nodes
    assert any(gone in (r.start, r.end) for r in rels.values())  # relationships are not deleted with it


def test_empty_change_conforms(validator, domain):
    assert validator.validate(GraphChange(), domain.neighbourhood).conforms


def test_repeated_validation_is_stable(validator, domain):
    """The engine reuses its shapes and prepared queries across calls; a bad change must not change
    the verdict on the good one that follows (and vice versa)."""
    good = move_gripper(domain)
    bad_node = NodeRecord(uid(), ("Entity",), {"name": "x", "mass": -1.0})
    bad = GraphChange(upsert_nodes=(bad_node,), upsert_rels=(RelRecord("IS_A", bad_node.uuid, domain.uuid("Block")),))
    hood = small_neighbourhood(domain, good)
    first_bad = validator.validate(bad, domain.neighbourhood)
    for _ in range(5):
        assert validator.validate(good, hood).conforms
        assert validator.validate(bad, domain.neighbourhood) == first_bad
    assert not first_bad.conforms


def test_module_level_helpers(domain):
    from logos_validator import default_validator, validate, validate_plan

    assert default_validator() is default_validator()
    assert validate(move_gripper(domain), domain.neighbourhood).conforms
    assert not validate_plan([], [], domain.neighbourhood).conforms
