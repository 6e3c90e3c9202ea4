"""The talos process: the one simulated world on the bus.

It owns a single `World`. Executed steps and pushes change it and are published on ``world/states``;
simulated plans run on a scratch copy of its state and leave it bit-identical (the final imagined
state of each rollout is published too). Handlers run on the bus's worker pool, so every use of the
world holds one lock: requests are served one at a time, in arrival order.

Recordings: unless ``LOGOS_TALOS_RECORD=0``, each episode (from a scene load or a reset to the next)
is recorded to ``<home>/recordings/talos-<timestamp>.rrd``, with the executed world under ``world/``
and every imagined rollout under ``imagined/<rollout_id>/``. A file is opened when the episode first
moves, so resets alone leave no empty files.
"""

from __future__ import annotations

import itertools
import logging
import os
import signal
import sys
import threading
from datetime import datetime, timezone
from typing import TYPE_CHECKING

import msgspec

from logos_shared.errors import BadRequest, LogosError, NotFound, Unavailable
from logos_shared.messages import hcg_store as hmsg
from logos_shared.messages import talos as msg
from logos_shared.node import Node, run_node
from logos_shared.world import RolloutResult, SceneSpec, Step
from logos_talos.motion import MotionSampler
from logos_talos.scenarios import default_scene
from logos_talos.placement import placement_problems
from logos_talos.scene_from_graph import graph_scene, scene_entities
from logos_talos.sensing import body_poses
from logos_talos.skills import NoSkills, check_domain, skills_for
from logos_talos.world import World, each_tick

if TYPE_CHECKING:
    from logos_talos.recording import Recorder

log = logging.getLogger("logos.talos")

RECORD_ENV = "LOGOS_TALOS_RECORD"


def recording_enabled(environ: dict[str, str] | None = None) -> bool:
    """Recording is on unless ``LOGOS_TALOS_RECORD`` is 0, false, no or off."""
    value = (environ if environ is not None else os.environ).get(RECORD_ENV, "1")
    return value.strip().lower() not in ("0", "false", "no", "off")


class TalosNode(Node):
    """Owns the simulated world: executes and rehearses steps, observes, loads scenes, applies pushes."""

    service = msg.SERVICE

    def on_configure(self) -> None:
        self._lock = threading.Lock()
        self._rollouts = itertools.count(1)
        self._record = recording_enabled()
        self._recorder: Recorder | None = None
        self._recordings = self.config.home_path / "recordings"
        self.world = World(default_scene())
        self._armed: msg.Disturb | None = None
        self._stopping = False
        self.serve(msg.EXECUTE, self._execute)
        self.serve(msg.SIMULATE, self._simulate)
        self.serve(msg.OBSERVE, self._observe)
        self.serve(msg.RESET, self._reset)
        self.serve(msg.LOAD_SCENE, self._load_scene)
        self.serve(msg.PUSH, self._push)
        self.serve(msg.CHECK_DOMAIN, self._check_domain)
        self.serve(msg.DISTURB, self._disturb)

    def on_cleanup(self) -> None:
        lock = getattr(self, "_lock", None)
        if lock is None:
            return
        with lock:
            self._close_recording()

    def health_detail(self) -> dict[str, str]:
        world, recorder = self.world, self._recorder
        scene = world.scene
        return {
            "time": f"{world.time:.3f}",
            "blocks": ",".join(b.name for b in scene.blocks),
            "bins": ",".join(b.name for b in scene.bins),
            "obstacles": ",".join(o.name for o in scene.obstacles),
            "bodies": ",".join(b.name for b in scene.bodies),
            "recording": str(recorder.path) if recorder is not None else ("on" if self._record else "off"),
        }

    # ---------------------------------------------------------------------------- recording

    def _recording(self) -> Recorder | None:
        """The episode's recorder, opened on first use; None when recording is off or failed."""
        if not self._record:
            return None
        if self._recorder is None:
            try:
                from logos_talos.recording import Recorder

                stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S.%fZ")
                path = self._recordings / f"talos-{stamp}.rrd"
                self._recorder = Recorder(path, app_id="logos-talos")
                self._recorder.log_state(self.world.layout, self.world.data, "world")
                log.info("recording to %s", path)
            except Exception:
                log.exception("cannot record; going on without recordings")
                self._record = False
                self._recorder = None
        return self._recorder

    def _flush(self, recorder: Recorder | None) -> None:
        if recorder is not None:
            try:
                recorder.stream.flush()
            except Exception:
                log.exception("flushing the recording failed")

    def _close_recording(self) -> None:
        recorder, self._recorder = self._recorder, None
        if recorder is not None:
            try:
                recorder.close()
            except Exception:
                log.exception("closing the recording failed")

    # ---------------------------------------------------------------------------- handlers

    def _up(self) -> None:
        """Refuse work once an armed ``stop`` disturbance has fired."""
        if self._stopping:
            raise Unavailable("talos is going down (a scenario disturbance stopped it)", service=msg.SERVICE)

    def _execute(self, req: msg.Execute) -> msg.Executed:
        with self._lock:
            self._up()
            recorder = self._recording()
            sampler = self._sampler() if req.motion else None
            tick = each_tick(self._frames(req.step), sampler.tick if sampler is not None else None)
            outcome = self.world.execute(req.step, recorder=recorder, tick=tick)
            armed = self._armed
            if armed is not None and armed.after.matches(req.step):
                self._armed = None
                outcome = self._fire(armed, outcome, recorder, tick)
            if sampler is not None:  # the step's frames, and those of a push right after it
                outcome = msgspec.structs.replace(outcome, motion=sampler.cut(float("-inf"), float("inf")))
            self._flush(recorder)
            # published under the lock, so events come in the order the steps ran
            self.bus.publish(msg.WORLD_STATES, msg.WorldSample(
                state=outcome.observed, source="executed", step=outcome.step, success=outcome.success))
        return msg.Executed(outcome=outcome)

    def _sampler(self) -> MotionSampler:
        """Frames of the world from now on (the first one now), for a step's `Motion`."""
        sampler = MotionSampler(self.world.layout)
        sampler.sample(self.world.data)
        return sampler

    def _frames(self, step: Step):
        """A per-control-period callback that publishes the moving world on ``world/frames``."""
        layout, period, last = self.world.layout, 1.0 / msg.FRAME_RATE, [float("-inf")]

        def tick(data) -> None:
            if data.time - last[0] >= period - 1e-9:
                last[0] = float(data.time)
                self.bus.publish(msg.WORLD_FRAMES, msg.WorldFrame(
                    time=last[0], poses=body_poses(layout, data), gripper_opening=layout.opening(data),
                    tool_position=tuple(float(v) for v in layout.tool(data)), step=step))

        return tick

    def _fire(self, armed: msg.Disturb, outcome, recorder, tick):
        """Apply an armed disturbance right after its step; the outcome observes the disturbed world."""
        if armed.stop:
            log.info("stopping after %s, as a scenario disturbance asked", outcome.step)
            self._stopping = True  # from here on every request is refused
            # the signal stops the node as `logos down` would; the short wait lets this reply go out first
            threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGTERM)).start()
            return outcome
        push = armed.push
        state = self.world.apply_push(push.body, force=push.force, displacement=push.displacement,
                                      duration_s=push.duration_s, max_force=push.max_force,
                                      settle_s=push.settle_s, recorder=recorder, tick=tick)
        self.bus.publish(msg.WORLD_STATES, msg.WorldSample(state=state, source="pushed"))
        return msgspec.structs.replace(outcome, observed=state)

    def _disturb(self, req: msg.Disturb) -> msg.Armed:
        if req.push is not None and req.stop:
            raise BadRequest("give at most one of push and stop", path="$.push")
        armed = req.push is not None or req.stop
        with self._lock:
            self._up()
            if req.push is not None:
                self._check_push(req.push)
            self._armed = req if armed else None
        return msg.Armed(after=req.after, armed=armed)

    def _check_push(self, push: msg.Push) -> None:
        if (push.force is None) == (push.displacement is None):
            raise BadRequest("give exactly one of displacement or force", path="$.displacement")
        if push.body not in self.world.layout.blocks:
            raise NotFound(f"{push.body!r} is not a block of the scene; blocks: "
                           f"{', '.join(b.name for b in self.world.scene.blocks)}", name=push.body)

    def _simulate(self, req: msg.Simulate) -> msg.Simulated:
        with self._lock:
            self._up()
            recorder = self._recording()
            rollout_id = req.rollout_id or f"r{next(self._rollouts)}"
            sampler = self._sampler() if req.motion else None
            result = self.world.simulate(req.steps, recorder=recorder, rollout_id=rollout_id,
                                         tick=sampler.tick if sampler else None)
            if sampler is not None:
                result = _with_motion(result, sampler)
            self._flush(recorder)
            if result.outcomes:
                last = result.outcomes[-1]
                self.bus.publish(msg.WORLD_STATES, msg.WorldSample(
                    state=last.observed, source="imagined", step=last.step, success=result.success,
                    rollout_id=result.rollout_id))
        return msg.Simulated(result=result)

    def _observe(self, _: msg.Observe) -> msg.Observation:
        with self._lock:
            self._up()
            return msg.Observation(state=self.world.observe())

    def _reset(self, _: msg.Reset) -> msg.Observation:
        with self._lock:
            self._close_recording()
            return msg.Observation(state=self.world.reset())

    def _load_scene(self, req: msg.LoadScene) -> msg.Observation:
        if req.from_hcg == (req.scene is not None):
            raise BadRequest("give either a scene or from_hcg=true, not both and not neither", path="$.scene")
        ignored: tuple[str, ...] = ()
        if req.from_hcg:
            scene, ignored = self._scene_from_hcg()
        else:
            scene = req.scene
        return self.load(scene, ignored)

    def load(self, scene: SceneSpec, ignored: tuple[str, ...] = ()) -> msg.Observation:
        """Replace the world by ``scene`` in its initial state (a new episode)."""
        try:
            world = World(scene)  # built outside the lock: the current world serves on meanwhile
        except ValueError as exc:
            raise BadRequest(f"the scene cannot be built: {exc}") from exc
        with self._lock:
            self._close_recording()
            self.world = world
            state = world.observe()
        log.info("loaded a %s scene of %d blocks, %d bins, %d obstacles, %d domain bodies%s", scene.domain,
                 len(scene.blocks), len(scene.bins), len(scene.obstacles), len(scene.bodies),
                 f"; left out: {'; '.join(ignored)}" if ignored else "")
        return msg.Observation(state=state, scene=world.scene, ignored=ignored, entities=scene_entities(world.scene))

    def _scene_from_hcg(self) -> tuple[SceneSpec, tuple[str, ...]]:
        try:
            graph = self.bus.call(hmsg.GET_ENTITIES, hmsg.GetEntities())
        except Unavailable as exc:
            raise Unavailable(f"cannot build the scene from the graph: hcg-store is unavailable ({exc})",
                              service=hmsg.SERVICE) from exc
        except LogosError as exc:
            raise Unavailable(f"cannot build the scene from the graph: hcg-store failed ({exc})",
                              service=hmsg.SERVICE) from exc
        built = graph_scene(graph.nodes, graph.rels)
        return built.scene, built.ignored

    def _check_domain(self, req: msg.CheckDomain) -> msg.DomainChecked:
        try:
            skills = skills_for(req.domain)
        except NoSkills as exc:
            return msg.DomainChecked(domain=req.domain, problems=(str(exc),))
        problems = check_domain(req.model, skills, req.source or f"the domain {req.domain}")
        if req.scene_nodes:
            problems += self._scene_problems(req)
        return msg.DomainChecked(domain=req.domain, problems=tuple(problems), skills=tuple(sorted(skills.skills)),
                                 sensors=tuple(sorted(skills.sensors)))

    @staticmethod
    def _scene_problems(req: msg.CheckDomain) -> list[str]:
        """What keeps the domain's default scene from being built, each naming its file and body."""
        source = req.scene_source or "the domain's scene"
        try:
            scene, ignored = graph_scene(req.scene_nodes, req.scene_rels, domain=req.domain)
        except BadRequest as exc:
            return [f"{source}: {exc.message}"]
        unbuilt = [f"{source}: entity {line} (no body kind in logos_talos.skills.{req.domain})" for line in ignored]
        return unbuilt + [f"{source}: {problem}" for problem in placement_problems(scene)]

    def _push(self, req: msg.Push) -> msg.Observation:
        with self._lock:
            self._up()
            self._check_push(req)
            recorder = self._recording()
            state = self.world.apply_push(req.body, force=req.force, displacement=req.displacement,
                                          duration_s=req.duration_s, max_force=req.max_force,
                                          settle_s=req.settle_s, recorder=recorder)
            self._flush(recorder)
            self.bus.publish(msg.WORLD_STATES, msg.WorldSample(state=state, source="pushed"))
        return msg.Observation(state=state)


def _with_motion(result: RolloutResult, sampler: MotionSampler) -> RolloutResult:
    """The rollout with each step's frames: from the end of the step before it to its own end."""
    outcomes, start = [], float("-inf")
    for outcome in result.outcomes:
        end = outcome.observed.time
        outcomes.append(msgspec.structs.replace(outcome, motion=sampler.cut(start, end)))
        start = end
    return msgspec.structs.replace(result, outcomes=tuple(outcomes))


def main() -> int:
    return run_node(TalosNode)


if __name__ == "__main__":
    sys.exit(main())
