"""The cognitive loop: plan → validate → imagine → execute → monitor → replan, free of transport.

`GoalRunner` talks to the world model and the physical world through two small ports, so the same
logic runs over the bus (`node.py`) and in-process (the loop benchmark's baseline).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import msgspec

from logos_shared.domain import DomainModel, Goal
from logos_shared.errors import LogosError
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange
from logos_shared.messages.sophia import Progress, RuledOut
from logos_shared import records
from logos_shared.plans import GOAL, INIT, Plan, PlanStep
from logos_shared.records import PlanHeader, StoredPlan, StoredStep
from logos_shared.world import (AnyFailure, Collision, ObservedState, Overloaded, RolloutResult, Step, StepOutcome,
                                Unreachable)
from logos_sophia.planning import PlanFound, PlanningModelError, Unsolvable, solve

log = logging.getLogger("logos.sophia")

MAX_PLANS = 6
"""Plans tried for one goal (imagined failures and replans from observation together)."""

VARIANT_INDEPENDENT = (Collision, Unreachable, Overloaded)
"""Failures that no physical variant of the step changes (its path, its reach, its load): they rule out
the step's variants with it. Any other failure (a slip, a drop) rules out that variant alone."""


class GraphPort(Protocol):
    def domain(self) -> tuple[DomainModel, Mapping[str, str]]: ...
    def commit(self, change: GraphChange, reason: str) -> None: ...


class WorldPort(Protocol):
    def observe(self) -> ObservedState: ...
    def simulate(self, steps: Sequence[Step], rollout_id: str) -> RolloutResult: ...
    def execute(self, step: Step) -> StepOutcome: ...


@dataclass
class Attempt:
    plan_id: str
    plan: Plan
    outcome: str
    """"rehearsal failed: …", "mismatch after …", "achieved", …"""
    header: PlanHeader | None = None
    """The Plan node as committed."""
    running: int | None = None
    """The step being executed, if any."""


@dataclass
class GoalRecord:
    goal_id: str
    goal: Goal
    status: str = "received"
    attempts: list[Attempt] = field(default_factory=list)
    detail: str = ""
    ruled_out: list[RuledOut] = field(default_factory=list)
    """The steps rehearsals ruled out, with their typed failures."""


def apply_step(facts: frozenset[Fact], step: PlanStep) -> frozenset[Fact]:
    return (facts - set(step.deletes)) | set(step.causes)


def _about(step: PlanStep) -> dict:
    """The typed fields of a progress event about a step."""
    return {"step": step.index, "schema": step.schema, "args": step.args}


def goal_holds(goal: Goal, facts: frozenset[Fact]) -> bool:
    return set(goal.facts) <= facts and not (set(goal.facts_not) & facts)


def backward_chain(plan: Plan) -> list[str]:
    """The goal traced back through causal links, depth first: each fact and the step that causes it,
    down to facts that hold now. A step already expanded is not expanded again."""
    lines: list[str] = []
    expanded: set[int] = set()

    def visit(consumer: int, depth: int) -> None:
        for link in sorted((l for l in plan.causal_links if l.consumer == consumer), key=lambda l: -l.producer):
            indent = "  " * depth
            if link.producer == INIT:
                lines.append(f"{indent}{link.literal} ← holds now")
                continue
            lines.append(f"{indent}{link.literal} ← {plan.steps[link.producer].signature}")
            if link.producer not in expanded:
                expanded.add(link.producer)
                visit(link.producer, depth + 1)

    visit(GOAL, 1)
    return lines


def ruled_out_by(model: DomainModel, step: PlanStep, failure: AnyFailure | None) -> list[tuple[str, tuple[str, ...]]]:
    """The ground actions a rehearsal failure of ``step`` rules out, as (schema, args): the step itself,
    and for a failure no variant changes (`VARIANT_INDEPENDENT`) every variant of it on the same arguments."""
    if not isinstance(failure, VARIANT_INDEPENDENT):
        return [(step.schema, step.args)]
    family = {s.name: s.family for s in model.schemas}
    mine = family.get(step.schema, step.schema)
    return [(step.schema, step.args)] + [(name, step.args) for name, head in sorted(family.items())
                                         if head == mine and name != step.schema]


def instead_of(plan: StoredPlan, index: int, earlier: Iterable[StoredPlan]) -> tuple[RuledOut, ...]:
    """The steps of ``earlier`` plans for the same goal that failed in rehearsal with the same effects
    as step ``index`` of ``plan`` (the alternatives the rehearsal ruled out in its favour), oldest first."""
    target = plan.steps[index].step
    out: list[tuple[str, RuledOut]] = []
    for other in earlier:
        if other.header.plan_id == plan.header.plan_id or other.header.goal_id != plan.header.goal_id:
            continue
        for s in other.steps:
            if (s.failure is not None and s.failed_in == "rehearsal"
                    and s.step.signature != target.signature and set(s.step.causes) == set(target.causes)):
                out.append((other.header.created_at,
                            RuledOut(other.header.plan_id, s.step.index, s.step.signature, s.failure)))
    return tuple(r for _, r in sorted(out, key=lambda pair: pair[0])) if plan.header.goal_id else ()


class GoalRunner:
    """Achieves one goal: every stage is published as a `Progress` event and recorded in the HCG."""

    def __init__(self, graph: GraphPort, world: WorldPort, publish: Callable[[Progress], None],
                 time_limit_s: float = 10.0) -> None:
        self.graph = graph
        self.world = world
        self.publish = publish
        self.time_limit_s = time_limit_s

    def _say(self, record: GoalRecord, stage: str, message: str, **extra) -> None:
        self.publish(Progress(goal_id=record.goal_id, stage=stage, message=message, **extra))

    def sync_state(self) -> tuple[DomainModel, Mapping[str, str], ObservedState]:
        """Observe the world and move the HCG's current states to what is observed."""
        observed = self.world.observe()
        model, uuids = self.graph.domain()
        facts = frozenset(observed.facts)
        if facts != frozenset(model.facts):
            self.graph.commit(records.state_move(model.facts, facts, uuids), "observed state")
            model = msgspec.structs.replace(model, facts=tuple(sorted(facts)))
        return model, uuids, observed

    def run(self, record: GoalRecord, execute: bool = True) -> GoalRecord:
        """Plan, rehearse and (if `execute`) carry out the goal, replanning as needed."""
        goal = record.goal
        self._say(record, "received", f"goal {', '.join(map(str, goal.facts))}")
        excluded: list[tuple[str, tuple[str, ...]]] = []
        """Ground actions the rehearsal ruled out, as (schema, args)."""
        try:
            model, uuids, _ = self.sync_state()
            self._say(record, "state", "current state read from the HCG", facts=model.facts)
            while len(record.attempts) < MAX_PLANS:
                started = time.perf_counter()
                result = solve(model, goal, time_limit=self.time_limit_s, exclude_actions=excluded,
                               quality="small-optimal")
                plan_s = time.perf_counter() - started
                if not isinstance(result, PlanFound):
                    reason = (result.reason if isinstance(result, Unsolvable)
                              else f"search stopped at its {result.which} limit")
                    tried = "; ".join(f"{a.plan_id[:8]}: {a.outcome}" for a in record.attempts)
                    return self._fail(record, f"no plan: {reason}" + (f" (tried {tried})" if tried else ""))
                plan = result.plan
                self._say(record, "chain", "backward chain from the goal:\n" + "\n".join(backward_chain(plan)))
                plan_id = records.new_id()
                attempt = Attempt(plan_id, plan, "planned")
                record.attempts.append(attempt)
                self._say(record, "planned", "\n".join(f"{s.index}: {s.signature}" for s in plan.steps),
                          plan_id=plan_id, duration_s=plan_s)
                started = time.perf_counter()
                header = attempt.header = self._commit_plan(record, plan_id, plan, model, uuids)
                self._say(record, "validated", "the plan conforms to the shapes and is in the HCG",
                          plan_id=plan_id, duration_s=time.perf_counter() - started)
                started = time.perf_counter()
                rollout = self.world.simulate([Step(s.schema, s.args, records.step_uuid(plan_id, s.index))
                                               for s in plan.steps], plan_id)
                imagine_s = time.perf_counter() - started
                if not rollout.success:
                    idx = rollout.first_failure_index or 0
                    failure = rollout.outcomes[idx].failure
                    why = failure.describe() if failure is not None else "failed"
                    attempt.outcome = f"rehearsal of {plan.steps[idx].signature} failed: {why}"
                    self._record_failure(plan_id, header, plan, idx, failure, why)
                    if failure is not None:
                        record.ruled_out.append(RuledOut(plan_id, idx, plan.steps[idx].signature, failure))
                    self._say(record, "imagined", attempt.outcome, plan_id=plan_id, failure=why, measured=failure,
                              duration_s=imagine_s, **_about(plan.steps[idx]))
                    ruled_out = ruled_out_by(model, plan.steps[idx], failure)
                    excluded += ruled_out
                    self._say(record, "replanning", "excluding " + ", ".join(
                        f"{schema}({', '.join(args)})" for schema, args in ruled_out), plan_id=plan_id)
                    continue
                self._say(record, "rehearsed", f"rehearsal succeeded ({len(rollout.outcomes)} steps)",
                          plan_id=plan_id, duration_s=imagine_s)
                if not execute:
                    attempt.outcome = "rehearsed"
                    record.status = "rehearsed"
                    return record
                done, model = self._execute(record, plan_id, header, plan, model, uuids)
                if done:
                    return record
            return self._fail(record, f"gave up after {MAX_PLANS} plans")
        except PlanningModelError as exc:
            return self._fail(record, f"the goal does not fit the domain: {exc}")
        except LogosError as exc:
            return self._fail(record, str(exc))

    # stages ------------------------------------------------------------------------------------
    def _commit_plan(self, record, plan_id, plan, model, uuids) -> PlanHeader:
        header = PlanHeader.new(plan_id, plan, record.goal, goal_id=record.goal_id)
        self.graph.commit(records.plan_change(header, plan, model, uuids), f"plan {plan_id}")
        return header

    @staticmethod
    def _status(header: PlanHeader, status: str, *steps: StoredStep, description: str = "",
                **observed: tuple[Fact, ...]) -> GraphChange:
        """The change that sets a plan's status (and some of its steps'); ``observed``: the header's
        ``contradicted`` / ``unexpected`` facts."""
        header = msgspec.structs.replace(header, status=status, description=description or header.description,
                                         **observed)
        return records.status_change(header, steps)

    def _record_failure(self, plan_id, header, plan, idx, failure, why) -> None:
        failed = StoredStep(plan.steps[idx], "failed", f"failed in rehearsal: {why}", failure, "rehearsal")
        self.graph.commit(self._status(header, "failed", failed), f"imagined failure in {plan_id}")

    def _execute(self, record, plan_id, header, plan, model, uuids) -> tuple[bool, DomainModel]:
        """Run the steps; (True, model) when the goal was observed, (False, model-from-observation) to replan."""
        attempt = record.attempts[-1]
        self.graph.commit(self._status(header, "running"), f"executing {plan_id}")
        expected = frozenset(model.facts)
        for step in plan.steps:
            if step.index:
                observed = frozenset(self.world.observe().facts)
                if observed != expected:
                    return False, self._mismatch(record, plan_id, header, plan, step.index, model, uuids, expected,
                                                 observed, f"before {step.signature}")
            self._say(record, "executing", step.signature, plan_id=plan_id, **_about(step))
            self.graph.commit(self._status(header, "running", StoredStep(step, "running")),
                              f"step {step.index} running")
            attempt.running = step.index
            started = time.perf_counter()
            outcome = self.world.execute(Step(step.schema, step.args, records.step_uuid(plan_id, step.index)))
            execute_s = time.perf_counter() - started
            observed = frozenset(outcome.observed.facts)
            started = time.perf_counter()
            self.graph.commit(records.state_move(model.facts, observed, uuids), f"observed after step {step.index}")
            model = msgspec.structs.replace(model, facts=tuple(sorted(observed)))
            status = "done" if outcome.success else "failed"
            why = "" if outcome.success else f"failed: {outcome.failure.describe() if outcome.failure else '?'}"
            self.graph.commit(self._status(header, "running", StoredStep(step, status, why, outcome.failure,
                                                                        None if outcome.success else "execution")),
                              f"step {step.index} {status}")
            attempt.running = None
            self._say(record, "executed", f"{step.signature}: {status}", plan_id=plan_id, **_about(step),
                      facts=tuple(sorted(observed)), failure=outcome.failure.describe() if outcome.failure else "",
                      measured=outcome.failure,
                      duration_s=execute_s, commit_s=time.perf_counter() - started)
            expected = apply_step(expected, step)
            if not outcome.success or observed != expected:
                return False, self._mismatch(record, plan_id, header, plan, step.index, model, uuids, expected,
                                             observed, f"after {step.signature}")
        final = frozenset(self.world.observe().facts)
        if goal_holds(record.goal, final):
            self.graph.commit(self._status(header, "done"), f"{plan_id} done")
            attempt.outcome = "achieved"
            record.status = "achieved"
            self._say(record, "achieved", "goal achieved: observed in the physics", plan_id=plan_id,
                      facts=tuple(sorted(final)))
            return True, model
        return False, self._mismatch(record, plan_id, header, plan, len(plan.steps), model, uuids, expected, final,
                                     "at the end")

    def _mismatch(self, record, plan_id, header, plan, index, model, uuids, expected, observed, where) -> DomainModel:
        missing = sorted(expected - observed)
        extra = sorted(observed - expected)
        text = (f"observed state differs from what the plan caused {where}: "
                f"missing {', '.join(map(str, missing)) or 'nothing'}; unexpected {', '.join(map(str, extra)) or 'nothing'}")
        record.attempts[-1].outcome = f"mismatch {where}"
        self.graph.commit(self._status(header, "failed", description=text, contradicted=tuple(missing),
                                       unexpected=tuple(extra)), f"{plan_id} interrupted")
        if frozenset(model.facts) != observed:
            self.graph.commit(records.state_move(model.facts, observed, uuids), "observed state")
        about = _about(plan.steps[index]) if index < len(plan.steps) else {}
        self._say(record, "mismatch", text, plan_id=plan_id, **about,
                  facts=tuple(sorted(observed)))
        self._say(record, "replanning", "planning again from the observed state", plan_id=plan_id)
        return msgspec.structs.replace(model, facts=tuple(sorted(observed)))

    def _fail(self, record: GoalRecord, why: str) -> GoalRecord:
        record.status = "failed"
        record.detail = why
        for attempt in record.attempts:
            if attempt.outcome in ("planned", "running"):
                attempt.outcome = "abandoned"
        self._mark_abandoned(record)
        self._say(record, "failed", why, ruled_out=tuple(record.ruled_out))
        return record

    def _mark_abandoned(self, record: GoalRecord) -> None:
        """Nothing stays marked running: the last plan, and the step it was running, are marked failed."""
        if not record.attempts or record.attempts[-1].header is None:
            return
        attempt = record.attempts[-1]
        steps = []
        if attempt.running is not None:
            steps.append(StoredStep(attempt.plan.steps[attempt.running], "failed", record.detail))
        try:
            self.graph.commit(self._status(attempt.header, "failed", *steps, description=record.detail),
                              "goal failed")
        except LogosError:
            log.exception("could not mark plan %s failed", attempt.plan_id)
