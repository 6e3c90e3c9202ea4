"""Requests, replies and events of sophia: planning, achieving goals, explaining plans."""

from __future__ import annotations

from typing import Annotated, Literal

import msgspec

from logos_shared.domain import Goal
from logos_shared.facts import Fact
from logos_shared.graph import ValidationReport
from logos_shared.messages.base import Endpoint, Message, Topic, health_endpoint
from logos_shared.plans import Explanation, Plan
from logos_shared.world import AnyFailure

SERVICE = "sophia"

Seconds = Annotated[float, msgspec.Meta(gt=0, le=600)]


class PlanGoal(Message, tag="plan_goal"):
    """Plan for a goal from the HCG's current state; the plan is validated and written to the HCG."""

    goal: Goal
    exclude_actions: tuple[str, ...] = ()
    """Ground steps the plan must not use, e.g. ``MoveToPlace(gripper, red_block, red_block, target_bin)``."""
    time_limit_s: Seconds = 10.0
    scope: Annotated[str, msgspec.Meta(max_length=200)] = ""
    """The body of knowledge to plan in: empty for the agent's world, or an imported PDDL problem's scope."""


class PlanPddl(Message, tag="plan_pddl"):
    """Import a PDDL domain and problem into the HCG (their own scope) and plan for the problem's goal."""

    domain: Annotated[str, msgspec.Meta(min_length=1, max_length=2_000_000)]
    problem: Annotated[str, msgspec.Meta(min_length=1, max_length=2_000_000)]
    time_limit_s: Seconds = 60.0


class PddlPlan(Message, tag="pddl_plan"):
    plan_id: str
    scope: str
    plan: Plan
    ipc: str
    """The plan in IPC format."""


class PlanReady(Message, tag="plan_ready"):
    plan_id: str
    plan: Plan
    validation: ValidationReport
    status: str


class NoPlan(Message, tag="no_plan"):
    """An expected outcome, not an error: no plan exists, or the search hit its limit."""

    kind: Literal["unsolvable", "limit_reached"]
    reason: str
    unreachable: tuple[Fact, ...] = ()


class Achieve(Message, tag="achieve"):
    """Plan, validate, rehearse, execute and monitor until the goal is observed; replies at once."""

    goal: Goal
    request: str = ""
    """The user's words, when the goal came from language."""
    execute: bool = True
    """False: plan and rehearse only."""


class AchieveAccepted(Message, tag="achieve_accepted"):
    goal_id: str
    queue_position: int = 0
    """Goals ahead of this one for the world (0: it starts now); goals run one at a time, in order."""


class GetGoal(Message, tag="get_goal"):
    goal_id: str


class GoalReport(Message, tag="goal_report"):
    """What happened to a goal, read back from the HCG (it survives a sophia restart)."""

    goal_id: str
    status: str
    plans: tuple[str, ...] = ()
    detail: str = ""


class ExplainStep(Message, tag="explain_step"):
    """Why is step `step` of a plan in the plan?"""

    plan_id: str
    step: Annotated[int, msgspec.Meta(ge=0)]


class ExplainOrder(Message, tag="explain_order"):
    """Why must step `before` come before step `after`?"""

    plan_id: str
    before: Annotated[int, msgspec.Meta(ge=0)]
    after: Annotated[int, msgspec.Meta(ge=0)]


class RuledOut(msgspec.Struct, frozen=True):
    """A step that failed in an earlier rehearsal for the same goal, and how (as the HCG records it)."""

    plan_id: str
    step: int
    signature: str
    failure: AnyFailure

    def __str__(self) -> str:
        return (f"{self.signature}, which failed in rehearsal (plan {self.plan_id[:8]}, step {self.step}): "
                f"{self.failure.explain()}")


class ExplainInstead(Message, tag="explain_instead"):
    """Why step `step` of a plan rather than `instead` (a step signature such as
    ``MoveToPreGrasp(gripper, home, blue_block)``), or rather than a step that makes `achieving` true
    there (what hermes grounds "go straight to the red block" to)? The goal is planned again with the
    alternative in that place. Exactly one of the two is given."""

    plan_id: str
    step: Annotated[int, msgspec.Meta(ge=0)]
    instead: Annotated[str, msgspec.Meta(max_length=500)] = ""
    achieving: Annotated[tuple[Fact, ...], msgspec.Meta(max_length=64)] = ()


class ExplainReplan(Message, tag="explain_replan"):
    """Why was the goal of this plan replanned: for each plan of the goal that gave way to the next,
    the failed rehearsal or the observation that contradicted its causal links."""

    plan_id: str


class ExplainNoPlan(Message, tag="explain_no_plan"):
    """Why is there no plan for this goal from the current state (or, if there is one, the plan)?"""

    goal: Goal
    time_limit_s: Seconds = 5.0
    """For each of the planner calls the answer takes."""


class ExplainWhatIf(Message, tag="explain_what_if"):
    """The plan for `goal` if the current state had `added` true and `removed` false: planned on a copy
    of the state, nothing executed, nothing written to the HCG."""

    goal: Goal
    added: Annotated[tuple[Fact, ...], msgspec.Meta(max_length=1000)] = ()
    removed: Annotated[tuple[Fact, ...], msgspec.Meta(max_length=1000)] = ()
    time_limit_s: Seconds = 5.0


class ExplanationReply(Message, tag="explanation"):
    answer: Explanation
    plan: Plan | None = None
    """The plan the answer is about (none for answers about a goal: no plan, what if)."""
    instead_of: tuple[RuledOut, ...] = ()
    """Why this step and not another: the steps with the same effects that failed in earlier rehearsals
    for the same goal (empty for an order question, or when none failed)."""


Stage = Literal[
    "queued", "received", "state", "chain", "planned", "validated", "imagined", "rehearsed", "replanning",
    "executing",
    "executed", "mismatch", "achieved", "failed", "recorded",
]
"""``imagined``: a rehearsal failed (``step`` and ``failure`` say where and how); ``rehearsed``: the
whole plan succeeded in rehearsal."""


class Progress(Message, tag="progress"):
    """A stage of achieving a goal, published as it happens."""

    goal_id: str
    stage: Stage
    message: str
    plan_id: str = ""
    step: int | None = None
    schema: str = ""
    """The schema of step ``step`` (e.g. ``MoveToPreGrasp``), when the event is about a step."""
    args: tuple[str, ...] = ()
    """The arguments of step ``step``, in the schema's parameter order."""
    facts: tuple[Fact, ...] = ()
    failure: str = ""
    measured: AnyFailure | None = None
    """The typed failure of step ``step`` (stages ``imagined`` and ``executed``), with its measured numbers."""
    ruled_out: tuple[RuledOut, ...] = ()
    """At stage ``failed``: the steps that rehearsals ruled out for this goal, with their failures."""
    duration_s: float = 0.0
    """Wall time of this stage's own work (planning, the validated commit, the rehearsal, the step)."""
    commit_s: float = 0.0
    """Wall time of the HCG commits this stage made (executed steps: the new current states)."""
    queue_position: int | None = None
    """At stage ``queued``: how many goals are ahead of this one."""
    recording: str = ""
    """At stage ``recorded``: the path of the goal's Rerun recording (empty when none was made)."""


HEALTH = health_endpoint(SERVICE)
PLAN = Endpoint(SERVICE, "plan", PlanGoal, PlanReady | NoPlan)
PLAN_PDDL = Endpoint(SERVICE, "plan_pddl", PlanPddl, PddlPlan | NoPlan)
ACHIEVE = Endpoint(SERVICE, "achieve", Achieve, AchieveAccepted)
GET_GOAL = Endpoint(SERVICE, "get_goal", GetGoal, GoalReport)
EXPLAIN_STEP = Endpoint(SERVICE, "explain_step", ExplainStep, ExplanationReply)
EXPLAIN_ORDER = Endpoint(SERVICE, "explain_order", ExplainOrder, ExplanationReply)
EXPLAIN_INSTEAD = Endpoint(SERVICE, "explain_instead", ExplainInstead, ExplanationReply)
EXPLAIN_REPLAN = Endpoint(SERVICE, "explain_replan", ExplainReplan, ExplanationReply)
EXPLAIN_NO_PLAN = Endpoint(SERVICE, "explain_no_plan", ExplainNoPlan, ExplanationReply)
EXPLAIN_WHAT_IF = Endpoint(SERVICE, "explain_what_if", ExplainWhatIf, ExplanationReply)

PROGRESS = Topic("sophia/progress", Progress)

Request = (PlanGoal | PlanPddl | Achieve | GetGoal | ExplainStep | ExplainOrder | ExplainInstead | ExplainReplan
           | ExplainNoPlan | ExplainWhatIf)

ENDPOINTS = (HEALTH, PLAN, PLAN_PDDL, ACHIEVE, GET_GOAL, EXPLAIN_STEP, EXPLAIN_ORDER, EXPLAIN_INSTEAD, EXPLAIN_REPLAN,
             EXPLAIN_NO_PLAN, EXPLAIN_WHAT_IF)
TOPICS = (PROGRESS,)
