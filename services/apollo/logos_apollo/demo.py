"""`logos demo`: the pick-and-place scenarios end to end, through all six processes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from logos_apollo.client import GoalFollower, parse_goal
from logos_apollo.domains import load_checked
from logos_apollo.output import Output
from logos_apollo.supervisor import Supervisor, stop_pid
from logos_shared.bus import Bus
from logos_shared.config import Config
from logos_shared.domain import Goal
from logos_shared.errors import LogosError
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import sophia, talos
from logos_shared.topology import service

OBSTACLE_UUID = "6f1d2c3b-4a5e-4f60-8b7c-9d0e1f2a3b4c"
GOAL_TIMEOUT_S = 120.0


@dataclass
class Scenario:
    name: str
    summary: str
    request: str
    formal: str
    expect_achieved: bool = True
    step_delay_s: float = 0.0
    domain: str = "pick_and_place"


SCENARIOS = {
    s.name: s for s in (
        Scenario("pick-and-place", "the seed scenario", "put the red block in the bin", "in(red_block, target_bin)"),
        Scenario("obstacle", "a tall obstacle between block and bin: the direct move collides in rehearsal",
                 "put the red block in the bin", "in(red_block, target_bin)"),
        Scenario("surprise", "the block is pushed elsewhere on the table between two steps",
                 "put the red block in the bin", "in(red_block, target_bin)", step_delay_s=1.0),
        Scenario("impossible", "a goal no process can cause", "put the table in the bin",
                 "in(table, target_bin)", expect_achieved=False),
        Scenario("service-down", "talos stops mid-plan, then comes back", "put the red block in the bin",
                 "in(red_block, target_bin)", expect_achieved=False, step_delay_s=1.0),
    )
}


class Demo:
    """Runs one scenario and prints its stages as they happen."""

    def __init__(self, config: Config, out: Output, use_language: bool = True) -> None:
        self.config = config
        self.out = out
        self.use_language = use_language
        self.supervisor = Supervisor(config)

    # set-up ------------------------------------------------------------------------------------
    def ensure_running(self) -> None:
        running = {c.name for c in self.supervisor.running_components()}
        if {"router", "hcg-store", "validator", "talos", "sophia"} <= running:
            return
        if running:
            self.out.say("[yellow]part of LOGOS is running; restarting it[/]")
            self.supervisor.down()
        self.out.say("starting LOGOS (Neo4j, the Zenoh router and the services) …")
        self.supervisor.up(lambda c: self.out.say(f"  started {c.name}"))

    def prepare(self, bus: Bus, scenario: Scenario) -> None:
        loaded = load_checked(bus, scenario.domain, reason="demo: ontology load")
        self.out.say(f"ontology and {loaded.name} scene loaded ({loaded.reply.nodes_written} nodes), "
                     f"checked against talos's {len(loaded.checked.skills)} skills")
        self._set_obstacle(bus, scenario.name == "obstacle", loaded.change)
        obs = bus.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
        self.out.say("talos built the world from the HCG: " + ", ".join(sorted(obs.state.poses)))

    def _set_obstacle(self, bus: Bus, present: bool, domain: GraphChange) -> None:
        concept = next(n.uuid for n in domain.upsert_nodes
                       if "Concept" in n.labels and n.properties.get("name") == "Obstacle")
        if present:
            wall = NodeRecord(OBSTACLE_UUID, ("Entity",), {
                "name": "pillar", "description": "A tall pillar standing between the red block and the bin.",
                "position_x": 0.025, "position_y": -0.025, "position_z": 0.525,
                "size_x": 0.08, "size_y": 0.08, "size_z": 0.25, "colour": "grey",
            })
            change = GraphChange(upsert_nodes=(wall,), upsert_rels=(RelRecord("IS_A", OBSTACLE_UUID, concept),))
            self.out.say("placed a 25 cm pillar between the red block and the bin")
        else:
            try:
                bus.call(hcg.GET_NODE, hcg.GetNode(uuid=OBSTACLE_UUID))
            except LogosError:
                return
            change = GraphChange(delete_nodes=(OBSTACLE_UUID,),
                                 delete_rels=(RelRecord("IS_A", OBSTACLE_UUID, concept),))
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason="demo: obstacle"), timeout=30)
        if isinstance(reply, hcg.Rejected):
            raise LogosError(f"the obstacle change was rejected: {reply.violations[0].message}")

    def goal_for(self, bus: Bus, scenario: Scenario) -> Goal:
        if self.use_language and bus.alive("hermes"):
            from logos_apollo.language import understand

            goal = understand(bus, scenario.request, self.out)
            if goal is not None:
                return goal
        self.out.say(f"goal (formal): {scenario.formal}")
        return parse_goal(scenario.formal)

    # running -----------------------------------------------------------------------------------
    def run(self, scenario: Scenario) -> bool:
        self.ensure_running()
        with Bus(self.config.bus) as bus:
            self.prepare(bus, scenario)
            self.out.say(f'[bold]scenario {scenario.name}[/]: {scenario.summary}')
            self.out.say(f'request: "{scenario.request}"')
            goal = self.goal_for(bus, scenario)
            disturb = self._disturbance(bus, scenario)
            outcome = self._follow(bus, goal, scenario, disturb)
            if scenario.name == "service-down":
                return self._after_talos_restart(bus, goal, outcome)
            return outcome == "achieved" if scenario.expect_achieved else outcome == "failed"

    def _follow(self, bus: Bus, goal: Goal, scenario: Scenario, disturb) -> str:
        outcome = "unknown"
        with GoalFollower(bus) as follower:
            goal_id = follower.achieve(goal, request=scenario.request, step_delay_s=scenario.step_delay_s)
            self.out.data({"goal_id": goal_id})
            for event in follower.events(GOAL_TIMEOUT_S):
                self.show(event)
                if event.stage in ("achieved", "failed"):
                    outcome = event.stage
                if disturb is not None:
                    disturb(event)
        return outcome

    def show(self, event: sophia.Progress) -> None:
        self.out.data(event)
        style = {"failed": "bold red", "mismatch": "yellow", "achieved": "bold green", "imagined": "cyan"}
        colour = style.get(event.stage, "white")
        text = event.message
        if event.stage == "executed" and event.facts:
            text += "\n    observed: " + ", ".join(map(str, event.facts))
        if event.stage == "state" and event.facts:
            text += ": " + ", ".join(map(str, event.facts))
        self.out.say(f"[{colour}]{event.stage:>10}[/] {text}")

    def _disturbance(self, bus: Bus, scenario: Scenario) -> Callable | None:
        if scenario.name == "surprise":
            done = []

            def push(event: sophia.Progress) -> None:
                # when the gripper has just reached the red block, push the block away from it
                reached = event.message.startswith("MoveToPreGrasp(") and "red_block): done" in event.message
                if event.stage == "executed" and reached and not done:
                    done.append(True)
                    obs = bus.call(talos.PUSH, talos.Push(body="red_block", displacement=(0.12, 0.0)), timeout=30)
                    pose = obs.state.poses["red_block"].position
                    self.out.say(f"[yellow]  surprise:[/] pushed the red block to ({pose[0]:.2f}, {pose[1]:.2f})")
            return push
        if scenario.name == "service-down":
            done = []

            def stop_talos(event: sophia.Progress) -> None:
                if event.stage == "executed" and event.step == 0 and not done:
                    done.append(True)
                    for comp in self.supervisor.running_components():
                        if comp.name == "talos":
                            stop_pid(comp.pid, comp.marker)
                            self.out.say("[yellow]  talos stopped[/]")
            return stop_talos
        return None

    def _after_talos_restart(self, bus: Bus, goal: Goal, outcome: str) -> bool:
        if outcome != "failed":
            self.out.error("sophia did not report the failure of talos")
            return False
        self.supervisor.restart_service(service("talos"), bus)
        self.out.say("talos restarted")
        bus.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
        again = self._follow(bus, goal, SCENARIOS["pick-and-place"], None)
        return again == "achieved"

