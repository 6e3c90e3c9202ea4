"""One controller per process schema, run in physics with execution monitors.

A controller is a short script of motion primitives (straight Cartesian moves with minimum-jerk
timing capped at the gripper's maximum speed, finger commands, waits). Setpoints are updated once per
control period (``PhysicsSpec.control_every`` physics steps, stepped in one ``mj_step`` call), and
after each period the monitors look for collisions, drops and time-outs. Steps are validated before
anything moves: an invalid step leaves the world untouched.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from logos_shared.facts import Fact
from logos_shared.world import (
    ELSEWHERE,
    AnyFailure,
    Collision,
    GraspFailed,
    InvalidStep,
    ObjectDropped,
    Step,
    StepOutcome,
    StepTimeout,
    UnknownEntity,
    Unreachable,
)
from logos_talos.model import FINGER_OVERCLOSE, PAD_HALF
from logos_talos.sensing import ARM_AT_TOLERANCE, Contacts, Layout, held_blocks, observe

Tick = Callable[[mujoco.MjData], None]

PLACE = "Place"  # a block, a bin, a pose, or `elsewhere`
#: schema -> parameter types, in the planner's parameter order.
SCHEMAS: dict[str, tuple[str, ...]] = {
    "MoveToPreGrasp": ("Gripper", PLACE, "Block"),
    "Grasp": ("Gripper", "Block", "Surface"),
    "MoveToPlace": ("Gripper", "Block", PLACE, "Bin"),
    "MoveToPlaceViaWaypoint": ("Gripper", "Block", PLACE, "Bin"),
    "Release": ("Gripper", "Block", "Bin"),
    "MoveToHome": ("Gripper",),
}

#: a move has settled when the tool is this close to its target and this slow.
SETTLE_DISTANCE, SETTLE_SPEED = 0.003, 0.02
#: time a move may take past its planned duration before it times out, seconds.
SETTLE_BUDGET = 1.5
#: pre-grasp: the pads' lower edges pass this far above the block's top.
PREGRASP_CLEARANCE = 0.03
#: a held block counts as dropped when its centre is this far from where it sat in the fingers...
DROP_DISTANCE = 0.02
#: ... or when a pad has lost contact for this long, seconds.
DROP_GRACE = 0.06
FINGER_CLOSE_TIME, FINGER_OPEN_TIME = 0.6, 0.5
RELEASE_SETTLE_TIME = 1.5
#: Release lowers the block until its bottom is this far below the rim (or just above the floor).
RELEASE_DEPTH = 0.03
#: outer-loop integral gain on the tool position error (1/s) and its bound (m): removes the sag of
#: the position servos under a carried load.
KI, BIAS_LIMIT = 6.0, 0.03


class StepFailed(Exception):
    def __init__(self, failure: AnyFailure):
        super().__init__(failure.describe())
        self.failure = failure


# --------------------------------------------------------------------------------------- validation


def validate(layout: Layout, step: Step) -> AnyFailure | None:
    """A typed failure if the step is malformed or names entities wrongly; None if well formed."""
    params = SCHEMAS.get(step.schema)
    if params is None:
        return InvalidStep(f"unknown schema {step.schema!r}; known: {', '.join(SCHEMAS)}")
    if len(step.args) != len(params):
        return InvalidStep(f"{step.schema} takes {len(params)} arguments ({', '.join(params)}), got {len(step.args)}")
    for arg, want in zip(step.args, params):
        if want == PLACE and arg == ELSEWHERE:
            continue
        have = layout.types.get(arg)
        if have is None:
            return UnknownEntity(arg)
        ok = have in ("Block", "Bin", "Pose") if want == PLACE else have == want
        if not ok:
            return InvalidStep(f"{step.schema}: {arg} is a {have}, expected a {want}")
    return None


# ------------------------------------------------------------------------------------------ running


@dataclass
class Guard:
    """What may touch what during a motion, and which block is carried."""

    allowed: set[frozenset[int]] = field(default_factory=set)
    held: str | None = None
    #: end the motion early when the held block touches one of these entities.
    stop_on: set[int] = field(default_factory=set)


class Runner:
    """Runs motion primitives on one mjData and applies the monitors after every control period."""

    def __init__(self, layout: Layout, data: mujoco.MjData, tick: Tick | None, budget: float):
        self.layout = layout
        self.model = layout.model
        self.data = data
        self.tick = tick
        self.period = layout.scene.physics.control_every
        self.dt_chunk = self.period * layout.dt
        self.t0 = float(data.time)
        self.deadline = self.t0 + budget
        self.g = layout.scene.gripper
        # Start from the offset the servos already hold (a settled arm under load keeps it).
        self._bias = np.clip(data.ctrl[layout.arm_ctrl] + layout.home - layout.tool(data), -BIAS_LIMIT, BIAS_LIMIT)
        self._hold = layout.tool(data)
        self.guard(Guard())

    # ---- monitors

    def guard(self, guard: Guard) -> None:
        """Set the monitors for the next motions."""
        lay = self.layout
        moving = [lay.gripper] + ([lay.blocks[guard.held].entity] if guard.held is not None else [])
        bad = np.zeros((len(lay.entity_names),) * 2, dtype=bool)
        bad[moving, :] = True
        bad[:, moving] = True
        for a in moving:  # the gripper's own parts, and the gripper with the block it carries
            for b in moving:
                bad[a, b] = False
        for a, b in guard.allowed:
            bad[a, b] = bad[b, a] = False
        self._bad = bad
        self._moving = set(moving)
        self._guard = guard
        self._grip_offset = None if guard.held is None else lay.block_pos(self.data, guard.held) - lay.tool(self.data)
        self._lost: tuple[float, np.ndarray] | None = None

    def _check(self) -> Contacts:
        d, lay = self.data, self.layout
        contacts = Contacts(lay, d)
        if len(contacts.entities):
            hits = self._bad[contacts.entities[:, 0], contacts.entities[:, 1]]
            if hits.any():
                i = int(np.argmax(hits))
                a, b = contacts.entities[i]
                other = b if a in self._moving else a
                self.stop()
                raise StepFailed(Collision(lay.entity_names[other], float(d.time), _vec(contacts.positions[i])))
        held = self._guard.held
        if held is not None:
            info = lay.blocks[held]
            pos = lay.block_pos(d, held)
            if contacts.touching(lay.pads[0], info.geom) and contacts.touching(lay.pads[1], info.geom):
                self._lost = None
            elif self._lost is None:
                self._lost = (float(d.time), pos)
            far = np.linalg.norm(pos - lay.tool(d) - self._grip_offset) > DROP_DISTANCE
            if far or (self._lost is not None and d.time - self._lost[0] >= DROP_GRACE):
                at, where = self._lost if self._lost is not None else (float(d.time), pos)
                self.stop()
                raise StepFailed(ObjectDropped(held, at, _vec(where)))
        if d.time > self.deadline:
            self.stop()
            raise StepFailed(StepTimeout(round(float(d.time) - self.t0, 6)))
        return contacts

    def advance(self) -> Contacts:
        mujoco.mj_step(self.model, self.data, nstep=self.period)
        if self.tick is not None:
            self.tick(self.data)
        return self._check()

    def coast(self, block: str, max_s: float = 1.0) -> None:
        """Let a dropped block come to rest (no monitors), the arm holding still."""
        lay, d = self.layout, self.data
        t_end, t_min = float(d.time) + max_s, float(d.time) + 0.1
        while d.time < t_end and (d.time < t_min or lay.block_speed(d, block) > 0.005):
            mujoco.mj_step(self.model, d, nstep=self.period)
            if self.tick is not None:
                self.tick(d)

    def stop(self) -> None:
        """Hold the arm where it is (used when a monitor fires)."""
        self._hold = self.layout.tool(self.data)
        self._bias = np.zeros(3)
        self.data.ctrl[self.layout.arm_ctrl] = self._hold - self.layout.home

    def track(self, setpoint: np.ndarray, integrate: bool = True) -> Contacts:
        """One control period towards a Cartesian setpoint.

        While holding a setpoint (``integrate``) the error is integrated into a bias, which removes
        the servos' sag under a load; while moving it is not (the lag of a moving servo is no load).
        """
        lay, d = self.layout, self.data
        self._hold = setpoint
        d.ctrl[lay.arm_ctrl] = setpoint + self._bias - lay.home
        contacts = self.advance()
        if integrate:
            self._bias = np.clip(self._bias + KI * self.dt_chunk * (setpoint - lay.tool(d)), -BIAS_LIMIT, BIAS_LIMIT)
        return contacts

    # ---- primitives

    def move(self, target: np.ndarray, speed: float | None = None) -> None:
        """Straight-line move of the tool point, minimum-jerk timing, then settle."""
        lay, d = self.layout, self.data
        start = lay.tool(d)
        delta = np.asarray(target, dtype=float) - start
        dist = float(np.linalg.norm(delta))
        vmax = speed or self.g.max_speed
        duration = max(1.875 * dist / vmax, 2 * self.dt_chunk)
        t_start = float(d.time)
        stop_on = self._guard.stop_on
        held = lay.blocks[self._guard.held] if self._guard.held else None
        while True:
            s = min((float(d.time) + self.dt_chunk - t_start) / duration, 1.0)
            blend = s * s * s * (10 - 15 * s + 6 * s * s)
            contacts = self.track(start + blend * delta, integrate=False)
            if stop_on and held is not None:
                if any(e in stop_on for e in contacts.entities[(contacts.geoms == held.geom).any(axis=1)].ravel()):
                    self.stop()
                    return
            if s >= 1.0:
                break
        self.settle(target)

    def settle(self, target: np.ndarray) -> None:
        lay, d = self.layout, self.data
        while np.linalg.norm(lay.tool(d) - target) > SETTLE_DISTANCE or lay.tool_speed(d) > SETTLE_SPEED:
            self.track(target)

    def fingers(self, close: bool, duration: float) -> None:
        """Command the fingers and wait until they stop moving (at most ``duration``)."""
        lay, d = self.layout, self.data
        d.ctrl[lay.finger_ctrl] = -FINGER_OVERCLOSE if close else self.g.finger_open
        t_end = float(d.time) + duration
        t_min = float(d.time) + 0.1
        while d.time < t_end:
            self.track(self._hold)
            if d.time >= t_min and np.all(np.abs(d.qvel[lay.finger_qvel]) < 0.005):
                break

    def wait(self, duration: float, until: Callable[[], bool] | None = None) -> None:
        t_end = float(self.data.time) + duration
        while self.data.time < t_end:
            self.track(self._hold)
            if until is not None and until():
                return


def _vec(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


# -------------------------------------------------------------------------------------- controllers


def _pair(a: int, b: int) -> frozenset[int]:
    return frozenset((a, b))


def _held(layout: Layout, data: mujoco.MjData) -> list[str]:
    mujoco.mj_forward(layout.model, data)
    return held_blocks(layout, Contacts(layout, data))


def _require_reach(layout: Layout, target: str, *points: np.ndarray) -> None:
    for p in points:
        if not layout.in_reach(p):
            raise StepFailed(Unreachable(target, _vec(p), layout.limits))


def _move_to_pregrasp(run: Runner, step: Step) -> None:
    lay, d = run.layout, run.data
    _, _, block = step.args
    held = _held(lay, d)
    if held:
        raise StepFailed(InvalidStep(f"gripper is holding {held[0]}; release it first"))
    info = lay.blocks[block]
    grasp = lay.block_pos(d, block)
    top = grasp[2] + info.half[2]
    pre_z = max(lay.table_top + run.g.carry_height, top + PAD_HALF[2] + PREGRASP_CLEARANCE)
    pre = np.array([grasp[0], grasp[1], pre_z])
    _require_reach(lay, block, pre, grasp)
    d.ctrl[lay.finger_ctrl] = run.g.finger_open
    run.guard(Guard())
    run.move(pre)
    run.fingers(close=False, duration=FINGER_OPEN_TIME)
    # Descending around the block, a graze of the target block is tolerated; arm_at is checked after.
    run.guard(Guard(allowed={_pair(lay.gripper, info.entity)}))
    run.move(grasp, speed=run.g.max_speed / 2)
    if np.linalg.norm(lay.tool(d) - lay.block_pos(d, block)) > ARM_AT_TOLERANCE:
        raise StepFailed(Collision(block, float(d.time), _vec(lay.block_pos(d, block))))


def _grasp(run: Runner, step: Step) -> None:
    lay, d = run.layout, run.data
    _, block, surface = step.args
    info = lay.blocks[block]
    held = _held(lay, d)
    if held:
        raise StepFailed(InvalidStep(f"gripper is already holding {held[0]}"))
    # The fingers close wherever the tool is: if the block is not between them, physics says so.
    surface_e = lay.entity[surface]
    allowed = {_pair(lay.gripper, info.entity), _pair(info.entity, surface_e)}
    run.guard(Guard(allowed=allowed))
    run.fingers(close=True, duration=FINGER_CLOSE_TIME)
    contacts = Contacts(lay, d)
    left = contacts.touching(lay.pads[0], info.geom)
    right = contacts.touching(lay.pads[1], info.geom)
    if not (left and right):
        width = 2 * float(np.min(info.half[:2]))
        if lay.opening(d) < 0.5 * width:
            reason = f"fingers closed without {block} between them"
        else:
            reason = f"only {'the left' if left else 'the right' if right else 'no'} pad touches {block}"
        run.fingers(close=False, duration=FINGER_OPEN_TIME)
        raise StepFailed(GraspFailed(reason))
    offset = lay.block_pos(d, block) - lay.tool(d)
    tool = lay.tool(d)
    lift = np.array([tool[0], tool[1], max(tool[2] + 0.05, lay.table_top + run.g.carry_height)])
    _require_reach(lay, block, lift)
    run.guard(Guard(allowed=allowed))  # the block is not yet "held": its slip is checked below
    run.move(lift, speed=run.g.max_speed / 2)
    run.wait(0.1)
    slip = lay.block_pos(d, block) - lay.tool(d) - offset
    if np.linalg.norm(slip) > DROP_DISTANCE or block not in _held(lay, d):
        # Let go of a slipping block, so the step ends in a defined state.
        failure = GraspFailed(f"{block} slipped: not lifted with the gripper (slip {np.linalg.norm(slip):.3f} m)")
        run.guard(Guard(allowed={_pair(lay.gripper, info.entity)}))
        run.fingers(close=False, duration=FINGER_OPEN_TIME)
        t_open = float(d.time)
        run.wait(RELEASE_SETTLE_TIME, until=lambda: d.time - t_open > 0.2 and lay.block_speed(d, block) < 0.005)
        raise StepFailed(failure)


def _move_to_place(run: Runner, step: Step, via_waypoint: bool) -> None:
    lay, d = run.layout, run.data
    _, block, _, bin_name = step.args
    if block not in _held(lay, d):
        raise StepFailed(InvalidStep(f"the gripper is not holding {block}"))
    target = lay.bins[bin_name].approach
    points = [target]
    if via_waypoint:
        z = lay.table_top + run.g.waypoint_height
        tool = lay.tool(d)
        points = [np.array([tool[0], tool[1], z]), np.array([target[0], target[1], z]), target]
    _require_reach(lay, bin_name, *points)
    run.guard(Guard(held=block))
    for p in points:
        run.move(p)


def _release(run: Runner, step: Step) -> None:
    lay, d = run.layout, run.data
    _, block, bin_name = step.args
    binfo = lay.bins[bin_name]
    info = lay.blocks[block]
    if block not in _held(lay, d):
        raise StepFailed(InvalidStep(f"the gripper is not holding {block}"))
    if not lay.inside_bin(lay.block_pos(d, block), bin_name, check_height=False):
        raise StepFailed(InvalidStep(f"{block} is not over {bin_name}"))
    in_bin = {i.entity for n, i in lay.blocks.items() if n != block and lay.inside_bin(lay.block_pos(d, n), bin_name)}
    allowed = {_pair(info.entity, binfo.entity)} | {_pair(info.entity, e) for e in in_bin}
    # Lower the block into the bin, stopping early if it touches the floor or a block already there.
    bottom = lay.block_bottom(d, block)
    goal_bottom = max(binfo.spec.rim_z - RELEASE_DEPTH, binfo.spec.floor_top_z + 0.005)
    tool = lay.tool(d)
    low = np.array([tool[0], tool[1], tool[2] - max(bottom - goal_bottom, 0.0)])
    run.guard(Guard(held=block, allowed=allowed, stop_on={binfo.entity, *in_bin}))
    run.move(low, speed=run.g.max_speed / 2)
    run.guard(Guard(allowed=allowed | {_pair(lay.gripper, info.entity)}))
    run.fingers(close=False, duration=FINGER_OPEN_TIME)
    t_open = float(d.time)
    run.wait(RELEASE_SETTLE_TIME, until=lambda: d.time - t_open > 0.2 and lay.block_speed(d, block) < 0.005)
    run.move(binfo.approach, speed=run.g.max_speed / 2)
    run.wait(0.1)
    if Fact("in", (block, bin_name)) not in observe(lay, d).facts:  # bounced out, or landed on a wall
        raise StepFailed(ObjectDropped(block, float(d.time), _vec(lay.block_pos(d, block))))


def _move_to_home(run: Runner, step: Step) -> None:
    lay, d = run.layout, run.data
    held = _held(lay, d)
    run.guard(Guard(held=held[0] if held else None))
    run.move(lay.home)


CONTROLLERS: dict[str, Callable[[Runner, Step], None]] = {
    "MoveToPreGrasp": _move_to_pregrasp,
    "Grasp": _grasp,
    "MoveToPlace": lambda run, step: _move_to_place(run, step, via_waypoint=False),
    "MoveToPlaceViaWaypoint": lambda run, step: _move_to_place(run, step, via_waypoint=True),
    "Release": _release,
    "MoveToHome": _move_to_home,
}

#: simulated-time budget per schema, seconds (generous; a step that needs more has gone wrong).
BUDGETS: dict[str, float] = {
    "MoveToPreGrasp": 8.0, "Grasp": 5.0, "MoveToPlace": 8.0, "MoveToPlaceViaWaypoint": 10.0,
    "Release": 6.0, "MoveToHome": 8.0,
}


def run_step(layout: Layout, data: mujoco.MjData, step: Step, tick: Tick | None = None) -> StepOutcome:
    """Validate and execute one step on ``data``; never raises for a failure of the step itself."""
    failure = validate(layout, step)
    t0 = float(data.time)
    if failure is None:
        run = Runner(layout, data, tick, BUDGETS[step.schema])
        try:
            CONTROLLERS[step.schema](run, step)
        except StepFailed as exc:
            failure = exc.failure
            if isinstance(failure, ObjectDropped):
                run.coast(failure.body)
    observed = observe(layout, data)
    return StepOutcome(
        step=step, success=failure is None, failure=failure, observed=observed,
        sim_duration=round(float(data.time) - t0, 9),
    )
