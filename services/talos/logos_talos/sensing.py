"""Named access to a compiled scene and the facts derived from its geometry.

``Layout`` resolves every name of a scene to MuJoCo ids once per model; ``observe`` turns an
``mjData`` into an ``ObservedState`` whose facts come from positions and contacts only: each predicate's
sensor, registered with the scene domain's skills (`logos_talos.skills`), reads a `Percept`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from logos_shared.facts import Fact
from logos_shared.world import (
    HOME,
    BinSpec,
    BlockSpec,
    BodyPose,
    ObservedState,
    SceneSpec,
)
from logos_talos.model import FLOOR_GEOM, GripperNames, bin_floor_geom, block_geom, table_geom
from logos_talos.skills import SkillSet, skills_for

#: arm_at tolerance: distance of the tool point from a place's approach pose, metres.
ARM_AT_TOLERANCE = 0.02
#: a support contact's normal must be within ~45 degrees of vertical.
SUPPORT_NORMAL_Z = 0.7
#: on(block, table) needs the block's lowest point this close to the table top.
RESTING_TOLERANCE = 0.006


@dataclass(frozen=True)
class BlockInfo:
    spec: BlockSpec
    body: int
    geom: int
    entity: int
    qpos: int  # address of the free joint's position (x, y, z, qw, qx, qy, qz)
    qvel: int
    half: np.ndarray


@dataclass(frozen=True)
class BinInfo:
    spec: BinSpec
    body: int
    floor_geom: int
    entity: int
    centre: np.ndarray  # world position of the floor centre (underside)
    rot: np.ndarray  # world orientation (3x3)
    approach: np.ndarray  # tool position when placing into it


class Layout:
    """Ids of every named element of a compiled scene, resolved by name once."""

    def __init__(self, model: mujoco.MjModel, scene: SceneSpec, skills: SkillSet | None = None):
        self.model = model
        self.scene = scene
        self.skills = skills if skills is not None else skills_for(scene.domain)
        self.dt = float(model.opt.timestep)
        self.names = n = GripperNames.of(scene.gripper.name)
        g = scene.gripper
        self.home = np.array(g.home, dtype=float)
        self.limits = tuple((float(lo), float(hi)) for lo, hi in zip(g.reach_min, g.reach_max))
        self.reach_min = np.array(g.reach_min, dtype=float)
        self.reach_max = np.array(g.reach_max, dtype=float)
        self.table_top = scene.table.top_z

        self.arm_qpos = np.array([model.joint(j).qposadr[0] for j in n.joints])
        self.arm_qvel = np.array([model.joint(j).dofadr[0] for j in n.joints])
        self.arm_ctrl = np.array([model.actuator(a).id for a in n.actuators])
        self.finger_qpos = np.array([model.joint(j).qposadr[0] for j in (n.left_joint, n.right_joint)])
        self.finger_qvel = np.array([model.joint(j).dofadr[0] for j in (n.left_joint, n.right_joint)])
        self.finger_ctrl = np.array([model.actuator(a).id for a in (n.left_actuator, n.right_actuator)])
        self.squeeze_ctrl = np.array([model.actuator(a).id for a in (n.left_squeeze, n.right_squeeze)])
        #: the vertical (lift) actuator, and the force the payload rating allows it, newtons.
        self.lift_ctrl = int(self.arm_ctrl[2])
        self.lift_limit = g.payload * abs(scene.physics.gravity[2])
        #: whether the monitors watch slip in the fingers and the lift's load (off only to measure their cost).
        self.sense_physics = True
        self.pads = (model.geom(n.left_pad).id, model.geom(n.right_pad).id)

        # Entities: the root bodies (children of the world body), plus the floor for the world body.
        self.entity_names: list[str] = []
        body_entity = np.zeros(model.nbody, dtype=np.int64)
        root_index: dict[int, int] = {}
        for b in range(model.nbody):
            root = int(model.body_rootid[b])
            if root not in root_index:
                root_index[root] = len(self.entity_names)
                self.entity_names.append(FLOOR_GEOM if root == 0 else model.body(root).name)
            body_entity[b] = root_index[root]
        self.geom_entity = body_entity[model.geom_bodyid]
        self.entity = {name: i for i, name in enumerate(self.entity_names)}
        self.gripper = self.entity[g.name]
        self.table_geom = model.geom(table_geom(scene.table.name)).id

        self.blocks: dict[str, BlockInfo] = {}
        for spec in scene.blocks:
            jnt = model.joint(f"{spec.name}_joint")
            self.blocks[spec.name] = BlockInfo(
                spec=spec, body=model.body(spec.name).id, geom=model.geom(block_geom(spec.name)).id,
                entity=self.entity[spec.name], qpos=int(jnt.qposadr[0]), qvel=int(jnt.dofadr[0]),
                half=np.array(spec.size, dtype=float) / 2,
            )
        self.bins: dict[str, BinInfo] = {}
        for spec in scene.bins:
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, np.array(spec.pose.quaternion, dtype=float))
            centre = np.array(spec.pose.position, dtype=float)
            approach = centre + rot.reshape(3, 3) @ np.array([0.0, 0.0, spec.size[2]])
            approach[2] += g.place_clearance
            self.bins[spec.name] = BinInfo(
                spec=spec, body=model.body(spec.name).id, floor_geom=model.geom(bin_floor_geom(spec.name)).id,
                entity=self.entity[spec.name], centre=centre, rot=rot.reshape(3, 3), approach=approach,
            )
        self.obstacles = {o.name: self.entity[o.name] for o in scene.obstacles}
        #: the domain bodies by name, and the qpos address of each joint their kinds report.
        self.bodies = {b.name: b for b in scene.bodies}
        kinds = self.skills.bodies
        self.body_joints = {j: int(model.joint(j).qposadr[0]) for b in scene.bodies for j in kinds[b.kind].joints(b)}
        self.types = scene.entity_types()

    # ------------------------------------------------------------------ direct state reads (exact)

    def tool(self, data: mujoco.MjData) -> np.ndarray:
        return self.home + data.qpos[self.arm_qpos]

    def tool_speed(self, data: mujoco.MjData) -> float:
        return float(np.linalg.norm(data.qvel[self.arm_qvel]))

    def block_pos(self, data: mujoco.MjData, name: str) -> np.ndarray:
        a = self.blocks[name].qpos
        return data.qpos[a : a + 3].copy()

    def block_speed(self, data: mujoco.MjData, name: str) -> float:
        a = self.blocks[name].qvel
        return float(np.linalg.norm(data.qvel[a : a + 3]))

    def block_bottom(self, data: mujoco.MjData, name: str) -> float:
        """Lowest z of the block's box (exact for any orientation)."""
        info = self.blocks[name]
        a = info.qpos
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, data.qpos[a + 3 : a + 7])
        return float(data.qpos[a + 2] - np.abs(mat.reshape(3, 3)[2]) @ info.half)

    def opening(self, data: mujoco.MjData) -> float:
        return float(data.qpos[self.finger_qpos].sum())

    def in_reach(self, point: np.ndarray) -> bool:
        return self.beyond_reach(point) is None

    def beyond_reach(self, point: np.ndarray) -> tuple[int, str, float] | None:
        """The first gantry axis whose range ``point`` leaves: (axis, "min" or "max", the bound); None in reach."""
        for axis in range(3):
            if point[axis] < self.reach_min[axis] - 1e-9:
                return axis, "min", float(self.reach_min[axis])
            if point[axis] > self.reach_max[axis] + 1e-9:
                return axis, "max", float(self.reach_max[axis])
        return None

    def place_position(self, name: str, data: mujoco.MjData) -> np.ndarray | None:
        """The tool position that arm_at(gripper, name) refers to, or None for a non-place."""
        if name == HOME:
            return self.home
        if name in self.bins:
            return self.bins[name].approach
        if name in self.blocks:
            return self.block_pos(data, name)
        return None

    def inside_bin(self, pos: np.ndarray, bin_name: str, *, check_height: bool = True) -> bool:
        """Point inside the bin's inner footprint and (with ``check_height``) below its rim."""
        info = self.bins[bin_name]
        local = info.rot.T @ (pos - info.centre)
        hx, hy = info.spec.inner_half_extents
        inside = abs(local[0]) < hx and abs(local[1]) < hy
        return bool(inside and (not check_height or 0.0 < local[2] < info.spec.size[2]))


class Contacts:
    """The active contacts of an mjData, at entity and geom level."""

    __slots__ = ("geoms", "entities", "frames", "positions")

    def __init__(self, layout: Layout, data: mujoco.MjData):
        n = data.ncon
        if n:
            c = data.contact
            self.geoms = c.geom.copy()
            self.frames = c.frame[:, :3].copy()  # contact normal, pointing from geom1 to geom2
            self.positions = c.pos.copy()
        else:
            self.geoms = np.zeros((0, 2), dtype=np.int64)
            self.frames = np.zeros((0, 3))
            self.positions = np.zeros((0, 3))
        self.entities = layout.geom_entity[self.geoms]

    def touching(self, geom_a: int, geom_b: int) -> bool:
        g = self.geoms
        return bool(np.any(((g[:, 0] == geom_a) & (g[:, 1] == geom_b)) | ((g[:, 0] == geom_b) & (g[:, 1] == geom_a))))

    def supports(self, geom: int) -> set[int]:
        """Geoms that hold ``geom`` up: contacts whose normal is near vertical, the other geom below."""
        out: set[int] = set()
        for (g1, g2), normal in zip(self.geoms, self.frames):
            if abs(normal[2]) < SUPPORT_NORMAL_Z:
                continue
            # The normal points from geom1 to geom2; geom rests on the other when it points up towards it.
            if g2 == geom and normal[2] > 0:
                out.add(int(g1))
            elif g1 == geom and normal[2] < 0:
                out.add(int(g2))
        return out

    def entity_pairs(self, layout: Layout) -> tuple[tuple[str, str], ...]:
        pairs = set()
        for a, b in self.entities:
            if a != b:
                na, nb = layout.entity_names[a], layout.entity_names[b]
                pairs.add((na, nb) if na < nb else (nb, na))
        return tuple(sorted(pairs))


def held_blocks(layout: Layout, contacts: Contacts) -> list[str]:
    """Blocks touched by both finger pads and not resting on anything."""
    left, right = layout.pads
    out = []
    for name, info in layout.blocks.items():
        if contacts.touching(left, info.geom) and contacts.touching(right, info.geom):
            if not contacts.supports(info.geom) - set(layout.pads):
                out.append(name)
    return out


class Percept:
    """What the sensors of a skill set read: one instant of the physics, with what several of them need
    (the contacts, the blocks held, what supports each block) computed once."""

    def __init__(self, layout: Layout, data: mujoco.MjData, contacts: Contacts) -> None:
        self.layout = layout
        self.data = data
        self.contacts = contacts
        self.gripper = layout.scene.gripper.name

    @functools.cached_property
    def held(self) -> list[str]:
        return held_blocks(self.layout, self.contacts)

    @functools.cached_property
    def supports(self) -> dict[str, set[int]]:
        """Block name -> the geoms it rests on."""
        return {name: self.contacts.supports(info.geom) for name, info in self.layout.blocks.items()}


def derive_facts(layout: Layout, data: mujoco.MjData, contacts: Contacts) -> tuple[Fact, ...]:
    """The facts every sensor of the scene's skill set derives, sorted."""
    percept = Percept(layout, data, contacts)
    facts: set[Fact] = set()
    for sensor in layout.skills.sensors.values():
        facts.update(sensor.derive(percept))
    return tuple(sorted(facts))


def body_poses(layout: Layout, data: mujoco.MjData) -> dict[str, BodyPose]:
    """The pose of the gripper and of every block, bin and obstacle, as ``data`` last computed them."""
    poses: dict[str, BodyPose] = {}
    for name in (layout.scene.gripper.name, *layout.blocks, *layout.bins, *layout.obstacles, *layout.bodies):
        body = layout.model.body(name).id
        poses[name] = BodyPose(
            position=tuple(float(v) for v in data.xpos[body]),
            quaternion=tuple(float(v) for v in data.xquat[body]),
        )
    return poses


def observe(layout: Layout, data: mujoco.MjData) -> ObservedState:
    """The observed state of ``data``; recomputes derived quantities (``mj_forward``), not the state."""
    mujoco.mj_forward(layout.model, data)
    contacts = Contacts(layout, data)
    return ObservedState(
        time=float(data.time),
        facts=derive_facts(layout, data, contacts),
        poses=body_poses(layout, data),
        gripper_opening=layout.opening(data),
        contacts=contacts.entity_pairs(layout),
        tool_position=tuple(float(v) for v in layout.tool(data)),
        joints={name: float(data.qpos[a]) for name, a in layout.body_joints.items()},
    )
