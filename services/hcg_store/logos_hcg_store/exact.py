"""Exact cosine search in memory: every node's normalised embedding, one matrix per scope and kind.

Milvus Lite walks every row of a collection in Python on each filtered search (de-duplicating row
versions across segments, building the filter mask row by row), so its search time grows with the
collection whatever the vector index. hcg-store on Milvus Lite therefore keeps this copy of the
collection, built from Milvus at start and changed with every write after Milvus took it: a search
is one matrix product per (scope, kind) it keeps, so a filter narrows what is read.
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
    """The nodes of one scope and kind: a matrix of their vectors, grown by doubling."""

    def __init__(self, dimension: int) -> None:
        self.vectors = np.zeros((16, dimension), dtype=np.float32)
        self.entries: list[Entry] = []

    def append(self, entry: Entry, vector: np.ndarray) -> int:
        row = len(self.entries)
        if row == len(self.vectors):
            self.vectors = np.concatenate([self.vectors, np.zeros_like(self.vectors)])
        self.vectors[row] = vector
        self.entries.append(entry)
        return row

    def remove(self, row: int) -> Entry | None:
        """Remove a row by moving the last one into its place; the moved entry (None: none moved)."""
        last = len(self.entries) - 1
        moved = None
        if row != last:
            self.vectors[row] = self.vectors[last]
            self.entries[row] = moved = self.entries[last]
        self.entries.pop()
        return moved

    def best(self, query: np.ndarray, limit: int) -> list[tuple[float, Entry]]:
        count = len(self.entries)
        scores = self.vectors[:count] @ query
        found = min(limit, count)
        top = np.argpartition(-scores, found - 1)[:found] if found < count else np.arange(count)
        top = top[np.argsort(-scores[top], kind="stable")]
        return [(float(scores[i]), self.entries[i]) for i in top]


class ExactIndex:
    """Node embeddings by scope, searched exactly; safe to use from several threads."""

    def __init__(self, dimension: int) -> None:
        self.dimension = dimension
        self._blocks: dict[tuple[str, str], _Block] = {}
        self._at: dict[str, tuple[tuple[str, str], int]] = {}
        """uuid -> ((scope, kind), row)."""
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
                key = (entry.scope, entry.kind)
                block = self._blocks.get(key)
                if block is None:
                    block = self._blocks[key] = _Block(self.dimension)
                self._at[entry.uuid] = (key, block.append(entry, vector))

    def remove(self, uuids: Iterable[str]) -> None:
        with self._lock:
            for uuid in uuids:
                self._drop(uuid)

    def _drop(self, uuid: str) -> None:
        where = self._at.pop(uuid, None)
        if where is None:
            return
        key, row = where
        block = self._blocks[key]
        moved = block.remove(row)
        if moved is not None:
            self._at[moved.uuid] = (key, row)
        if not block.entries:
            del self._blocks[key]

    def search(self, vector: np.ndarray, limit: int, kinds: Iterable[str] | None = None,
               scope: str | None = "") -> list[tuple[float, Entry]]:
        """The `limit` nodes nearest to `vector` by cosine, best first: of one scope (None: every
        scope), of one of `kinds` (None: any kind)."""
        query = np.asarray(vector, dtype=np.float32)
        query = query / max(float(np.linalg.norm(query)), 1e-12)
        wanted = None if kinds is None else set(kinds)
        with self._lock:
            found = [hit for (in_scope, kind), block in self._blocks.items()
                     if (scope is None or in_scope == scope) and (wanted is None or kind in wanted)
                     for hit in block.best(query, limit)]
        found.sort(key=lambda hit: -hit[0])
        return found[:limit]
