"""MJCF model of a scene: table, free blocks, open-top bins, static obstacles, the bodies of the kinds the
scene's domain brings (`logos_talos.bodies`) and a gantry gripper.

Built programmatically with ``dm_control.mjcf`` from a ``SceneSpec``. Nothing is welded or attached:
a grasp holds only by the friction of the finger pads. Element names follow fixed patterns (see
``names``) so the rest of the package addresses everything by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
from dm_control import mjcf

from logos_shared.world import BinSpec, CameraSpec, SceneSpec
from logos_talos.skills import skills_for

#: Gripper geometry, metres, relative to the tool point (midway between the pads, at their centre).
PAD_HALF = (0.015, 0.004, 0.015)
FINGER_BAR_HALF = (0.01, 0.004, 0.025)
FINGER_BAR_Z = 0.04
PALM_HALF = (0.03, 0.06, 0.01)
PALM_Z = 0.075

#: Servo gains (measured to hold friction grasps, see the field notes).
CARRIAGE_KP, CARRIAGE_KV, CARRIAGE_DAMPING = 800.0, 60.0, 5.0
FINGER_KP, FINGER_KV, FINGER_DAMPING = 400.0, 4.0, 1.0
CARRIAGE_MASS, FINGER_MASS = 0.8, 0.1
#: Finger commands may go past closed so the force limit, not the gain, sets the squeeze.
FINGER_OVERCLOSE = 0.02


@dataclass(frozen=True)
class GripperNames:
    """Names of the gripper's MJCF elements."""

    body: str
    left_finger: str
    right_finger: str
    left_pad: str
    right_pad: str
    tool_site: str
    joints: tuple[str, str, str]
    actuators: tuple[str, str, str]
    left_joint: str
    right_joint: str
    left_actuator: str
    right_actuator: str
    left_squeeze: str
    right_squeeze: str

    @classmethod
    def of(cls, name: str) -> GripperNames:
        return cls(
            body=name,
            left_finger=f"{name}_left_finger",
            right_finger=f"{name}_right_finger",
            left_pad=f"{name}_left_pad",
            right_pad=f"{name}_right_pad",
            tool_site=f"{name}_tool",
            joints=(f"{name}_x", f"{name}_y", f"{name}_z"),
            actuators=(f"{name}_ax", f"{name}_ay", f"{name}_az"),
            left_joint=f"{name}_left",
            right_joint=f"{name}_right",
            left_actuator=f"{name}_left_act",
            right_actuator=f"{name}_right_act",
            left_squeeze=f"{name}_left_squeeze",
            right_squeeze=f"{name}_right_squeeze",
        )


def block_geom(name: str) -> str:
    return f"{name}_geom"


def table_geom(name: str) -> str:
    return f"{name}_top"


def bin_floor_geom(name: str) -> str:
    return f"{name}_floor"


FLOOR_GEOM = "floor"


def _half(size) -> list[float]:
    return [s / 2 for s in size]


def _camera_xyaxes(cam: CameraSpec) -> list[float]:
    fwd = [b - a for a, b in zip(cam.position, cam.look_at)]
    n = math.sqrt(sum(c * c for c in fwd))
    fwd = [c / n for c in fwd]
    up = (0.0, 0.0, 1.0)
    right = [fwd[1] * up[2] - fwd[2] * up[1], fwd[2] * up[0] - fwd[0] * up[2], fwd[0] * up[1] - fwd[1] * up[0]]
    n = math.sqrt(sum(c * c for c in right)) or 1.0
    right = [c / n for c in right]
    upc = [
        right[1] * fwd[2] - right[2] * fwd[1],
        right[2] * fwd[0] - right[0] * fwd[2],
        right[0] * fwd[1] - right[1] * fwd[0],
    ]
    return right + upc


def _add_bin(world, spec: BinSpec) -> None:
    sx, sy, sz = spec.size
    w = spec.wall
    body = world.add("body", name=spec.name, pos=list(spec.pose.position), quat=list(spec.pose.quaternion))
    common = dict(type="box", rgba=list(spec.rgba), condim=3)
    body.add("geom", name=bin_floor_geom(spec.name), size=[sx / 2, sy / 2, w / 2], pos=[0, 0, w / 2], **common)
    wall_h = (sz - w) / 2
    zc = w + wall_h
    body.add("geom", name=f"{spec.name}_wall_px", size=[w / 2, sy / 2, wall_h], pos=[sx / 2 - w / 2, 0, zc], **common)
    body.add("geom", name=f"{spec.name}_wall_nx", size=[w / 2, sy / 2, wall_h], pos=[-sx / 2 + w / 2, 0, zc], **common)
    inner_x = sx / 2 - w
    body.add("geom", name=f"{spec.name}_wall_py", size=[inner_x, w / 2, wall_h], pos=[0, sy / 2 - w / 2, zc], **common)
    body.add("geom", name=f"{spec.name}_wall_ny", size=[inner_x, w / 2, wall_h], pos=[0, -sy / 2 + w / 2, zc], **common)


def _add_gripper(root, scene: SceneSpec) -> None:
    g = scene.gripper
    n = GripperNames.of(g.name)
    friction = list(g.finger_friction)
    carriage = root.worldbody.add("body", name=n.body, pos=list(g.home), gravcomp=1)
    for axis, joint, lo, hi, home in zip(((1, 0, 0), (0, 1, 0), (0, 0, 1)), n.joints, g.reach_min, g.reach_max, g.home):
        carriage.add(
            "joint", name=joint, type="slide", axis=list(axis), range=[lo - home, hi - home],
            limited=True, damping=CARRIAGE_DAMPING,
        )
    carriage.add("geom", name=f"{g.name}_palm", type="box", size=list(PALM_HALF), pos=[0, 0, PALM_Z],
                 mass=CARRIAGE_MASS, rgba=[0.2, 0.2, 0.22, 1])
    carriage.add("site", name=n.tool_site, size=[0.004], rgba=[1, 1, 0, 0.6])
    for side, finger, pad, joint, sign in (
        ("left", n.left_finger, n.left_pad, n.left_joint, 1.0),
        ("right", n.right_finger, n.right_pad, n.right_joint, -1.0),
    ):
        body = carriage.add("body", name=finger, gravcomp=1)
        body.add("joint", name=joint, type="slide", axis=[0, sign, 0], range=[0, g.finger_open + 0.005],
                 limited=True, damping=FINGER_DAMPING)
        body.add("geom", name=f"{finger}_bar", type="box", size=list(FINGER_BAR_HALF),
                 pos=[0, sign * (PAD_HALF[1] * 2 + FINGER_BAR_HALF[1]), FINGER_BAR_Z],
                 mass=FINGER_MASS * 0.5, rgba=[0.3, 0.3, 0.32, 1])
        body.add("geom", name=pad, type="box", size=list(PAD_HALF), pos=[0, sign * PAD_HALF[1], 0],
                 mass=FINGER_MASS * 0.5, friction=friction, condim=4, priority=1, rgba=[0.9, 0.6, 0.1, 1])
    root.contact.add("exclude", body1=n.left_finger, body2=n.right_finger)
    # The fingers are coupled like a parallel gripper's linkage: symmetric about the tool point, so a
    # held block has lateral stiffness even while both finger drives are at their force limit.
    root.equality.add("joint", name=f"{g.name}_finger_coupling", joint1=n.left_joint, joint2=n.right_joint,
                      polycoef=[0, 1, 0, 0, 0])
    for joint, actuator in zip(n.joints, n.actuators):
        lo, hi = carriage.find("joint", joint).range
        root.actuator.add("position", name=actuator, joint=joint, kp=CARRIAGE_KP, kv=CARRIAGE_KV,
                          ctrlrange=[lo, hi], ctrllimited=True)
    for joint, actuator in ((n.left_joint, n.left_actuator), (n.right_joint, n.right_actuator)):
        root.actuator.add("position", name=actuator, joint=joint, kp=FINGER_KP, kv=FINGER_KV,
                          ctrlrange=[-FINGER_OVERCLOSE, g.finger_open + 0.005], ctrllimited=True,
                          forcerange=[-g.grip_force, g.grip_force], forcelimited=True)
    # A firm grasp adds a closing force on top of the servo's, up to the fingers' force rating.
    for joint, squeeze in ((n.left_joint, n.left_squeeze), (n.right_joint, n.right_squeeze)):
        root.actuator.add("motor", name=squeeze, joint=joint, gear=[-1],
                          ctrlrange=[0, max(g.firm_grip_force - g.grip_force, 1e-6)], ctrllimited=True)


def build_mjcf(scene: SceneSpec) -> mjcf.RootElement:
    """The scene as an MJCF element tree (its bodies built by the kinds of its domain's skill set)."""
    root = mjcf.RootElement(model="logos_world")
    p = scene.physics
    root.option.timestep = p.timestep
    root.option.integrator = "implicitfast"
    root.option.cone = "elliptic"
    root.option.impratio = p.impratio
    root.option.gravity = list(p.gravity)
    getattr(root.visual, "global").offwidth = 640
    getattr(root.visual, "global").offheight = 480
    world = root.worldbody
    world.add("light", name="sun", pos=[0, 0, 2.5], dir=[0, 0, -1], directional=True)
    world.add("geom", name=FLOOR_GEOM, type="plane", size=[3, 3, 0.1], rgba=[0.85, 0.85, 0.85, 1])

    t = scene.table
    table = world.add("body", name=t.name, pos=list(t.pose.position), quat=list(t.pose.quaternion))
    table.add("geom", name=table_geom(t.name), type="box", size=_half(t.size), rgba=list(t.rgba),
              friction=list(t.friction), condim=3)

    for b in scene.blocks:
        body = world.add("body", name=b.name, pos=list(b.pose.position), quat=list(b.pose.quaternion))
        body.add("freejoint", name=f"{b.name}_joint")
        body.add("geom", name=block_geom(b.name), type="box", size=_half(b.size), mass=b.mass,
                 rgba=list(b.rgba), friction=list(b.friction), condim=4, priority=2)
    for b in scene.bins:
        _add_bin(world, b)
    for o in scene.obstacles:
        body = world.add("body", name=o.name, pos=list(o.pose.position), quat=list(o.pose.quaternion))
        body.add("geom", name=f"{o.name}_geom", type="box", size=_half(o.size), rgba=list(o.rgba), condim=3)
    kinds = skills_for(scene.domain).bodies if scene.bodies else {}
    for spec in scene.bodies:
        kinds[spec.kind].build(world, spec)
    if scene.camera is not None:
        c = scene.camera
        world.add("camera", name=c.name, pos=list(c.position), xyaxes=_camera_xyaxes(c), fovy=c.fovy)
    _add_gripper(root, scene)
    return root


def build_model(scene: SceneSpec) -> mujoco.MjModel:
    """The compiled MuJoCo model of a scene."""
    return mujoco.MjModel.from_xml_string(build_mjcf(scene).to_xml_string())
