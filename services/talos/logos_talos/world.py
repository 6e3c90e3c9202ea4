"""The simulated world: one MuJoCo model and state, stepped only through controllers and pushes.

``World.execute`` changes the world; ``World.simulate`` rehearses a plan on a scratch copy and leaves
the world bit-identical. A world is deterministic: the same state and steps give the same outcomes.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from logos_shared.world import ObservedState, RolloutResult, SceneSpec, Step, StepOutcome, validated
from logos_talos.controllers import Tick, run_step
from logos_talos.model import build_model
from logos_talos.placement import placement_problems
from logos_talos.scenarios import default_scene
from logos_talos.sensing import Layout, observe

if TYPE_CHECKING:
    from logos_talos.recording import Recorder

#: what a snapshot holds: everything that determines the future of the simulation.
STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION

#: simulated seconds a reset lets the scene settle, so blocks start in resting contact.
SETTLE_ON_RESET = 0.1

#: pushes drive the block's base this far above its bottom, so it slides rather than tips.
PUSH_HEIGHT = 0.004


def each_tick(*ticks: Tick | None) -> Tick | None:
    """One per-control-period callback that calls each of ``ticks`` (None when there is none)."""
    live = [t for t in ticks if t is not None]
    if len(live) <= 1:
        return live[0] if live else None

    def both(data: mujoco.MjData) -> None:
        for t in live:
            t(data)

    return both


@dataclass(frozen=True)
class Snapshot:
    """A full integration state (time, qpos, qvel, act, warm start, controls, applied forces...)."""

    state: np.ndarray

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Snapshot) and self.state.tobytes() == other.state.tobytes()

    __hash__ = None  # type: ignore[assignment]


class World:
    """A scene in MuJoCo with observation, execution, imagination and external pushes."""

    def __init__(self, scene: SceneSpec | None = None):
        self._rollouts = itertools.count(1)
        self.load(scene if scene is not None else default_scene())

    # ------------------------------------------------------------------------------ set-up

    def load(self, scene: SceneSpec) -> ObservedState:
        """Build the world from a scene (validated first) and put it in its initial state.

        Raises ``ValueError`` naming the bodies when two share one place or one is out of reach.
        """
        scene = validated(scene)
        problems = placement_problems(scene)
        if problems:
            raise ValueError("; ".join(problems))
        self.scene = scene
        self.model = build_model(self.scene)
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)
        self.layout = Layout(self.model, self.scene)
        self._state_size = mujoco.mj_stateSize(self.model, STATE_SPEC)
        return self.reset()

    def reset(self) -> ObservedState:
        """Initial state: bodies where the scene puts them, gripper at home with fingers open.

        The world then settles for ``SETTLE_ON_RESET`` simulated seconds, so blocks rest in contact
        with what they stand on (the initial observation starts from a resting state).
        """
        m, d, lay = self.model, self.data, self.layout
        mujoco.mj_resetData(m, d)
        d.qpos[lay.finger_qpos] = self.scene.gripper.finger_open
        d.ctrl[lay.finger_ctrl] = self.scene.gripper.finger_open
        d.ctrl[lay.arm_ctrl] = 0.0
        mujoco.mj_step(m, d, nstep=max(1, round(SETTLE_ON_RESET / m.opt.timestep)))
        return self.observe()

    # ------------------------------------------------------------------------------ state

    def observe(self) -> ObservedState:
        return observe(self.layout, self.data)

    def snapshot(self) -> Snapshot:
        state = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, state, STATE_SPEC)
        return Snapshot(state)

    def restore(self, snapshot: Snapshot) -> None:
        mujoco.mj_setState(self.model, self.data, snapshot.state, STATE_SPEC)
        mujoco.mj_forward(self.model, self.data)

    def copy(self) -> World:
        """An independent world with the same scene and the same state."""
        other = World.__new__(World)
        other._rollouts = itertools.count(1)
        other.scene, other.model, other.layout = self.scene, self.model, self.layout
        other._state_size = self._state_size
        other.data = mujoco.MjData(self.model)
        mujoco.mj_copyData(other.data, self.model, self.data)
        other._scratch = mujoco.MjData(self.model)
        return other

    @property
    def time(self) -> float:
        return float(self.data.time)

    # ------------------------------------------------------------------------------ acting

    def execute(self, step: Step, *, recorder: Recorder | None = None, tick: Tick | None = None) -> StepOutcome:
        """Run one step in this world.

        ``recorder`` logs it under ``world/``; ``tick(data)`` is called after every control period
        (instrumentation, or an external disturbance applied through ``data.xfrc_applied``).
        """
        tick = each_tick(tick, recorder.ticker(self.layout, "world") if recorder is not None else None)
        outcome = run_step(self.layout, self.data, step, tick)
        if recorder is not None:
            recorder.log_outcome("world", outcome)
        return outcome

    def simulate(
        self,
        steps: Iterable[Step],
        *,
        recorder: Recorder | None = None,
        rollout_id: str | None = None,
        tick: Tick | None = None,
    ) -> RolloutResult:
        """Rehearse steps on a copy of the current state; stops at the first failure.

        The world itself is not touched (its full integration state stays bit-identical).
        """
        rollout_id = rollout_id or f"r{next(self._rollouts)}"
        scratch = self._scratch
        mujoco.mj_copyData(scratch, self.model, self.data)
        prefix = f"imagined/{rollout_id}"
        tick = each_tick(tick, recorder.ticker(self.layout, prefix) if recorder is not None else None)
        outcomes: list[StepOutcome] = []
        failed: int | None = None
        for i, step in enumerate(steps):
            outcome = run_step(self.layout, scratch, step, tick)
            outcomes.append(outcome)
            if recorder is not None:
                recorder.log_outcome(prefix, outcome)
            if not outcome.success:
                failed = i
                break
        return RolloutResult(outcomes=tuple(outcomes), success=failed is None, first_failure_index=failed,
                             rollout_id=rollout_id)

    def apply_push(
        self,
        body: str,
        *,
        force: tuple[float, float, float] | None = None,
        displacement: tuple[float, float] | None = None,
        duration_s: float = 0.3,
        max_force: float = 3.0,
        settle_s: float = 1.0,
        recorder: Recorder | None = None,
        tick: Tick | None = None,
    ) -> ObservedState:
        """An external push on a block through ``xfrc_applied`` (no teleporting).

        ``force``: a constant force (N, world frame) for ``duration_s``. ``displacement``: drive the
        block by (dx, dy) on its support with a bounded force (at most ``max_force``, for at most
        ``duration_s`` + 3 s). Either way the force acts low on the block, so it slides rather than
        tips; then the world settles for ``settle_s`` with the gripper holding still.
        """
        lay, m, d = self.layout, self.model, self.data
        if body not in lay.blocks:
            raise KeyError(f"{body!r} is not a block of this scene")
        if (force is None) == (displacement is None):
            raise ValueError("give exactly one of force= or displacement=")
        info = lay.blocks[body]
        tick = each_tick(tick, recorder.ticker(lay, "world") if recorder is not None else None)
        period = self.scene.physics.control_every
        gravity = abs(self.scene.physics.gravity[2])
        mu = info.spec.friction[0]

        def apply(f: np.ndarray) -> None:
            pos = lay.block_pos(d, body)
            lever = np.array([0.0, 0.0, lay.block_bottom(d, body) + PUSH_HEIGHT]) - np.array([0.0, 0.0, pos[2]])
            d.xfrc_applied[info.body, :3] = f
            d.xfrc_applied[info.body, 3:] = np.cross(lever, f)

        def chunk() -> None:
            mujoco.mj_step(m, d, nstep=period)
            if tick is not None:
                tick(d)

        t0 = float(d.time)
        if force is not None:
            f = np.asarray(force, dtype=float)
            while d.time - t0 < duration_s:
                apply(f)
                chunk()
        else:
            goal = lay.block_pos(d, body)[:2] + np.asarray(displacement, dtype=float)
            speed = 0.15
            while d.time - t0 < duration_s + 3.0:
                pos = lay.block_pos(d, body)
                err = goal - pos[:2]
                dist = float(np.linalg.norm(err))
                vel = d.qvel[info.qvel : info.qvel + 2]
                if dist < 0.002 and np.linalg.norm(vel) < 0.01:
                    break
                direction = err / dist if dist > 1e-9 else np.zeros(2)
                v_goal = direction * min(speed, 3.0 * dist)
                # Friction compensation while moving, plus a velocity servo.
                f_xy = info.spec.mass * gravity * mu * direction * (dist > 0.002) + 2.0 * (v_goal - vel)
                norm = float(np.linalg.norm(f_xy))
                if norm > max_force:
                    f_xy *= max_force / norm
                apply(np.array([f_xy[0], f_xy[1], 0.0]))
                chunk()
        d.xfrc_applied[info.body] = 0.0
        t1 = float(d.time)
        while d.time - t1 < settle_s:
            chunk()
        return self.observe()

    # ------------------------------------------------------------------------------ camera

    def render(self, camera: str | None = None) -> np.ndarray:
        """An RGB image (H x W x 3, uint8) from the scene's camera; needs ``MUJOCO_GL=egl`` headless."""
        cam = self.scene.camera
        if cam is None:
            raise ValueError("this scene has no camera")
        renderer = getattr(self, "_renderer", None)
        if renderer is None or renderer.model is not self.model:
            renderer = self._renderer = mujoco.Renderer(self.model, cam.height, cam.width)
        renderer.update_scene(self.data, camera=camera or cam.name)
        return renderer.render()
