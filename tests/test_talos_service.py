"""talos as its own OS process: steps executed and rehearsed over the bus, typed failures and errors,
scenes loaded from messages and from hcg-store, world states published as events."""

from __future__ import annotations

import subprocess
import sys
import threading

import msgspec
import pytest
from conftest import ServiceProcess, _wait_present
from support.waiting import wait_subscribed

from logos_shared.errors import BadRequest, NotFound, Unavailable
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import talos
from logos_shared.messages.base import Endpoint, Message
from logos_shared.ontology import default_domain_path, load_domain
from logos_shared.world import BlockSpec, Collision, InvalidStep, Pose, Step, UnknownEntity
from logos_talos.scenarios import default_scene, pick_and_place, wall_scene

CALL = 60.0  # seconds: a rollout of the whole plan is a few seconds of CPU on a busy machine


@pytest.fixture(scope="module")
def talos_proc(config, router):
    """One talos process for the module (recording on, as by default)."""
    proc = ServiceProcess(["-m", "logos_talos.node"], config.home_path / "logs" / "talos.log")
    _wait_present(config, talos.SERVICE, proc, 90)
    yield proc
    assert proc.stop() == 0, proc.log.read_text()


@pytest.fixture()
def world(bus, talos_proc):
    """The bus, with talos holding the default scene in its initial state."""
    bus.call(talos.LOAD_SCENE, talos.LoadScene(scene=default_scene()), timeout=CALL)
    return bus


def execute(bus, step: Step):
    return bus.call(talos.EXECUTE, talos.Execute(step=step), timeout=CALL).outcome


def observe(bus):
    return bus.call(talos.OBSERVE, talos.Observe(), timeout=CALL).state


def simulate(bus, steps, rollout_id: str = ""):
    return bus.call(talos.SIMULATE, talos.Simulate(steps=tuple(steps), rollout_id=rollout_id), timeout=CALL).result


class Collector:
    """WorldSample events received on ``world/states``."""

    def __init__(self) -> None:
        self.samples: list[talos.WorldSample] = []
        self._cond = threading.Condition()

    def __call__(self, sample: talos.WorldSample) -> None:
        with self._cond:
            self.samples.append(sample)
            self._cond.notify_all()

    def wait(self, n: int, timeout: float = 10.0) -> list[talos.WorldSample]:
        with self._cond:
            assert self._cond.wait_for(lambda: len(self.samples) >= n, timeout), self.samples
            return list(self.samples)


def test_pick_and_place_over_the_bus_puts_the_block_in_the_bin(world):
    start = observe(world)
    assert start.holds("on(red_block, table)") and start.holds("arm_at(gripper, home)")
    for step in pick_and_place():
        outcome = execute(world, step)
        assert outcome.success, (str(step), outcome.failure)
        assert outcome.step == step
    final = observe(world)
    assert final == outcome.observed
    assert final.holds(Fact("in", ("red_block", "target_bin")))
    assert not final.holds("on(red_block, table)") and final.holds("gripper_empty(gripper)")
    bin_spec = default_scene().bins[0]
    hx, hy = bin_spec.inner_half_extents
    x, y, z = final.poses["red_block"].position
    bx, by, bz = bin_spec.pose.position
    assert abs(x - bx) < hx and abs(y - by) < hy and bz < z < bin_spec.rim_z


def test_simulate_succeeds_and_leaves_the_world_unchanged(world):
    execute(world, pick_and_place()[0])  # not from the initial state only
    before = observe(world)
    result = simulate(world, pick_and_place()[1:], rollout_id="rehearsal")
    assert result.success and result.first_failure_index is None and result.rollout_id == "rehearsal"
    assert len(result.outcomes) == 3
    assert result.outcomes[-1].observed.holds("in(red_block, target_bin)")
    after = observe(world)
    assert after == before  # time, poses, contacts, facts: all exactly the same
    assert after.poses["red_block"].position == before.poses["red_block"].position
    assert not after.holds("in(red_block, target_bin)")
    # A rollout without an id gets one.
    assert simulate(world, pick_and_place()[1:2]).rollout_id


def test_obstacle_scene_collides_on_the_direct_move_and_the_waypoint_clears_it(world):
    loaded = world.call(talos.LOAD_SCENE, talos.LoadScene(scene=wall_scene()), timeout=CALL)
    assert loaded.scene == wall_scene() and loaded.ignored == ()
    assert "wall" in loaded.state.poses
    direct = simulate(world, pick_and_place())
    assert not direct.success and direct.first_failure_index == 2
    failure = direct.outcomes[2].failure
    assert isinstance(failure, Collision) and failure.with_body == "wall"
    assert direct.outcomes[2].step.schema == "MoveToPlace"
    around = simulate(world, pick_and_place(via_waypoint=True))
    assert around.success, [o.failure for o in around.outcomes]
    assert around.outcomes[-1].observed.holds("in(red_block, target_bin)")
    assert observe(world) == loaded.state


def test_unknown_schema_or_entity_is_a_typed_failure_and_changes_nothing(world):
    before = observe(world)
    fly = execute(world, Step("Fly", ("gripper", "home")))
    assert not fly.success and isinstance(fly.failure, InvalidStep) and "Fly" in fly.failure.reason
    ghost = execute(world, Step("Grasp", ("gripper", "purple_block", "table")))
    assert not ghost.success and ghost.failure == UnknownEntity("purple_block")
    rollout = simulate(world, [Step("MoveToPreGrasp", ("gripper", "home", "unicorn"))])
    assert not rollout.success and rollout.outcomes[0].failure == UnknownEntity("unicorn")
    assert observe(world) == before


class BadArgs(msgspec.Struct, frozen=True):
    schema: str
    args: int


class MistypedExecute(Message, tag="execute"):
    step: BadArgs


def test_malformed_payloads_get_a_bad_request_naming_the_field(world):
    wrong = Endpoint(talos.SERVICE, "execute", MistypedExecute, talos.Executed)
    with pytest.raises(BadRequest) as info:
        world.call(wrong, MistypedExecute(step=BadArgs(schema="Grasp", args=3)), timeout=CALL)
    assert info.value.detail["path"] == "$.step.args"
    # A scene that breaks a constraint is refused when it is decoded, before any world is built.
    weightless = BlockSpec(name="feather", pose=Pose((0.0, 0.0, 0.42)), mass=0.0)
    scene = msgspec.structs.replace(default_scene(), blocks=(weightless,))
    with pytest.raises(BadRequest) as info:
        world.call(talos.LOAD_SCENE, talos.LoadScene(scene=scene), timeout=CALL)
    assert info.value.detail["path"] == "$.scene.blocks[0].mass"
    glassy = BlockSpec(name="glassy", pose=Pose((0.0, 0.0, 0.42)), friction=(0.0, 0.01, 0.0001))
    with pytest.raises(BadRequest) as info:
        world.call(talos.LOAD_SCENE, talos.LoadScene(scene=msgspec.structs.replace(scene, blocks=(glassy,))),
                   timeout=CALL)
    assert info.value.detail["path"] == "$.scene.blocks[0].friction[0]"
    unrated = msgspec.structs.replace(scene, blocks=(), gripper=msgspec.structs.replace(scene.gripper, payload=0.0))
    with pytest.raises(BadRequest) as info:
        world.call(talos.LOAD_SCENE, talos.LoadScene(scene=unrated), timeout=CALL)
    assert info.value.detail["path"] == "$.scene.gripper.payload"
    with pytest.raises(BadRequest, match="either a scene or from_hcg"):
        world.call(talos.LOAD_SCENE, talos.LoadScene(), timeout=CALL)
    with pytest.raises(BadRequest, match="exactly one of displacement or force"):
        world.call(talos.PUSH, talos.Push(body="red_block"), timeout=CALL)
    with pytest.raises(NotFound) as info:
        world.call(talos.PUSH, talos.Push(body="table", displacement=(0.1, 0.0)), timeout=CALL)
    assert info.value.detail == {"name": "table"}
    # The world is still the default scene's, and still serves.
    assert {"red_block", "blue_block", "green_block"} <= set(observe(world).poses)


def start_x(block: str) -> float:
    """The x coordinate of a block in the default scene."""
    return next(b for b in default_scene().blocks if b.name == block).pose.position[0]


def test_world_samples_follow_executed_steps_and_pushes(world):
    got = Collector()
    with world.subscribe(talos.WORLD_STATES, got):
        wait_subscribed(world.config, talos.WORLD_STATES)
        outcome = execute(world, pick_and_place()[0])
        (sample,) = got.wait(1)
        assert sample.source == "executed" and sample.step == pick_and_place()[0] and sample.success
        assert sample.state == outcome.observed
        simulate(world, pick_and_place()[1:2], rollout_id="peek")
        imagined = got.wait(2)[1]
        assert imagined.source == "imagined" and imagined.rollout_id == "peek"
        assert imagined.state.holds("holding(gripper, red_block)")
        pushed = world.call(talos.PUSH, talos.Push(body="blue_block", displacement=(0.05, 0.0)), timeout=CALL)
        last = got.wait(3)[2]
        assert last.source == "pushed" and last.state == pushed.state
    x0 = start_x("blue_block")
    assert pushed.state.poses["blue_block"].position[0] == pytest.approx(x0 + 0.05, abs=0.01)


def test_the_moving_world_is_published_frame_by_frame_while_a_step_executes(world):
    got = Collector()
    with world.subscribe(talos.WORLD_FRAMES, got):
        wait_subscribed(world.config, talos.WORLD_FRAMES)
        start = observe(world)
        step = pick_and_place()[0]
        outcome = execute(world, step)
        period = 1 / talos.FRAME_RATE
        frames = got.wait(int((outcome.observed.time - start.time) / period) - 1)
    times = [f.time for f in frames]
    assert times[0] == pytest.approx(start.time, abs=period)
    assert all(period - 1e-6 <= b - a < 2 * period for a, b in zip(times, times[1:])), times
    assert all(f.step == step and {"gripper", "red_block", "target_bin"} <= set(f.poses) for f in frames)
    first, last = frames[0].tool_position, frames[-1].tool_position
    assert first == pytest.approx(start.tool_position, abs=0.01)
    assert last == pytest.approx(outcome.observed.tool_position, abs=0.02) and last != first


def test_reset_returns_to_the_initial_state_and_recordings_are_written(world, config):
    initial = observe(world)
    execute(world, pick_and_place()[0])
    assert observe(world) != initial
    reset = world.call(talos.RESET, talos.Reset(), timeout=CALL).state
    assert reset == initial
    recordings = sorted((config.home_path / "recordings").glob("talos-*.rrd"))
    assert recordings and all(p.stat().st_size > 0 for p in recordings)
    health = world.call(talos.HEALTH, talos.HEALTH.request(), timeout=CALL)
    assert health.service == "talos"
    assert set(health.detail["blocks"].split(",")) == {"red_block", "blue_block", "green_block"}


def test_scene_from_hcg_needs_hcg_store(lonely):
    world = lonely("logos_talos.node", "talos")
    before = observe(world)
    with pytest.raises(Unavailable, match="hcg-store"):
        world.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=CALL)
    assert observe(world) == before


@pytest.mark.stack
def test_scene_from_the_graph_follows_the_graph(config, hcg_services, world):
    result = subprocess.run([sys.executable, "-m", "logos_apollo.cli", "ontology", "load"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    loaded = world.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=CALL)
    assert {b.name for b in loaded.scene.blocks} == {"red_block", "blue_block", "green_block"}
    assert loaded.state.poses["blue_block"].position[:2] == pytest.approx((0.0, 0.15), abs=1e-3)
    for step in pick_and_place():
        assert execute(world, step).success, step
    assert observe(world).holds("in(red_block, target_bin)")

    domain = load_domain(default_domain_path())
    blue = next(n for n in domain.upsert_nodes if n.properties.get("name") == "blue_block" and "Entity" in n.labels)
    moved = msgspec.structs.replace(blue, properties={**blue.properties, "position_x": -0.1, "position_y": -0.05})
    try:
        committed = world.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(moved,)),
                                                      reason="move the blue block"), timeout=CALL)
        assert isinstance(committed, hcg.Committed), committed
        again = world.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=CALL)
        assert again.state.poses["blue_block"].position[:2] == pytest.approx((-0.1, -0.05), abs=1e-3)
        assert again.state.holds("on(red_block, table)")  # a new scene starts from its initial state
    finally:
        world.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(blue,)), reason="restore"),
                   timeout=CALL)


def test_recording_is_on_unless_switched_off():
    from logos_talos.node import recording_enabled

    assert recording_enabled({})
    assert recording_enabled({"LOGOS_TALOS_RECORD": "1"})
    for off in ("0", "false", "No", " off "):
        assert not recording_enabled({"LOGOS_TALOS_RECORD": off})


REACHED_RED = talos.AfterStep(schema="MoveToPreGrasp", with_args=("red_block",))


def test_an_armed_push_fires_once_right_after_the_matching_step(world):
    push = talos.Push(body="red_block", displacement=(-0.12, 0.0))  # away from the blue block
    with pytest.raises(BadRequest, match="at most one of push and stop"):
        world.call(talos.DISTURB, talos.Disturb(after=REACHED_RED, push=push, stop=True), timeout=CALL)
    with pytest.raises(NotFound):
        table = talos.Push(body="table", displacement=(0.1, 0.0))
        world.call(talos.DISTURB, talos.Disturb(after=REACHED_RED, push=table), timeout=CALL)
    armed = world.call(talos.DISTURB, talos.Disturb(after=REACHED_RED, push=push), timeout=CALL)
    assert armed.armed and armed.after == REACHED_RED
    x0 = start_x("red_block")
    # the matching step: its outcome observes the block pushed away from the gripper
    reached = execute(world, pick_and_place()[0])
    assert reached.success, reached.failure
    assert reached.observed.poses["red_block"].position[0] == pytest.approx(x0 - 0.12, abs=0.01)
    assert not reached.observed.holds("arm_at(gripper, red_block)")
    # it fired once: the world stays as the push left it
    assert observe(world).poses["red_block"].position == pytest.approx(
        reached.observed.poses["red_block"].position, abs=0.005)


def test_a_push_armed_for_another_step_or_disarmed_does_not_fire(world):
    push = talos.Push(body="red_block", displacement=(0.12, 0.0))
    other = talos.AfterStep(schema="MoveToPreGrasp", with_args=("blue_block",))
    world.call(talos.DISTURB, talos.Disturb(after=other, push=push), timeout=CALL)
    outcome = execute(world, pick_and_place()[0])
    assert outcome.success and outcome.observed.holds("arm_at(gripper, red_block)")
    world.call(talos.RESET, talos.Reset(), timeout=CALL)
    world.call(talos.DISTURB, talos.Disturb(after=REACHED_RED, push=push), timeout=CALL)
    disarmed = world.call(talos.DISTURB, talos.Disturb(after=REACHED_RED), timeout=CALL)
    assert not disarmed.armed
    outcome = execute(world, pick_and_place()[0])
    assert outcome.success and outcome.observed.holds("arm_at(gripper, red_block)")
