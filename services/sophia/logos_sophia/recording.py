"""One Rerun recording per goal, laid out for a viewer.

- ``world/…`` on the ``execution`` timeline: the executed world at talos's frame rate (every body
  with its boxes: table, bin, blocks, the gripper and its fingers) and the gripper's path;
- ``rehearsal/<plan>/…`` on the ``rehearsal`` timeline: each rehearsed plan's world the same way;
- ``plans/<plan>``: each plan as a graph (steps, causal links to the goal, orderings) when it is made;
- ``…/steps``: each step's span (a log line where it starts and where it ends, with the facts
  observed) and the index of the step running, as a plot;
- ``log``: every progress event, on the ``event`` sequence and at the world's time.

Times are simulated seconds. A blueprint opens the recording with the execution in 3D beside the
rehearsals, the plan graph and the log.
"""

from __future__ import annotations

import threading
from pathlib import Path

from logos_shared.messages.sophia import Progress
from logos_shared.plans import GOAL, Plan
from logos_shared.world import BodyShape, Motion, StepOutcome

EXECUTION = "execution"
REHEARSAL = "rehearsal"
WORLD = "world"


def rehearsal_branch(plan_id: str) -> str:
    """Where a plan's rehearsal goes (on the ``rehearsal`` timeline)."""
    return f"{REHEARSAL}/{plan_id[:8]}"


def _xyzw(q) -> list[float]:
    return [float(q[1]), float(q[2]), float(q[3]), float(q[0])]


def _rgba8(rgba) -> list[int]:
    return [int(round(255 * float(c))) for c in rgba]


class GoalRecording:
    """Writes ``goal-<…>.rrd`` as the goal goes; safe to call from several threads."""

    def __init__(self, path: Path, goal_id: str) -> None:
        import rerun as rr
        import rerun.blueprint as rrb

        self._rr = rr
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = rr.RecordingStream("logos", recording_id=goal_id)
        self._stream.save(str(path))
        self._stream.send_blueprint(rrb.Blueprint(
            rrb.Horizontal(
                rrb.Vertical(rrb.Spatial3DView(name="execution", origin=WORLD),
                             rrb.TimeSeriesView(name="step running", origin=f"{WORLD}/steps"), row_shares=[4, 1]),
                rrb.Vertical(rrb.Spatial3DView(name="rehearsals", origin=REHEARSAL),
                             rrb.GraphView(name="plans", origin="plans"),
                             rrb.TextLogView(name="log", origin="/"), row_shares=[3, 2, 2]),
                column_shares=[3, 2]),
            rrb.TimePanel(timeline=EXECUTION),
            collapse_panels=False,
        ))
        self._lock = threading.Lock()
        self._log_seq = 0
        self._described: set[str] = set()
        self._paths: dict[str, list[list[float]]] = {}
        self._now: dict[str, float] = {EXECUTION: 0.0}
        self._steps: dict[str, int] = {}

    @staticmethod
    def _timeline(branch: str) -> str:
        return EXECUTION if branch == WORLD else REHEARSAL

    def _log(self, path: str, entity, static: bool = False) -> None:
        self._stream.log(path, entity, static=static)

    def _describe(self, branch: str, shapes: tuple[BodyShape, ...]) -> None:
        """Each body's boxes once per branch; bodies that do not move get their pose too."""
        rr = self._rr
        if branch in self._described:
            return
        self._described.add(branch)
        for shape in shapes:
            where = f"{branch}/bodies/{shape.name}"
            self._log(where, rr.Boxes3D(
                half_sizes=[b.half_size for b in shape.boxes], centers=[b.center for b in shape.boxes],
                quaternions=[rr.Quaternion(xyzw=_xyzw(b.quaternion)) for b in shape.boxes],
                colors=[_rgba8(b.rgba) for b in shape.boxes], fill_mode="solid"), static=True)
            if not shape.moving:
                self._log(where, rr.Transform3D(translation=shape.pose.position,
                                                quaternion=rr.Quaternion(xyzw=_xyzw(shape.pose.quaternion))),
                          static=True)

    def motion(self, branch: str, motion: Motion) -> None:
        """A step's frames: every moving body's pose at each frame, and the gripper's path so far."""
        rr = self._rr
        timeline = self._timeline(branch)
        with self._lock:
            self._describe(branch, motion.shapes)
            path = self._paths.setdefault(branch, [])
            self._stream.reset_time()
            for i, (t, poses) in enumerate(zip(motion.times, motion.frames)):
                self._stream.set_time(timeline, duration=t)
                for body, pose in zip(motion.bodies, poses):
                    self._log(f"{branch}/bodies/{body}", rr.Transform3D(
                        translation=pose.position, quaternion=rr.Quaternion(xyzw=_xyzw(pose.quaternion))))
                if i < len(motion.tool):
                    path.append(list(motion.tool[i]))
                    self._log(f"{branch}/gripper_path", rr.LineStrips3D([path], colors=[[250, 200, 40]]))
            if branch == WORLD and motion.times:
                self._now[EXECUTION] = max(self._now[EXECUTION], motion.times[-1])

    def step(self, branch: str, outcome: StepOutcome, index: int | None = None) -> None:
        """A step's span on the branch's timeline: where it started, where it ended, what was observed.
        ``index``: its place in its plan (by default, its place among the branch's steps so far)."""
        rr = self._rr
        if index is None:
            index = self._steps[branch] = self._steps.get(branch, -1) + 1
        end = outcome.observed.time  # after a disturbance that followed the step, its end
        moved = outcome.motion.times if outcome.motion is not None else ()
        start = moved[0] if moved else end - outcome.sim_duration
        name = f"step {index} {outcome.step.schema}({', '.join(outcome.step.args)})"
        facts = ", ".join(map(str, outcome.observed.facts))
        with self._lock:
            self._stream.reset_time()
            self._stream.set_time(self._timeline(branch), duration=start)
            self._log(f"{branch}/steps", rr.TextLog(f"{name} starts", level="INFO"))
            self._log(f"{branch}/steps/running", rr.Scalars(float(index)))
            self._stream.set_time(self._timeline(branch), duration=end)
            if outcome.success:
                self._log(f"{branch}/steps", rr.TextLog(
                    f"{name} done in {outcome.sim_duration:.2f} s; observed: {facts}", level="INFO"))
            else:
                why = outcome.failure.describe() if outcome.failure is not None else "failed"
                self._log(f"{branch}/steps", rr.TextLog(f"{name} failed: {why}; observed: {facts}", level="ERROR"))
            self._log(f"{branch}/steps/running", rr.Scalars(float(index)))

    def plan(self, plan_id: str, plan: Plan) -> None:
        """The plan as a graph, when it is made: its steps, the goal, causal links and orderings."""
        rr = self._rr
        goal = f"{plan_id[:8]}:goal"
        ids = [f"{plan_id[:8]}:{s.index}" for s in plan.steps]
        edges = {(ids[o.before], ids[o.after]) for o in plan.precedes}
        edges |= {(ids[link.producer], goal) for link in plan.causal_links
                  if link.consumer == GOAL and link.producer >= 0}
        with self._lock:
            self._at_now()
            self._log(f"plans/{plan_id[:8]}", rr.GraphNodes(ids + [goal], labels=[
                f"{s.index}: {s.signature}" for s in plan.steps] + ["goal"]))
            self._log(f"plans/{plan_id[:8]}", rr.GraphEdges(sorted(edges), graph_type="directed"))

    def progress(self, event: Progress) -> None:
        """A progress event in the log, in order and at the world's time."""
        rr = self._rr
        with self._lock:
            self._at_now()
            level = "ERROR" if event.stage in ("failed", "mismatch") else "INFO"
            self._log("log", rr.TextLog(f"[{event.stage}] {event.message}", level=level))

    def seen(self, time: float) -> None:
        """The executed world was observed at ``time``: later events are logged there."""
        with self._lock:
            self._now[EXECUTION] = max(self._now[EXECUTION], time)

    def _at_now(self) -> None:
        self._stream.reset_time()
        self._log_seq += 1
        self._stream.set_time("event", sequence=self._log_seq)
        self._stream.set_time(EXECUTION, duration=self._now[EXECUTION])

    def close(self) -> None:
        with self._lock:
            self._stream.flush()
            self._stream.disconnect()
