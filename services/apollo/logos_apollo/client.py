"""Apollo's side of the bus: following a goal's progress, turning requests into goals."""

from __future__ import annotations

import queue
import time
from collections.abc import Callable

from logos_shared import records
from logos_shared.bus import Bus
from logos_shared.domain import Goal
from logos_shared.errors import BadRequest, NoSuchService, NotFound, Timeout
from logos_shared.facts import Fact
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import sophia
from logos_shared.records import StoredPlan

FINAL_STAGES = ("recorded",)
WATCH_S = 0.5
"""While waiting for progress, how often the router and sophia are checked."""


def parse_goal(text: str) -> Goal:
    """A formal goal (see `Goal.parse`)."""
    return Goal.parse(text)


class GoalFollower:
    """Sends `Achieve` and yields the goal's progress events as they arrive, until it is recorded."""

    def __init__(self, bus: Bus) -> None:
        self.bus = bus
        self._events: queue.Queue[sophia.Progress] = queue.Queue()
        self._sub = None

    def __enter__(self) -> GoalFollower:
        self._sub = self.bus.subscribe(sophia.PROGRESS, self._events.put)
        time.sleep(0.1)  # let the subscription reach the router before the goal starts
        return self

    def __exit__(self, *exc: object) -> None:
        if self._sub is not None:
            self._sub.close()

    def achieve(self, goal: Goal, request: str = "", execute: bool = True) -> str:
        reply = self.accepted = self.bus.call(sophia.ACHIEVE, sophia.Achieve(goal=goal, request=request,
                                                                             execute=execute))
        self.goal_id = reply.goal_id
        return reply.goal_id

    def events(self, timeout_s: float, on_each: Callable[[sophia.Progress], None] | None = None):
        """Progress of the current goal, in order; raises `Timeout` if it stalls for `timeout_s`."""
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                event = self._events.get(timeout=max(0.0, min(WATCH_S, deadline - time.monotonic())))
            except queue.Empty:
                # every WATCH_S: the router first (without it every service looks gone), then sophia
                self.bus.check_router()
                if not self.bus.alive("sophia", timeout=WATCH_S):
                    self.bus.check_router()  # the router may have gone while presence was asked
                    raise NoSuchService("sophia stopped while achieving the goal", service="sophia") from None
                if time.monotonic() >= deadline:
                    raise Timeout(f"no progress on goal {self.goal_id} for {timeout_s:g} s") from None
                continue
            if event.goal_id != self.goal_id:
                continue
            deadline = time.monotonic() + timeout_s
            if on_each is not None:
                on_each(event)
            yield event
            if event.stage in FINAL_STAGES:
                return



class AmbiguousPlanId(BadRequest):
    """A plan id prefix that starts more than one plan's id."""

    def __init__(self, prefix: str, candidates: tuple[str, ...]) -> None:
        super().__init__(f"plan id {prefix!r} is ambiguous: it starts {len(candidates)} plans' ids "
                         f"({', '.join(candidates)}); give more of it", prefix=prefix,
                         candidates=",".join(candidates))
        self.candidates = candidates


def resolve_plan(bus: Bus, prefix: str) -> str:
    """The whole id of the one plan whose id starts with ``prefix`` (like git's short hashes).

    Raises `NotFound` when none does and `AmbiguousPlanId`, naming the candidates, when several do."""
    prefix = prefix.strip().lower()
    if not prefix:
        raise BadRequest("a plan id (or the start of one) is needed; 'logos plans' lists them")
    return match_prefix(prefix, [h.plan_id for h in records.plan_headers(
        bus.call(hcg.LIST_PLANS, hcg.ListPlans()).nodes)])


def match_prefix(prefix: str, ids: list[str]) -> str:
    """The one id of ``ids`` that is ``prefix`` or starts with it (see `resolve_plan`)."""
    if prefix in ids:
        return prefix
    matches = tuple(i for i in ids if i.startswith(prefix))
    if not matches:
        raise NotFound(f"no plan id starts with {prefix!r}; 'logos plans' lists them", prefix=prefix)
    if len(matches) > 1:
        raise AmbiguousPlanId(prefix, matches)
    return matches[0]


def stored_plan(bus: Bus, plan_id: str) -> StoredPlan:
    """A plan as the HCG holds it: its header, its steps with their status, and their order."""
    reply = bus.call(hcg.GET_PLAN, hcg.GetPlan(plan=plan_id))
    return records.stored_plan(plan_id, reply.nodes, reply.rels)


class GoalWatch:
    """What a goal's progress has said so far, kept event by event for its final result."""

    def __init__(self, execute: bool = True) -> None:
        self.execute = execute
        self.outcome: str = "failed"
        self.plan_id = ""
        self.facts: tuple[Fact, ...] = ()
        self.failure = ""
        self.recording = ""

    def see(self, event: sophia.Progress) -> None:
        if event.plan_id:
            self.plan_id = event.plan_id
        if event.stage in ("state", "executed", "mismatch", "achieved") and event.facts:
            self.facts = event.facts
        match event.stage:
            case "rehearsed" if not self.execute:
                self.outcome = "rehearsed"
            case "achieved":
                self.outcome = "achieved"
            case "failed":
                self.outcome, self.failure = "failed", event.message
            case "recorded":
                self.recording = event.recording
