"""The one interface hermes's language understanding depends on, and its offline implementation.

`LanguageModel` is all the parser asks of a model: vectors for texts whose dot products are
similarities. The default wraps the offline Universal Sentence Encoder port; any other model (a
MiniLM, an LLM's embedding endpoint) plugs in by implementing ``embed``. `Searcher` is the semantic
search over HCG nodes (hcg-store's ``SEARCH`` on the bus, or `LocalIndex` in-process).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from logos_shared.embedding import CachedEmbedder, UniversalSentenceEncoder, node_text
from logos_shared.graph import NodeRecord
from logos_shared.records import words_of


class LanguageModel(Protocol):
    """Unit-length vectors for texts (rows), so that ``a @ b`` is a cosine similarity."""

    name: str

    def embed(self, texts: Sequence[str]) -> np.ndarray: ...


def default_model() -> LanguageModel:
    """The offline Universal Sentence Encoder (numpy, one thread), with a cache of embedded texts."""
    return CachedEmbedder(UniversalSentenceEncoder())


@dataclass(frozen=True)
class Hit:
    name: str
    labels: tuple[str, ...]
    score: float


class Searcher(Protocol):
    """Nearest HCG nodes to a text, best first (only nodes with one of ``labels`` when given)."""

    def search(self, text: str, limit: int, labels: tuple[str, ...] = ()) -> list[Hit]: ...


class LocalIndex:
    """In-process semantic search over node records, embedded as hcg-store embeds them."""

    def __init__(self, model: LanguageModel, nodes: Iterable[NodeRecord]) -> None:
        self.model = model
        rows = [(n, text) for n in nodes if (text := node_text(n))]
        self._nodes = [n for n, _ in rows]
        self._matrix = model.embed([t for _, t in rows]) if rows else np.zeros((0, 1), dtype=np.float32)

    def search(self, text: str, limit: int, labels: tuple[str, ...] = ()) -> list[Hit]:
        if not self._nodes:
            return []
        scores = self._matrix @ self.model.embed([text])[0]
        out = []
        for i in np.argsort(-scores):
            node = self._nodes[int(i)]
            if labels and not set(labels) & set(node.labels):
                continue
            out.append(Hit(words_of(node).name, tuple(node.labels), float(scores[int(i)])))
            if len(out) >= limit:
                break
        return out
