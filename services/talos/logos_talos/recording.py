"""Rerun recordings of the world: bodies as boxes over simulated time, and a log of step outcomes.

The executed world goes under ``world/…``, each imagined rollout under ``imagined/<rollout_id>/…``,
both on the ``sim`` timeline (seconds of simulated time), so a rehearsal shows beside the execution
that followed it. Open a saved file with ``rerun FILE.rrd``.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

from logos_shared.world import StepOutcome
from logos_talos.motion import shapes
from logos_talos.sensing import Layout

TIMELINE = "sim"
#: at most this many frames per simulated second, per recorded world.
DEFAULT_RATE = 30.0


def _xyzw(wxyz) -> list[float]:
    return [float(wxyz[1]), float(wxyz[2]), float(wxyz[3]), float(wxyz[0])]


def _rgba8(rgba) -> list[int]:
    return [int(round(255 * float(c))) for c in rgba]


class Recorder:
    """One Rerun recording; pass it to ``World.execute`` / ``simulate`` / ``apply_push``.

    ``path``: save to this ``.rrd`` file (streamed while recording). ``strict``: raise on bad
    arguments instead of warning (use in tests).
    """

    def __init__(
        self,
        path: str | Path | None = None,
        *,
        app_id: str = "logos",
        recording_id: str | None = None,
        rate: float = DEFAULT_RATE,
        strict: bool = False,
    ):
        self.stream = rr.RecordingStream(app_id, recording_id=recording_id)
        self.path = Path(path) if path is not None else None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.stream.save(str(self.path))
        self.period = 1.0 / rate
        self.strict = strict
        self._last: dict[str, float] = {}
        self._described: set[str] = set()

    def _log(self, path: str, entity, *, static: bool = False) -> None:
        self.stream.log(path, entity, static=static, strict=self.strict)

    def _describe(self, layout: Layout, prefix: str) -> list[int]:
        """Log the bodies' geometry once per prefix (static); return the ids of moving bodies."""
        first = prefix not in self._described
        moving = []
        for shape in shapes(layout):
            if first:
                self._log(
                    f"{prefix}/bodies/{shape.name}",
                    rr.Boxes3D(
                        half_sizes=[b.half_size for b in shape.boxes],
                        centers=[b.center for b in shape.boxes],
                        quaternions=[rr.Quaternion(xyzw=_xyzw(b.quaternion)) for b in shape.boxes],
                        colors=[_rgba8(b.rgba) for b in shape.boxes],
                        fill_mode="solid",
                    ),
                    static=True,
                )
            if shape.moving:
                moving.append(layout.model.body(shape.name).id)
            elif first:
                self._log(
                    f"{prefix}/bodies/{shape.name}",
                    rr.Transform3D(translation=shape.pose.position, quaternion=rr.Quaternion(xyzw=_xyzw(shape.pose.quaternion))),
                    static=True,
                )
        self._described.add(prefix)
        return moving

    def log_state(self, layout: Layout, data: mujoco.MjData, prefix: str = "world", moving: list[int] | None = None) -> None:
        """Poses of the moving bodies at the data's simulated time."""
        if moving is None:
            moving = self._describe(layout, prefix)
        self.stream.set_time(TIMELINE, duration=float(data.time))
        m = layout.model
        for body in moving:
            self._log(
                f"{prefix}/bodies/{m.body(body).name}",
                rr.Transform3D(translation=data.xpos[body].tolist(), quaternion=rr.Quaternion(xyzw=_xyzw(data.xquat[body]))),
            )

    def ticker(self, layout: Layout, prefix: str):
        """A per-control-period callback that logs the state at most ``rate`` times a simulated second."""
        moving = self._describe(layout, prefix)

        def tick(data: mujoco.MjData) -> None:
            last = self._last.get(prefix)
            if last is None or data.time - last >= self.period - 1e-9 or data.time < last:
                self._last[prefix] = float(data.time)
                self.log_state(layout, data, prefix, moving)

        return tick

    def log_outcome(self, prefix: str, outcome: StepOutcome) -> None:
        self.stream.set_time(TIMELINE, duration=outcome.observed.time)
        if outcome.success:
            text = f"{outcome.step} succeeded in {outcome.sim_duration:.2f} s"
            level = "INFO"
        else:
            text = f"{outcome.step} failed: {outcome.failure.describe()}"
            level = "ERROR"
        facts = ", ".join(str(f) for f in outcome.observed.facts)
        self._log(f"{prefix}/log", rr.TextLog(f"{text}; observed: {facts}", level=level))

    def log_image(self, path: str, image: np.ndarray, time: float) -> None:
        """A camera image (H x W x 3, uint8) at a simulated time."""
        self.stream.set_time(TIMELINE, duration=time)
        self._log(path, rr.Image(image))

    def close(self) -> None:
        """Flush everything to the file."""
        self.stream.flush()
        self.stream.disconnect()
