"""The property-graph form of HCG data that crosses the bus.

These records are what hcg-store reads from and writes to Neo4j, and what the validator checks. They
carry no RDF: the single mapping between these records and RDF lives in `logos_shared.ontology`.

Semantics of a `GraphChange` (applied in this order: deletes, then upserts):

- a node is identified by its ``uuid``; an upserted `NodeRecord` is the node's *complete* new state
  (labels and properties replace the old ones);
- a relationship is identified by ``(type, start, end)``: there is at most one relationship of a type
  between two nodes; an upserted `RelRecord` replaces that relationship's properties;
- ``delete_rels`` are matched by ``(type, start, end)``; their properties are ignored;
- deleting a node does **not** delete its relationships (as a plain Cypher ``DELETE``): a change that
  deletes a node must also delete every relationship that touches it, or the validator reports the
  relationships left behind as dangling references.

A `Neighbourhood` is the context a change is validated in. hcg-store builds it from the committed
graph: every node within one hop of a node the change touches (an upserted or deleted node, or an end
of an upserted or deleted relationship), with all its labels and properties; the relationships between
those nodes; and the IS_A ancestry (Concept nodes and IS_A relationships up to the taxonomy root) of
every Entity, Parameter and Concept in it. Only the touched nodes are checked; the others are context.
"""

from __future__ import annotations

import sys
from typing import Annotated, Union

import msgspec

UUID_PATTERN = r"^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}$"
"""Canonical lower-case UUID text (any version)."""

Uuid = Annotated[str, msgspec.Meta(pattern=UUID_PATTERN, description="canonical lower-case UUID")]
Label = Annotated[str, msgspec.Meta(pattern=r"^[A-Z][A-Za-z0-9]*$")]
RelType = Annotated[str, msgspec.Meta(pattern=r"^[A-Z][A-Z0-9_]*$")]

MAX_PROPERTY_TEXT = 50_000
"""Characters in one string property (a description, a name)."""
MAX_PROPERTY_LIST = 1_000
MAX_PROPERTIES = 100
"""Properties of one node or relationship."""
MAX_CHANGE_NODES = 20_000
"""Nodes one change may upsert or delete (a whole domain is a few hundred)."""
MAX_CHANGE_RELS = 50_000
MAX_NEIGHBOURHOOD_NODES = 50_000
"""Nodes of the context a change is validated in: past this the validator refuses before SHACL runs."""
MAX_NEIGHBOURHOOD_RELS = 200_000

Text = Annotated[str, msgspec.Meta(max_length=MAX_PROPERTY_TEXT)]
Finite = Annotated[float, msgspec.Meta(ge=-sys.float_info.max, le=sys.float_info.max,
                                       description="a finite number (no NaN, no infinity)")]
Scalar = Union[Text, int, Finite, bool]
PropertyValue = Union[Text, int, Finite, bool, Annotated[list[Scalar], msgspec.Meta(max_length=MAX_PROPERTY_LIST)]]
PropertyName = Annotated[str, msgspec.Meta(min_length=1, max_length=100)]
Properties = Annotated[dict[PropertyName, PropertyValue], msgspec.Meta(max_length=MAX_PROPERTIES)]


class NodeRecord(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A node: its key, its labels (e.g. ``("Process", "ProcessSchema")``) and its properties.

    ``properties`` does not need to repeat the uuid; if it does, the value must be the same.
    """

    uuid: Uuid
    labels: Annotated[tuple[Label, ...], msgspec.Meta(max_length=20)]
    properties: Properties = {}


class RelRecord(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A directed relationship ``(start)-[:type {properties}]->(end)``."""

    type: RelType
    start: Uuid
    end: Uuid
    properties: Properties = {}

    @property
    def key(self) -> tuple[str, str, str]:
        """The identity of the relationship: ``(type, start, end)``."""
        return (self.type, self.start, self.end)


class GraphChange(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A proposed write to the HCG, committed atomically or not at all."""

    upsert_nodes: Annotated[tuple[NodeRecord, ...], msgspec.Meta(max_length=MAX_CHANGE_NODES)] = ()
    upsert_rels: Annotated[tuple[RelRecord, ...], msgspec.Meta(max_length=MAX_CHANGE_RELS)] = ()
    delete_nodes: Annotated[tuple[Uuid, ...], msgspec.Meta(max_length=MAX_CHANGE_NODES)] = ()
    delete_rels: Annotated[tuple[RelRecord, ...], msgspec.Meta(max_length=MAX_CHANGE_RELS)] = ()

    @property
    def is_empty(self) -> bool:
        return not (self.upsert_nodes or self.upsert_rels or self.delete_nodes or self.delete_rels)

    def touched(self) -> frozenset[str]:
        """Uuids of the nodes this change touches (upserted, deleted, or an end of a changed relationship)."""
        out: set[str] = {n.uuid for n in self.upsert_nodes}
        out.update(self.delete_nodes)
        for rel in self.upsert_rels + self.delete_rels:
            out.add(rel.start)
            out.add(rel.end)
        return frozenset(out)


class Neighbourhood(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A snapshot of committed nodes and relationships around a change (see the module docstring)."""

    nodes: Annotated[tuple[NodeRecord, ...], msgspec.Meta(max_length=MAX_NEIGHBOURHOOD_NODES)] = ()
    rels: Annotated[tuple[RelRecord, ...], msgspec.Meta(max_length=MAX_NEIGHBOURHOOD_RELS)] = ()


class Violation(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """One reason a change was rejected.

    ``focus_node`` is the uuid of the offending node (or the IRI, for something that is not a node);
    ``path`` the property or relationship involved (``"REQUIRES"``, ``"^HAS_STATE"`` for an incoming
    relationship, ``"position_x"``), or None; ``shape`` the name of the SHACL shape, or of the
    allow-list check (``"AllowList"``), that failed; ``value`` the offending value, when there is one.
    """

    focus_node: str
    path: str | None
    message: str
    severity: str = "Violation"
    shape: str | None = None
    value: str | None = None


class ValidationReport(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The validator's verdict on a change or a plan: it conforms, or here is why not."""

    conforms: bool
    violations: tuple[Violation, ...] = ()
