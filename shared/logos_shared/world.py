"""Messages of the physical world: scene descriptions, plan steps, observations and step outcomes.

Everything here is a frozen msgspec Struct and crosses the bus as is. Geometry is in metres, world
frame, z up; quaternions are ``(w, x, y, z)``; box sizes are *full* extents. Typed failures form a
tagged union (``Failure``, tag field ``kind``) so a caller can branch on what went wrong.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Literal, Union

import msgspec

from logos_shared.facts import Fact

MAX_EXTENT = 100.0
"""Metres: no coordinate, size or distance of a scene is larger (a scene is a workcell)."""
MAX_MAGNITUDE = 1e4
"""Largest mass, force, speed or ratio a scene may give."""

Positive = Annotated[float, msgspec.Meta(gt=0, le=MAX_MAGNITUDE)]
NonNegative = Annotated[float, msgspec.Meta(ge=0, le=MAX_MAGNITUDE)]
Unit = Annotated[float, msgspec.Meta(ge=0, le=1)]
Name = Annotated[str, msgspec.Meta(min_length=1, max_length=100, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")]
Coordinate = Annotated[float, msgspec.Meta(ge=-MAX_EXTENT, le=MAX_EXTENT)]
Vec3 = tuple[Coordinate, Coordinate, Coordinate]
QuatPart = Annotated[float, msgspec.Meta(ge=-1, le=1)]
Quat = tuple[QuatPart, QuatPart, QuatPart, QuatPart]
Length = Annotated[float, msgspec.Meta(gt=0, le=MAX_EXTENT)]
Size3 = tuple[Length, Length, Length]
Rgba = tuple[Unit, Unit, Unit, Unit]
MAX_FRICTION = 5.0
"""Largest sliding friction coefficient a body may have (real materials stay well below it)."""
SlidingFriction = Annotated[float, msgspec.Meta(gt=0, le=MAX_FRICTION)]
Friction = tuple[SlidingFriction, NonNegative, NonNegative]
"""Sliding (in (0, 5]), torsional and rolling coefficients."""

#: The pose name used in ``arm_at(gripper, elsewhere)`` when the tool point is at no known place.
ELSEWHERE = "elsewhere"
#: The name of the gripper's home pose.
HOME = "home"

IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)


# --------------------------------------------------------------------------------------------- scene


class SceneStruct(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Base of every part of a scene description."""


class Pose(SceneStruct):
    """A position and an orientation (unit quaternion, w first)."""

    position: Vec3
    quaternion: Quat = IDENTITY


class TableSpec(SceneStruct):
    """The static table; ``pose`` is the centre of its box, so its top is at z + size[2] / 2."""

    name: Name = "table"
    size: Size3 = (0.8, 0.8, 0.05)
    pose: Pose = Pose((0.0, 0.0, 0.375))
    rgba: Rgba = (0.55, 0.42, 0.3, 1.0)
    friction: Friction = (1.0, 0.005, 0.0001)

    @property
    def top_z(self) -> float:
        return self.pose.position[2] + self.size[2] / 2


class BlockSpec(SceneStruct):
    """A free rigid box that can be pushed, grasped and dropped."""

    name: Name
    pose: Pose
    size: Size3 = (0.04, 0.04, 0.04)
    rgba: Rgba = (0.8, 0.1, 0.1, 1.0)
    mass: Positive = 0.05
    #: sliding, torsional, rolling; the block's values govern all of its contacts.
    friction: Friction = (1.5, 0.01, 0.0001)


class BinSpec(SceneStruct):
    """An open-top container of five boxes; ``pose`` is the centre of its floor's underside."""

    name: Name
    pose: Pose
    size: Size3 = (0.16, 0.16, 0.07)
    wall: Positive = 0.01
    rgba: Rgba = (0.25, 0.3, 0.75, 1.0)

    @property
    def rim_z(self) -> float:
        return self.pose.position[2] + self.size[2]

    @property
    def floor_top_z(self) -> float:
        return self.pose.position[2] + self.wall

    @property
    def inner_half_extents(self) -> tuple[float, float]:
        return (self.size[0] / 2 - self.wall, self.size[1] / 2 - self.wall)


class ObstacleSpec(SceneStruct):
    """A static box; ``pose`` is its centre."""

    name: Name
    pose: Pose
    size: Size3
    rgba: Rgba = (0.45, 0.45, 0.45, 1.0)


Setting = Annotated[float, msgspec.Meta(ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]


class BodySpec(SceneStruct):
    """A body of a kind a domain brings (a cabinet with a drawer): ``kind`` is its Concept, which the
    domain's talos skills register as a body kind; ``pose`` is the centre of its bounding box, ``size``
    the box's full extents, ``settings`` the kind's own numbers by name (checked by the kind)."""

    kind: Name
    name: Name
    pose: Pose
    size: Size3
    rgba: Rgba = (0.6, 0.6, 0.6, 1.0)
    settings: Annotated[dict[Name, Setting], msgspec.Meta(max_length=32)] = {}


class GripperSpec(SceneStruct):
    """A Cartesian gantry (slide joints x, y, z) carrying a two-finger parallel gripper.

    Positions are of the *tool point*, midway between the finger pads at their centre height.
    ``reach_min``/``reach_max`` are the joint ranges, in world coordinates.
    """

    name: Name = "gripper"
    home: Vec3 = (0.0, -0.25, 0.7)
    reach_min: Vec3 = (-0.35, -0.35, 0.415)
    reach_max: Vec3 = (0.35, 0.35, 0.9)
    #: force of each finger in a normal grasp, newtons.
    grip_force: Positive = 5.0
    #: force of each finger in a firm grasp (the fingers' force rating), newtons.
    firm_grip_force: Positive = 15.0
    #: payload rating: the largest mass the gantry's lift may carry, kilograms.
    payload: Positive = 1.0
    #: of the finger pads; against a block the block's own friction applies (blocks take priority).
    finger_friction: Friction = (1.5, 0.01, 0.0001)
    #: opening of each finger from the centre line when open, metres.
    finger_open: Positive = 0.04
    max_speed: Positive = 0.3
    #: tool speed of a normal carry to a bin (MoveToPlace, MoveToPlaceViaWaypoint), m/s.
    carry_speed: Positive = 0.3
    #: tool speed of a slow carry (MoveToPlaceSlowly), m/s.
    slow_carry_speed: Positive = 0.1
    #: tool height above the table top when moving over blocks and when lifting one.
    carry_height: Positive = 0.12
    #: tool height above the table top of the high waypoint of MoveToPlaceViaWaypoint.
    waypoint_height: Positive = 0.35
    #: tool height above a bin's rim when placing into it.
    place_clearance: Positive = 0.05


class CameraSpec(SceneStruct):
    """An optional fixed camera looking at a point."""

    name: Name = "camera"
    position: Vec3 = (0.0, -1.1, 1.2)
    look_at: Vec3 = (0.0, 0.0, 0.4)
    fovy: Positive = 45.0
    width: Annotated[int, msgspec.Meta(gt=0, le=4096)] = 320
    height: Annotated[int, msgspec.Meta(gt=0, le=4096)] = 240


class PhysicsSpec(SceneStruct):
    """Simulator options; the defaults are the ones friction grasps were tuned with."""

    timestep: Annotated[float, msgspec.Meta(gt=0, le=0.05)] = 0.002
    #: physics steps between two controller updates.
    control_every: Annotated[int, msgspec.Meta(ge=1, le=1000)] = 10
    impratio: Positive = 10.0
    gravity: Vec3 = (0.0, 0.0, -9.81)


class SceneSpec(SceneStruct):
    """Everything needed to build the simulated world."""

    #: the domain whose skills and sensors run this world (``logos_talos.skills.<domain>``).
    domain: Name = "pick_and_place"
    table: TableSpec = TableSpec()
    blocks: Annotated[tuple[BlockSpec, ...], msgspec.Meta(max_length=64)] = ()
    bins: Annotated[tuple[BinSpec, ...], msgspec.Meta(max_length=16)] = ()
    obstacles: Annotated[tuple[ObstacleSpec, ...], msgspec.Meta(max_length=64)] = ()
    #: bodies of the kinds the scene's domain brings (see `BodySpec`).
    bodies: Annotated[tuple[BodySpec, ...], msgspec.Meta(max_length=32)] = ()
    gripper: GripperSpec = GripperSpec()
    physics: PhysicsSpec = PhysicsSpec()
    camera: CameraSpec | None = None

    def __post_init__(self) -> None:
        names = [self.table.name, self.gripper.name, HOME, ELSEWHERE]
        names += [b.name for b in self.blocks] + [b.name for b in self.bins]
        names += [o.name for o in self.obstacles] + [b.name for b in self.bodies]
        if self.camera is not None:
            names.append(self.camera.name)
        seen: set[str] = set()
        for name in names:
            if name in seen:
                raise ValueError(f"entity name {name!r} is used twice (or is reserved)")
            seen.add(name)
        lo, hi = self.gripper.reach_min, self.gripper.reach_max
        if any(a >= b for a, b in zip(lo, hi)):
            raise ValueError("gripper reach_min must be below reach_max on every axis")
        if any(not (a <= h <= b) for a, h, b in zip(lo, self.gripper.home, hi)):
            raise ValueError("gripper home must be within reach")
        if self.gripper.firm_grip_force < self.gripper.grip_force:
            raise ValueError("gripper firm_grip_force must be at least its grip_force")
        if self.gripper.slow_carry_speed > self.gripper.carry_speed:
            raise ValueError("gripper slow_carry_speed must be at most its carry_speed")
        for b in self.bins:
            if 2 * b.wall >= min(b.size[0], b.size[1]) or b.wall >= b.size[2]:
                raise ValueError(f"bin {b.name!r}: walls too thick for its size")

    def entity_types(self) -> dict[str, str]:
        """Entity name -> type name of the fixed vocabulary."""
        types = {self.gripper.name: "Gripper", self.table.name: "Surface", HOME: "Pose"}
        types.update({b.name: "Block" for b in self.blocks})
        types.update({b.name: "Bin" for b in self.bins})
        types.update({o.name: "Obstacle" for o in self.obstacles})
        types.update({b.name: b.kind for b in self.bodies})
        if self.camera is not None:
            types[self.camera.name] = "Camera"
        return types


# --------------------------------------------------------------------------------------------- steps


class Step(msgspec.Struct, frozen=True):
    """A grounded process step: schema name and its arguments in the schema's parameter order."""

    schema: str
    args: tuple[str, ...]
    step_id: str = ""

    def __str__(self) -> str:
        return f"{self.schema}({', '.join(self.args)})"


class BodyPose(msgspec.Struct, frozen=True):
    position: Vec3
    quaternion: Quat


class ObservedState(msgspec.Struct, frozen=True):
    """What the world looks like at one instant, with the facts derived from geometry."""

    time: float
    facts: tuple[Fact, ...]
    poses: dict[str, BodyPose]
    #: distance between the finger pads' inner faces, metres.
    gripper_opening: float
    #: touching pairs of entity names (sorted, each pair once); gripper parts count as the gripper.
    contacts: tuple[tuple[str, str], ...]
    tool_position: Vec3
    #: joint name -> position (metres or radians) of the joints of the scene's domain bodies (a drawer's slide).
    joints: dict[str, float] = {}

    def holds(self, fact: Fact | str) -> bool:
        if isinstance(fact, str):
            fact = Fact.parse(fact)
        return fact in self.facts


# ------------------------------------------------------------------------------------------ failures


def spoken_number(value: object) -> str:
    """A value as a person reads it: floats rounded to millimetres (3 decimals, no trailing zeros)."""
    if isinstance(value, float):
        return f"{value:.3f}".rstrip("0").rstrip(".") if abs(value) >= 0.0005 else "0"
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(spoken_number(v) for v in value) + ")"
    return str(value)


def _at(position: Sequence[float]) -> str:
    return "at " + spoken_number(tuple(position)) + " m"


class Failure(msgspec.Struct, frozen=True, tag_field="kind"):
    """Base of the typed step failures; `describe` says each in English, numbers rounded."""

    def describe(self) -> str:
        """The failure as one English sentence fragment (e.g. "collided with pillar at … after 1.2 s")."""
        words = type(self).__name__
        fields = ", ".join(f"{f.replace('_', ' ')} {spoken_number(getattr(self, f))}" for f in self.__struct_fields__)
        return f"{words}: {fields}" if fields else words

    def explain(self) -> str:
        """What happened, with its numbers, as a clause for people (by default `describe`)."""
        return self.describe()


class Collision(Failure, tag="collision"):
    with_body: str
    at_time: float
    position: Vec3

    def describe(self) -> str:
        return f"collided with {self.with_body} {_at(self.position)}, {spoken_number(self.at_time)} s into the run"


class GraspFailed(Failure, tag="grasp_failed"):
    reason: str

    def describe(self) -> str:
        return f"the grasp failed: {self.reason}"


class ObjectDropped(Failure, tag="object_dropped"):
    body: str
    at_time: float
    position: Vec3

    def describe(self) -> str:
        return f"dropped {self.body} {_at(self.position)}, {spoken_number(self.at_time)} s into the run"


class Unreachable(Failure, tag="unreachable"):
    target: str
    position: Vec3
    #: (min, max) per axis x, y, z.
    limits: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    #: the gantry joint whose range the position leaves (e.g. ``gripper_z``), the bound it passes
    #: (``min``/``max``) and that bound, metres, world frame.
    joint: str = ""
    bound: Literal["min", "max", ""] = ""
    limit: float = 0.0

    @property
    def excess(self) -> float:
        """How far the position lies outside the limits, metres (on the axis furthest out)."""
        return max(max(lo - p, p - hi, 0.0) for p, (lo, hi) in zip(self.position, self.limits))

    def describe(self) -> str:
        reach = ", ".join(f"{axis} {spoken_number(lo)} to {spoken_number(hi)}"
                          for axis, (lo, hi) in zip("xyz", self.limits))
        return f"{self.target} {_at(self.position)} is out of the gripper's reach ({reach} m)"

    def explain(self) -> str:
        if not self.joint:
            return super().explain()
        return (f"{self.target} is {self.excess * 1000:.0f} mm past the {self.bound} of joint {self.joint} "
                f"({self.limit:.3f} m)")


class Slipped(Failure, tag="slipped"):
    """The held body moved relative to the fingers by more than ``tolerance`` while both pads held it."""

    body: str
    #: how far it had moved from where it sat in the fingers, metres.
    distance: float
    tolerance: float
    #: simulated time it passed the tolerance, and seconds into the step.
    at_time: float
    into_step_s: float
    #: tool speed at that moment, m/s.
    tool_speed: float

    def explain(self) -> str:
        return (f"{self.body} slipped {self.distance * 1000:.1f} mm in the fingers (tolerance "
                f"{self.tolerance * 1000:.0f} mm), {self.into_step_s:.2f} s into the step at a tool speed of "
                f"{self.tool_speed:.2f} m/s")


class Overloaded(Failure, tag="overloaded"):
    """An actuator's force went past the gripper's rating (the lift past the payload's weight)."""

    actuator: str
    #: the rating the force is held against (``payload``) and the force it allows, newtons.
    rating: Literal["payload"]
    limit: float
    #: the force measured, newtons, and when.
    force: float
    at_time: float

    @property
    def excess(self) -> float:
        """By how much the force passed the limit, newtons."""
        return self.force - self.limit

    def explain(self) -> str:
        return (f"actuator {self.actuator} pushed {self.force:.2f} N against the {self.rating} rating's "
                f"{self.limit:.2f} N ({self.excess:.2f} N over)")


class StepTimeout(Failure, tag="timeout"):
    after_s: float

    def describe(self) -> str:
        return f"the step did not finish within {spoken_number(self.after_s)} s"


class UnknownEntity(Failure, tag="unknown_entity"):
    name: str

    def describe(self) -> str:
        return f"there is no body named {self.name} in the world"


class InvalidStep(Failure, tag="invalid_step"):
    reason: str

    def describe(self) -> str:
        return f"the step cannot run: {self.reason}"


AnyFailure = Union[Collision, GraspFailed, ObjectDropped, Unreachable, Slipped, Overloaded, StepTimeout,
                   UnknownEntity, InvalidStep]


class BodyBox(msgspec.Struct, frozen=True, array_like=True):
    """One box of a body's shape, in the body's own frame."""

    half_size: Vec3
    center: Vec3
    quaternion: Quat
    rgba: Rgba


class BodyShape(msgspec.Struct, frozen=True):
    """A body as a viewer draws it: its boxes, and where it stands when it does not move."""

    name: str
    boxes: tuple[BodyBox, ...]
    moving: bool
    pose: BodyPose


class Motion(msgspec.Struct, frozen=True):
    """How the world moved during a step: the moving bodies' poses sampled over simulated time."""

    bodies: tuple[str, ...]
    """The moving bodies, in the order of each frame's poses."""
    times: tuple[float, ...]
    frames: tuple[tuple[BodyPose, ...], ...]
    tool: tuple[Vec3, ...] = ()
    """The gripper's tool point at each frame: its path."""
    shapes: tuple[BodyShape, ...] = ()
    """Every body of the scene (the same for every step of a scene)."""


class StepOutcome(msgspec.Struct, frozen=True):
    step: Step
    success: bool
    failure: AnyFailure | None
    observed: ObservedState
    #: simulated seconds the step took.
    sim_duration: float
    motion: Motion | None = None
    """The step's motion, when the request asked for it (``Execute.motion`` / ``Simulate.motion``)."""


class RolloutResult(msgspec.Struct, frozen=True):
    """A plan run on a copy of the world; stops at the first failed step."""

    outcomes: tuple[StepOutcome, ...]
    success: bool
    first_failure_index: int | None = None
    rollout_id: str = ""


# -------------------------------------------------------------------------------------- encoding

_encoder = msgspec.msgpack.Encoder()
scene_decoder = msgspec.msgpack.Decoder(SceneSpec)
step_decoder = msgspec.msgpack.Decoder(Step)
observed_decoder = msgspec.msgpack.Decoder(ObservedState)
outcome_decoder = msgspec.msgpack.Decoder(StepOutcome)
rollout_decoder = msgspec.msgpack.Decoder(RolloutResult)
failure_decoder = msgspec.msgpack.Decoder(AnyFailure)


def encode(message: msgspec.Struct) -> bytes:
    """MessagePack bytes of any message of this module."""
    return _encoder.encode(message)


def validated(scene: SceneSpec) -> SceneSpec:
    """The scene after checking the constraints a decoder checks (constructors do not check them).

    Raises ``msgspec.ValidationError`` (a ValueError) on a non-positive size or mass, a bad name, ...
    """
    return msgspec.convert(msgspec.to_builtins(scene), SceneSpec)
