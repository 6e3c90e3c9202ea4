"""The LOGOS ontology, loaded once, and the one mapping between the property graph and RDF.

- `load_ontology()` reads ``ontology/core.ttl`` and returns an `Ontology`: the allow-lists of node
  labels, relationship types, node and relationship properties (with their datatypes), and the class
  hierarchy of the labels.
- `records_to_rdf()` / `rdf_to_records()` are the mapping between `NodeRecord` / `RelRecord` and RDF.
  The rules are documented at the top of ``ontology/core.ttl``.
- `load_domain(path)` turns a domain folder (or one Turtle file) into the `GraphChange` that loads it into the HCG.

How values are laid out as records (facts, entities, schemas, plans) is `logos_shared.records`.
"""

from __future__ import annotations

import functools
import os
import uuid as uuid_mod
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from rdflib import RDF, RDFS, XSD, BNode, Graph, Literal, Namespace, URIRef
from rdflib.collection import Collection

from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, PropertyValue, RelRecord
from logos_shared.records.facts import state_uuid

LOGOS = Namespace("https://w3id.org/logos/core#")
"""Namespace of the core vocabulary (classes, relationships, properties)."""

SHAPES = Namespace("https://w3id.org/logos/shapes#")
"""Namespace of the SHACL shapes."""

NODE_IRI_PREFIX = "urn:uuid:"
"""A property-graph node with uuid U is the IRI ``urn:uuid:U`` in RDF."""

DOMAIN_UUID_NAMESPACE = uuid_mod.UUID("8a3c6f0e-5d1b-4b7e-9a2f-6c0d9e4b1a73")
"""Namespace for uuid5 identifiers of domain nodes whose Turtle gives no logos:uuid."""

ONTOLOGY_DIR_ENV = "LOGOS_ONTOLOGY_DIR"


def default_ontology_dir() -> Path:
    """``$LOGOS_ONTOLOGY_DIR``, else the ``ontology/`` folder of the source tree."""
    env = os.environ.get(ONTOLOGY_DIR_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "ontology"


@dataclass(frozen=True)
class PropertySpec:
    """An allow-listed property (of nodes, or of one relationship type)."""

    name: str
    iri: URIRef
    datatype: URIRef
    """The literal datatype; for a list property, the datatype of its items."""
    is_list: bool = False
    allowed_on: frozenset[str] = frozenset()
    """Labels whose nodes may carry it; empty means any node."""
    relationship: str | None = None
    """For a relationship property, the relationship type that carries it."""


@dataclass(frozen=True)
class Ontology:
    """The core vocabulary as the property graph sees it."""

    graph: Graph = field(repr=False)
    labels: frozenset[str]
    rel_types: frozenset[str]
    node_properties: dict[str, PropertySpec]
    rel_properties: dict[str, dict[str, PropertySpec]]
    label_class: dict[str, URIRef]
    class_label: dict[URIRef, str]
    superclasses: dict[URIRef, frozenset[URIRef]]
    """Reflexive-transitive rdfs:subClassOf closure of every class of the core."""
    rel_iri: dict[str, URIRef]
    iri_rel: dict[URIRef, str]

    def label_closure(self, labels: Iterable[str]) -> tuple[str, ...]:
        """The labels with the labels of all their superclasses, most general first."""
        out: set[str] = set()
        for label in labels:
            cls = self.label_class.get(label)
            if cls is None:
                out.add(label)
                continue
            for sup in self.superclasses[cls]:
                if sup in self.class_label:
                    out.add(self.class_label[sup])
        def depth(lab: str) -> int:
            cls = self.label_class.get(lab)
            return len(self.superclasses[cls]) if cls is not None else 0

        return tuple(sorted(out, key=lambda lab: (depth(lab), lab)))

    def is_subclass(self, label: str, of: str) -> bool:
        """True when the class of ``label`` is (a subclass of) the class of ``of``."""
        a, b = self.label_class.get(label), self.label_class.get(of)
        return a is not None and b is not None and b in self.superclasses[a]

    def property_allowed_on(self, name: str, labels: Iterable[str]) -> bool:
        """Whether a node with these labels may carry the node property ``name``."""
        spec = self.node_properties.get(name)
        if spec is None:
            return False
        if not spec.allowed_on:
            return True
        return any(self.is_subclass(label, allowed) for label in labels for allowed in spec.allowed_on)


def _closure(graph: Graph, cls: URIRef) -> frozenset[URIRef]:
    seen = {cls}
    todo = [cls]
    while todo:
        c = todo.pop()
        for sup in graph.objects(c, RDFS.subClassOf):
            if isinstance(sup, URIRef) and sup not in seen:
                seen.add(sup)
                todo.append(sup)
    return frozenset(seen)


def build_ontology(graph: Graph) -> Ontology:
    """Read the allow-lists and class hierarchy out of a parsed core ontology."""
    label_class: dict[str, URIRef] = {}
    for cls, label in graph.subject_objects(LOGOS.neo4jLabel):
        label_class[str(label)] = URIRef(cls)
    classes = {URIRef(c) for c in graph.subjects(RDF.type, URIRef("http://www.w3.org/2002/07/owl#Class"))}
    classes.update(label_class.values())
    superclasses = {c: _closure(graph, c) for c in classes}
    class_label = {c: lab for lab, c in label_class.items()}

    rel_iri: dict[str, URIRef] = {}
    for prop, name in graph.subject_objects(LOGOS.neo4jType):
        rel_iri[str(name)] = URIRef(prop)
    iri_rel = {iri: name for name, iri in rel_iri.items()}

    node_properties: dict[str, PropertySpec] = {}
    rel_properties: dict[str, dict[str, PropertySpec]] = {name: {} for name in rel_iri}
    for prop, name in graph.subject_objects(LOGOS.neo4jProperty):
        prop = URIRef(prop)
        rng = graph.value(prop, RDFS.range)
        item = graph.value(prop, LOGOS.listOf)
        is_list = rng == RDF.List
        datatype = URIRef(item if is_list and item is not None else (rng or XSD.string))
        allowed = frozenset(class_label[URIRef(c)] for c in graph.objects(prop, LOGOS.allowedOn) if URIRef(c) in class_label)
        on_rels = [iri_rel[URIRef(r)] for r in graph.objects(prop, LOGOS.onRelationship)]
        for rel_name in on_rels:
            rel_properties[rel_name][str(name)] = PropertySpec(str(name), prop, datatype, is_list, frozenset(), rel_name)
        if not on_rels:
            node_properties[str(name)] = PropertySpec(str(name), prop, datatype, is_list, allowed)
    return Ontology(
        graph=graph,
        labels=frozenset(label_class),
        rel_types=frozenset(rel_iri),
        node_properties=node_properties,
        rel_properties=rel_properties,
        label_class=label_class,
        class_label=class_label,
        superclasses=superclasses,
        rel_iri=rel_iri,
        iri_rel=iri_rel,
    )


@functools.lru_cache(maxsize=4)
def load_ontology(directory: str | os.PathLike[str] | None = None) -> Ontology:
    """Parse ``core.ttl`` of ``directory`` (default `default_ontology_dir()`) once and cache it."""
    path = Path(directory) if directory is not None else default_ontology_dir()
    graph = Graph()
    graph.parse(path / "core.ttl", format="turtle")
    return build_ontology(graph)


# ------------------------------------------------------------------------------------------------
# Identifiers
# ------------------------------------------------------------------------------------------------
def node_iri(node_uuid: str) -> URIRef:
    """The RDF IRI of the property-graph node with this uuid."""
    return URIRef(NODE_IRI_PREFIX + node_uuid)


def iri_uuid(iri: object) -> str | None:
    """The uuid of a node IRI made by `node_iri`, or None for any other term."""
    text = str(iri)
    if isinstance(iri, URIRef) and text.startswith(NODE_IRI_PREFIX):
        return text[len(NODE_IRI_PREFIX):]
    return None


REL_IRI_PREFIX = "urn:logos:rel:"
"""The rdf:Statement that carries a relationship's properties is ``urn:logos:rel:TYPE:START:END``."""


def rel_statement_iri(rel_type: str, start: str, end: str) -> URIRef:
    """The IRI of the rdf:Statement reifying a relationship (identified by type, start, end)."""
    return URIRef(f"{REL_IRI_PREFIX}{rel_type}:{start}:{end}")


def domain_uuid(iri: str) -> str:
    """The stable uuid5 given to a domain node that has no explicit logos:uuid."""
    return str(uuid_mod.uuid5(DOMAIN_UUID_NAMESPACE, iri))


# ------------------------------------------------------------------------------------------------
# Property graph -> RDF
# ------------------------------------------------------------------------------------------------
_NUMERIC = {XSD.double, XSD.float, XSD.decimal}


def _literal(value: object, datatype: URIRef | None) -> Literal:
    """A literal for a property value. Only safe conversions are made (int -> double, str -> date-time);
    a value of the wrong kind keeps its natural datatype, so the shapes report it."""
    if isinstance(value, bool):
        return Literal(value)
    if isinstance(value, int):
        if datatype in _NUMERIC:
            return Literal(float(value), datatype=XSD.double)
        return Literal(value, datatype=XSD.integer)
    if isinstance(value, float):
        return Literal(value, datatype=XSD.double)
    if isinstance(value, str):
        if datatype in (XSD.dateTime, XSD.date):
            return Literal(value, datatype=datatype, normalize=False)  # keep the text as written
        return Literal(value)  # a simple literal is an xsd:string (RDF 1.1)
    return Literal(str(value))


def _add_value(g: Graph, subject: URIRef | BNode, spec_iri: URIRef, spec: PropertySpec | None, value: object) -> None:
    datatype = spec.datatype if spec is not None else None
    if isinstance(value, (list, tuple)):
        head = BNode()
        Collection(g, head, [_literal(v, datatype) for v in value])
        g.add((subject, spec_iri, head))
    else:
        g.add((subject, spec_iri, _literal(value, datatype)))


def records_to_rdf(
    nodes: Iterable[NodeRecord],
    rels: Iterable[RelRecord],
    ontology: Ontology | None = None,
    graph: Graph | None = None,
) -> Graph:
    """The RDF view of property-graph records (into ``graph`` if given).

    Unknown labels, relationship types and properties are mapped into the core namespace all the same
    (the allow-list check, not the mapping, rejects them).
    """
    onto = ontology or load_ontology()
    g = graph if graph is not None else Graph()
    for node in nodes:
        s = node_iri(node.uuid)
        g.add((s, LOGOS.uuid, Literal(node.uuid)))
        types: set[URIRef] = set()
        for label in node.labels:
            cls = onto.label_class.get(label)
            if cls is None:
                types.add(LOGOS[label])
            else:
                types.update(onto.superclasses[cls])
        for t in types:
            g.add((s, RDF.type, t))
        for name, value in node.properties.items():
            if name == "uuid":
                if value != node.uuid:
                    g.add((s, LOGOS.uuid, _literal(value, XSD.string)))
                continue
            spec = onto.node_properties.get(name)
            _add_value(g, s, spec.iri if spec else LOGOS[name], spec, value)
    for rel in rels:
        s, o = node_iri(rel.start), node_iri(rel.end)
        p = onto.rel_iri.get(rel.type, LOGOS[rel.type])
        g.add((s, p, o))
        extra = {}
        for name, value in rel.properties.items():
            if rel.type == "HAS_STATE" and name == "current":
                if value is True:
                    g.add((s, LOGOS.currentState, o))
                elif value is not False:
                    extra[name] = value
                continue
            extra[name] = value
        if extra:
            stmt = rel_statement_iri(rel.type, rel.start, rel.end)
            g.add((stmt, RDF.type, RDF.Statement))
            g.add((stmt, RDF.subject, s))
            g.add((stmt, RDF.predicate, p))
            g.add((stmt, RDF.object, o))
            specs = onto.rel_properties.get(rel.type, {})
            for name, value in extra.items():
                spec = specs.get(name)
                _add_value(g, stmt, spec.iri if spec else LOGOS[name], spec, value)
    return g


# ------------------------------------------------------------------------------------------------
# RDF -> property graph
# ------------------------------------------------------------------------------------------------
def _python(term: object) -> PropertyValue:
    if not isinstance(term, Literal):
        return str(term)
    if term.datatype in _NUMERIC:
        return float(term.toPython())
    if term.datatype is None or term.datatype in (XSD.dateTime, XSD.date, XSD.string):
        return str(term)
    value = term.toPython()
    if isinstance(value, bool | int | float | str):
        return value
    return str(term)


def _value(g: Graph, term: object) -> PropertyValue:
    if isinstance(term, BNode) and (term, RDF.first, None) in g:
        return [_python(item) for item in Collection(g, term)]  # type: ignore[misc]
    if term == RDF.nil:
        return []
    return _python(term)


def rdf_to_records(graph: Graph, ontology: Ontology | None = None) -> tuple[tuple[NodeRecord, ...], tuple[RelRecord, ...]]:
    """The property-graph records of an RDF graph: every subject typed with a labelled core class is a
    node; every triple whose predicate is a relationship type between two such nodes is a relationship.

    A node's uuid is its logos:uuid literal, else the uuid of a ``urn:uuid:`` IRI, else a stable uuid5 of
    its IRI. Results are sorted, so the same file always gives the same records.
    """
    onto = ontology or load_ontology()
    prop_by_iri = {spec.iri: spec for spec in onto.node_properties.values()}
    uuids: dict[object, str] = {}
    labels: dict[object, set[str]] = {}
    for s, t in graph.subject_objects(RDF.type):
        label = onto.class_label.get(URIRef(t)) if isinstance(t, URIRef) else None
        if label is None:
            continue
        labels.setdefault(s, set()).add(label)
    for s in labels:
        explicit = graph.value(s, LOGOS.uuid)
        if explicit is not None:
            uuids[s] = str(explicit)
        elif iri_uuid(s) is not None:
            uuids[s] = iri_uuid(s)  # type: ignore[assignment]
        elif labels[s] == {"State"} and graph.value(s, LOGOS.predicate) is not None:
            args = graph.value(s, LOGOS.args)
            arg_list = [str(a) for a in _value(graph, args)] if args is not None else []
            uuids[s] = state_uuid(Fact(str(graph.value(s, LOGOS.predicate)), tuple(arg_list)))
        else:
            uuids[s] = domain_uuid(str(s))

    nodes: list[NodeRecord] = []
    for s, labs in labels.items():
        props: dict[str, PropertyValue] = {}
        for p, o in graph.predicate_objects(s):
            spec = prop_by_iri.get(URIRef(p))
            if spec is None or spec.name == "uuid":
                continue
            props[spec.name] = _value(graph, o)
        nodes.append(NodeRecord(uuid=uuids[s], labels=onto.label_closure(labs), properties=dict(sorted(props.items()))))

    rels: dict[tuple[str, str, str], dict[str, PropertyValue]] = {}
    for p_iri, rel_type in onto.iri_rel.items():
        for s, o in graph.subject_objects(p_iri):
            if s in uuids and o in uuids:
                key = (rel_type, uuids[s], uuids[o])
                rels.setdefault(key, {})
                if rel_type == "HAS_STATE":
                    rels[key].setdefault("current", False)
    for s, o in graph.subject_objects(LOGOS.currentState):
        if s in uuids and o in uuids:
            rels.setdefault(("HAS_STATE", uuids[s], uuids[o]), {})["current"] = True
    for stmt in graph.subjects(RDF.type, RDF.Statement):
        s, p, o = graph.value(stmt, RDF.subject), graph.value(stmt, RDF.predicate), graph.value(stmt, RDF.object)
        rel_type = onto.iri_rel.get(p) if isinstance(p, URIRef) else None
        if rel_type is None or s not in uuids or o not in uuids:
            continue
        key = (rel_type, uuids[s], uuids[o])
        bucket = rels.setdefault(key, {})
        specs = {spec.iri: spec for spec in onto.rel_properties.get(rel_type, {}).values()}
        for q, v in graph.predicate_objects(stmt):
            spec = specs.get(URIRef(q))
            if spec is not None:
                bucket[spec.name] = _value(graph, v)
    rel_records = tuple(
        RelRecord(type=t, start=a, end=b, properties=dict(sorted(props.items())))
        for (t, a, b), props in sorted(rels.items())
    )
    return tuple(sorted(nodes, key=lambda n: n.uuid)), rel_records


# ------------------------------------------------------------------------------------------------
# Domains
# ------------------------------------------------------------------------------------------------
def load_domain(path: str | os.PathLike[str], ontology: Ontology | None = None) -> GraphChange:
    """The change that loads a domain into the HCG (what ``logos ontology load`` commits).

    ``path`` is a domain folder (its imports' taxonomy and schemas, its own, and its default scene are
    read: see `logos_shared.domains`), a domain name, or a single Turtle file. The files are read
    together with the core ontology (so their classes are known); only domain nodes and relationships
    come out, never the core vocabulary itself. A malformed file raises `DomainError` naming it.
    """
    from logos_shared.domains import DomainError, resolve

    onto = ontology or load_ontology()
    source = Path(path)
    files = (source,) if source.suffix == ".ttl" else resolve(source if source.is_dir() else str(path)).turtle_files()
    g = Graph()
    for file in files:
        try:
            g.parse(str(file), format="turtle")
        except Exception as exc:  # rdflib raises parser-specific exceptions of many kinds
            raise DomainError(f"not valid Turtle: {exc}", file=file) from exc
    nodes, rels = rdf_to_records(g, onto)
    return GraphChange(upsert_nodes=nodes, upsert_rels=rels)


def default_domain_path(name: str = "pick_and_place") -> Path:
    """``ontology/domains/<name>``: the folder of a domain."""
    return default_ontology_dir() / "domains" / name
