"""What the dashboard shows live: the latest of each kind of news, fanned out to every open page.

Free of transport: the node feeds it bus events, the web server drains one queue per page. A page
that connects later first gets the current picture (goal and stages, plan, world, recent validation
failures), then the news as it comes.
"""

from __future__ import annotations

import collections
import queue
import threading
from typing import Any

import msgspec

from logos_shared.facts import Fact

PAGE_QUEUE = 20_000
"""News a page may fall behind by; past it the page is dropped (its EventSource reconnects)."""
KEPT_REJECTIONS = 50
KEPT_HISTORY = 200
"""States kept per entity in its history."""


class News(msgspec.Struct, frozen=True):
    """One item for the pages: ``kind`` names the browser event, ``data`` is JSON-ready."""

    kind: str
    data: Any


def _builtins(value: Any) -> Any:
    return msgspec.to_builtins(value, str_keys=True)


class LiveView:
    """The current picture and the open pages."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._pages: list[queue.Queue[News | None]] = []
        self.goal: dict | None = None
        """The goal being worked on: its id, request and every stage so far."""
        self.plan: dict | None = None
        self.world: dict | None = None
        self.scene: dict | None = None
        self.rejections: collections.deque[dict] = collections.deque(maxlen=KEPT_REJECTIONS)
        self._history: dict[str, collections.deque[dict]] = {}

    # pages -----------------------------------------------------------------------------------
    def connect(self) -> queue.Queue[News | None]:
        """A new page's queue, holding the current picture first."""
        page: queue.Queue[News | None] = queue.Queue(PAGE_QUEUE)
        with self._lock:
            for news in self._picture():
                page.put_nowait(news)
            self._pages.append(page)
        return page

    def disconnect(self, page: queue.Queue) -> None:
        with self._lock:
            if page in self._pages:
                self._pages.remove(page)

    def close(self) -> None:
        """Tell every page's stream to end."""
        with self._lock:
            pages, self._pages = self._pages, []
        for page in pages:
            try:
                page.put_nowait(None)
            except queue.Full:
                pass

    def _picture(self) -> list[News]:
        # the plan before the goal's stages, which mark its steps
        news = [News(k, v) for k, v in (("scene", self.scene), ("world", self.world), ("plan", self.plan),
                                        ("goal", self.goal)) if v is not None]
        news += [News("rejection", r) for r in self.rejections]
        return news

    def _emit(self, news: News) -> None:
        """Under the lock: to every page; a page too far behind is dropped."""
        for page in list(self._pages):
            try:
                page.put_nowait(news)
            except queue.Full:
                self._pages.remove(page)

    def snapshot(self) -> dict:
        with self._lock:
            return {n.kind: n.data for n in self._picture() if n.kind != "rejection"} | {
                "rejections": list(self.rejections)}

    # news --------------------------------------------------------------------------------------
    def progress(self, event: Any) -> None:
        """A stage of a goal (sophia's `Progress`): a new goal starts a new list of stages."""
        stage = _builtins(event)
        with self._lock:
            if self.goal is None or self.goal["goal_id"] != event.goal_id:
                self.goal = {"goal_id": event.goal_id, "stages": []}
            self.goal["stages"].append(stage)
            if event.facts and event.stage in ("state", "executed", "mismatch", "achieved"):
                self._remember(event.facts, event.stage, event.step)
            self._emit(News("progress", stage))

    def plan_made(self, plan_id: str, goal_id: str, plan: Any) -> None:
        with self._lock:
            self.plan = {"plan_id": plan_id, "goal_id": goal_id, "plan": _builtins(plan)}
            self._emit(News("plan", self.plan))

    def world_state(self, state: Any, source: str) -> None:
        """An observed state of the world (talos's `ObservedState`)."""
        with self._lock:
            self.world = {"source": source, "state": _builtins(state)}
            self._emit(News("world", self.world))

    def frame(self, frame: Any) -> None:
        """The world moving (talos's `WorldFrame`): passed on, not kept."""
        with self._lock:
            self._emit(News("frame", _builtins(frame)))

    def scene_built(self, entities: list[dict]) -> None:
        """The entities of the world with their geometry, for drawing it."""
        with self._lock:
            self.scene = {"entities": entities}
            self._emit(News("scene", self.scene))

    def rejected(self, event: Any) -> None:
        """A commit the validator refused (hcg-store's `ChangeRejected`)."""
        with self._lock:
            item = _builtins(event)
            self.rejections.append(item)
            self._emit(News("rejection", item))

    def changed(self, event: Any) -> None:
        """A commit was applied (hcg-store's `ChangeEvent`)."""
        with self._lock:
            self._emit(News("change", _builtins(event)))

    # history -----------------------------------------------------------------------------------
    def _remember(self, facts: tuple[Fact, ...], stage: str, step: int | None) -> None:
        by_entity: dict[str, list[str]] = {}
        for fact in facts:
            for entity in dict.fromkeys(fact.args):
                by_entity.setdefault(entity, []).append(str(fact))
        for entity, held in by_entity.items():
            past = self._history.setdefault(entity, collections.deque(maxlen=KEPT_HISTORY))
            if not past or past[-1]["facts"] != held:
                past.append({"goal_id": self.goal["goal_id"] if self.goal else "", "stage": stage, "step": step,
                             "facts": held})

    def history(self, entity: str) -> list[dict]:
        """The states of `entity` seen since the dashboard started, oldest first, each when it changed."""
        with self._lock:
            return list(self._history.get(entity, ()))
