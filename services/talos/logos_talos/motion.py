"""The world's motion for recordings made elsewhere: body shapes once, body poses at the physics' rate.

A `MotionSampler` is a per-control-period tick (see `World.execute` / `World.simulate`) that keeps a
frame every control period (50 a simulated second with the default physics); `cut` hands out the
frames of one step.
"""

from __future__ import annotations

import mujoco

from logos_shared.world import BodyBox, BodyPose, BodyShape, Motion
from logos_talos.sensing import Layout

def _wxyz(q) -> tuple[float, float, float, float]:
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _vec(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def shapes(layout: Layout) -> tuple[BodyShape, ...]:
    """Every body with box geometry: its boxes in its own frame, and whether it moves."""
    m = layout.model
    out = []
    for body in range(1, m.nbody):
        boxes = tuple(
            BodyBox(half_size=_vec(m.geom_size[g]), center=_vec(m.geom_pos[g]), quaternion=_wxyz(m.geom_quat[g]),
                    rgba=tuple(min(max(float(c), 0.0), 1.0) for c in m.geom_rgba[g]))
            for g in range(m.ngeom)
            if m.geom_bodyid[g] == body and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        )
        if boxes:
            out.append(BodyShape(name=m.body(body).name, boxes=boxes, moving=bool(m.body_weldid[body] != 0),
                                 pose=BodyPose(_vec(m.body_pos[body]), _wxyz(m.body_quat[body]))))
    return tuple(out)


class MotionSampler:
    """Collects frames of the moving bodies while steps run; `cut` gives one step's `Motion`."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.shapes = shapes(layout)
        self.bodies = tuple(s.name for s in self.shapes if s.moving)
        self._ids = [layout.model.body(name).id for name in self.bodies]
        self._frames: list[tuple[float, tuple[BodyPose, ...], tuple[float, float, float]]] = []

    def sample(self, data: mujoco.MjData) -> None:
        """Keep a frame of ``data`` now."""
        poses = tuple(BodyPose(_vec(data.xpos[b]), _wxyz(data.xquat[b])) for b in self._ids)
        self._frames.append((float(data.time), poses, _vec(self.layout.tool(data))))

    def tick(self, data: mujoco.MjData) -> None:
        """After a control period: its frame."""
        self.sample(data)

    def cut(self, start: float, end: float) -> Motion:
        """The frames from ``start`` to ``end`` (simulated seconds, both included)."""
        frames = [f for f in self._frames if start - 1e-9 <= f[0] <= end + 1e-9]
        return Motion(bodies=self.bodies, times=tuple(f[0] for f in frames), frames=tuple(f[1] for f in frames),
                      tool=tuple(f[2] for f in frames), shapes=self.shapes)
