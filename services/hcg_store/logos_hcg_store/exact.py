"""Exact cosine search in memory: every node's normalised embedding, one matrix per scope.

Milvus Lite walks every row of a collection in Python on each filtered search (de-duplicating row
versions across segments, building the filter mask row by row), so its search time grows with the
collection whatever the vector index. hcg-store on Milvus Lite therefore keeps this copy of the
collection, built from Milvus at start and changed with every write after Milvus took it: a search
is one matrix product per scope searched and a mask over the nodes' kinds.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Entry:
    """What a search returns of a node besides its score."""

    uuid: str
    name: str
    scope: str
    kind: str
    labels: tuple[str, ...]


class _Block:
    """The nodes of one scope: a matrix of their vectors (grown by doubling), their kinds as ids."""

    def __init__(self, dimension: int) -> None:
        self.vectors = np.zeros((16, dimension), dtype=np.float32)
        self.kinds = np.zeros(16, dtype=np.int32)
        self.entries: list[Entry] = []

    def append(self, entry: Entry, vector: np.ndarray, kind: int) -> int:
        row = len(self.entries)
        if row == len(self.kinds):
            self.vectors = np.concatenate([self.vectors, np.zeros_like(self.vectors)])
            self.kinds = np.concatenate([self.kinds, np.zeros_like(self.kinds)])
        self.vectors[row] = vector
        self.kinds[row] = kind
        self.entries.append(entry)
        return row

    def remove(self, row: int) -> Entry | None:
        """Remove a row by moving the last one into its place; the moved entry (None: none moved)."""
        last = len(self.entries) - 1
        moved = None
        if row != last:
            self.vectors[row] = self.vectors[last]
            self.kinds[row] = self.kinds[last]
            self.entries[row] = moved = self.entries[last]
        self.entries.pop()
        return moved

    def best(self, query: np.ndarray, limit: int, kinds: np.ndarray | None) -> list[tuple[float, Entry]]:
        count = len(self.entries)
        if count == 0:
            return []
        scores = self.vectors[:count] @ query
        if kinds is not None:
            scores = np.where(np.isin(self.kinds[:count], kinds), scores, -np.inf)
        found = min(limit, count if kinds is None else int(np.isfinite(scores).sum()))
        if found == 0:
            return []
        top = np.argpartition(-scores, found - 1)[:found] if found < count else np.arange(count)
        top = top[np.argsort(-scores[top], kind="stable")]
        return [(float(scores[i]), self.entries[i]) for i in top]


class ExactIndex:
    """Node embeddings by scope, searched exactly; safe to use from several threads."""

    def __init__(self, dimension: int) -> None:
        self.dimension = dimension
        self._blocks: dict[str, _Block] = {}
        self._at: dict[str, tuple[str, int]] = {}
        """uuid -> (scope, row)."""
        self._kind_ids: dict[str, int] = {}
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._at)

    def uuids(self) -> set[str]:
        with self._lock:
            return set(self._at)

    def put(self, entries: Sequence[Entry], vectors: np.ndarray) -> None:
        """Add or replace the nodes of `entries`, with their vectors (normalised here)."""
        vectors = np.asarray(vectors, dtype=np.float32).reshape(len(entries), self.dimension)
        vectors = vectors / np.maximum(np.linalg.norm(vectors, axis=1, keepdims=True), 1e-12)
        with self._lock:
            for entry, vector in zip(entries, vectors):
                self._drop(entry.uuid)
                kind = self._kind_ids.setdefault(entry.kind, len(self._kind_ids))
                block = self._blocks.get(entry.scope)
                if block is None:
                    block = self._blocks[entry.scope] = _Block(self.dimension)
                self._at[entry.uuid] = (entry.scope, block.append(entry, vector, kind))

    def remove(self, uuids: Iterable[str]) -> None:
        with self._lock:
            for uuid in uuids:
                self._drop(uuid)

    def _drop(self, uuid: str) -> None:
        where = self._at.pop(uuid, None)
        if where is None:
            return
        scope, row = where
        block = self._blocks[scope]
        moved = block.remove(row)
        if moved is not None:
            self._at[moved.uuid] = (scope, row)
        if not block.entries:
            del self._blocks[scope]

    def search(self, vector: np.ndarray, limit: int, kinds: Iterable[str] | None = None,
               scope: str | None = "") -> list[tuple[float, Entry]]:
        """The `limit` nodes nearest to `vector` by cosine, best first: of one scope (None: every
        scope), of one of `kinds` (None: any kind)."""
        query = np.asarray(vector, dtype=np.float32)
        query = query / max(float(np.linalg.norm(query)), 1e-12)
        with self._lock:
            wanted = None
            if kinds is not None:
                wanted = np.array([self._kind_ids[k] for k in kinds if k in self._kind_ids], dtype=np.int32)
                if wanted.size == 0:
                    return []
            blocks = list(self._blocks.values()) if scope is None else [b for b in (self._blocks.get(scope),) if b]
            found = [hit for block in blocks for hit in block.best(query, limit, wanted)]
        found.sort(key=lambda hit: -hit[0])
        return found[:limit]
