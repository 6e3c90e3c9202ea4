"""The one mapping between property-graph records and RDF, and the records themselves."""

from __future__ import annotations

import uuid as uuid_mod

import msgspec
import pytest
import rdflib
from rdflib import Graph
from rdflib.collection import Collection

from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, Neighbourhood, NodeRecord, RelRecord, ValidationReport, Violation
from logos_shared.ontology import (
    LOGOS,
    iri_uuid,
    node_iri,
    rdf_to_records,
    records_to_rdf,
)
from logos_shared.records import fact_of, fact_properties


def uid() -> str:
    return str(uuid_mod.uuid4())


def test_round_trip_of_the_domain(domain):
    g = records_to_rdf(domain.change.upsert_nodes, domain.change.upsert_rels)
    nodes, rels = rdf_to_records(g)
    assert nodes == tuple(sorted(domain.change.upsert_nodes, key=lambda n: n.uuid))
    assert rels == domain.change.upsert_rels


def test_labels_become_types_with_superclasses():
    step = NodeRecord(uid(), ("PlanStep",), {"action": "Grasp"})
    g = records_to_rdf([step], [])
    types = set(g.objects(node_iri(step.uuid), rdflib.RDF.type))
    assert {LOGOS.PlanStep, LOGOS.Process, LOGOS.Node} <= types
    nodes, _ = rdf_to_records(g)
    assert nodes[0].labels == ("Process", "PlanStep")


def test_has_state_current_flag():
    e, s1, s2 = uid(), uid(), uid()
    nodes = [NodeRecord(e, ("Entity",), {"name": "gripper"}),
             NodeRecord(s1, ("State",), fact_properties(Fact("gripper_empty", ("gripper",)))),
             NodeRecord(s2, ("State",), fact_properties(Fact("holding", ("gripper", "red_block"))))]
    rels = [RelRecord("HAS_STATE", e, s1, {"current": True}), RelRecord("HAS_STATE", e, s2, {"current": False})]
    g = records_to_rdf(nodes, rels)
    assert (node_iri(e), LOGOS.HAS_STATE, node_iri(s1)) in g
    assert (node_iri(e), LOGOS.currentState, node_iri(s1)) in g
    assert (node_iri(e), LOGOS.HAS_STATE, node_iri(s2)) in g
    assert (node_iri(e), LOGOS.currentState, node_iri(s2)) not in g
    _, back = rdf_to_records(g)
    assert {(r.end, r.properties["current"]) for r in back} == {(s1, True), (s2, False)}


def test_other_relationship_properties_are_reified():
    e, s = uid(), uid()
    nodes = [NodeRecord(e, ("Entity",), {"name": "gripper"}), NodeRecord(s, ("State",), {"predicate": "p", "args": ["gripper"]})]
    rels = [RelRecord("HAS_STATE", e, s, {"current": True, "since": "2026-05-01T10:00:00Z"})]
    g = records_to_rdf(nodes, rels)
    stmts = list(g.subjects(rdflib.RDF.type, rdflib.RDF.Statement))
    assert len(stmts) == 1
    assert g.value(stmts[0], rdflib.RDF.predicate) == LOGOS.HAS_STATE
    since = g.value(stmts[0], LOGOS.since)
    assert since.datatype == rdflib.XSD.dateTime and str(since) == "2026-05-01T10:00:00Z"
    _, back = rdf_to_records(g)
    assert back[0].properties == {"current": True, "since": "2026-05-01T10:00:00Z"}


def test_lists_are_rdf_collections_in_order():
    s = NodeRecord(uid(), ("StateTemplate",), {"predicate": "on", "args": ["?b", "?s"]})
    g = records_to_rdf([s], [])
    head = g.value(node_iri(s.uuid), LOGOS.args)
    assert [str(x) for x in Collection(g, head)] == ["?b", "?s"]
    nodes, _ = rdf_to_records(g)
    assert nodes[0].properties["args"] == ["?b", "?s"]
    assert fact_of(nodes[0]) == Fact("on", ("?b", "?s"))


def test_literal_datatypes():
    e = NodeRecord(uid(), ("Entity",), {"position_x": 1, "mass": 0.5, "name": "b", "created_at": "2026-01-01T00:00:00Z"})
    g = records_to_rdf([e], [])
    s = node_iri(e.uuid)
    assert g.value(s, LOGOS.position_x).datatype == rdflib.XSD.double  # int widened to double
    assert g.value(s, LOGOS.mass).datatype == rdflib.XSD.double
    assert g.value(s, LOGOS.created_at).datatype == rdflib.XSD.dateTime
    assert g.value(s, LOGOS.name).datatype is None  # simple literal = xsd:string
    p = NodeRecord(uid(), ("Parameter",), {"index": 2})
    assert records_to_rdf([p], []).value(node_iri(p.uuid), LOGOS["index"]).datatype == rdflib.XSD.integer


def test_iri_helpers():
    u = uid()
    assert iri_uuid(node_iri(u)) == u
    assert iri_uuid(LOGOS.Entity) is None


def test_rdf_to_records_derives_uuids_for_domain_iris():
    explicit = uid()
    g = Graph()
    g.parse(data=f"""
        @prefix logos: <https://w3id.org/logos/core#> .
        <http://example.org/thing> a logos:Concept ; logos:name "Thing" .
        <http://example.org/other> a logos:Concept ; logos:name "Other" .
        <http://example.org/given> a logos:Concept ; logos:name "Given" ; logos:uuid "{explicit}" .
    """, format="turtle")
    nodes, _ = rdf_to_records(g)
    by_name = {n.properties["name"]: n for n in nodes}
    assert set(by_name) == {"Thing", "Other", "Given"}
    # uuid5 of the IRI in the domain namespace (8a3c6f0e-...): the same file always gives the same uuids
    namespace = uuid_mod.UUID("8a3c6f0e-5d1b-4b7e-9a2f-6c0d9e4b1a73")
    assert by_name["Thing"].uuid == str(uuid_mod.uuid5(namespace, "http://example.org/thing"))
    assert by_name["Other"].uuid == str(uuid_mod.uuid5(namespace, "http://example.org/other"))
    assert by_name["Given"].uuid == explicit
    assert all(n.labels == ("Concept",) for n in nodes)


def test_fact_helpers():
    fact = Fact("in", ("red_block", "target_bin"))
    props = fact_properties(fact)
    assert props == {"name": "in(red_block, target_bin)", "predicate": "in", "args": ["red_block", "target_bin"]}
    assert fact_of(NodeRecord(uid(), ("State",), props)) == fact


# ------------------------------------------------------------------------------------------------
# The records on the wire
# ------------------------------------------------------------------------------------------------
def test_records_round_trip_msgpack(domain):
    change = GraphChange(upsert_nodes=domain.change.upsert_nodes[:5], upsert_rels=domain.change.upsert_rels[:5],
                         delete_nodes=(uid(),), delete_rels=domain.change.upsert_rels[5:6])
    data = msgspec.msgpack.encode(change)
    assert msgspec.msgpack.decode(data, type=GraphChange) == change
    hood = Neighbourhood(nodes=domain.change.upsert_nodes[:3])
    assert msgspec.json.decode(msgspec.json.encode(hood), type=Neighbourhood) == hood
    report = ValidationReport(False, (Violation("x", "mass", "bad", shape="EntityShape", value="-1"),))
    assert msgspec.msgpack.decode(msgspec.msgpack.encode(report), type=ValidationReport) == report


def test_records_reject_bad_uuids_on_decode():
    with pytest.raises(msgspec.ValidationError, match="uuid"):
        msgspec.json.decode(b'{"uuid": "nope", "labels": ["Entity"], "properties": {}}', type=NodeRecord)
    with pytest.raises(msgspec.ValidationError):
        msgspec.json.decode(b'{"type": "has state", "start": "%s", "end": "%s"}' % (uid().encode(), uid().encode()),
                            type=RelRecord)


def test_records_are_frozen():
    node = NodeRecord(uid(), ("Entity",))
    with pytest.raises(AttributeError):
        node.uuid = uid()  # type: ignore[misc]


def test_change_touched_and_keys():
    a, b, c = uid(), uid(), uid()
    change = GraphChange(upsert_nodes=(NodeRecord(a, ("Entity",)),), upsert_rels=(RelRecord("IS_A", a, b),),
                         delete_nodes=(c,))
    assert change.touched() == {a, b, c}
    assert RelRecord("IS_A", a, b, {"x": 1}).key == ("IS_A", a, b)
    assert GraphChange().is_empty
