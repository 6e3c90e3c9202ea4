"""One Rerun recording per goal: the plan graph, world states over time, imagined rollouts beside the
executed one, and the step log."""

from __future__ import annotations

import threading
from pathlib import Path

from logos_shared.messages.sophia import Progress
from logos_shared.plans import Plan
from logos_shared.world import ObservedState

_COLOURS = {"red": (220, 40, 40), "blue": (40, 80, 220), "green": (40, 170, 60)}


class GoalRecording:
    """Writes ``goal-<id>.rrd``; safe to call from several threads."""

    def __init__(self, path: Path, goal_id: str, sizes: dict[str, tuple[float, float, float]],
                 colours: dict[str, str]) -> None:
        import rerun as rr

        self._rr = rr
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = rr.RecordingStream("logos", recording_id=goal_id)
        self._stream.save(str(path))
        self._sizes = sizes
        self._colours = colours
        self._lock = threading.Lock()
        self._log_seq = 0
        self._clock: dict[str, float] = {}

    def plan(self, plan_id: str, plan: Plan) -> None:
        rr = self._rr
        ids = [f"{plan_id[:8]}:{s.index}" for s in plan.steps]
        with self._lock:
            self._stream.log(f"plans/{plan_id[:8]}", rr.GraphNodes(ids, labels=[s.signature for s in plan.steps]))
            self._stream.log(f"plans/{plan_id[:8]}", rr.GraphEdges(
                [(ids[o.before], ids[o.after]) for o in plan.precedes], graph_type="directed"))

    def state(self, branch: str, state: ObservedState) -> None:
        """World boxes at sim time; `branch` is ``world`` or ``imagined/<plan>``."""
        rr = self._rr
        names = [n for n in state.poses if n in self._sizes]
        if not names:
            return
        with self._lock:
            t = max(self._clock.get(branch, 0.0), state.time)
            self._clock[branch] = t
            self._stream.set_time("sim", duration=t)
            self._stream.log(f"{branch}/bodies", rr.Boxes3D(
                centers=[state.poses[n].position for n in names],
                half_sizes=[tuple(v / 2 for v in self._sizes[n]) for n in names],
                labels=names,
                colors=[_COLOURS.get(self._colours.get(n, ""), (150, 150, 150)) for n in names],
            ))

    def progress(self, event: Progress) -> None:
        rr = self._rr
        with self._lock:
            self._log_seq += 1
            self._stream.set_time("event", sequence=self._log_seq)
            level = "ERROR" if event.stage in ("failed", "mismatch") else "INFO"
            self._stream.log("log", rr.TextLog(f"[{event.stage}] {event.message}", level=level))

    def close(self) -> None:
        with self._lock:
            self._stream.flush()
            self._stream.disconnect()
