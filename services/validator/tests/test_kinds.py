"""A node keeps its ontology kind: an Entity is never relabelled a Concept (delete it, make a new one)."""

from __future__ import annotations

from logos_shared.graph import GraphChange, NodeRecord
from logos_validator import KIND_CHANGE


def test_an_entity_cannot_become_a_concept(validator, domain, find):
    block = next(n for n in domain.change.upsert_nodes if n.properties.get("name") == "red_block")
    relabelled = NodeRecord(block.uuid, ("Concept",), dict(block.properties))
    report = validator.validate(GraphChange(upsert_nodes=(relabelled,)), domain.neighbourhood)
    hits = find(report, focus=block.uuid, shape=KIND_CHANGE)
    assert not report.conforms and hits and "Entity" in hits[0].message and "Concept" in hits[0].message


def test_an_unchanged_kind_passes_the_check(validator, domain, find):
    block = next(n for n in domain.change.upsert_nodes if n.properties.get("name") == "red_block")
    same = NodeRecord(block.uuid, block.labels, {**block.properties, "description": "the red one"})
    report = validator.validate(GraphChange(upsert_nodes=(same,)), domain.neighbourhood)
    assert not find(report, focus=block.uuid, shape=KIND_CHANGE)
