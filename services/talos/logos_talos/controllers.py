"""Running a skill in physics, with execution monitors.

A skill (registered per domain in `logos_talos.skills`) is a short script of motion primitives (straight Cartesian moves with minimum-jerk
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

from logos_shared.world import (
    ELSEWHERE,
    AnyFailure,
    Collision,
    InvalidStep,
    ObjectDropped,
    Overloaded,
    Slipped,
    Step,
    StepOutcome,
    StepTimeout,
    UnknownEntity,
)
from logos_talos.model import FINGER_OVERCLOSE
from logos_talos.sensing import Contacts, Layout, observe

Tick = Callable[[mujoco.MjData], None]

#: a move has settled when the tool is this close to its target and this slow.
SETTLE_DISTANCE, SETTLE_SPEED = 0.003, 0.02
#: time a move may take past its planned duration before it times out, seconds.
SETTLE_BUDGET = 1.5
#: a held block counts as dropped when its centre is this far from where it sat in the fingers...
DROP_DISTANCE = 0.02
#: ... or when a pad has lost contact for this long, seconds.
DROP_GRACE = 0.06
#: a held block has slipped when it moves this far from where it sat in the fingers while both pads
#: still touch it, metres.
SLIP_TOLERANCE = 0.005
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
    skills = layout.skills
    skill = skills.skills.get(step.schema)
    if skill is None:
        return InvalidStep(f"unknown schema {step.schema!r}; known: {', '.join(sorted(skills.skills))}")
    params = skill.params
    if len(step.args) != len(params):
        return InvalidStep(f"{step.schema} takes {len(params)} arguments ({', '.join(params)}), got {len(step.args)}")
    for arg, want in zip(step.args, params):
        if arg == ELSEWHERE and skills.accepts(want, "Pose"):
            continue
        have = layout.types.get(arg)
        if have is None:
            return UnknownEntity(arg)
        if not skills.accepts(want, have):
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
                raise StepFailed(Collision(lay.entity_names[other], float(d.time), vec3(contacts.positions[i])))
        lift = float(d.actuator_force[lay.lift_ctrl]) if lay.sense_physics else 0.0
        if lift > lay.lift_limit:
            self.stop()
            raise StepFailed(Overloaded(lay.model.actuator(lay.lift_ctrl).name, "payload", round(lay.lift_limit, 6),
                                        round(lift, 6), float(d.time)))
        held = self._guard.held
        if held is not None:
            info = lay.blocks[held]
            pos = lay.block_pos(d, held)
            gripped = contacts.touching(lay.pads[0], info.geom) and contacts.touching(lay.pads[1], info.geom)
            if gripped:
                self._lost = None
            elif self._lost is None:
                self._lost = (float(d.time), pos)
            moved = float(np.linalg.norm(pos - lay.tool(d) - self._grip_offset))
            if moved > DROP_DISTANCE or (self._lost is not None and d.time - self._lost[0] >= DROP_GRACE):
                at, where = self._lost if self._lost is not None else (float(d.time), pos)
                self.stop()
                raise StepFailed(ObjectDropped(held, at, vec3(where)))
            if lay.sense_physics and gripped and moved > SLIP_TOLERANCE:
                speed = lay.tool_speed(d)
                self.stop()
                raise StepFailed(Slipped(held, round(moved, 6), SLIP_TOLERANCE, float(d.time),
                                         round(float(d.time) - self.t0, 6), round(speed, 6)))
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

    def fingers(self, close: bool, duration: float, force: float | None = None) -> None:
        """Command the fingers and wait until they stop moving (at most ``duration``).

        A close squeezes with ``force`` newtons per finger (default: the gripper's normal grip force).
        """
        lay, d = self.layout, self.data
        d.ctrl[lay.finger_ctrl] = -FINGER_OVERCLOSE if close else self.g.finger_open
        d.ctrl[lay.squeeze_ctrl] = max((force or self.g.grip_force) - self.g.grip_force, 0.0) if close else 0.0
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


def vec3(v) -> tuple[float, float, float]:
    """A plain (x, y, z) of floats, for messages."""
    return (float(v[0]), float(v[1]), float(v[2]))


# -------------------------------------------------------------------------------------- controllers


def run_step(layout: Layout, data: mujoco.MjData, step: Step, tick: Tick | None = None) -> StepOutcome:
    """Validate and execute one step on ``data``; never raises for a failure of the step itself."""
    failure = validate(layout, step)
    t0 = float(data.time)
    if failure is None:
        skill = layout.skills.skills[step.schema]
        run = Runner(layout, data, tick, skill.budget)
        try:
            skill.run(run, step)
        except StepFailed as exc:
            failure = exc.failure
            if isinstance(failure, ObjectDropped):
                run.coast(failure.body)
    observed = observe(layout, data)
    return StepOutcome(
        step=step, success=failure is None, failure=failure, observed=observed,
        sim_duration=round(float(data.time) - t0, 9),
    )
