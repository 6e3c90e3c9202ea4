"""Semantic search over the HCG: node texts embedded offline, stored in Milvus (Lite by default)."""

from __future__ import annotations

import re
from collections.abc import Iterable

from pymilvus import DataType, MilvusClient, MilvusException

from logos_shared.embedding import Embedder, node_text
from logos_shared.errors import Unavailable
from logos_shared.graph import NodeRecord
from logos_shared.records import words_of


_LABEL = re.compile(r"^[A-Z][A-Za-z0-9]*$")


class SemanticIndex:
    """One Milvus collection of node embeddings keyed by uuid."""

    def __init__(self, uri: str, collection: str, embedder: Embedder) -> None:
        self.embedder = embedder
        self.collection = collection
        try:
            self.client = MilvusClient(uri)
        except MilvusException as exc:
            hint = " (Milvus Lite allows one process per data folder: is another hcg-store running?)" \
                if "://" not in uri else ""
            raise Unavailable(f"cannot open Milvus at {uri}: {exc}{hint}", uri=uri) from exc
        if not self.client.has_collection(collection):
            schema = MilvusClient.create_schema(auto_id=False, enable_dynamic_field=False)
            schema.add_field("uuid", DataType.VARCHAR, is_primary=True, max_length=64)
            schema.add_field("name", DataType.VARCHAR, max_length=512)
            schema.add_field("labels", DataType.VARCHAR, max_length=512)
            schema.add_field("embedding", DataType.FLOAT_VECTOR, dim=embedder.dimension)
            index = self.client.prepare_index_params()
            index.add_index("embedding", index_type="FLAT", metric_type="COSINE")
            self.client.create_collection(collection, schema=schema, index_params=index)
        self.client.load_collection(collection)

    def close(self) -> None:
        self.client.close()

    def upsert(self, nodes: Iterable[NodeRecord]) -> int:
        rows = [(n, text) for n in nodes if (text := node_text(n))]
        if not rows:
            return 0
        vectors = self.embedder.embed([text for _, text in rows])
        data = [
            {"uuid": n.uuid, "name": words_of(n).name[:512], "labels": ",".join(n.labels)[:512],
             "embedding": vec.tolist()}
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

    def search(self, text: str, limit: int, labels: Iterable[str] = ()) -> list[tuple[str, str, tuple[str, ...], float]]:
        """(uuid, name, labels, cosine score) of the nearest nodes, best first."""
        vector = self.embedder.embed([text])[0].tolist()
        wanted = sorted(set(labels))
        for label in wanted:
            if not _LABEL.match(label):
                raise ValueError(f"not a label: {label!r}")
        # labels are stored comma-joined; a label is matched as a whole item of that list
        expr = " or ".join(f'labels like "%{label}%"' for label in wanted)
        hits = self.client.search(
            self.collection, data=[vector], limit=limit * 2 if wanted else limit, filter=expr,
            output_fields=["uuid", "name", "labels"], search_params={"metric_type": "COSINE"},
        )[0]
        out = []
        for hit in hits:
            entity = hit["entity"]
            node_labels = tuple(l for l in entity["labels"].split(",") if l)
            if wanted and not set(wanted) & set(node_labels):
                continue
            out.append((entity["uuid"], entity["name"], node_labels, float(hit["distance"])))
        return out[:limit]
