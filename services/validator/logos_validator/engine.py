"""The validation engine: SHACL shapes over the RDF view of a change applied to its neighbourhood.

The shapes and the core ontology are parsed once, when a `ShapeValidator` is made; each call then
builds a small RDF graph (the neighbourhood with the change applied), runs pyshacl over it with the
pre-built shapes, and keeps the results whose focus node is one the change touches.
"""

from __future__ import annotations

import logging
import os
import re
import threading
from collections.abc import Iterable, Sequence
from pathlib import Path

from pyshacl import Validator
from pyshacl.graph_abstraction import DataGraph
from pyshacl.shapes_graph import ShapesGraph
from rdflib import RDF, BNode, Graph, Literal, Namespace, URIRef
from rdflib.plugins.sparql import prepareQuery

from logos_shared.graph import GraphChange, Neighbourhood, NodeRecord, RelRecord, ValidationReport, Violation
from logos_shared.ontology import (
    LOGOS,
    NODE_IRI_PREFIX,
    REL_IRI_PREFIX,
    Ontology,
    default_ontology_dir,
    iri_uuid,
    load_domain,
    load_ontology,
    node_iri,
    records_to_rdf,
    rel_statement_iri,
)
from logos_validator.allowlist import check_allow_list, check_kinds_kept

SH = Namespace("http://www.w3.org/ns/shacl#")

_log = logging.getLogger("logos_validator")


class _PrebuiltValidator(Validator):
    """pyshacl's Validator, made once with a parsed shapes graph and run on many data graphs.

    pyshacl builds its shape objects (and prepares its SPARQL queries) per Validator; keeping one
    Validator and swapping its data graph keeps that cost out of every call.
    """

    def __init__(self, shapes: Graph) -> None:  # noqa: D107 - deliberately not calling super().__init__
        options: dict = {}
        self._load_default_options(options)
        options["logger"] = _log
        self.options = options
        self.logger = _log
        self.debug = False
        self.pre_inferenced = False
        self.inplace = True
        self.ont_graph = None
        self.data_graph = Graph()
        self.data_graph_is_multigraph = False
        self._target_graph = None
        self.shacl_graph = ShapesGraph(shapes, False, _log)
        list(self.shacl_graph.shapes)  # build the shape cache now
        self._prepared: dict[str, object] = {}

    def _query(self, impl: Graph):
        # pyshacl sends the same SPARQL text for every focus node (binding $this separately), and
        # rdflib parses a query string anew on every call; parse each text once instead.
        prepared = self._prepared

        def query(query_object, processor="sparql", result="sparql", initNs=None, initBindings=None,  # noqa: N803
                  use_store_provided=True, **kwargs):
            if isinstance(query_object, str):
                parsed = prepared.get(query_object)
                if parsed is None:
                    parsed = prepared[query_object] = prepareQuery(query_object)
                query_object = parsed
            return impl.query(query_object, processor, result, initNs, initBindings, use_store_provided, **kwargs)

        return query

    def make_executor(self):
        executor = super().make_executor()
        if executor.focus_nodes:
            # pyshacl tests membership of every target in this list; a set makes that O(1)
            executor.focus_nodes = frozenset(executor.focus_nodes)  # type: ignore[assignment]
        return executor

    def check(self, data: Graph, focus: set[URIRef] | None) -> tuple[bool, Graph]:
        # With focus nodes, pyshacl evaluates only the shapes' targets among them. It applies the same
        # filter to nested shapes over value nodes (sh:node, sh:or ...), which shapes.ttl therefore
        # avoids; see the note at the top of shapes.ttl.
        self.options["focus_nodes"] = [str(f) for f in focus] if focus else None
        graph = DataGraph.from_rdflib(data)
        graph.query = self._query(data)  # type: ignore[method-assign]
        self.data_graph = graph
        self._target_graph = None
        self.inplace = True
        conforms, report, _text = self.run()
        return conforms, report


def _local(term: object) -> str:
    text = str(term)
    for sep in ("#", "/"):
        if sep in text:
            text = text.rsplit(sep, 1)[1]
    return text


def _node_text(term: object) -> str:
    uuid = iri_uuid(term)
    if uuid is not None:
        return uuid
    text = str(term)
    if text.startswith(REL_IRI_PREFIX):
        rel_type, start, end = text[len(REL_IRI_PREFIX):].split(":", 2)
        return f"({start})-[:{rel_type}]->({end})"
    return text


class ShapeValidator:
    """SHACL validation of HCG changes and plans. Thread-safe; make one per process and reuse it."""

    def __init__(self, ontology_dir: str | os.PathLike[str] | None = None) -> None:
        directory = Path(ontology_dir) if ontology_dir is not None else default_ontology_dir()
        self.ontology_dir = directory
        self.ontology: Ontology = load_ontology(str(directory)) if ontology_dir is not None else load_ontology()
        self.shapes = Graph()
        self.shapes.parse(directory / "shapes.ttl", format="turtle")
        self._engine = _PrebuiltValidator(self.shapes)
        self._lock = threading.Lock()
        self._property_shape_owner: dict[BNode, str] = {}
        for owner, prop in self.shapes.subject_objects(SH.property):
            if isinstance(prop, BNode) and isinstance(owner, URIRef):
                self._property_shape_owner[prop] = _local(owner)

    # --------------------------------------------------------------------------------------------
    # Public API
    # --------------------------------------------------------------------------------------------
    def validate(
        self,
        change: GraphChange,
        neighbourhood: Neighbourhood = Neighbourhood(),
        focus: Iterable[str] | None = None,
    ) -> ValidationReport:
        """Check ``change`` applied to ``neighbourhood``.

        First the allow-list (labels, relationship types, properties); a change that fails it is rejected
        at once. Then the shapes, on the nodes the change touches (or on ``focus``, uuids, if given) and
        on every referenced node that is missing (a dangling reference).
        """
        allow = check_allow_list(change, self.ontology) + check_kinds_kept(change, neighbourhood, self.ontology)
        if allow:
            return ValidationReport(conforms=False, violations=tuple(allow))
        nodes, rels = apply_change(change, neighbourhood)
        focus_set = set(focus) if focus is not None else set(change.touched())
        if focus is None:
            deleted = set(change.delete_nodes)
            for rel in rels.values():
                if rel.start in deleted or rel.end in deleted:
                    focus_set.update((rel.start, rel.end))
        for rel in rels.values():
            for end in (rel.start, rel.end):
                if end not in nodes:
                    focus_set.add(end)
        focus_iris = {node_iri(u) for u in focus_set}
        for rel in change.upsert_rels:
            if rel.properties:
                focus_iris.add(rel_statement_iri(rel.type, rel.start, rel.end))
        return self._run(nodes.values(), rels.values(), focus_iris)

    def validate_plan(
        self,
        plan_nodes: Sequence[NodeRecord],
        plan_rels: Sequence[RelRecord],
        context: Neighbourhood = Neighbourhood(),
    ) -> ValidationReport:
        """Check a plan given as records: one Plan node, its PlanSteps (HAS_STEP, PRECEDES,
        INSTANCE_OF, PERFORMED_BY, REQUIRES/CAUSES/DELETES) and any new State nodes.

        ``context`` holds the committed nodes the plan refers to (schemas, entities with their IS_A
        ancestry, existing states). Only the plan's own nodes are checked (and dangling references);
        the context is assumed valid.
        """
        plans = [n for n in plan_nodes if "Plan" in n.labels]
        pre: list[Violation] = []
        if len(plans) != 1:
            pre.append(Violation(
                focus_node=plans[1].uuid if len(plans) > 1 else "",
                path=None, shape="PlanRecords",
                message=f"plan records must hold exactly one Plan node, not {len(plans)}",
            ))
        change = GraphChange(upsert_nodes=tuple(plan_nodes), upsert_rels=tuple(plan_rels))
        report = self.validate(change, context, focus=[n.uuid for n in plan_nodes])
        if pre:
            return ValidationReport(conforms=False, violations=tuple(pre) + report.violations)
        return report

    def validate_domain(self, path: str | os.PathLike[str]) -> ValidationReport:
        """Check a whole domain file, as `logos_shared.ontology.load_domain` would load it."""
        return self.validate(load_domain(path, self.ontology))

    def validate_rdf(self, data: Graph, focus: Iterable[URIRef] | None = None) -> ValidationReport:
        """Check an RDF graph already in the RDF view (every node typed); all nodes are checked unless
        ``focus`` (IRIs) is given."""
        return self._report(data, set(focus) if focus is not None else None)

    # --------------------------------------------------------------------------------------------
    # Internals
    # --------------------------------------------------------------------------------------------
    def _run(self, nodes: Iterable[NodeRecord], rels: Iterable[RelRecord], focus: set[URIRef]) -> ValidationReport:
        data = records_to_rdf(nodes, rels, self.ontology)
        return self._report(data, focus)

    def _report(self, data: Graph, focus: set[URIRef] | None) -> ValidationReport:
        if focus is not None and not focus:
            return ValidationReport(conforms=True)
        with self._lock:
            conforms, report = self._engine.check(data, focus)
        if conforms:
            return ValidationReport(conforms=True)
        violations: list[Violation] = []
        for result in report.objects(None, SH.result):
            focus_node = report.value(result, SH.focusNode)
            if focus is not None and focus_node not in focus:
                continue
            violations.append(self._violation(report, result, focus_node, data))
        violations.sort(key=lambda v: (v.focus_node, v.shape or "", v.path or "", v.value or ""))
        blocking = [v for v in violations if v.severity == "Violation"]
        return ValidationReport(conforms=not blocking, violations=tuple(violations))

    def _violation(self, report: Graph, result: object, focus_node: object, data: Graph) -> Violation:
        path = report.value(result, SH.resultPath)
        source = report.value(result, SH.sourceShape)
        message = report.value(result, SH.resultMessage)
        severity = report.value(result, SH.resultSeverity)
        value = report.value(result, SH.value)
        if isinstance(source, URIRef):
            shape = _local(source)
        elif isinstance(source, BNode):
            shape = self._property_shape_owner.get(source)
            if shape is None:
                shape = self._owner_of(source)
        else:
            shape = None
        if value is None:
            value_text = None
        elif isinstance(value, Literal):
            value_text = str(value)
        elif isinstance(value, BNode):
            value_text = None
        else:
            value_text = _node_text(value)
        return Violation(
            focus_node=_node_text(focus_node),
            path=render_path(report, path) if path is not None else None,
            message=_readable(str(message), data) if message is not None else "constraint violated",
            severity=_local(severity) if severity is not None else "Violation",
            shape=shape,
            value=value_text,
        )

    def _owner_of(self, shape: BNode) -> str | None:
        # an anonymous shape nested in a property shape (sh:or members ...)
        for parent in self.shapes.subjects(None, shape):
            if isinstance(parent, URIRef):
                return _local(parent)
            if parent in self._property_shape_owner:
                return self._property_shape_owner[parent]
        return None


_NODE_IRI = re.compile(re.escape(NODE_IRI_PREFIX) + r"([0-9A-Za-z-]+)")


def _readable(message: str, data: Graph) -> str:
    """A message with node IRIs written as ``name (uuid)``."""

    def name_of(match: re.Match[str]) -> str:
        name = data.value(URIRef(match.group(0)), LOGOS.name)
        return f"{name} ({match.group(1)})" if name is not None else match.group(1)

    return _NODE_IRI.sub(name_of, message)


def render_path(g: Graph, path: object) -> str:
    """A SHACL property path as text: ``REQUIRES``, ``^HAS_STATE``, ``PERFORMED_BY/IS_A+``, ``A|B``."""
    if isinstance(path, URIRef):
        if path == RDF.type:
            return "rdf:type"
        return _local(path)
    if isinstance(path, BNode):
        inv = g.value(path, SH.inversePath)
        if inv is not None:
            return "^" + render_path(g, inv)
        alt = g.value(path, SH.alternativePath)
        if alt is not None:
            return "|".join(render_path(g, p) for p in g.items(alt))
        for pred, suffix in ((SH.zeroOrMorePath, "*"), (SH.oneOrMorePath, "+"), (SH.zeroOrOnePath, "?")):
            inner = g.value(path, pred)
            if inner is not None:
                return render_path(g, inner) + suffix
        if (path, RDF.first, None) in g:
            return "/".join(render_path(g, p) for p in g.items(path))
    return str(path)


def apply_change(
    change: GraphChange, neighbourhood: Neighbourhood
) -> tuple[dict[str, NodeRecord], dict[tuple[str, str, str], RelRecord]]:
    """The neighbourhood snapshot with ``change`` applied (deletes first, then upserts; see
    `logos_shared.graph`). Relationships of a deleted node are kept unless deleted too."""
    nodes = {n.uuid: n for n in neighbourhood.nodes}
    rels = {r.key: r for r in neighbourhood.rels}
    for rel in change.delete_rels:
        rels.pop(rel.key, None)
    for uuid in change.delete_nodes:
        nodes.pop(uuid, None)
    for node in change.upsert_nodes:
        nodes[node.uuid] = node
    for rel in change.upsert_rels:
        rels[rel.key] = rel
    return nodes, rels


_default: ShapeValidator | None = None
_default_lock = threading.Lock()


def default_validator() -> ShapeValidator:
    """A process-wide `ShapeValidator` over the default ontology directory, made on first use."""
    global _default
    with _default_lock:
        if _default is None:
            _default = ShapeValidator()
        return _default


def validate(change: GraphChange, neighbourhood: Neighbourhood = Neighbourhood()) -> ValidationReport:
    """`ShapeValidator.validate` with the `default_validator`."""
    return default_validator().validate(change, neighbourhood)


def validate_plan(
    plan_nodes: Sequence[NodeRecord], plan_rels: Sequence[RelRecord], context: Neighbourhood = Neighbourhood()
) -> ValidationReport:
    """`ShapeValidator.validate_plan` with the `default_validator`."""
    return default_validator().validate_plan(plan_nodes, plan_rels, context)


__all__ = [
    "ShapeValidator",
    "apply_change",
    "default_validator",
    "render_path",
    "validate",
    "validate_plan",
]
