"""The sophia process: planner, executor and imagination loop over the bus."""

from __future__ import annotations

import logging
import sys
import threading
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone

import msgspec

from logos_shared.domain import DomainModel
from logos_shared.errors import BadRequest, InvalidChange, LogosError, NotFound
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, ValidationReport
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import sophia as msg
from logos_shared.messages import talos
from logos_shared.node import Node, run_node
from logos_shared import records
from logos_shared.plans import Plan
from logos_shared.records import PlanHeader
from logos_shared.world import ObservedState, RolloutResult, Step, StepOutcome
from logos_sophia import counterfactual, recovery
from logos_sophia.goals import GoalQueue, Recent
from logos_sophia.loop import GoalRecord, GoalRunner, instead_of
from logos_sophia import pddl_import
from logos_sophia.planning import (
    LimitReached,
    PddlError,
    PlanFound,
    PlanningModelError,
    Unsolvable,
    adl,
    build_plan,
    explain_order,
    explain_step,
    pddl,
    solve,
)
from logos_sophia.recording import WORLD, GoalRecording, rehearsal_branch

log = logging.getLogger("logos.sophia")

PHYSICS_TIMEOUT_S = 60.0


class BusGraph:
    """The HCG through hcg-store, with the domain model cached until a change event arrives."""

    def __init__(self, node: SophiaNode) -> None:
        self._bus = node.bus
        self._cached: tuple[DomainModel, Mapping[str, str]] | None = None
        self._lock = threading.Lock()

    def invalidate(self, _event=None) -> None:
        with self._lock:
            self._cached = None

    def domain(self, scope: str = "") -> tuple[DomainModel, Mapping[str, str]]:
        """The domain model of a scope; the agent's own world's is cached until the HCG changes."""
        if scope:
            reply = self._bus.call(hcg.GET_DOMAIN_MODEL, hcg.GetDomainModel(scope=scope), timeout=60)
            return reply.model, reply.uuids
        with self._lock:
            if self._cached is None:
                reply = self._bus.call(hcg.GET_DOMAIN_MODEL, hcg.GetDomainModel())
                self._cached = (reply.model, reply.uuids)
            return self._cached

    def submit(self, change: GraphChange, reason: str) -> hcg.Committed | hcg.Rejected:
        reply = self._bus.call(hcg.COMMIT, hcg.Commit(change=change, reason=reason), timeout=120)
        self.invalidate()
        return reply

    def commit(self, change: GraphChange, reason: str) -> None:
        reply = self.submit(change, reason)
        if isinstance(reply, hcg.Rejected):
            text = "; ".join(f"{v.focus_node} {v.path or ''}: {v.message}" for v in reply.violations[:5])
            raise InvalidChange(f"the HCG rejected {reason}: {text}", violations=len(reply.violations))


class BusWorld:
    """Talos over the bus; with a recording, every step's motion and span also go to the goal's recording."""

    def __init__(self, node: SophiaNode, recording: GoalRecording | None) -> None:
        self._bus = node.bus
        self._recording = recording

    def observe(self) -> ObservedState:
        state = self._bus.call(talos.OBSERVE, talos.Observe(), timeout=PHYSICS_TIMEOUT_S).state
        if self._recording is not None:
            self._recording.seen(state.time)
        return state

    def simulate(self, steps: Sequence[Step], rollout_id: str) -> RolloutResult:
        recording = self._recording
        result = self._bus.call(talos.SIMULATE, talos.Simulate(steps=tuple(steps), rollout_id=rollout_id,
                                                               motion=recording is not None),
                                timeout=PHYSICS_TIMEOUT_S).result
        if recording is not None:
            branch = rehearsal_branch(rollout_id)
            for index, outcome in enumerate(result.outcomes):
                if outcome.motion is not None:
                    recording.motion(branch, outcome.motion)
                recording.step(branch, outcome, index)
        return result

    def execute(self, step: Step) -> StepOutcome:
        recording = self._recording
        outcome = self._bus.call(talos.EXECUTE, talos.Execute(step=step, motion=recording is not None),
                                 timeout=PHYSICS_TIMEOUT_S).outcome
        if recording is not None:
            if outcome.motion is not None:
                recording.motion(WORLD, outcome.motion)
            recording.step(WORLD, outcome)
        return outcome


RECENT_GOALS = 1000
"""Goal records kept in memory; an older goal is reported from its plans in the HCG."""
RECENT_PLANS = 200
"""Plans kept in memory; an older one is read back from the HCG when it is explained."""


class SophiaNode(Node):
    """Plans from the HCG, rehearses in Talos, executes, monitors and explains."""

    service = msg.SERVICE

    def on_configure(self) -> None:
        self.graph = BusGraph(self)
        self.goals: Recent[str, GoalRecord] = Recent(RECENT_GOALS)
        self.plans: Recent[str, Plan] = Recent(RECENT_PLANS)
        self.queue: GoalQueue[tuple[GoalRecord, msg.Achieve]] = GoalQueue(
            lambda item: self._run_goal(*item), self._report_position, before_each=self._reconcile)
        self.subscribe(hcg.CHANGES, self.graph.invalidate)
        self.serve(msg.PLAN, self.plan)
        self.serve(msg.PLAN_PDDL, self.plan_pddl)
        self.serve(msg.ACHIEVE, self.achieve)
        self.serve(msg.GET_GOAL, self.get_goal)
        self.serve(msg.EXPLAIN_STEP, self.explain_step)
        self.serve(msg.EXPLAIN_ORDER, self.explain_order)
        self.serve(msg.EXPLAIN_INSTEAD, self.explain_instead)
        self.serve(msg.EXPLAIN_REPLAN, self.explain_replan)
        self.serve(msg.EXPLAIN_NO_PLAN, self.explain_no_plan)
        self.serve(msg.EXPLAIN_WHAT_IF, self.explain_what_if)

    def on_cleanup(self) -> None:
        queue = getattr(self, "queue", None)
        if queue is not None:
            queue.close()

    # planning ----------------------------------------------------------------------------------
    def plan(self, req: msg.PlanGoal) -> msg.PlanReady | msg.NoPlan:
        model, uuids = self.graph.domain(req.scope)
        try:
            result = solve(model, req.goal, time_limit=req.time_limit_s, exclude_actions=req.exclude_actions,
                           quality="small-optimal")
        except PlanningModelError as exc:
            raise BadRequest(f"the goal does not fit the domain: {exc}") from exc
        if not isinstance(result, PlanFound):
            return self._no_plan(result)
        plan_id = records.new_id()
        change = records.plan_change(PlanHeader.new(plan_id, result.plan, req.goal), result.plan, model, uuids,
                                     scope=req.scope)
        reply = self.graph.submit(change, f"plan {plan_id}")
        if isinstance(reply, hcg.Rejected):
            return msg.PlanReady(plan_id=plan_id, plan=result.plan, status="rejected",
                                 validation=ValidationReport(conforms=False, violations=reply.violations))
        self.plans[plan_id] = result.plan
        return msg.PlanReady(plan_id=plan_id, plan=result.plan, status="validated",
                             validation=ValidationReport(conforms=True))

    @staticmethod
    def _no_plan(result: Unsolvable | LimitReached) -> msg.NoPlan:
        match result:
            case Unsolvable(reason=reason, unreachable=unreachable):
                return msg.NoPlan(kind="unsolvable", reason=reason, unreachable=unreachable)
            case LimitReached(which=which):
                return msg.NoPlan(kind="limit_reached", reason=f"the search reached its {which} limit")

    def plan_pddl(self, req: msg.PlanPddl) -> msg.PddlPlan | msg.NoPlan:
        """Import the problem into the HCG, read its domain model back from the HCG, plan, write the plan."""
        try:
            parsed_domain = pddl.parse_domain(req.domain)
            parsed_problem = pddl.parse_problem(req.problem)
            model, goal = adl.hcg_model(parsed_domain, parsed_problem)
            scope = pddl_import.scope_of(model, parsed_problem.name)
            held = self.bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState(scope=scope), timeout=60).facts
            change, _ = pddl_import.import_change(model, goal, scope, held)
        except (PddlError, PlanningModelError) as exc:
            raise BadRequest(f"PDDL: {exc}", kind=type(exc).__name__) from exc
        reply = self.graph.submit(change, f"import {scope}")
        if isinstance(reply, hcg.Rejected):
            text = "; ".join(f"{v.focus_node} {v.path or ''}: {v.message}" for v in reply.violations[:5])
            raise InvalidChange(f"the HCG rejected the import of {scope}: {text}")
        answer = self.plan(msg.PlanGoal(goal=goal, time_limit_s=req.time_limit_s, scope=scope))
        if isinstance(answer, msg.NoPlan):
            return answer
        if answer.status != "validated":
            text = "; ".join(v.message for v in answer.validation.violations[:5])
            raise InvalidChange(f"the plan for {scope} was rejected: {text}")
        return msg.PddlPlan(plan_id=answer.plan_id, scope=scope, plan=answer.plan,
                            ipc=pddl.plan_to_ipc(answer.plan, cost=answer.plan.cost
                                                 if pddl.has_action_costs(parsed_domain) else None))

    def achieve(self, req: msg.Achieve) -> msg.AchieveAccepted:
        record = GoalRecord(records.new_id(), req.goal)
        self.goals[record.goal_id] = record
        ahead = self.queue.submit((record, req))
        return msg.AchieveAccepted(goal_id=record.goal_id, queue_position=ahead)

    def _report_position(self, item: tuple[GoalRecord, msg.Achieve], ahead: int) -> None:
        self.bus.publish(msg.PROGRESS, msg.Progress(
            goal_id=item[0].goal_id, stage="queued", queue_position=ahead,
            message=f"waiting for the world: {ahead} goal{'s' if ahead > 1 else ''} ahead"))

    def _reconcile(self) -> None:
        """Between goals nothing of sophia's runs: a plan or step still marked running was left by a
        crash (of sophia, the store, the world or the bus) and is marked interrupted."""
        try:
            running = [h.plan_id for h in records.plan_headers(self.bus.call(hcg.LIST_PLANS, hcg.ListPlans()).nodes)
                       if h.status == recovery.RUNNING]
            reason = (f"found still running by sophia at {datetime.now(timezone.utc).isoformat(timespec='seconds')}: "
                      "a process stopped while the plan ran")
            for plan_id in running:
                reply = self.bus.call(hcg.GET_PLAN, hcg.GetPlan(plan=plan_id))
                stored = records.stored_plan(plan_id, reply.nodes, reply.rels)
                self.graph.commit(recovery.interrupted_change(stored, reason), f"{plan_id} interrupted")
                log.warning("plan %s was left running: marked interrupted", plan_id)
        except LogosError as exc:
            log.warning("could not reconcile plans left running: %s", exc)

    def _run_goal(self, record: GoalRecord, req: msg.Achieve) -> None:
        recording = self._recording_for(record.goal_id)

        def publish(event: msg.Progress) -> None:
            if recording is not None:
                if event.stage == "planned" and record.attempts:
                    recording.plan(event.plan_id, record.attempts[-1].plan)
                recording.progress(event)
            self.bus.publish(msg.PROGRESS, event)

        runner = GoalRunner(self.graph, BusWorld(self, recording), publish)
        try:
            runner.run(record, execute=req.execute)
        except Exception as exc:  # the goal fails; the service keeps serving
            log.exception("goal %s crashed", record.goal_id)
            record.status, record.detail = "failed", f"{type(exc).__name__}: {exc}"
            publish(msg.Progress(goal_id=record.goal_id, stage="failed", message=record.detail))
        finally:
            for attempt in record.attempts:
                self.plans[attempt.plan_id] = attempt.plan
            if recording is not None:
                recording.close()
            self.bus.publish(msg.PROGRESS, msg.Progress(
                goal_id=record.goal_id, stage="recorded",
                message=f"recording written to {recording.path}" if recording else "no recording was made",
                recording=str(recording.path) if recording else ""))

    def _recording_for(self, goal_id: str) -> GoalRecording | None:
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S")
        path = self.config.home_path / "recordings" / f"goal-{stamp}-{goal_id[:8]}.rrd"
        try:
            return GoalRecording(path, goal_id)
        except Exception:
            log.exception("cannot record goal %s; going on without a recording", goal_id)
            return None

    def get_goal(self, req: msg.GetGoal) -> msg.GoalReport:
        record = self.goals.get(req.goal_id)
        if record is not None:
            return msg.GoalReport(goal_id=record.goal_id, status=record.status,
                                  plans=tuple(a.plan_id for a in record.attempts), detail=record.detail)
        plans = [p for p in records.plan_headers(self.bus.call(hcg.LIST_PLANS, hcg.ListPlans()).nodes)
                 if p.goal_id == req.goal_id]
        if not plans:
            raise NotFound(f"no goal {req.goal_id}", goal_id=req.goal_id)
        newest = plans[0]
        return msg.GoalReport(goal_id=req.goal_id, status=newest.status,
                              plans=tuple(p.plan_id for p in plans), detail=newest.description)

    # explaining --------------------------------------------------------------------------------
    def _plan(self, plan_id: str) -> Plan:
        plan = self.plans.get(plan_id)
        if plan is None:
            plan = self._load_plan(plan_id)
            self.plans[plan_id] = plan
        return plan

    def _stored(self, plan_id: str) -> records.StoredPlan:
        reply = self.bus.call(hcg.GET_PLAN, hcg.GetPlan(plan=plan_id))
        return records.stored_plan(plan_id, reply.nodes, reply.rels)

    def _load_plan(self, plan_id: str) -> Plan:
        """Rebuild a plan from the HCG: its steps with their states; causal links are recomputed."""
        stored = self._stored(plan_id)
        steps = [s.step for s in stored.steps]
        goal = stored.header.goal
        produced: set[Fact] = set()
        init: set[Fact] = set()
        for step in steps:
            init |= set(step.requires) - produced
            produced |= set(step.causes)
        init |= set(goal.facts) - produced
        return build_plan(steps, init, goal)

    def explain_step(self, req: msg.ExplainStep) -> msg.ExplanationReply:
        plan = self._plan(req.plan_id)
        self._check_step(plan, req.step)
        return msg.ExplanationReply(plan=plan, answer=explain_step(plan, req.step),
                                    instead_of=self._instead_of(req.plan_id, req.step))

    def _instead_of(self, plan_id: str, index: int) -> tuple[msg.RuledOut, ...]:
        """The steps earlier rehearsals for the plan's goal ruled out in favour of this one."""
        stored = self._stored(plan_id)
        if not stored.header.goal_id or index >= len(stored.steps):
            return ()
        headers = records.plan_headers(self.bus.call(hcg.LIST_PLANS, hcg.ListPlans()).nodes)
        earlier = [self._stored(h.plan_id) for h in headers
                   if h.goal_id == stored.header.goal_id and h.plan_id != plan_id and h.status == "failed"]
        return instead_of(stored, index, earlier)

    def explain_order(self, req: msg.ExplainOrder) -> msg.ExplanationReply:
        plan = self._plan(req.plan_id)
        self._check_step(plan, req.before)
        self._check_step(plan, req.after)
        return msg.ExplanationReply(plan=plan, answer=explain_order(plan, req.before, req.after))

    def _citer(self) -> tuple[DomainModel, counterfactual.Citer]:
        model, uuids = self.graph.domain()
        return model, counterfactual.Citer(uuids, (s.name for s in model.schemas))

    def _goal_plans(self, stored: records.StoredPlan) -> list[records.StoredPlan]:
        """The plans of the same goal, oldest first (only this one when it has no goal id)."""
        goal_id = stored.header.goal_id
        if not goal_id:
            return [stored]
        headers = [h for h in records.plan_headers(self.bus.call(hcg.LIST_PLANS, hcg.ListPlans()).nodes)
                   if h.goal_id == goal_id]
        headers.sort(key=lambda h: h.created_at)
        return [stored if h.plan_id == stored.header.plan_id else self._stored(h.plan_id) for h in headers]

    def explain_instead(self, req: msg.ExplainInstead) -> msg.ExplanationReply:
        plan = self._plan(req.plan_id)
        self._check_step(plan, req.step)
        stored = self._stored(req.plan_id)
        model, citer = self._citer()
        if bool(req.instead) == bool(req.achieving):
            raise BadRequest("give the alternative step either as a signature (instead) or as facts it makes true "
                             "(achieving), not both or neither", field="instead")
        try:
            alternative = (counterfactual.ground_step(model, req.instead) if req.instead
                           else counterfactual.alternative_for(model, plan, req.step, req.achieving))
            answer = counterfactual.compare_alternative(model, stored.header.goal, plan, req.step, alternative,
                                                        plan_id=req.plan_id, citer=citer)
        except (ValueError, PlanningModelError) as exc:
            raise BadRequest(str(exc), field="instead") from exc
        failed = next((s for p in self._goal_plans(stored) for s in p.steps if s.status == "failed"
                       and s.step.signature == alternative.signature and s.failed_in == "rehearsal"), None)
        if failed is not None:
            answer = msgspec.structs.replace(
                answer, failure=failed.failure.explain() if failed.failure is not None else failed.description)
        return msg.ExplanationReply(plan=plan, answer=answer)

    def explain_replan(self, req: msg.ExplainReplan) -> msg.ExplanationReply:
        stored = self._stored(req.plan_id)
        plans = [(p, self._plan(p.header.plan_id)) for p in self._goal_plans(stored)]
        _, citer = self._citer()
        answer = counterfactual.explain_replan(stored.header.goal_id, plans, citer)
        return msg.ExplanationReply(plan=self._plan(req.plan_id), answer=answer)

    def explain_no_plan(self, req: msg.ExplainNoPlan) -> msg.ExplanationReply:
        model, citer = self._citer()
        try:
            answer = counterfactual.explain_no_plan(model, req.goal, citer=citer, time_limit=req.time_limit_s)
        except PlanningModelError as exc:
            raise BadRequest(f"the goal does not fit the domain: {exc}", field="goal") from exc
        return msg.ExplanationReply(answer=answer)

    def explain_what_if(self, req: msg.ExplainWhatIf) -> msg.ExplanationReply:
        """Plans on a copy of the current state; writes nothing."""
        model, citer = self._citer()
        try:
            answer = counterfactual.what_if(model, req.goal, req.added, req.removed, citer=citer,
                                            time_limit=req.time_limit_s)
        except PlanningModelError as exc:
            raise BadRequest(f"the goal or the change does not fit the domain: {exc}", field="goal") from exc
        return msg.ExplanationReply(answer=answer)

    @staticmethod
    def _check_step(plan: Plan, index: int) -> None:
        if index >= len(plan.steps):
            raise NotFound(f"the plan has no step {index} (it has {len(plan.steps)})", step=index)


def main() -> int:
    return run_node(SophiaNode)


if __name__ == "__main__":
    sys.exit(main())
