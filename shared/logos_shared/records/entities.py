"""Entities and Concepts: the taxonomy (IS_A ancestry) and entity views with typed geometry.

An Entity node's type is a Concept it IS_A; Concepts form a taxonomy by IS_A among themselves.
Geometry is in metres and kilograms, world frame, z up; ``position`` is the centre of the body,
``size`` its full extents; an axis the graph does not give is None.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import msgspec

from logos_shared.graph import NodeRecord, PropertyValue, RelRecord
from logos_shared.records._props import InvalidRecord, Props, put

ENTITY = "Entity"
CONCEPT = "Concept"
IS_A = "IS_A"
AXES = "xyz"

Axes = tuple[float | None, float | None, float | None]
NO_AXES: Axes = (None, None, None)


class Taxonomy:
    """The IS_A links among a set of records: an entity's types and their ancestry."""

    def __init__(self, nodes: Iterable[NodeRecord], rels: Iterable[RelRecord]) -> None:
        self.by_uuid = {n.uuid: n for n in nodes}
        self.parents: dict[str, list[str]] = {}
        for rel in rels:
            if rel.type == IS_A:
                self.parents.setdefault(rel.start, []).append(rel.end)

    def concept_name(self, uuid: str) -> str | None:
        node = self.by_uuid.get(uuid)
        if node is None or CONCEPT not in node.labels:
            return None
        return Props(node).text("name")

    def direct(self, uuid: str) -> tuple[str, ...]:
        """The names of the Concepts a node IS_A directly, sorted."""
        return tuple(sorted(n for n in map(self.concept_name, self.parents.get(uuid, ())) if n))

    def type_of(self, uuid: str) -> str | None:
        """A node's type: the first of its direct Concepts by name, None when it has none."""
        direct = self.direct(uuid)
        return direct[0] if direct else None

    def levels(self, uuid: str) -> tuple[tuple[str, ...], ...]:
        """The Concepts above a node, nearest first: level k holds those k + 1 IS_A links away."""
        seen, level, out = {uuid}, [uuid], []
        while level:
            nxt = [p for u in level for p in self.parents.get(u, ()) if p not in seen]
            seen.update(nxt)
            names = tuple(sorted({n for n in map(self.concept_name, nxt) if n}))
            if names:
                out.append(names)
            level = nxt
        return tuple(out)


class ConceptView(msgspec.Struct, frozen=True):
    """A Concept node: a type of the taxonomy, its parent, and the words for it."""

    uuid: str
    name: str
    parent: str | None = None
    synonyms: tuple[str, ...] = ()
    description: str = ""
    scope: str = ""


RATINGS = ("grip_force", "firm_grip_force", "payload", "carry_speed", "slow_carry_speed")
"""The properties of a gripper's ratings, as the graph names them (see `Ratings`)."""


class Ratings(msgspec.Struct, frozen=True):
    """A gripper's ratings, each None when the graph does not give it: the finger force of a normal
    and of a firm grasp (newtons), the payload (kilograms), the speeds of a normal and a slow carry (m/s)."""

    grip_force: float | None = None
    firm_grip_force: float | None = None
    payload: float | None = None
    carry_speed: float | None = None
    slow_carry_speed: float | None = None


class EntityView(msgspec.Struct, frozen=True):
    """An Entity node with its type, its ancestry and its typed geometry."""

    uuid: str
    name: str
    kind: str | None = None
    """Its type: the Concept it IS_A (None when it has none)."""
    ancestry: tuple[tuple[str, ...], ...] = ()
    """The Concepts above it, nearest first (see `Taxonomy.levels`)."""
    position: Axes = NO_AXES
    size: Axes = NO_AXES
    colour: str | None = None
    mass: float | None = None
    friction: float | None = None
    """The sliding friction coefficient."""
    ratings: Ratings | None = None
    """A gripper's ratings (absent: none given)."""
    description: str = ""
    synonyms: tuple[str, ...] = ()
    scope: str = ""

    @property
    def ancestors(self) -> tuple[str, ...]:
        """Its type and every Concept above it, nearest first."""
        return tuple(name for level in self.ancestry for name in level)

    def is_a(self, concept: str) -> bool:
        return concept in self.ancestors


def _axes(props: Props, stem: str) -> Axes:
    x, y, z = (props.optional_number(f"{stem}_{a}") for a in AXES)
    return (x, y, z)


def _ratings(props: Props) -> Ratings | None:
    values = {name: props.optional_number(name) for name in RATINGS}
    return Ratings(**values) if any(v is not None for v in values.values()) else None


def entity_view(node: NodeRecord, taxonomy: Taxonomy) -> EntityView:
    """The typed view of an Entity node; raises `InvalidRecord` naming a property of the wrong kind."""
    props = Props(node)
    return EntityView(
        uuid=node.uuid,
        name=props.text("name"),
        kind=taxonomy.type_of(node.uuid),
        ancestry=taxonomy.levels(node.uuid),
        position=_axes(props, "position"),
        size=_axes(props, "size"),
        colour=props.optional_text("colour"),
        mass=props.optional_number("mass"),
        friction=props.optional_number("friction"),
        ratings=_ratings(props),
        description=props.text("description", ""),
        synonyms=props.texts("synonyms"),
        scope=props.text("scope", ""),
    )


def entities(nodes: Iterable[NodeRecord], rels: Iterable[RelRecord]) -> tuple[EntityView, ...]:
    """Every Entity among the records (typed by the records' IS_A links), sorted by name."""
    nodes = list(nodes)
    taxonomy = Taxonomy(nodes, rels)
    views = [entity_view(n, taxonomy) for n in nodes if ENTITY in n.labels]
    return tuple(sorted(views, key=lambda e: e.name))


def concept_view(node: NodeRecord, taxonomy: Taxonomy) -> ConceptView:
    props = Props(node)
    return ConceptView(uuid=node.uuid, name=props.text("name"), parent=taxonomy.type_of(node.uuid),
                       synonyms=props.texts("synonyms"), description=props.text("description", ""),
                       scope=props.text("scope", ""))


def concepts(nodes: Iterable[NodeRecord], rels: Iterable[RelRecord]) -> tuple[ConceptView, ...]:
    """Every Concept among the records, with its parent, sorted by name."""
    nodes = list(nodes)
    taxonomy = Taxonomy(nodes, rels)
    return tuple(sorted((concept_view(n, taxonomy) for n in nodes if CONCEPT in n.labels), key=lambda c: c.name))


def _common(props: dict[str, PropertyValue], view: EntityView | ConceptView) -> dict[str, PropertyValue]:
    return put(props, description=view.description or None, synonyms=list(view.synonyms) or None,
               scope=view.scope or None)


def entity_records(view: EntityView, concept_uuids: Mapping[str, str]) -> tuple[NodeRecord, tuple[RelRecord, ...]]:
    """The Entity node of a view and its IS_A link to the Concept of its kind (``concept_uuids``:
    Concept name -> uuid). The ancestry above the kind is the taxonomy's, not the entity's."""
    props: dict[str, PropertyValue] = {"name": view.name}
    for stem, axes in (("position", view.position), ("size", view.size)):
        put(props, **{f"{stem}_{a}": v for a, v in zip(AXES, axes)})
    put(props, colour=view.colour, mass=view.mass, friction=view.friction)
    if view.ratings is not None:
        put(props, **msgspec.structs.asdict(view.ratings))
    node = NodeRecord(view.uuid, (ENTITY,), _common(props, view))
    if view.kind is None:
        return node, ()
    return node, (RelRecord(IS_A, view.uuid, concept_uuid(concept_uuids, view.kind, view.name)),)


def concept_records(view: ConceptView, concept_uuids: Mapping[str, str]) -> tuple[NodeRecord, tuple[RelRecord, ...]]:
    """The Concept node of a view and its IS_A link to its parent."""
    node = NodeRecord(view.uuid, (CONCEPT,), _common({"name": view.name}, view))
    if view.parent is None:
        return node, ()
    return node, (RelRecord(IS_A, view.uuid, concept_uuid(concept_uuids, view.parent, view.name)),)


def concept_uuid(concept_uuids: Mapping[str, str], concept: str, of: str) -> str:
    """The uuid of a Concept by name; raises `InvalidRecord` naming ``of``'s IS_A when there is none."""
    if concept not in concept_uuids:
        raise InvalidRecord(of, IS_A, f"no Concept named {concept!r}")
    return concept_uuids[concept]


def uuids_by_name(nodes: Iterable[NodeRecord], label: str) -> dict[str, str]:
    """Name -> uuid of the nodes with a label (e.g. every Concept of a loaded domain)."""
    return {Props(n).text("name"): n.uuid for n in nodes if label in n.labels}


class Words(msgspec.Struct, frozen=True):
    """What any node says about itself in words: its name, synonyms and description."""

    name: str
    synonyms: tuple[str, ...] = ()
    description: str = ""


def scope_of(node: NodeRecord) -> str:
    """The scope a node belongs to: empty for the agent's own world, else e.g. ``pddl:blocks/p1``."""
    return Props(node).text("scope", "")


def words_of(node: NodeRecord) -> Words | None:
    """The words of a node, None when it has no name."""
    props = Props(node)
    name = props.text("name", "")
    if not name:
        return None
    return Words(name, props.texts("synonyms"), props.text("description", ""))
