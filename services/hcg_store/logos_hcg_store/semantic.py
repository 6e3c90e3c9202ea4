"""Semantic search over the HCG: node texts embedded offline, stored in Milvus (Lite by default).

One collection holds a row per named node: its uuid, name, scope (empty for the agent's own world),
labels (with their superclasses, so a search for ``Process`` finds plan steps) and embedding. Scope
and labels are fields of their own, so a filtered search never matches text inside a string. The
vector index is chosen per backend (`index_for`); a collection written with another layout is
dropped and created anew, and the caller re-embeds from Neo4j (``created`` says so).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

from pymilvus import DataType, MilvusClient, MilvusException

from logos_shared.embedding import Embedder, node_text
from logos_shared.errors import Unavailable
from logos_shared.graph import NodeRecord
from logos_shared.messages import hcg_store as msg
from logos_shared.records import scope_of, words_of


_LABEL = re.compile(r"^[A-Z][A-Za-z0-9]*$")
MAX_LABELS = 32
LABEL_LENGTH = 64
SCOPE_LENGTH = 200
NAME_LENGTH = 512


@dataclass(frozen=True)
class VectorIndex:
    """A vector index type with its build and search parameters."""

    index_type: str
    build: dict = field(default_factory=dict)
    search: dict = field(default_factory=dict)


# Measured with scripts/bench/hcg.py (README, "Semantic search"): HNSW keeps p50 in milliseconds at
# 100k nodes where FLAT scans every row; ef is the candidate list, kept above the largest limit (100).
LITE_INDEX = VectorIndex("HNSW", {"M": 16, "efConstruction": 200}, {"ef": 160})
SERVER_INDEX = VectorIndex("HNSW", {"M": 16, "efConstruction": 200}, {"ef": 160})


def is_server(uri: str) -> bool:
    """A Milvus server URI (``http://host:port``), as against a Milvus Lite data folder."""
    return "://" in uri


def index_for(uri: str) -> VectorIndex:
    return SERVER_INDEX if is_server(uri) else LITE_INDEX


def _literal(text: str) -> str:
    """A Milvus filter string literal holding `text` exactly."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def scope_filter(scope: msg.SearchScope) -> str:
    """The filter expression that keeps the nodes of one scope (empty: every scope)."""
    if isinstance(scope, msg.AllScopes):
        return ""
    name = scope.name if isinstance(scope, msg.PddlScope) else ""
    return f"scope == {_literal(name)}"


def label_filter(labels: Iterable[str]) -> str:
    """The filter expression that keeps nodes with at least one of `labels` (empty: no filter)."""
    wanted = sorted(set(labels))
    for label in wanted:
        if not _LABEL.match(label):
            raise ValueError(f"not a label: {label!r}")
    if not wanted:
        return ""
    return f"array_contains_any(labels, [{', '.join(_literal(l) for l in wanted)}])"


class SemanticIndex:
    """One Milvus collection of node embeddings keyed by uuid."""

    def __init__(self, uri: str, collection: str, embedder: Embedder) -> None:
        self.embedder = embedder
        self.collection = collection
        self.index = index_for(uri)
        try:
            self.client = MilvusClient(uri)
        except MilvusException as exc:
            hint = " (Milvus Lite allows one process per data folder: is another hcg-store running?)" \
                if not is_server(uri) else ""
            raise Unavailable(f"cannot open Milvus at {uri}: {exc}{hint}", uri=uri) from exc
        self.server = is_server(uri)
        self.created = False
        """True when the collection was created empty here (new home, or an older layout replaced)."""
        if self.client.has_collection(collection) and not self._layout_matches():
            self.client.drop_collection(collection)
        if not self.client.has_collection(collection):
            self._create()
            self.created = True
        self.client.load_collection(collection)

    def _schema(self):
        schema = MilvusClient.create_schema(auto_id=False, enable_dynamic_field=False)
        schema.add_field("uuid", DataType.VARCHAR, is_primary=True, max_length=64)
        schema.add_field("name", DataType.VARCHAR, max_length=NAME_LENGTH)
        schema.add_field("scope", DataType.VARCHAR, max_length=SCOPE_LENGTH)
        schema.add_field("labels", DataType.ARRAY, element_type=DataType.VARCHAR, max_capacity=MAX_LABELS,
                         max_length=LABEL_LENGTH)
        schema.add_field("embedding", DataType.FLOAT_VECTOR, dim=self.embedder.dimension)
        return schema

    def _create(self) -> None:
        params = self.client.prepare_index_params()
        params.add_index("embedding", index_type=self.index.index_type, metric_type="COSINE",
                         params=self.index.build)
        if not self.server:  # Milvus Lite answers `scope == ...` from an inverted index, not a scan
            params.add_index("scope", index_type="INVERTED")
        # Strong consistency: a search right after a commit sees the commit (a server defaults to Bounded)
        self.client.create_collection(self.collection, schema=self._schema(), index_params=params,
                                      consistency_level="Strong")

    def _layout_matches(self) -> bool:
        """Whether the stored collection has this version's fields, dimension and vector index."""
        described = self.client.describe_collection(self.collection)
        stored = {f["name"]: (f["type"], f.get("params", {}).get("dim")) for f in described["fields"]}
        wanted = {f.name: (f.dtype, f.params.get("dim")) for f in self._schema().fields}
        if {k: (t, int(d) if d else None) for k, (t, d) in stored.items()} != \
                {k: (t, int(d) if d else None) for k, (t, d) in wanted.items()}:
            return False
        try:
            index = self.client.describe_index(self.collection, "embedding")
        except MilvusException:
            return False
        return bool(index) and index.get("index_type") == self.index.index_type

    def close(self) -> None:
        self.client.close()

    def upsert(self, nodes: Iterable[NodeRecord]) -> int:
        """Embed and store named nodes (their labels as given: the caller adds superclasses)."""
        rows = [(n, text) for n in nodes if (text := node_text(n))]
        if not rows:
            return 0
        vectors = self.embedder.embed([text for _, text in rows])
        data = [
            {"uuid": n.uuid, "name": words_of(n).name[:NAME_LENGTH],
             "scope": scope_of(n)[:SCOPE_LENGTH],
             "labels": [l[:LABEL_LENGTH] for l in n.labels[:MAX_LABELS]], "embedding": vec.tolist()}
            for (n, _), vec in zip(rows, vectors)
        ]
        self.client.upsert(self.collection, data)
        return len(data)

    def delete(self, uuids: Iterable[str]) -> None:
        ids = list(uuids)
        if ids:
            self.client.delete(self.collection, ids=ids)

    def uuids(self) -> set[str]:
        found: set[str] = set()
        iterator = self.client.query_iterator(self.collection, batch_size=1000, filter="", output_fields=["uuid"])
        try:
            while batch := iterator.next():
                found.update(row["uuid"] for row in batch)
        finally:
            iterator.close()
        return found

    def search(self, text: str, limit: int, labels: Iterable[str] = (),
               scope: msg.SearchScope = msg.WorldScope()) -> list[msg.SearchHit]:
        """The nearest nodes of `scope` with one of `labels` (any label when empty), best first."""
        vector = self.embedder.embed([text])[0].tolist()
        expr = " and ".join(f for f in (scope_filter(scope), label_filter(labels)) if f)
        hits = self.client.search(
            self.collection, data=[vector], limit=limit, filter=expr,
            output_fields=["uuid", "name", "labels", "scope"],
            search_params={"metric_type": "COSINE", "params": self.index.search},
        )[0]
        return [msg.SearchHit(uuid=e["uuid"], name=e["name"], labels=tuple(e["labels"]), scope=e["scope"],
                              score=round(float(hit["distance"]), 4))
                for hit in hits for e in (hit["entity"],)]
