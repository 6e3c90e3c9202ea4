"""`logos demo`: the pick-and-place scenarios end to end, through all six processes."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

from logos_apollo.client import GoalFollower, GoalWatch, parse_goal, stored_plan
from logos_apollo.domains import load_checked
from logos_apollo.output import Output
from logos_apollo.render import progress_lines, short_id
from logos_apollo.results import GoalResult
from logos_apollo.scenes import commit_observed_state
from logos_apollo.supervisor import Supervisor
from logos_shared import records
from logos_shared.bus import Bus
from logos_shared.config import Config
from logos_shared.domain import Goal
from logos_shared.errors import LogosError
from logos_shared.graph import GraphChange
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import hermes, sophia, talos
from logos_shared.records import StoredPlan
from logos_shared.topology import service
from logos_shared.world import Step

PILLAR = records.EntityView(
    uuid="6f1d2c3b-4a5e-4f60-8b7c-9d0e1f2a3b4c", name="pillar", kind="Obstacle",
    description="A tall pillar standing between the red block and the bin.",
    position=(0.025, -0.025, 0.525), size=(0.08, 0.08, 0.25), colour="grey",
)
"""The obstacle of the obstacle scenario."""

GOAL_TIMEOUT_S = 120.0
TALOS_EXIT_TIMEOUT_S = 30.0


@dataclass
class Scenario:
    name: str
    summary: str
    request: str
    formal: str
    expect_achieved: bool = True
    disturbance: talos.Disturb | None = None
    """Armed in talos before the goal: it fires right after the step it names, whatever the timing."""
    domain: str = "pick_and_place"
    setup: str = ""
    """A formal goal achieved first, through the physics (the start the scenario needs: a tower to take apart)."""
    expect: str = ""
    """Formal facts talos's observation must show at the end, beside sophia's "achieved"."""


REACHED_RED_BLOCK = talos.AfterStep(schema="MoveToPreGrasp", with_args=("red_block",))
"""The step after which the gripper is at the red block."""


SCENARIOS = {
    s.name: s for s in (
        Scenario("pick-and-place", "the seed scenario", "put the red block in the bin", "in(red_block, target_bin)"),
        Scenario("obstacle", "a tall obstacle between block and bin: the direct move collides in rehearsal",
                 "put the red block in the bin", "in(red_block, target_bin)"),
        Scenario("surprise", "the block is pushed elsewhere on the table when the gripper has reached it",
                 "put the red block in the bin", "in(red_block, target_bin)",
                 disturbance=talos.Disturb(after=REACHED_RED_BLOCK,
                                           push=talos.Push(body="red_block", displacement=(0.12, 0.0)))),
        Scenario("tower", "the Sussman anomaly: with the green block on the red one, build red on blue on green",
                 "put the red block on the blue block and the blue block on the green block",
                 "on(red_block, blue_block); on(blue_block, green_block)",
                 setup="on(green_block, red_block)", expect="on(red_block, blue_block); on(blue_block, green_block)"),
        Scenario("fill-bin", "every block into the bin, side by side", "put all the blocks in the bin",
                 "in(red_block, target_bin); in(blue_block, target_bin); in(green_block, target_bin)",
                 expect="in(red_block, target_bin); in(blue_block, target_bin); in(green_block, target_bin)"),
        Scenario("impossible", "a goal no process can cause", "put the table in the bin",
                 "in(table, target_bin)", expect_achieved=False),
        Scenario("service-down", "talos stops mid-plan, then comes back", "put the red block in the bin",
                 "in(red_block, target_bin)", expect_achieved=False,
                 disturbance=talos.Disturb(after=talos.AfterStep(), stop=True)),
    )
}


class Demo:
    """Runs one scenario and prints its stages as they happen."""

    def __init__(self, config: Config, out: Output, use_language: bool = True) -> None:
        self.config = config
        self.out = out
        self.use_language = use_language
        self.supervisor = Supervisor(config)
        self.watch = GoalWatch()
        """The progress of the last goal followed."""
        self.goal_id = ""
        self.goal: Goal | None = None
        self.parse: hermes.ParseReply | None = None
        self.failure = ""
        """Why the scenario did not succeed, beside the goal's own failure."""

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
        self.out.event(loaded.reply)
        self.out.say(f"ontology and {loaded.name} scene loaded ({loaded.reply.nodes_written} nodes), "
                     f"checked against talos's {len(loaded.checked.skills)} skills")
        self._set_obstacle(bus, scenario.name == "obstacle", loaded.change)
        obs = bus.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
        self.out.event(obs)
        self.out.say("talos built the world from the HCG: " + ", ".join(sorted(obs.state.poses)))
        moved = commit_observed_state(bus, obs, "demo: the new world's state")
        if isinstance(moved, hcg.Rejected):
            raise LogosError(f"the HCG rejected the new world's state: {moved.violations[0].message}")

    def _set_obstacle(self, bus: Bus, present: bool, domain: GraphChange) -> None:
        wall, is_a = records.entity_records(PILLAR, records.uuids_by_name(domain.upsert_nodes, "Concept"))
        if present:
            change = GraphChange(upsert_nodes=(wall,), upsert_rels=is_a)
            self.out.say("placed a 25 cm pillar between the red block and the bin")
        else:
            try:
                bus.call(hcg.GET_NODE, hcg.GetNode(uuid=PILLAR.uuid))
            except LogosError:
                return
            change = GraphChange(delete_nodes=(PILLAR.uuid,), delete_rels=is_a)
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason="demo: obstacle"), timeout=30)
        if isinstance(reply, hcg.Rejected):
            raise LogosError(f"the obstacle change was rejected: {reply.violations[0].message}")

    def goal_for(self, bus: Bus, scenario: Scenario) -> Goal:
        if self.use_language and bus.alive("hermes"):
            from logos_apollo.language import understand

            understood = understand(bus, scenario.request, self.out)
            self.parse = understood.reply
            if understood.goal is not None:
                return understood.goal
        self.out.say(f"{'goal':>10}  {scenario.formal} (formal)")
        return parse_goal(scenario.formal)

    # running -----------------------------------------------------------------------------------
    def run(self, scenario: Scenario) -> GoalResult:
        """Run the scenario on the stack (started if need be); ``ok`` when it succeeded."""
        self.ensure_running()
        with Bus(self.config.bus) as bus:
            ok = self._run(bus, scenario)
            return self.result(scenario, ok, bus)

    def _run(self, bus: Bus, scenario: Scenario) -> bool:
        self.prepare(bus, scenario)
        if scenario.setup and not self._set_up(bus, scenario):
            return False
        self.out.say(f'[bold]scenario {scenario.name}[/]: {scenario.summary}')
        self.out.say(f'request: "{scenario.request}"')
        goal = self.goal = self.goal_for(bus, scenario)
        if scenario.disturbance is not None:
            bus.call(talos.DISTURB, scenario.disturbance, timeout=30)
        outcome = self._follow(bus, goal, scenario)
        if scenario.name == "service-down":
            return self._after_talos_restart(bus, goal, outcome)
        if not scenario.expect_achieved:
            return outcome == "failed"
        return outcome == "achieved" and self._physics_shows(bus, scenario.expect)

    def _set_up(self, bus: Bus, scenario: Scenario) -> bool:
        """Achieve the scenario's starting state through the physics."""
        self.out.say(f"[bold]setting up[/]: {scenario.setup}")
        setup = dataclasses.replace(scenario, request=scenario.setup, disturbance=None)
        if self._follow(bus, parse_goal(scenario.setup), setup) != "achieved":
            self._problem(f"the set-up {scenario.setup} was not achieved")
            return False
        return self._physics_shows(bus, scenario.setup)

    def _physics_shows(self, bus: Bus, expect: str) -> bool:
        """Talos's observation holds every fact of ``expect`` (nothing to check when empty)."""
        if not expect:
            return True
        observed = set(bus.call(talos.OBSERVE, talos.Observe(), timeout=30).state.facts)
        missing = [f for f in parse_goal(expect).facts if f not in observed]
        if missing:
            self._problem("the physics does not show " + ", ".join(map(str, missing)))
            return False
        self.out.say("the physics shows " + ", ".join(map(str, parse_goal(expect).facts)))
        return True

    def _follow(self, bus: Bus, goal: Goal, scenario: Scenario) -> str:
        """Achieve ``goal``, showing its progress; its outcome (``achieved`` or ``failed``)."""
        disturbance, fired = scenario.disturbance, False
        self.watch = GoalWatch()
        with GoalFollower(bus) as follower:
            self.goal_id = follower.achieve(goal, request=scenario.request)
            self.out.event(follower.accepted)
            for event in follower.events(GOAL_TIMEOUT_S):
                self.watch.see(event)
                self.show(event)
                if disturbance is not None and not fired and _after(disturbance.after, event):
                    fired = True
                    self._tell_disturbance(bus, disturbance)
        if disturbance is not None and not fired:
            bus.call(talos.DISTURB, talos.Disturb(after=disturbance.after), timeout=30)  # disarm it
        if not self.out.json_mode:
            self.summary(self.watch, stored_plan(bus, self.watch.plan_id) if self.watch.plan_id else None)
        return self.watch.outcome

    def _tell_disturbance(self, bus: Bus, disturbance: talos.Disturb) -> None:
        """Say what the disturbance that fired after the event's step did."""
        if disturbance.push is not None:
            body = disturbance.push.body
            pose = bus.call(talos.OBSERVE, talos.Observe(), timeout=30).state.poses[body].position
            self.out.say(f"[yellow]  surprise:[/] pushed the {body.replace('_', ' ')} to "
                         f"({pose[0]:.2f}, {pose[1]:.2f})")
        elif disturbance.stop:
            self.out.say("[yellow]  talos stopped[/]")

    def show(self, event: sophia.Progress) -> None:
        """A progress event: its JSON line, or its stage and text with the details indented below."""
        self.out.event(event)
        for line in progress_lines(event):
            self.out.say(line)

    def summary(self, watch: GoalWatch, plan: StoredPlan | None) -> None:
        """One closing line for people: how the goal ended, with the plan and the recording."""
        steps = f"plan {short_id(plan.header.plan_id)}, {len(plan.steps)} steps" if plan is not None else "no plan"
        match watch.outcome:
            case "achieved":
                self.out.say(f"[bold green]goal achieved[/] ({steps})")
            case "rehearsed":
                self.out.say(f"[bold green]plan rehearsed[/] ({steps}); nothing was executed")
            case _:
                self.out.say(f"[bold red]goal not achieved[/] ({steps}): {self.out.plain(watch.failure or watch.outcome)}")

    def result(self, scenario: Scenario, ok: bool, bus: Bus) -> GoalResult:
        """The scenario's outcome with its (last) goal's, for ``--json``."""
        plan = stored_plan(bus, self.watch.plan_id) if self.watch.plan_id else None
        return GoalResult(command="demo", ok=ok, outcome=self.watch.outcome, scenario=scenario.name,
                          goal_id=self.goal_id, goal=self.goal, facts=self.watch.facts, plan_id=self.watch.plan_id,
                          plan=plan, failure=self.failure or self.watch.failure, parse=self.parse,
                          recording=self.watch.recording)

    def _problem(self, text: str) -> None:
        """Why the scenario fails, beside what sophia reported."""
        self.failure = text
        if not self.out.json_mode:
            self.out.error(text)

    def _after_talos_restart(self, bus: Bus, goal: Goal, outcome: str) -> bool:
        if outcome != "failed":
            self._problem("sophia did not report the failure of talos")
            return False
        deadline = time.monotonic() + TALOS_EXIT_TIMEOUT_S
        while any(c.name == "talos" for c in self.supervisor.running_components()):
            if time.monotonic() > deadline:
                self._problem(f"talos did not exit within {TALOS_EXIT_TIMEOUT_S:g} s")
                return False
            time.sleep(0.1)
        self.supervisor.restart_service(service("talos"), bus)
        self.out.say("talos restarted")
        obs = bus.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
        commit_observed_state(bus, obs, "demo: the restarted world's state")
        again = self._follow(bus, goal, SCENARIOS["pick-and-place"])
        return again == "achieved"


def _after(step: talos.AfterStep, event: sophia.Progress) -> bool:
    """The event reports the execution of a step that ``step`` matches (by its typed fields)."""
    return event.stage == "executed" and step.matches(Step(event.schema, event.args))
