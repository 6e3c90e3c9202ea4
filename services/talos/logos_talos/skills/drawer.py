"""The drawer skills: a cabinet standing on the table with a drawer on a slide joint, beside the
pick-and-place world (whose skills, sensors and bodies this set imports).

The cabinet is a body kind of the Concept ``Drawer``: a static carcass open at its +x face and, inside
it, a tray on a slide along +x with a knob on its front. The gripper opens and closes the drawer by
closing its fingers on the knob and pulling or pushing it (the knob holds by friction only), and
sets a held block down in the open tray. One skill per schema of ``ontology/domains/drawer/schemas.ttl``
and one sensor per predicate it adds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import msgspec
import mujoco
import numpy as np

from logos_shared.facts import Fact
from logos_shared.world import BodySpec, InvalidStep, ObjectDropped, Step
from logos_talos.bodies import Box, BodyKind, box_of
from logos_talos.controllers import Guard, Runner, StepFailed, vec3
from logos_talos.sensing import Contacts, Layout, Percept, held_blocks, observe
from logos_talos.skills import SkillSet, skills_for

SKILLS = SkillSet("drawer", imports=(skills_for("pick_and_place"),))

#: carcass walls, tray walls and the gap between tray and carcass, metres.
WALL, TRAY_WALL, GAP = 0.01, 0.008, 0.005
#: the knob on the tray's front: how far it sticks out (x), its width (y) and height (z).
KNOB = (0.04, 0.024, 0.024)
#: the tray's walls are this high above its floor's underside.
TRAY_HEIGHT = 0.06
#: the tool point on the knob: this far out from the tray's front face (the pads clear the face).
KNOB_GRIP = 0.022
#: the drawer is pulled to this short of its travel (never against the joint's stop) ...
PULL_SHORT = 0.01
#: ... and pushed to this far from closed.
PUSH_SHORT = 0.002
#: open: the slide is out at least this fraction of its travel; closed: in to within this, metres.
OPEN_FRACTION, CLOSED_WITHIN = 0.8, 0.01
SLIDE_DAMPING, TRAY_MASS = 2.0, 0.3
#: the smallest cabinet whose tray takes a 4 cm block with room for the fingers, metres.
MIN_SIZE = (0.12, 0.16, 0.09)
FINGER_TIME, SETTLE_TIME = 0.6, 1.5
#: a carried block passes this far above the cabinet and what stands on the table.
PASS_CLEARANCE = 0.03
SET_DOWN_GAP = 0.002


class DrawerSettings(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    travel: Annotated[float, msgspec.Meta(ge=0.05, le=0.5)] = 0.13
    """How far the drawer slides out, metres."""


@dataclass(frozen=True)
class Geometry:
    """Where the parts of a cabinet are, world frame, with the drawer closed (slide at 0)."""

    centre: np.ndarray
    size: np.ndarray
    travel: float

    @property
    def front(self) -> float:
        """x of the carcass's open face (the closed tray's front face is flush with it)."""
        return float(self.centre[0] + self.size[0] / 2)

    @property
    def bottom(self) -> float:
        return float(self.centre[2] - self.size[2] / 2)

    @property
    def tray_size(self) -> np.ndarray:
        return np.array([self.size[0] - WALL - GAP, self.size[1] - 2 * WALL - 2 * GAP, TRAY_HEIGHT])

    @property
    def tray_centre(self) -> np.ndarray:
        """Centre of the closed tray's bounding box (its floor floats a gap above the carcass floor)."""
        sx, _, sz = self.tray_size
        return np.array([self.front - sx / 2, self.centre[1], self.bottom + WALL + GAP / 5 + sz / 2])

    @property
    def floor_top(self) -> float:
        return float(self.tray_centre[2] - TRAY_HEIGHT / 2 + TRAY_WALL)

    def knob(self, slide: float) -> np.ndarray:
        """The tool point that grips the knob with the drawer out by ``slide``."""
        return np.array([self.front + slide + KNOB_GRIP, self.centre[1], self.tray_centre[2] - 0.005])

    def slot(self, slide: float) -> np.ndarray:
        """(x, y) of the middle of the part of the tray's floor outside the carcass, out by ``slide``."""
        inner_front = self.front + slide - TRAY_WALL
        return np.array([(self.front + inner_front) / 2, self.centre[1]])

    def inner(self, slide: float) -> Box:
        """The tray's inner volume, out by ``slide``."""
        sx, sy, _ = map(float, self.tray_size)
        x1, y = self.front + slide - TRAY_WALL, float(self.centre[1])
        return ((x1 - sx + 2 * TRAY_WALL, x1), (y - sy / 2 + TRAY_WALL, y + sy / 2 - TRAY_WALL),
                (self.floor_top, self.floor_top + TRAY_HEIGHT))


def geometry(spec: BodySpec, settings: DrawerSettings) -> Geometry:
    return Geometry(np.array(spec.pose.position, dtype=float), np.array(spec.size, dtype=float), settings.travel)


def slide_joint(name: str) -> str:
    return f"{name}_slide"


def tray_body(name: str) -> str:
    return f"{name}_tray"


def tray_floor(name: str) -> str:
    return f"{name}_tray_floor"


@SKILLS.body("Drawer")
class Cabinet(BodyKind):
    """A cabinet with one drawer: ``pose``/``size`` are the carcass's box; the drawer opens along +x."""

    Settings = DrawerSettings

    def settings(self, spec: BodySpec) -> DrawerSettings:
        """The drawer's settings; raises ``ValueError`` when the cabinet is too small for a drawer a block
        fits in, or the drawer would slide out further than its tray is deep."""
        settings = super().settings(spec)
        if any(s < m for s, m in zip(spec.size, MIN_SIZE)):
            raise ValueError(f"drawer {spec.name}: size {spec.size} is too small for a drawer (at least {MIN_SIZE})")
        depth = spec.size[0] - WALL - GAP - TRAY_WALL  # the back wall of the tray stays in the cabinet
        if settings.travel > depth:
            raise ValueError(f"drawer {spec.name}: travel {settings.travel} is more than its tray is deep ({depth:.3f})")
        return settings

    def build(self, world, spec: BodySpec) -> None:
        g = geometry(spec, self.settings(spec))
        sx, sy, sz = spec.size
        rgba = list(spec.rgba)
        body = world.add("body", name=spec.name, pos=list(spec.pose.position))
        plates = {  # name: (centre relative to the carcass's centre, half extents)
            "floor": ((0, 0, -sz / 2 + WALL / 2), (sx / 2, sy / 2, WALL / 2)),
            "top": ((0, 0, sz / 2 - WALL / 2), (sx / 2, sy / 2, WALL / 2)),
            "back": ((-sx / 2 + WALL / 2, 0, 0), (WALL / 2, sy / 2, sz / 2 - WALL)),
            "left": ((WALL / 2, sy / 2 - WALL / 2, 0), (sx / 2 - WALL / 2, WALL / 2, sz / 2 - WALL)),
            "right": ((WALL / 2, -sy / 2 + WALL / 2, 0), (sx / 2 - WALL / 2, WALL / 2, sz / 2 - WALL)),
        }
        for part, (pos, half) in plates.items():
            body.add("geom", name=f"{spec.name}_{part}", type="box", pos=list(pos), size=list(half), rgba=rgba,
                     condim=3)
        tx, ty, tz = g.tray_size
        tray = body.add("body", name=tray_body(spec.name), pos=list(g.tray_centre - g.centre))
        tray.add("joint", name=slide_joint(spec.name), type="slide", axis=[1, 0, 0], range=[0, g.travel],
                 limited=True, damping=SLIDE_DAMPING)
        tray.add("inertial", pos=[0, 0, 0], mass=TRAY_MASS, diaginertia=[0.001, 0.001, 0.001])
        walls = {
            "floor": ((0, 0, -tz / 2 + TRAY_WALL / 2), (tx / 2, ty / 2, TRAY_WALL / 2)),
            "front": ((tx / 2 - TRAY_WALL / 2, 0, 0), (TRAY_WALL / 2, ty / 2, tz / 2)),
            "back": ((-tx / 2 + TRAY_WALL / 2, 0, 0), (TRAY_WALL / 2, ty / 2, tz / 2)),
            "left": ((0, ty / 2 - TRAY_WALL / 2, 0), (tx / 2 - TRAY_WALL, TRAY_WALL / 2, tz / 2)),
            "right": ((0, -ty / 2 + TRAY_WALL / 2, 0), (tx / 2 - TRAY_WALL, TRAY_WALL / 2, tz / 2)),
        }
        for part, (pos, half) in walls.items():
            tray.add("geom", name=f"{spec.name}_tray_{part}", type="box", pos=list(pos), size=list(half),
                     rgba=[0.8, 0.7, 0.5, 1], condim=3, friction=[1.0, 0.005, 0.0001])
        knob = g.knob(0.0) - g.tray_centre
        tray.add("geom", name=f"{spec.name}_knob", type="box", pos=[tx / 2 + KNOB[0] / 2, 0, knob[2]],
                 size=[k / 2 for k in KNOB], rgba=[0.2, 0.2, 0.2, 1], condim=4, priority=2,
                 friction=[1.5, 0.01, 0.0001])

    def boxes(self, spec: BodySpec) -> tuple[Box, ...]:
        """The carcass, and the room the drawer sweeps when it opens (knob included)."""
        g = geometry(spec, self.settings(spec))
        carcass = box_of(spec.pose.position, spec.size)
        (_, _), y, z = box_of(tuple(map(float, g.tray_centre)), tuple(map(float, g.tray_size)))
        swept = ((g.front, g.front + g.travel + KNOB[0]), y, z)
        return (carcass, swept)

    def holds(self, spec: BodySpec) -> tuple[Box, ...]:
        return (geometry(spec, self.settings(spec)).inner(0.0),)

    def reach_points(self, spec: BodySpec) -> tuple[tuple[float, float, float], ...]:
        g = geometry(spec, self.settings(spec))
        return (vec3(g.knob(0.0)), vec3(g.knob(g.travel)))

    def joints(self, spec: BodySpec) -> tuple[str, ...]:
        return (slide_joint(spec.name),)


# --------------------------------------------------------------------------------------------- state


@dataclass(frozen=True)
class DrawerState:
    """One drawer of a compiled scene: its geometry and the ids its skills and sensors read."""

    name: str
    geometry: Geometry
    slide_qpos: int
    floor_geom: int
    entity: int

    def slide(self, data) -> float:
        return float(data.qpos[self.slide_qpos])


def drawer_state(lay: Layout, name: str) -> DrawerState:
    spec = lay.bodies[name]
    kind = lay.skills.bodies[spec.kind]
    m = lay.model
    return DrawerState(name, geometry(spec, kind.settings(spec)), int(m.joint(slide_joint(name)).qposadr[0]),
                       m.geom(tray_floor(name)).id, lay.entity[name])


def drawers(lay: Layout) -> list[DrawerState]:
    return [drawer_state(lay, name) for name, spec in lay.bodies.items() if spec.kind == "Drawer"]


def _held(lay: Layout, data) -> list[str]:
    mujoco.mj_forward(lay.model, data)
    return held_blocks(lay, Contacts(lay, data))


def _inside(point: np.ndarray, box: Box) -> bool:
    return all(lo < p < hi for p, (lo, hi) in zip(point, box))


# -------------------------------------------------------------------------------------------- skills


def _slide_to(run: Runner, drawer: DrawerState, goal: float) -> None:
    """Grip the knob, move the drawer to ``goal`` on its slide, let go and rise above the cabinet."""
    lay, d = run.layout, run.data
    held = _held(lay, d)
    if held:
        raise StepFailed(InvalidStep(f"the gripper is holding {held[0]}; it needs both fingers for the knob"))
    g = drawer.geometry
    grip = g.knob(drawer.slide(d))
    above_z = max(lay.table_top + run.g.carry_height, g.centre[2] + g.size[2] / 2 + PASS_CLEARANCE + 0.03)
    above = np.array([grip[0], grip[1], above_z])
    touching = {frozenset((lay.gripper, drawer.entity))}
    run.guard(Guard())
    tool = lay.tool(d)
    if tool[2] < above_z:
        run.move(np.array([tool[0], tool[1], above_z]))
    run.move(above)
    run.fingers(close=False, duration=FINGER_TIME)
    run.guard(Guard(allowed=touching))
    run.move(grip, speed=run.g.max_speed / 2)
    run.fingers(close=True, duration=FINGER_TIME)
    target = lay.tool(d) + np.array([goal - drawer.slide(d), 0.0, 0.0])
    run.move(target, speed=run.g.max_speed / 3)
    run.fingers(close=False, duration=FINGER_TIME)
    run.move(np.array([target[0], target[1], above_z]), speed=run.g.max_speed / 2)
    run.wait(0.1)


def _drawer(run: Runner, name: str) -> DrawerState:
    return drawer_state(run.layout, name)


@SKILLS.skill("OpenDrawer", params=("Gripper", "Place", "Drawer"), budget=12.0,
              senses=("open", "closed", "arm_at", "gripper_empty"))
def open_drawer(run: Runner, step: Step) -> None:
    """Pull the drawer out by its knob, let go and rise clear of it."""
    drawer = _drawer(run, step.args[2])
    _slide_to(run, drawer, drawer.geometry.travel - PULL_SHORT)
    if Fact("open", (drawer.name,)) not in observe(run.layout, run.data).facts:
        raise StepFailed(InvalidStep(f"{drawer.name} did not open (out by {drawer.slide(run.data):.3f} m)"))


@SKILLS.skill("CloseDrawer", params=("Gripper", "Place", "Drawer"), budget=12.0,
              senses=("open", "closed", "arm_at", "gripper_empty", "in_drawer"))
def close_drawer(run: Runner, step: Step) -> None:
    """Push the drawer in by its knob (what is in it goes along), let go and rise clear of it."""
    drawer = _drawer(run, step.args[2])
    _slide_to(run, drawer, PUSH_SHORT)
    if Fact("closed", (drawer.name,)) not in observe(run.layout, run.data).facts:
        raise StepFailed(InvalidStep(f"{drawer.name} did not close (out by {drawer.slide(run.data):.3f} m)"))


@SKILLS.skill("PlaceInDrawer", params=("Gripper", "Block", "Place", "Drawer"), budget=12.0,
              senses=("in_drawer", "holding", "gripper_empty", "arm_at", "on"))
def place_in_drawer(run: Runner, step: Step) -> None:
    """Carry the held block over the open drawer's tray, lower it onto the tray's floor, let go and rise."""
    lay, d = run.layout, run.data
    _, block, _, name = step.args
    drawer = _drawer(run, name)
    if block not in _held(lay, d):
        raise StepFailed(InvalidStep(f"the gripper is not holding {block}"))
    g = drawer.geometry
    slide = drawer.slide(d)
    if slide < OPEN_FRACTION * g.travel:
        raise StepFailed(InvalidStep(f"{name} is not open (out by {slide:.3f} m)"))
    info = lay.blocks[block]
    tool = lay.tool(d)
    offset = lay.block_pos(d, block) - tool
    tops = [lay.block_pos(d, n)[2] + i.half[2] for n, i in lay.blocks.items() if n != block]
    tops += [b.spec.rim_z for b in lay.bins.values()] + [g.centre[2] + g.size[2] / 2]
    safe = max(lay.table_top + run.g.carry_height, max(tops) + PASS_CLEARANCE + info.half[2] - offset[2])
    xy = g.slot(slide) - offset[:2]
    up = np.array([tool[0], tool[1], max(safe, tool[2])])
    above = np.array([xy[0], xy[1], up[2]])
    place = np.array([xy[0], xy[1], g.floor_top + info.half[2] + SET_DOWN_GAP - offset[2]])
    touching = {frozenset((info.entity, drawer.entity))}
    run.guard(Guard(held=block))
    run.move(up)
    run.move(above)
    run.guard(Guard(held=block, allowed=touching, stop_on={drawer.entity}))
    run.move(place, speed=run.g.max_speed / 3)
    run.guard(Guard(allowed=touching | {frozenset((lay.gripper, info.entity))}))
    run.fingers(close=False, duration=FINGER_TIME)
    t_open = float(d.time)
    run.wait(SETTLE_TIME, until=lambda: d.time - t_open > 0.2 and lay.block_speed(d, block) < 0.005)
    run.move(np.array([place[0], place[1], up[2]]), speed=run.g.max_speed / 2)
    run.wait(0.1)
    if Fact("in_drawer", (block, name)) not in observe(lay, d).facts:
        raise StepFailed(ObjectDropped(block, float(d.time), vec3(lay.block_pos(d, block))))


# ------------------------------------------------------------------------------------------- sensors


@SKILLS.sensor("open")
def sense_open(p: Percept) -> list[Fact]:
    """open(drawer): slid out at least most of its travel."""
    return [Fact("open", (s.name,)) for s in drawers(p.layout) if s.slide(p.data) >= OPEN_FRACTION * s.geometry.travel]


@SKILLS.sensor("closed")
def sense_closed(p: Percept) -> list[Fact]:
    """closed(drawer): slid in to within a centimetre."""
    return [Fact("closed", (s.name,)) for s in drawers(p.layout) if s.slide(p.data) <= CLOSED_WITHIN]


@SKILLS.sensor("in_drawer")
def sense_in_drawer(p: Percept) -> list[Fact]:
    """in_drawer(block, drawer): inside the tray's inner volume, resting on its floor."""
    lay, d = p.layout, p.data
    facts = []
    for s in drawers(lay):
        inner = s.geometry.inner(s.slide(d))
        for name in lay.blocks:
            if name not in p.held and s.floor_geom in p.supports[name] and _inside(lay.block_pos(d, name), inner):
                facts.append(Fact("in_drawer", (name, s.name)))
    return facts
