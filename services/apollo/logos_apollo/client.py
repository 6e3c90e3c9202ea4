"""Apollo's side of the bus: following a goal's progress, turning requests into goals."""

from __future__ import annotations

import queue
import time
from collections.abc import Callable

from logos_shared.bus import Bus
from logos_shared.domain import Goal
from logos_shared.errors import NoSuchService, Timeout
from logos_shared.messages import sophia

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
        reply = self.bus.call(sophia.ACHIEVE, sophia.Achieve(goal=goal, request=request, execute=execute))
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

