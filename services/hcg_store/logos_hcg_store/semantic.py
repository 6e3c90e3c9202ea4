"""Semantic search over the HCG: node texts embedded offline, stored in Milvus (Lite by default).

One collection holds a row per named node: its uuid, name, scope (empty for the agent's own world),
kind (its most specific label), labels (with their superclasses, as Neo4j stores them) and
embedding. Filters compare whole scalar fields, which Milvus Lite answers from inverted indexes: a
scope is ``scope == "…"``, and a label filter is ``kind in [...]`` over the wanted labels and all
their subclasses (a search for ``Process`` finds plan steps). A node with several unrelated specific
labels is found by its deepest one. The vector index is chosen per backend (`index_for`); a
collection written with another layout is dropped and created anew, and the caller re-embeds from
Neo4j (``created`` says so).

On a Milvus server, searches go to the server's own index. On Milvus Lite, Milvus stays the system
of record but searches are answered by an exact in-memory copy (`ExactIndex`), read from Milvus at
start and changed after each write Milvus took: Lite walks every row in Python on each filtered
search, so its search time grows with the collection (README, "Semantic search").
"""

from __future__ import annotations

import logging
import re
import time
import shutil
import tempfile
import threading
from collections.abc import Iterable
from concurrent import futures
from dataclasses import dataclass, field
from pathlib import Path

from pymilvus import DataType, MilvusClient, MilvusException

from logos_hcg_store.exact import Entry, ExactIndex
from logos_hcg_store.store import BASE_LABEL
from logos_shared.embedding import Embedder, node_text
from logos_shared.errors import Unavailable
from logos_shared.graph import NodeRecord
from logos_shared.messages import hcg_store as msg
from logos_shared.ontology import Ontology
from logos_shared.records import scope_of, words_of

log = logging.getLogger("logos.hcg_store")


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


def scope_name(scope: msg.SearchScope) -> str | None:
    """The `scope` field of the nodes a search scope keeps (None: every scope)."""
    if isinstance(scope, msg.AllScopes):
        return None
    return scope.name if isinstance(scope, msg.PddlScope) else ""


def scope_filter(scope: msg.SearchScope) -> str:
    """The filter expression that keeps the nodes of one scope (empty: every scope)."""
    name = scope_name(scope)
    return "" if name is None else f"scope == {_literal(name)}"


def kind_filter(kinds: Iterable[str]) -> str:
    """The filter expression that keeps nodes of one of `kinds` (empty: no filter)."""
    wanted = sorted(set(kinds))
    for label in wanted:
        if not _LABEL.match(label):
            raise ValueError(f"not a label: {label!r}")
    return f"kind in [{', '.join(_literal(l) for l in wanted)}]" if wanted else ""


class _Flusher:
    """Milvus Lite searches rows it has not flushed yet by converting them row by row, on every
    search; flushing after each write, in the background, keeps that part a handful of rows."""

    def __init__(self, client: MilvusClient, collection: str) -> None:
        self.client = client
        self.collection = collection
        self._dirty = threading.Event()
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="milvus-flush", daemon=True)
        self._thread.start()

    def written(self) -> None:
        self._dirty.set()

    def _run(self) -> None:
        while True:
            self._dirty.wait()
            if self._closed:
                return
            self._dirty.clear()
            try:
                self.client.flush(self.collection)
            except MilvusException:
                log.exception("flushing the semantic index failed (its rows stay searchable)")

    def close(self) -> None:
        self._closed = True
        self._dirty.set()
        self._thread.join(30)


class LiteServer:
    """Milvus Lite in this process, served to this process only.

    pymilvus opens a ``.db`` path by starting Milvus Lite's gRPC server on a TCP port of 127.0.0.1,
    unauthenticated, so any local user could read and rewrite the index. Here the same server listens
    on a unix socket in a new folder only this user may enter (mode 700), and nothing on TCP.
    """

    def __init__(self, data_dir: str) -> None:
        import grpc
        from milvus_lite import MilvusLite
        from milvus_lite.adapter.grpc.servicer import MilvusServicer
        from milvus_lite.exceptions import DataDirLockedError
        from pymilvus.grpc_gen import milvus_pb2_grpc

        try:
            self._db = MilvusLite(data_dir)
        except DataDirLockedError as exc:
            raise Unavailable(f"cannot open Milvus Lite at {data_dir}: {exc} (Milvus Lite allows one process per "
                              f"data folder: is another hcg-store running?)", uri=data_dir) from exc
        self._folder = Path(tempfile.mkdtemp(prefix="logos-milvus-"))
        self.uri = f"unix:{self._folder / 'grpc.sock'}"
        self._server = grpc.server(futures.ThreadPoolExecutor(max_workers=8), options=[
            ("grpc.max_receive_message_length", LITE_MESSAGE_BYTES), ("grpc.max_send_message_length", LITE_MESSAGE_BYTES)])
        milvus_pb2_grpc.add_MilvusServiceServicer_to_server(MilvusServicer(self._db), self._server)
        if not self._server.add_insecure_port(self.uri):
            self.close()
            raise Unavailable(f"cannot listen on {self.uri} for Milvus Lite", uri=data_dir)
        self._server.start()

    def close(self) -> None:
        self._server.stop(grace=2).wait()
        self._db.close()
        shutil.rmtree(self._folder, ignore_errors=True)


LITE_MESSAGE_BYTES = 256 * 1024 * 1024
"""The largest gRPC message between hcg-store and its Milvus Lite (a bulk insert)."""


class SemanticIndex:
    """One Milvus collection of node embeddings keyed by uuid."""

    def __init__(self, uri: str, collection: str, embedder: Embedder, ontology: Ontology) -> None:
        self.embedder = embedder
        self.collection = collection
        self.ontology = ontology
        self.index = index_for(uri)
        self.server = is_server(uri)
        self._lite = None if self.server else LiteServer(uri)
        try:
            self.client = MilvusClient(uri if self._lite is None else self._lite.uri)
        except MilvusException as exc:
            if self._lite is not None:
                self._lite.close()
            raise Unavailable(f"cannot open Milvus at {uri}: {exc}", uri=uri) from exc
        self.created = False
        """True when the collection was created empty here (new home, or an older layout replaced)."""
        if self.client.has_collection(collection) and not self._layout_matches():
            self.client.drop_collection(collection)
        if not self.client.has_collection(collection):
            self._create()
            self.created = True
        self.client.load_collection(collection)
        self._flusher = None if self.server else _Flusher(self.client, collection)
        self.exact = None if self.server else self._read_exact()
        """On Milvus Lite: the in-memory copy that answers searches."""

    def _read_exact(self) -> ExactIndex:
        started = time.monotonic()
        exact = ExactIndex(self.embedder.dimension)
        iterator = self.client.query_iterator(self.collection, batch_size=5000, filter="",
                                              output_fields=["uuid", "name", "scope", "kind", "labels", "embedding"])
        try:
            while batch := iterator.next():
                exact.put([self._entry(row) for row in batch], [row["embedding"] for row in batch])
        finally:
            iterator.close()
        log.info("semantic index: %d nodes read from Milvus Lite in %.1f s", len(exact), time.monotonic() - started)
        return exact

    @staticmethod
    def _entry(row: dict) -> Entry:
        return Entry(uuid=row["uuid"], name=row["name"], scope=row["scope"], kind=row["kind"],
                     labels=tuple(row["labels"]))

    def _schema(self):
        schema = MilvusClient.create_schema(auto_id=False, enable_dynamic_field=False)
        schema.add_field("uuid", DataType.VARCHAR, is_primary=True, max_length=64)
        schema.add_field("name", DataType.VARCHAR, max_length=NAME_LENGTH)
        schema.add_field("scope", DataType.VARCHAR, max_length=SCOPE_LENGTH)
        schema.add_field("kind", DataType.VARCHAR, max_length=LABEL_LENGTH)
        schema.add_field("labels", DataType.ARRAY, element_type=DataType.VARCHAR, max_capacity=MAX_LABELS,
                         max_length=LABEL_LENGTH)
        schema.add_field("embedding", DataType.FLOAT_VECTOR, dim=self.embedder.dimension)
        return schema

    def _create(self) -> None:
        params = self.client.prepare_index_params()
        params.add_index("embedding", index_type=self.index.index_type, metric_type="COSINE",
                         params=self.index.build)
        if not self.server:  # Milvus Lite answers `==` and `in` from inverted indexes, not a scan
            params.add_index("scope", index_type="INVERTED")
            params.add_index("kind", index_type="INVERTED")
        # Strong consistency: a search right after a commit sees the commit (a server defaults to Bounded)
        self.client.create_collection(self.collection, schema=self._schema(), index_params=params,
                                      consistency_level="Strong")

    def _layout_matches(self) -> bool:
        """Whether the stored collection has this version's fields, dimension and vector index."""
        described = self.client.describe_collection(self.collection)
        stored = {f["name"]: (f["type"], int(f.get("params", {}).get("dim") or 0)) for f in described["fields"]}
        wanted = {f.name: (f.dtype, int(f.params.get("dim") or 0)) for f in self._schema().fields}
        if stored != wanted:
            return False
        try:
            index = self.client.describe_index(self.collection, "embedding")
        except MilvusException:
            return False
        return bool(index) and index.get("index_type") == self.index.index_type

    def close(self) -> None:
        if self._flusher is not None:
            self._flusher.close()
        self.client.close()
        if self._lite is not None:
            self._lite.close()

    def _written(self) -> None:
        if self._flusher is not None:
            self._flusher.written()

    def flush(self) -> None:
        """Seal what was written, so that it is searched through the vector index (after a bulk load)."""
        self.client.flush(self.collection)

    def _row(self, node: NodeRecord, vector) -> dict:
        labels = [l for l in self.ontology.label_closure(node.labels) if l != BASE_LABEL]
        return {"uuid": node.uuid, "name": words_of(node).name[:NAME_LENGTH], "scope": scope_of(node)[:SCOPE_LENGTH],
                "kind": labels[-1][:LABEL_LENGTH] if labels else "",
                "labels": [l[:LABEL_LENGTH] for l in labels[-MAX_LABELS:]], "embedding": vector.tolist()}

    def upsert(self, nodes: Iterable[NodeRecord]) -> int:
        """Embed and store the named nodes among `nodes`; how many were stored."""
        rows = [(n, text) for n in nodes if (text := node_text(n))]
        if not rows:
            return 0
        vectors = self.embedder.embed([text for _, text in rows])
        stored = [self._row(n, vec) for (n, _), vec in zip(rows, vectors)]
        self.client.upsert(self.collection, stored)
        self._written()
        if self.exact is not None:
            self.exact.put([self._entry(row) for row in stored], vectors)
        return len(rows)

    def delete(self, uuids: Iterable[str]) -> None:
        ids = list(uuids)
        if ids:
            self.client.delete(self.collection, ids=ids)
            self._written()
            if self.exact is not None:
                self.exact.remove(ids)

    def kinds(self, labels: Iterable[str]) -> set[str]:
        """The labels that are one of `labels` or a subclass of one."""
        wanted = set(labels)
        return wanted | {l for l in self.ontology.labels if wanted & set(self.ontology.label_closure([l]))}

    def uuids(self) -> set[str]:
        if self.exact is not None:
            return self.exact.uuids()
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
        vector = self.embedder.embed([text])[0]
        if self.exact is not None:
            wanted = set(labels)
            kind_filter(wanted)  # the same check of label names as on a server
            found = self.exact.search(vector, limit, self.kinds(wanted) if wanted else None, scope_name(scope))
            return [msg.SearchHit(uuid=e.uuid, name=e.name, labels=e.labels, scope=e.scope, score=round(score, 4))
                    for score, e in found]
        expr = " and ".join(f for f in (scope_filter(scope), kind_filter(self.kinds(labels))) if f)
        hits = self.client.search(
            self.collection, data=[vector.tolist()], limit=limit, filter=expr,
            output_fields=["uuid", "name", "labels", "scope"],
            search_params={"metric_type": "COSINE", "params": self.index.search},
        )[0]
        return [msg.SearchHit(uuid=e["uuid"], name=e["name"], labels=tuple(e["labels"]), scope=e["scope"],
                              score=round(float(hit["distance"]), 4))
                for hit in hits for e in (hit["entity"],)]
