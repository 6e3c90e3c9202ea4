"""The simulated scene of the HCG's entities: what hcg-store's ``GET_ENTITIES`` returns, as a `SceneSpec`.

An Entity node becomes a body of the kind of its most specific known Concept, found by following
IS_A links upwards (an entity of a Concept ``Cube`` IS_A ``Block`` is a block):

========== ============================================================================================
Block      a free box; ``position_x``/``position_y`` required, ``position_z`` (its centre) defaults to
           resting on the table; ``size_*``, ``mass``, ``friction``, ``colour`` optional
Bin        an open box; position required (``position_z`` is the centre of the whole bin, as in the
           domain file, and defaults to standing on the table); ``size_*``, ``colour`` optional
Table /    the table (at most one); everything optional
Surface
Gripper    the gripper (at most one); ``friction`` is the finger pads'; its position is its home when
           the graph has no ``home`` pose; ``grip_force``, ``firm_grip_force``, ``payload``,
           ``carry_speed``, ``slow_carry_speed`` (its ratings) optional
Pose       ``home`` is the gripper's home (``position_*`` required); ``elsewhere`` is the world's own
           "at no known place"; other poses are left out
Obstacle   a static box; position and all three sizes required
Camera     a fixed camera (at most one); ``position_*`` optional, it looks at the table's centre
========== ============================================================================================

and an entity of a Concept for which the scene's domain registers a body kind (`logos_talos.bodies`)
becomes a body of that kind, read by the kind's ``from_entity``. The scene's domain is the one given,
or else the domain whose skill set simulates the most of the entities (the one with the fewest body
kinds on a tie: the plain pick-and-place world unless a domain's bodies are in the graph).

Entities of other types (a Cup, a Sensor that is not a camera, no type at all) are left out, each
with a one-line reason. A required property that is missing, or any value that is not usable (not a
number, not positive, a friction outside (0, 5], an unknown colour, a name a scene cannot use) raises `InvalidEntity`, a
`BadRequest` that names the entity and the property. Geometry is in metres and kilograms, world frame,
z up; ``size_*`` are full extents; ``friction`` is the sliding coefficient.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import NamedTuple

import msgspec

from logos_shared.errors import BadRequest
from logos_shared.graph import NodeRecord, RelRecord
from logos_shared.records import EntityView, InvalidRecord, entities
from logos_shared.records.entities import AXES
from logos_shared.world import (
    ELSEWHERE,
    HOME,
    MAX_FRICTION,
    BinSpec,
    BlockSpec,
    CameraSpec,
    GripperSpec,
    ObstacleSpec,
    Pose,
    Rgba,
    SceneSpec,
    TableSpec,
    validated,
)
from logos_talos.bodies import BodyKind
from logos_talos.skills import domain_modules, skills_for

#: Concept name -> the kind of body it becomes.
KINDS: dict[str, str] = {
    "Block": "block",
    "Bin": "bin",
    "Table": "table",
    "Surface": "table",
    "Gripper": "gripper",
    "Pose": "pose",
    "Obstacle": "obstacle",
    "Camera": "camera",
}

#: colour names of the graph -> RGBA. ``#rrggbb`` is accepted as well.
COLOURS: dict[str, Rgba] = {
    "red": (0.85, 0.1, 0.1, 1.0),
    "green": (0.1, 0.7, 0.2, 1.0),
    "blue": (0.1, 0.2, 0.85, 1.0),
    "yellow": (0.9, 0.8, 0.1, 1.0),
    "orange": (0.95, 0.5, 0.1, 1.0),
    "purple": (0.5, 0.2, 0.7, 1.0),
    "pink": (0.95, 0.5, 0.7, 1.0),
    "cyan": (0.1, 0.75, 0.8, 1.0),
    "magenta": (0.8, 0.1, 0.7, 1.0),
    "brown": (0.55, 0.42, 0.3, 1.0),
    "black": (0.05, 0.05, 0.05, 1.0),
    "white": (0.95, 0.95, 0.95, 1.0),
    "grey": (0.5, 0.5, 0.5, 1.0),
    "light_grey": (0.75, 0.75, 0.75, 1.0),
    "dark_grey": (0.25, 0.25, 0.25, 1.0),
}
for _name in [n for n in COLOURS if "grey" in n]:
    COLOURS[_name.replace("grey", "gray")] = COLOURS[_name]

_HEX = re.compile(r"^#([0-9a-fA-F]{6})$")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class InvalidEntity(BadRequest):
    """An entity of the graph cannot become part of the scene; ``entity`` and ``property`` say where."""

    def __init__(self, entity: str, prop: str, problem: str) -> None:
        super().__init__(f"entity {entity!r}, property {prop!r}: {problem}", entity=entity, property=prop)
        self.entity = entity
        self.property = prop


class GraphScene(NamedTuple):
    scene: SceneSpec
    #: one line per entity left out, saying why.
    ignored: tuple[str, ...]


class SceneEntity:
    """One entity's typed view, with the checks a body of the scene needs."""

    def __init__(self, view: EntityView) -> None:
        if not _NAME.match(view.name):
            raise InvalidEntity(view.name, "name", "must be a letter or _ followed by letters, digits or _")
        self.view = view
        self.name = view.name

    def check(self, prop: str, value: float | None, default: float | None = None, *, positive: bool = False,
              non_negative: bool = False) -> float:
        if value is None:
            if default is None:
                raise InvalidEntity(self.name, prop, "missing")
            return default
        if positive and value <= 0:
            raise InvalidEntity(self.name, prop, f"must be positive, not {value!r}")
        if non_negative and value < 0:
            raise InvalidEntity(self.name, prop, f"must not be negative, not {value!r}")
        return value

    def vector(self, stem: str, default: tuple[float | None, float | None, float | None], *,
               positive: bool = False) -> tuple[float, float, float]:
        """The entity's ``position`` or ``size``; a None default makes that axis required."""
        values = {"position": self.view.position, "size": self.view.size}[stem]
        x, y, z = (self.check(f"{stem}_{a}", v, d, positive=positive) for a, v, d in zip(AXES, values, default))
        return (x, y, z)

    def has_position(self) -> bool:
        return any(v is not None for v in self.view.position)

    def mass(self, default: float) -> float:
        return self.check("mass", self.view.mass, default, positive=True)

    def colour(self, default: Rgba) -> Rgba:
        raw = self.view.colour
        if raw is None:
            return default
        key = raw.strip().lower().replace(" ", "_").replace("-", "_")
        if key in COLOURS:
            return COLOURS[key]
        match = _HEX.match(raw.strip())
        if match:
            h = match.group(1)
            r, g, b = (int(h[i : i + 2], 16) / 255 for i in (0, 2, 4))
            return (r, g, b, 1.0)
        raise InvalidEntity(self.name, "colour",
                            f"unknown colour {raw!r}; known: {', '.join(sorted(COLOURS))} or #rrggbb")

    def friction(self, default: tuple[float, float, float]) -> tuple[float, float, float]:
        value = self.view.friction
        if value is None:
            return default
        if not 0 < value <= MAX_FRICTION:
            raise InvalidEntity(self.name, "friction", f"must be in (0, {MAX_FRICTION:g}], not {value!r}")
        return (value, default[1], default[2])

    def ratings(self) -> dict[str, float]:
        """The gripper's ratings the graph gives, each positive."""
        given = msgspec.structs.asdict(self.view.ratings) if self.view.ratings is not None else {}
        return {name: self.check(name, value, positive=True) for name, value in given.items() if value is not None}


BODY = "body"
"""The group of the entities that are bodies of a domain's kinds."""


def _kind_of(entity: EntityView, bodies: dict[str, BodyKind]) -> str | None:
    """The kind of the nearest known Concept up the entity's IS_A ancestry (`BODY` for a body kind's)."""
    for level in entity.ancestry:
        kinds = {KINDS[n] if n in KINDS else BODY for n in level if n in KINDS or n in bodies}
        if len(kinds) > 1:
            raise InvalidEntity(entity.name, "IS_A", f"is of several kinds at once: {', '.join(sorted(kinds))}")
        if kinds:
            return kinds.pop()
    return None


def _body_kind(entity: EntityView, bodies: dict[str, BodyKind]) -> BodyKind:
    return next(bodies[n] for level in entity.ancestry for n in level if n in bodies)


def scene_domain(views: Iterable[EntityView]) -> str:
    """The domain whose skill set simulates the most of these entities (the fewest body kinds on a tie)."""
    views = tuple(views)
    ranked = []
    for domain in domain_modules():
        bodies = skills_for(domain).bodies
        left_out = sum(1 for v in views if _kind_of(v, bodies) is None)
        ranked.append((left_out, len(bodies), domain))
    return min(ranked)[2]


def graph_scene(nodes: Iterable[NodeRecord], rels: Iterable[RelRecord] = (), domain: str | None = None) -> GraphScene:
    """The scene of the Entity nodes among ``nodes`` (typed by ``rels``' IS_A links), and what was left out.

    ``domain`` picks the skill set whose body kinds the scene may use (default: see `scene_domain`)."""
    try:
        views = entities(nodes, rels)
    except InvalidRecord as exc:
        raise InvalidEntity(exc.record, exc.property, exc.problem) from exc
    domain = domain or scene_domain(views)
    bodies = skills_for(domain).bodies
    groups: dict[str, list[SceneEntity]] = {k: [] for k in {*KINDS.values(), BODY}}
    ignored: list[str] = []
    for view in views:
        entity = SceneEntity(view)
        kind = _kind_of(view, bodies)
        if kind is None:
            direct = view.ancestry[0] if view.ancestry else ()
            why = f"its type {', '.join(direct)} is not simulated" if direct else "it has no type (no IS_A Concept)"
            ignored.append(f"{entity.name}: {why}")
            continue
        groups[kind].append(entity)

    for kind in ("table", "gripper", "camera"):
        if len(groups[kind]) > 1:
            names = ", ".join(e.name for e in groups[kind])
            raise InvalidEntity(groups[kind][1].name, "IS_A",
                                f"the scene has room for one {kind}, the graph has {names}")

    table = _table(groups["table"][0]) if groups["table"] else TableSpec()
    top = table.top_z
    home_pose = None
    for pose in groups["pose"]:
        if pose.name == HOME:
            home_pose = pose.vector("position", (None, None, None))
        elif pose.name == ELSEWHERE:
            continue  # the world's name for "at no known place": always there, nothing to build
        else:
            ignored.append(f"{pose.name}: only the gripper's home pose is simulated")
    gripper = _gripper(groups["gripper"][0], home_pose) if groups["gripper"] else (
        GripperSpec(home=home_pose) if home_pose is not None else GripperSpec())
    g = gripper
    if any(not (lo <= h <= hi) for lo, h, hi in zip(g.reach_min, g.home, g.reach_max)):
        source = HOME if home_pose is not None else g.name
        raise InvalidEntity(source, "position",
                            f"{g.home} is outside the gripper's reach {g.reach_min} .. {g.reach_max}")

    _check_names(groups)
    blocks = tuple(_block(e, top) for e in groups["block"])
    bins = tuple(_bin(e, top) for e in groups["bin"])
    obstacles = tuple(_obstacle(e, top) for e in groups["obstacle"])
    domain_bodies = tuple(_body_kind(e.view, bodies).from_entity(e, top) for e in groups[BODY])
    camera = _camera(groups["camera"][0], table) if groups["camera"] else None
    try:
        scene = validated(SceneSpec(domain=domain, table=table, blocks=blocks, bins=bins, obstacles=obstacles,
                                    bodies=domain_bodies, gripper=gripper, camera=camera))
    except (msgspec.ValidationError, ValueError) as exc:
        raise BadRequest(f"the graph's entities do not make a valid scene: {exc}") from exc
    return GraphScene(scene, tuple(ignored))


def scene_from_records(nodes: Iterable[NodeRecord], rels: Iterable[RelRecord] = ()) -> SceneSpec:
    """The scene of the graph's entities (see `graph_scene` for what was left out)."""
    return graph_scene(nodes, rels).scene


def _check_names(groups: dict[str, list[SceneEntity]]) -> None:
    """Raise `InvalidEntity` when two bodies share a name, or a body uses a reserved one."""
    reserved = {ELSEWHERE}
    seen: dict[str, str] = {}
    for kind, entities in groups.items():
        if kind == "pose":
            continue
        for e in entities:
            if e.name in reserved or e.name == HOME:
                raise InvalidEntity(e.name, "name", f"{e.name!r} is reserved and cannot name a {kind}")
            if e.name in seen:
                raise InvalidEntity(e.name, "name", f"used by a {seen[e.name]} and a {kind}")
            seen[e.name] = kind


def _table(e: SceneEntity) -> TableSpec:
    d = TableSpec()
    return TableSpec(
        name=e.name,
        size=e.vector("size", d.size, positive=True),
        pose=Pose(e.vector("position", d.pose.position)),
        rgba=e.colour(d.rgba),
        friction=e.friction(d.friction),
    )


def _block(e: SceneEntity, top: float) -> BlockSpec:
    d = BlockSpec(name="_", pose=Pose((0.0, 0.0, 0.0)))
    size = e.vector("size", d.size, positive=True)
    return BlockSpec(
        name=e.name,
        pose=Pose(e.vector("position", (None, None, top + size[2] / 2))),
        size=size,
        rgba=e.colour(d.rgba),
        mass=e.mass(d.mass),
        friction=e.friction(d.friction),
    )


def _bin(e: SceneEntity, top: float) -> BinSpec:
    d = BinSpec(name="_", pose=Pose((0.0, 0.0, 0.0)))
    size = e.vector("size", d.size, positive=True)
    x, y, z = e.vector("position", (None, None, top + size[2] / 2))
    if 2 * d.wall >= min(size[0], size[1]) or d.wall >= size[2]:
        raise InvalidEntity(e.name, "size", f"{size} is too small for a bin with {d.wall} m walls")
    return BinSpec(name=e.name, pose=Pose((x, y, z - size[2] / 2)), size=size, rgba=e.colour(d.rgba))


def _obstacle(e: SceneEntity, top: float) -> ObstacleSpec:
    size = e.vector("size", (None, None, None), positive=True)
    default = ObstacleSpec(name="_", pose=Pose((0.0, 0.0, 0.0)), size=(1.0, 1.0, 1.0))
    return ObstacleSpec(name=e.name, pose=Pose(e.vector("position", (None, None, top + size[2] / 2))),
                        size=size, rgba=e.colour(default.rgba))


def _gripper(e: SceneEntity, home: tuple[float, float, float] | None) -> GripperSpec:
    d = GripperSpec()
    if home is None:
        home = e.vector("position", d.home) if e.has_position() else d.home
    return GripperSpec(name=e.name, home=home, finger_friction=e.friction(d.finger_friction), **e.ratings())


def _camera(e: SceneEntity, table: TableSpec) -> CameraSpec:
    d = CameraSpec()
    look_at = (table.pose.position[0], table.pose.position[1], table.top_z)
    return CameraSpec(name=e.name, position=e.vector("position", d.position), look_at=look_at)


def _colour_name(rgba: Rgba) -> str:
    """The graph's name of a colour: a known name when ``rgba`` is one, else ``#rrggbb``."""
    for name, known in COLOURS.items():
        if all(abs(a - b) < 1e-6 for a, b in zip(known[:3], rgba[:3])):
            return name
    return "#" + "".join(f"{round(255 * min(max(c, 0.0), 1.0)):02x}" for c in rgba[:3])


def scene_entities(scene: SceneSpec) -> tuple[EntityView, ...]:
    """The entities of a scene as the graph holds them, the inverse of `graph_scene` (without uuids:
    the caller keeps those of entities it already has): what `logos scene load` commits to the HCG."""

    def view(name: str, kind: str, position, size=(None, None, None), rgba: Rgba | None = None, **more) -> EntityView:
        colour = _colour_name(rgba) if rgba is not None else None
        return EntityView(uuid="", name=name, kind=kind, position=tuple(position), size=tuple(size), colour=colour,
                          **more)

    table, gripper = scene.table, scene.gripper
    views = [view(table.name, "Table", table.pose.position, table.size, table.rgba, friction=table.friction[0]),
             view(gripper.name, "Gripper", gripper.home, friction=gripper.finger_friction[0]),
             view(HOME, "Pose", gripper.home)]
    views += [view(b.name, "Block", b.pose.position, b.size, b.rgba, mass=b.mass, friction=b.friction[0])
              for b in scene.blocks]
    views += [view(b.name, "Bin", (b.pose.position[0], b.pose.position[1], b.pose.position[2] + b.size[2] / 2),
                   b.size, b.rgba) for b in scene.bins]
    views += [view(o.name, "Obstacle", o.pose.position, o.size, o.rgba) for o in scene.obstacles]
    views += [view(b.name, b.kind, b.pose.position, b.size, b.rgba) for b in scene.bodies]
    if scene.camera is not None:
        views.append(view(scene.camera.name, "Camera", scene.camera.position))
    return tuple(views)
