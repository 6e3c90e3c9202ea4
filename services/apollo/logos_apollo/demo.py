"""`logos demo`: a domain's scenarios (`logos_shared.scenarios`) end to end, through all six processes."""

from __future__ import annotations

import time

from logos_apollo.client import GoalFollower, GoalWatch, stored_plan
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
from logos_shared.scenarios import Scenario, all_scenarios
from logos_shared.topology import service
from logos_shared.world import Step

GOAL_TIMEOUT_S = 120.0
TALOS_EXIT_TIMEOUT_S = 30.0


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
        self._set_entities(bus, scenario, loaded.change)
        self._set_properties(bus, scenario, loaded.change)
        self._load_world(bus, "demo: the new world's state")

    def _load_world(self, bus: Bus, reason: str) -> None:
        """talos builds the world from the HCG, and what it observes becomes the HCG's current state
        (the facts a goal before left current do not hold in a world built anew)."""
        obs = bus.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
        self.out.event(obs)
        self.out.say("talos built the world from the HCG: " + ", ".join(sorted(obs.state.poses)))
        moved = commit_observed_state(bus, obs, reason)
        if isinstance(moved, hcg.Rejected):
            raise LogosError(f"the HCG rejected the new world's state: {moved.violations[0].message}")

    def _set_entities(self, bus: Bus, scenario: Scenario, domain: GraphChange) -> None:
        """Add (or change) the scenario's own bodies in the HCG, and remove those other scenarios added
        (a scene entity another scenario changed is back as the domain's load just wrote it)."""
        concepts = records.uuids_by_name(domain.upsert_nodes, "Concept")
        keep = {e.uuid for e in scenario.entities} | {n.uuid for n in domain.upsert_nodes}
        others = {e.uuid: e for s in all_scenarios().values() for e in s.entities if e.uuid not in keep}
        nodes, rels = [], []
        for entity in scenario.entities:
            node, is_a = records.entity_records(entity, concepts)
            nodes.append(node)
            rels += is_a
            self.out.say(f"placed {entity.name}: {entity.description}")
        stale, stale_rels = [], []
        for uuid, entity in others.items():
            try:
                bus.call(hcg.GET_NODE, hcg.GetNode(uuid=uuid))
            except LogosError:
                continue
            stale.append(uuid)
            stale_rels += records.entity_records(entity, concepts)[1]
        if not nodes and not stale:
            return
        change = GraphChange(upsert_nodes=tuple(nodes), upsert_rels=tuple(rels), delete_nodes=tuple(stale),
                             delete_rels=tuple(stale_rels))
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason=f"demo: scenario {scenario.name}"), timeout=30)
        if isinstance(reply, hcg.Rejected):
            raise LogosError(f"the scenario's bodies were rejected: {reply.violations[0].message}")

    def _set_properties(self, bus: Bus, scenario: Scenario, domain: GraphChange) -> None:
        """Write the scenario's physical properties over the default scene's (the load put those back)."""
        if not scenario.properties:
            return
        change = GraphChange(upsert_nodes=scenario.changed_nodes(domain.upsert_nodes))
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason=f"demo: scenario {scenario.name}"), timeout=30)
        if isinstance(reply, hcg.Rejected):
            raise LogosError(f"the scenario's properties were rejected: {reply.violations[0].message}")
        for name, props in scenario.properties.items():
            self.out.say(f"{name.replace('_', ' ')}: " + ", ".join(f"{k} {v:g}" for k, v in props.items()))

    def goal_for(self, bus: Bus, scenario: Scenario) -> Goal:
        if self.use_language and bus.alive("hermes"):
            from logos_apollo.language import understand

            understood = understand(bus, scenario.request, self.out)
            self.parse = understood.reply
            if understood.goal is not None:
                return understood.goal
        self.out.say(f"{'goal':>10}  {scenario.goal} (formal)")
        return scenario.goal

    # running -----------------------------------------------------------------------------------
    def run(self, scenario: Scenario) -> GoalResult:
        """Run the scenario on the stack (started if need be); ``ok`` when it succeeded."""
        self.ensure_running()
        with Bus(self.config.bus) as bus:
            ok = self._run(bus, scenario)
            return self.result(scenario, ok, bus)

    def _run(self, bus: Bus, scenario: Scenario) -> bool:
        self.prepare(bus, scenario)
        for setup in scenario.setup:
            if not self._set_up(bus, setup):
                return False
        self.out.say(f'[bold]scenario {scenario.name}[/]: {scenario.summary}')
        self.out.say(f'request: "{scenario.request}"')
        goal = self.goal = self.goal_for(bus, scenario)
        disturbance = scenario.disturbance
        if disturbance is not None:
            bus.call(talos.DISTURB, disturbance, timeout=30)
        outcome = self._follow(bus, goal, scenario.request, disturbance)
        if disturbance is not None and disturbance.stop:
            if not self._after_talos_restart(bus, outcome):
                return False
            outcome = self._follow(bus, goal, scenario.request)
        if not scenario.expect.achieved:
            return outcome == "failed"
        return outcome == "achieved" and self._physics_shows(bus, scenario)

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

    def _set_up(self, bus: Bus, setup: Goal) -> bool:
        """Achieve one of the scenario's starting states through the physics."""
        self.out.say(f"[bold]setting up[/]: {setup}")
        if self._follow(bus, setup, str(setup)) != "achieved":
            self._problem(f"the set-up {setup} was not achieved")
            return False
        return self._shows(bus, setup.facts, {})

    def _physics_shows(self, bus: Bus, scenario: Scenario) -> bool:
        return self._shows(bus, scenario.expect.facts, scenario.expect.joints)

    def _shows(self, bus: Bus, facts, joints) -> bool:
        """Talos's observation holds every fact and has every joint in its range."""
        if not facts and not joints:
            return True
        state = bus.call(talos.OBSERVE, talos.Observe(), timeout=30).state
        missing = [str(f) for f in facts if f not in state.facts]
        missing += [f"{name} in [{r.min}, {r.max}] (it is at {state.joints.get(name)})"
                    for name, r in joints.items() if name not in state.joints or not r.holds(state.joints[name])]
        if missing:
            self._problem("the physics does not show " + ", ".join(missing))
            return False
        shown = [*map(str, facts), *(f"{name} at {state.joints[name]:.3f}" for name in joints)]
        self.out.say("the physics shows " + ", ".join(shown))
        return True

    def _follow(self, bus: Bus, goal: Goal, request: str, disturbance: talos.Disturb | None = None) -> str:
        """Achieve ``goal``, showing its progress; its outcome (``achieved`` or ``failed``)."""
        fired = False
        self.watch = GoalWatch()
        with GoalFollower(bus) as follower:
            self.goal_id = follower.achieve(goal, request=request)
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
        """One closing line for people: how the goal ended, with the plan."""
        steps = f"plan {short_id(plan.header.plan_id)}, {len(plan.steps)} steps" if plan is not None else "no plan"
        match watch.outcome:
            case "achieved":
                self.out.say(f"[bold green]goal achieved[/] ({steps})")
            case "rehearsed":
                self.out.say(f"[bold green]plan rehearsed[/] ({steps}); nothing was executed")
            case _:
                self.out.say(f"[bold red]goal not achieved[/] ({steps}): {self.out.plain(watch.failure or watch.outcome)}")

    def _after_talos_restart(self, bus: Bus, outcome: str) -> bool:
        """Talos stopped mid-plan: sophia must have reported the goal failed; then talos is restarted and
        rebuilds the world from the HCG."""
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
        self._load_world(bus, "demo: the restarted world's state")
        return True


def _after(step: talos.AfterStep, event: sophia.Progress) -> bool:
    """The event reports the execution of a step that ``step`` matches (by its typed fields)."""
    return event.stage == "executed" and step.matches(Step(event.schema, event.args))
