"""The allow-list: labels, relationship types and properties must be declared by the core ontology."""

from __future__ import annotations

import uuid as uuid_mod

from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_validator import ALLOW_LIST, check_allow_list


def uid() -> str:
    return str(uuid_mod.uuid4())


def test_domain_is_allow_listed(validator, domain):
    assert check_allow_list(domain.change, validator.ontology) == []


def test_unknown_label(validator, domain, find):
    node = NodeRecord(uid(), ("Entity", "Robot"), {"name": "r2"})
    change = GraphChange(upsert_nodes=(node,), upsert_rels=(RelRecord("IS_A", node.uuid, domain.uuid("Gripper")),))
    report = validator.validate(change, domain.neighbourhood)
    assert not report.conforms
    hits = find(report, focus=node.uuid, shape=ALLOW_LIST)
    assert len(hits) == 1 and hits[0].value == "Robot" and "Robot" in hits[0].message


def test_node_without_label(validator, find):
    node = NodeRecord(uid(), (), {"name": "nothing"})
    report = validator.validate(GraphChange(upsert_nodes=(node,)))
    assert find(report, focus=node.uuid, shape=ALLOW_LIST)


def test_unknown_relationship_type(validator, domain, find):
    rel = RelRecord("LIKES", domain.uuid("gripper"), domain.uuid("red_block"))
    report = validator.validate(GraphChange(upsert_rels=(rel,)), domain.neighbourhood)
    assert not report.conforms
    hits = find(report, focus=rel.start, shape=ALLOW_LIST, path="LIKES")
    assert hits and "LIKES" in hits[0].message


def test_unknown_relationship_type_in_delete(validator, domain, find):
    rel = RelRecord("LIKES", domain.uuid("gripper"), domain.uuid("red_block"))
    report = validator.validate(GraphChange(delete_rels=(rel,)), domain.neighbourhood)
    assert find(report, shape=ALLOW_LIST, path="LIKES")


def test_unknown_property(validator, domain, find):
    node = NodeRecord(uid(), ("Entity",), {"name": "b", "weight": 3.0})
    change = GraphChange(upsert_nodes=(node,), upsert_rels=(RelRecord("IS_A", node.uuid, domain.uuid("Block")),))
    report = validator.validate(change, domain.neighbourhood)
    hits = find(report, focus=node.uuid, shape=ALLOW_LIST, path="weight")
    assert hits and hits[0].value == "weight"


def test_property_on_the_wrong_label(validator, find):
    plan = NodeRecord(uid(), ("Plan",), {"name": "p", "mass": 1.0})
    report = validator.validate(GraphChange(upsert_nodes=(plan,)))
    hits = find(report, focus=plan.uuid, shape=ALLOW_LIST, path="mass")
    assert hits and "Entity" in hits[0].message


def test_subclass_inherits_allowed_properties(validator, domain):
    # action is allowed on Process, hence on a ProcessSchema
    assert validator.ontology.property_allowed_on("action", ["ProcessSchema"])
    assert validator.ontology.property_allowed_on("uuid", ["Concept"])
    assert not validator.ontology.property_allowed_on("predicate", ["Entity"])


def test_unknown_relationship_property(validator, domain, find):
    rel = RelRecord("LOCATED_AT", domain.uuid("red_block"), domain.uuid("table"), {"confidence": 0.9})
    report = validator.validate(GraphChange(upsert_rels=(rel,)), domain.neighbourhood)
    assert find(report, shape=ALLOW_LIST, path="LOCATED_AT.confidence")
    rel = RelRecord("LOCATED_AT", domain.uuid("red_block"), domain.uuid("table"), {"current": True})
    report = validator.validate(GraphChange(upsert_rels=(rel,)), domain.neighbourhood)
    assert find(report, shape=ALLOW_LIST, path="LOCATED_AT.current")


def test_uuid_property_must_match(validator, find):
    node = NodeRecord(uid(), ("Plan",), {"uuid": uid()})
    report = validator.validate(GraphChange(upsert_nodes=(node,)))
    assert find(report, focus=node.uuid, shape=ALLOW_LIST, path="uuid")
    same = NodeRecord(node.uuid, ("Plan",), {"uuid": node.uuid})
    assert validator.validate(GraphChange(upsert_nodes=(same,))).conforms


def test_allow_list_from_the_ontology(validator):
    onto = validator.ontology
    assert {"Entity", "Concept", "State", "StateTemplate", "Process", "ProcessSchema", "PlanStep", "Plan",
            "Parameter", "Formula", "ConditionalEffect", "Axiom", "FunctionValue"} == set(onto.labels)
    assert {"IS_A", "HAS_STATE", "CAUSES", "REQUIRES", "DELETES", "PRECEDES", "PART_OF", "CONTAINS",
            "LOCATED_AT", "HAS_PARAMETER", "INSTANCE_OF", "PERFORMED_BY", "HAS_STEP", "REQUIRES_NOT",
            "PRECONDITION", "OPERAND", "IF", "THEN", "BINDS", "WHEN", "HAS_EFFECT", "DERIVES"} == set(onto.rel_types)
    assert onto.node_properties["position_x"].datatype.endswith("#double")
    assert onto.node_properties["args"].is_list
    assert set(onto.rel_properties["HAS_STATE"]) == {"current", "since", "position"}
    assert set(onto.rel_properties["OPERAND"]) == set(onto.rel_properties["HAS_EFFECT"]) == {"position"}
    assert onto.label_closure(["PlanStep"]) == ("Process", "PlanStep")
