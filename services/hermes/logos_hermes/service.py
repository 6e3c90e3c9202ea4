"""Hermes's logic behind the bus: a parser over the latest world, rebuilt when the HCG changes.

No transport here: the world is fetched through a callable (the node passes one that asks hcg-store),
so tests and benchmarks drive the same object in-process.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Iterable

from logos_shared.errors import LogosError, Unavailable
from logos_shared.messages.hermes import Choice
from logos_shared.plans import Explanation, Plan

from logos_hermes.explain import explain
from logos_hermes.model import LanguageModel, Searcher
from logos_hermes.parser import CONFIRM_BELOW, Parser, ParseResult
from logos_hermes.world import World

log = logging.getLogger("logos.hermes")

WORLD_LABELS = frozenset({"Entity", "Concept", "State", "ProcessSchema", "StateTemplate", "Parameter"})
"""Changes to nodes with these labels change what words can refer to (or what the domain supports)."""


class HermesService:
    """Parses requests against the live world and renders plans; the world is fetched lazily."""

    def __init__(self, model: LanguageModel, fetch_world: Callable[[], World], searcher: Searcher | None = None,
                 confirm_below: float = CONFIRM_BELOW) -> None:
        self.model = model
        self.searcher = searcher
        self.confirm_below = confirm_below
        self._fetch_world = fetch_world
        self._parser: Parser | None = None
        self._stale = True
        self._lock = threading.Lock()

    @property
    def world(self) -> World | None:
        return self._parser.world if self._parser is not None else None

    def invalidate(self, labels: Iterable[str] = ()) -> None:
        """The HCG changed: refresh before the next parse if the change can affect grounding."""
        labels = set(labels)
        if not labels or labels & WORLD_LABELS:
            self._stale = True

    def refresh(self) -> Parser:
        """Fetch the world now; raises `Unavailable` when it cannot be fetched and none is known."""
        with self._lock:
            if not self._stale and self._parser is not None:
                return self._parser
            try:
                world = self._fetch_world()
            except LogosError as exc:
                if self._parser is not None:
                    log.warning("could not refresh the world, keeping the last one: %s", exc)
                    return self._parser
                raise Unavailable(f"hermes cannot read the world from hcg-store: {exc}", service="hcg-store") from exc
            self._parser = Parser(world, self.model, self.searcher, self.confirm_below)
            self._stale = False
            log.info("world: %d entities, %d concepts", len(world.entities), len(world.concepts))
            return self._parser

    def _current(self) -> Parser:
        return self._parser if not self._stale and self._parser is not None else self.refresh()

    def parse(self, utterance: str) -> ParseResult:
        return self._current().parse(utterance)

    def answer(self, utterance: str, choices: tuple[Choice, ...]) -> ParseResult:
        """The request continued with the user's answers to its clarifying questions."""
        return self._current().answer(utterance, choices)

    def explain(self, plan: Plan | None, answer: Explanation | None = None) -> list[str]:
        world = self.world
        if world is None:
            try:
                world = self.refresh().world
            except Unavailable:
                world = None  # plans render without the world; entity names read plainly
        if world is None:
            return explain(plan, answer)

        def namer(name: str) -> str:
            entity = world.entities.get(name)
            return entity.phrase if entity is not None else name.replace("_", " ")

        return explain(plan, answer, namer, world.words.predicates)
