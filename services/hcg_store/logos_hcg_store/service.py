"""hcg-store's logic, free of transport: reads, semantic search, and the validated commit path."""

from __future__ import annotations

import logging
import os
import threading
import uuid as uuid_mod
from collections.abc import Callable, Iterable
from pathlib import Path

import msgspec

from logos_hcg_store.semantic import SemanticIndex
from logos_hcg_store.store import GraphStore
from logos_shared.errors import NotFound
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, Neighbourhood, NodeRecord, RelRecord, ValidationReport
from logos_shared.messages import hcg_store as msg
from logos_shared.records import domain_model, domain_uuids

log = logging.getLogger("logos.hcg_store")

Validate = Callable[[GraphChange, Neighbourhood], ValidationReport]


class ReindexJournal:
    """The uuids whose embeddings a commit is about to change, one file a commit, kept until Milvus has
    them: a crash between the Neo4j transaction and the Milvus write leaves the file behind."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)

    def begin(self, change_id: str, uuids: Iterable[str]) -> Path:
        entry = self.folder / change_id
        with open(entry, "w") as out:
            out.write("\n".join(uuids))
            out.flush()
            os.fsync(out.fileno())
        return entry

    def pending(self) -> tuple[list[Path], set[str]]:
        entries = sorted(self.folder.iterdir())
        return entries, {u for e in entries for u in e.read_text().split() if u}


class HcgService:
    """The Hybrid Causal Graph: Neo4j for structure, Milvus for meaning, kept in agreement."""

    def __init__(self, store: GraphStore, index: SemanticIndex, validate: Validate,
                 publish: Callable[[msg.ChangeEvent | msg.ChangeRejected], None], journal: ReindexJournal | None = None) -> None:
        self.store = store
        self.index = index
        self.validate = validate
        self.publish = publish
        self.journal = journal
        self.revision = f"start-{uuid_mod.uuid4()}"
        self._commit_lock = threading.Lock()
        self._applied = 0
        """Changes applied since start: a commit validated before the count moved is checked again."""

    def recover(self) -> msg.ResyncReply:
        """At start: bring Milvus back in agreement with Neo4j after any crash, a commit cut between the
        two stores included (the journal names what it changed)."""
        embedded = removed = 0
        if self.journal is not None:
            entries, uuids = self.journal.pending()
            if uuids:
                live = [n for n in (self.store.node(u) for u in sorted(uuids)) if n is not None]
                gone = uuids - {n.uuid for n in live}
                self.index.delete(gone)
                embedded, removed = self.index.upsert(live), len(gone)
                log.warning("re-indexed %d nodes of %d commits cut short", len(uuids), len(entries))
            for entry in entries:
                entry.unlink()
        synced = self.resync()
        return msgspec.structs.replace(synced, embedded=synced.embedded + embedded, removed=synced.removed + removed)

    # the commit path -------------------------------------------------------------------------
    def commit(self, change: GraphChange, reason: str = "") -> msg.Committed | msg.Rejected:
        """Validate the change in its neighbourhood; apply it atomically and re-index, or write nothing."""
        # validate outside the lock, so a large change being checked holds up no other commit; if a
        # commit landed meanwhile and changed this one's neighbourhood, check again against what holds
        seen = self._applied
        neighbourhood = self.store.commit_context(change)
        report = self.validate(change, neighbourhood)
        with self._commit_lock:
            if self._applied != seen:
                current = self.store.commit_context(change)
                if current != neighbourhood:
                    report = self.validate(change, current)
            if not report.conforms:
                self.publish(msg.ChangeRejected(violations=report.violations, reason=reason,
                                                nodes=len(change.upsert_nodes), rels=len(change.upsert_rels)))
                return msg.Rejected(violations=report.violations)
            change_id = str(uuid_mod.uuid4())
            entry = None
            if self.journal is not None:
                entry = self.journal.begin(change_id, [n.uuid for n in change.upsert_nodes] + list(change.delete_nodes))
            written, linked, removed, unlinked = self.store.apply(change)
            self._applied += 1
            self.revision = change_id
        if self._reindex(change) and entry is not None:
            entry.unlink()
        labels = sorted({label for n in change.upsert_nodes for label in n.labels})
        self.publish(msg.ChangeEvent(
            change_id=change_id, upserted=tuple(n.uuid for n in change.upsert_nodes),
            deleted=tuple(change.delete_nodes), labels=tuple(labels), reason=reason,
        ))
        return msg.Committed(change_id=change_id, nodes_written=written, rels_written=linked,
                             nodes_deleted=removed, rels_deleted=unlinked)

    def _reindex(self, change: GraphChange) -> bool:
        try:
            self.index.delete(change.delete_nodes)
            self.index.upsert(change.upsert_nodes)
            return True
        except Exception:  # Neo4j is the source of truth; the journal entry stays for the next start
            log.exception("Milvus update failed after commit; the next start re-indexes it")
            return False

    def resync(self, batch: int = 5000) -> msg.ResyncReply:
        """Embed the nodes Milvus lacks and drop embeddings of nodes Neo4j no longer has.

        Commits re-index what they change, so nodes already in the index are left as they are.
        """
        nodes = self.store.all_nodes()
        live = {n.uuid for n in nodes}
        indexed = self.index.uuids()
        stale = indexed - live
        self.index.delete(stale)
        missing = [n for n in nodes if n.uuid not in indexed]
        embedded = sum(self.index.upsert(missing[i:i + batch]) for i in range(0, len(missing), batch))
        if embedded:
            self.index.flush()
        return msg.ResyncReply(embedded=embedded, removed=len(stale), total=len(live))

    # reads -----------------------------------------------------------------------------------
    def node(self, uuid: str) -> NodeRecord:
        node = self.store.node(uuid)
        if node is None:
            raise NotFound(f"no node with uuid {uuid}", uuid=uuid)
        return node

    def neighbourhood(self, uuid: str, depth: int) -> tuple[tuple[NodeRecord, ...], tuple[RelRecord, ...]]:
        self.node(uuid)
        hood = self.store.neighbourhood([uuid], depth)
        return hood.nodes, hood.rels

    def schemas_causing(self, state: Fact) -> tuple[NodeRecord, ...]:
        return tuple(self.store.schemas_causing(state))

    def requirements(self, process: str) -> tuple[Fact, ...]:
        facts = self.store.requirements(process)
        if facts is None:
            raise NotFound(f"no process with uuid {process}", uuid=process)
        return tuple(facts)

    def current_states(self, entity: str, scope: str = "") -> tuple[Fact, ...]:
        facts = self.store.current_states(entity, scope)
        if facts is None:
            raise NotFound(f"no entity named {entity!r}", entity=entity)
        return tuple(facts)

    def domain_model(self, scope: str = "") -> msg.DomainModelReply:
        nodes, rels = self.store.domain_subgraph(scope)
        model = domain_model(nodes, rels, name=scope or "hcg")
        return msg.DomainModelReply(model=model, revision=self.revision, uuids=domain_uuids(nodes))

    def query(self, request: msg.Query) -> msg.QueryResult:
        columns, rows, truncated = self.store.read_only(request.cypher, request.parameters, request.limit,
                                                        request.timeout_s, msg.MAX_QUERY_REPLY_BYTES)
        encode = msgspec.json.encode
        return msg.QueryResult(columns=tuple(columns), rows=tuple(tuple(encode(v).decode() for v in row) for row in rows),
                               truncated=truncated)

    def plans(self) -> tuple[NodeRecord, ...]:
        return tuple(self.store.plans())

    def entities(self, scope: str = "") -> tuple[tuple[NodeRecord, ...], tuple[RelRecord, ...]]:
        nodes, rels = self.store.entities(scope)
        return tuple(nodes), tuple(rels)

    def concepts(self, scope: str = "") -> tuple[tuple[NodeRecord, ...], tuple[RelRecord, ...]]:
        nodes, rels = self.store.concepts(scope)
        return tuple(nodes), tuple(rels)

    def plan(self, plan: str) -> tuple[tuple[NodeRecord, ...], tuple[RelRecord, ...]]:
        found = self.store.plan(plan)
        if found is None:
            raise NotFound(f"no plan with uuid {plan}", uuid=plan)
        return tuple(found[0]), tuple(found[1])

    def search(self, text: str, limit: int, labels: tuple[str, ...] = (),
               scope: msg.SearchScope = msg.WorldScope()) -> tuple[msg.SearchHit, ...]:
        return tuple(self.index.search(text, limit, labels, scope))
