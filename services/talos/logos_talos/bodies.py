"""Body kinds: the kinds of body a domain brings to the world beyond the gantry world's own (table,
blocks, bins, obstacles, gripper, camera).

A body kind is a `BodyKind` subclass registered beside the domain's skills with
``@SKILLS.body("Concept")`` (see `logos_talos.skills`). It says, for the bodies of its Concept,

- how an Entity of the HCG becomes a `BodySpec` (``from_entity``: the scene import),
- how the body is built in MJCF (``build``: the model builder),
- which boxes it fills and where blocks may be inside it (``boxes``, ``holds``: the placement check),
  and which points the gripper must reach to use it (``reach_points``),
- which of its joints the observation reports (``joints``: sensing).

A kind's ``Settings`` (a msgspec Struct) types the numbers of ``BodySpec.settings``; an unknown or
out-of-range setting is a ``ValueError`` naming the body and the setting.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import msgspec

from logos_shared.world import BodySpec, Pose, Vec3

if TYPE_CHECKING:
    from dm_control import mjcf

    from logos_talos.scene_from_graph import SceneEntity

Box = tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
"""An axis-aligned box: (lo, hi) along x, y and z, world frame."""


class NoSettings(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A kind without settings of its own."""


def box_of(centre: tuple[float, float, float], size: tuple[float, float, float]) -> Box:
    """The axis-aligned box of a centre and full extents."""
    x, y, z = ((c - s / 2, c + s / 2) for c, s in zip(centre, size))
    return (x, y, z)


class BodyKind:
    """How the bodies of one Concept are read from the graph, built, placed and observed."""

    concept: ClassVar[str] = ""
    """The Concept whose entities are bodies of this kind (set by ``@SKILLS.body``)."""
    Settings: ClassVar[type[msgspec.Struct]] = NoSettings

    def settings(self, spec: BodySpec) -> msgspec.Struct:
        """The body's typed settings; raises ``ValueError`` naming the body and the setting."""
        try:
            return msgspec.convert(spec.settings, self.Settings)
        except msgspec.ValidationError as exc:
            raise ValueError(f"{self.concept.lower()} {spec.name}: bad settings: {exc}") from exc

    def from_entity(self, entity: SceneEntity, table_top: float) -> BodySpec:
        """The body of an Entity of the graph: position (x, y) and all three sizes required, standing
        on the table unless ``position_z`` says otherwise; ``colour`` optional."""
        size = entity.vector("size", (None, None, None), positive=True)
        pose = Pose(entity.vector("position", (None, None, table_top + size[2] / 2)))
        default = BodySpec(kind=self.concept, name="_", pose=pose, size=size)
        return BodySpec(kind=self.concept, name=entity.name, pose=pose, size=size, rgba=entity.colour(default.rgba))

    def build(self, world: mjcf.Element, spec: BodySpec) -> None:
        """Add the body to the MJCF world body; its root body must be named ``spec.name``."""
        raise NotImplementedError(f"{type(self).__name__} does not build its bodies")

    def boxes(self, spec: BodySpec) -> tuple[Box, ...]:
        """The boxes the body fills, for the placement check (default: its bounding box)."""
        return (box_of(spec.pose.position, spec.size),)

    def holds(self, spec: BodySpec) -> tuple[Box, ...]:
        """Volumes inside the body where a block may be placed in the scene (a drawer's tray)."""
        return ()

    def reach_points(self, spec: BodySpec) -> tuple[Vec3, ...]:
        """Tool positions the gripper must reach to use the body (a drawer's handle, open and closed)."""
        return ()

    def joints(self, spec: BodySpec) -> tuple[str, ...]:
        """Names of the body's joints whose positions the observation reports."""
        return ()
