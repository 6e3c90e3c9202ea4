"""The hermes process: requests in English to goals, plans to English, over the bus.

The world (entities, concepts, domain model) comes from hcg-store and is refreshed after every change
event that touches it; when hcg-store is not up yet, the first parse retries and replies
``Unavailable`` naming hcg-store if it still cannot read it.
"""

from __future__ import annotations

import logging
import sys

from logos_shared.errors import LogosError, Unavailable
from logos_shared.graph import NodeRecord, RelRecord
from logos_shared.messages import hcg_store as hmsg
from logos_shared.messages import hermes as msg
from logos_shared.node import Node, run_node

from logos_hermes.model import Hit, default_model
from logos_hermes.service import HermesService
from logos_hermes.world import World

log = logging.getLogger("logos.hermes")


class BusSearcher:
    """hcg-store's semantic search (``SEARCH``)."""

    def __init__(self, bus) -> None:
        self.bus = bus

    def search(self, text: str, limit: int, labels: tuple[str, ...] = ()) -> list[Hit]:
        reply = self.bus.call(hmsg.SEARCH, hmsg.Search(text=text[:1000], limit=limit, labels=labels), timeout=5.0)
        return [Hit(h.name, tuple(h.labels), h.score) for h in reply.hits]


class HermesNode(Node):
    """Parses requests into goals over grounded HCG entities and explains plans in English."""

    service = msg.SERVICE

    def on_configure(self) -> None:
        self._concepts: dict[str, NodeRecord] = {}
        self._concept_rels: list[RelRecord] = []
        self._concepts_stale = True
        self.hermes = HermesService(default_model(), self._fetch_world, BusSearcher(self.bus))
        self.serve(msg.PARSE, lambda r: self.hermes.parse(r.utterance))
        self.serve(msg.ANSWER, lambda r: self.hermes.answer(r.utterance, r.choices))
        self.serve(msg.EXPLAIN, lambda r: msg.ExplanationText(sentences=tuple(self.hermes.explain(r.plan, r.answer))))
        self.subscribe(hmsg.CHANGES, self._on_change)
        try:
            self.hermes.refresh()
        except Unavailable as exc:
            log.warning("%s; will retry on the first request", exc)

    def _on_change(self, event: hmsg.ChangeEvent) -> None:
        if not event.labels or "Concept" in event.labels:
            self._concepts_stale = True
        self.hermes.invalidate(event.labels)

    def _fetch_world(self) -> World:
        try:
            entities = self.bus.call(hmsg.GET_ENTITIES, hmsg.GetEntities(), timeout=10.0)
            model = self.bus.call(hmsg.GET_DOMAIN_MODEL, hmsg.GetDomainModel(), timeout=20.0)
            if self._concepts_stale:
                self._fetch_concepts()
        except LogosError as exc:
            raise Unavailable(f"hcg-store did not answer: {exc}", service="hcg-store") from exc
        nodes = {n.uuid: n for n in entities.nodes}
        for uuid, node in self._concepts.items():
            nodes.setdefault(uuid, node)
        rels = list(entities.rels) + self._concept_rels
        return World.from_records(nodes.values(), rels, model.model, model.revision)

    def _fetch_concepts(self) -> None:
        """Every Concept with its synonyms (GET_ENTITIES has only those above some entity: a Cup that no
        entity is would be missing, and "mug" would not be known as a Cup)."""
        taxonomy = self.bus.call(hmsg.GET_CONCEPTS, hmsg.GetConcepts(), timeout=10.0)
        self._concepts = {n.uuid: n for n in taxonomy.nodes}
        self._concept_rels = list(taxonomy.rels)
        self._concepts_stale = False

    def health_detail(self) -> dict[str, str]:
        world = self.hermes.world
        if world is None:
            return {"world": "not loaded"}
        return {"entities": str(len(world.entities)), "concepts": str(len(world.concepts)),
                "revision": world.revision, "model": getattr(self.hermes.model, "name", "")}


def main() -> int:
    return run_node(HermesNode)


if __name__ == "__main__":
    sys.exit(main())
