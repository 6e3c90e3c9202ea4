#!/usr/bin/env python3
"""HCG benchmark: validated commits, semantic search and bulk load on graphs of growing size.

Starts a private stack (Neo4j launcher, Zenoh router, validator and hcg-store as their own processes),
loads the pick-and-place domain through hcg-store COMMIT, then grows the graph to each size with
realistic HCG content (work cells of entities IS_A concepts, current and past states, executed plans
with their steps) written straight into Neo4j in UNWIND batches. At each size it measures:

- commit latency (p50/p99) of a one-node change through the bus: a new State with HAS_STATE from an
  existing entity, as the executor writes it (neighbourhood, validation, apply, Milvus re-index);
- as the baseline in the same run, pyshacl over the whole graph with the same change applied (exported
  from Neo4j, `records_to_rdf`, `ShapeValidator.validate_rdf`), and the same graph with the changed
  nodes as focus; the ratio is full-graph validation / neighbourhood commit;
- where the commit time goes (neighbourhood query, validator, apply, Milvus re-index), measured apart;
- a one-node change that touches a hub (a new Entity IS_A the domain's Block concept);
- semantic search through the bus (p50/p99) with the filters hermes and sophia use (the world; the
  world's entities; one PDDL scope; every scope's states), and its recall@10 against exact search
  (every node's embedding, computed here with the same model, brute-forced with the same filters);
- bulk load rate (nodes/s) and the time of a full RESYNC of the Milvus index.

A third of the work cells are written into PDDL scopes (as `logos plan --pddl` imports are), so a
world search has scope to filter. `--search-only` skips the commit and validation measurements;
`--million` adds the 1M-node point (bulk load and search; long, never part of the tests).

Writes bench-results/hcg.json. The machine is shared: figures are noisy, read them with the load.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import uuid as uuid_mod
from pathlib import Path

import neo4j
import numpy as np
from benchlib import free_port, summary

from logos_apollo.supervisor import start_neo4j, start_router, start_service, stop_pid
from logos_hcg_store.store import BASE_LABEL, GraphStore
from logos_shared.bus import Bus
from logos_shared.config import load_config
from logos_shared.embedding import node_text
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_shared.messages import hcg_store as hmsg
from logos_shared.messages import validator as vmsg
from logos_shared.ontology import (
    default_domain_path,
    load_domain,
    load_ontology,
    node_iri,
    records_to_rdf,
    rel_statement_iri,
)
from logos_shared import records
from logos_shared.topology import service
from logos_validator.engine import ShapeValidator

ROOT = Path(__file__).resolve().parents[2]
TARGET_COMMIT_P50_MS = 50.0
BATCH = 5000
SEARCH_TEXTS = (
    "red block on the table", "the gripper is holding a cube", "an open box to put blocks in",
    "grasp the blue block", "where is the green brick", "move the arm home", "a camera that watches",
    "release the block into the bin", "a toy block variant", "the work table",
)

PDDL_SCOPES = tuple(f"pddl:bench/p{i}" for i in range(4))
SEARCH_FILTERS = {
    "world": ((), hmsg.WorldScope()),
    "world, Entity": (("Entity",), hmsg.WorldScope()),
    "one PDDL scope": ((), hmsg.PddlScope(name=PDDL_SCOPES[0])),
    "all scopes, State": (("State",), hmsg.AllScopes()),
}
"""The searches measured at each size: (labels, scope)."""
RECALL_K = 10
TARGET_SEARCH = {"p50_ms": 20.0, "p99_ms": 50.0, "recall": 0.95}
SEARCH_ANSWERED_BY = {
    "lite": "hcg-store's exact in-memory copy of the collection, one matrix per scope and kind (Milvus Lite walks "
            "every row in Python on each search, so it is the system of record only)",
    "server": "the Milvus server's HNSW index",
}
"""What answers a SEARCH on each backend: printed with the figures."""

_CREATE_NODES = """
UNWIND $rows AS row
CREATE (n:Node)
SET n = row.props, n:$(row.labels)
"""

_CREATE_RELS = """
UNWIND $rows AS row
MATCH (a:Node {uuid: row.start})
MATCH (b:Node {uuid: row.end})
CREATE (a)-[r:$(row.type)]->(b)
SET r = row.props
"""


def log(text: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {text}", flush=True)


# ------------------------------------------------------------------------------------------------
# Content: work cells of the pick-and-place world
# ------------------------------------------------------------------------------------------------
COLOURS = ("red", "blue", "green", "yellow", "orange", "purple")


class Content:
    """Deterministic HCG content: each work cell is a table with a bin, a home pose, a gripper and four
    blocks, their current and past states, and the executed four-step plan that put one block into
    the bin (about 26 nodes and 50 relationships). Every tenth cell adds a Concept under Block."""

    def __init__(self, domain: GraphChange, seed: int) -> None:
        self.rng = random.Random(seed)
        self.onto = load_ontology()
        self.concept = records.uuids_by_name(domain.upsert_nodes, "Concept")
        self.schema = records.uuids_by_name(domain.upsert_nodes, "ProcessSchema")
        self.cells = 0
        self.variants: list[str] = []
        self.targets: list[tuple[str, str, str]] = []
        """(entity uuid, entity name, place name) of entities a commit may add a state to."""
        self.domain_targets = [(uuid, name, "table") for name, uuid in
                               records.uuids_by_name(domain.upsert_nodes, "Entity").items() if name != "table"]
        """The domain's own entities: used only to warm the stack up before the first size."""

    def uuid(self) -> str:
        return str(uuid_mod.UUID(int=self.rng.getrandbits(128), version=4))

    def _node(self, nodes: list[dict], labels: tuple[str, ...], props: dict) -> str:
        uid = self.uuid()
        nodes.append({"uuid": uid, "labels": [BASE_LABEL, *self.onto.label_closure(labels)],
                      "props": {**props, "uuid": uid}})
        return uid

    @staticmethod
    def _rel(rels: list[dict], rel_type: str, start: str, end: str, **props) -> None:
        rels.append({"type": rel_type, "start": start, "end": end, "props": props})

    def cell(self) -> tuple[list[dict], list[dict]]:
        w = self.cells
        self.cells += 1
        nodes, rels = self._cell(w)
        if w % 3 == 2:  # an imported problem's cell: in its own scope, never a commit target
            scope = PDDL_SCOPES[w % len(PDDL_SCOPES)]
            for node in nodes:
                node["props"]["scope"] = scope
            self.targets = [t for t in self.targets if t[0] not in {n["uuid"] for n in nodes}]
        return nodes, rels

    def _cell(self, w: int) -> tuple[list[dict], list[dict]]:
        nodes: list[dict] = []
        rels: list[dict] = []
        r = self.rng
        if w % 10 == 0:
            kind = self._node(nodes, ("Concept",), {
                "name": f"BlockKind{w // 10}", "description": f"A kind of toy block, batch {w // 10}.",
                "synonyms": [f"cube kind {w // 10}"]})
            self._rel(rels, "IS_A", kind, self.concept["Block"])
            self.variants.append(kind)
        x0, y0 = (w % 60) * 1.0, (w // 60) * 1.0
        table_name = f"table_{w}"
        table = self._node(nodes, ("Entity",), {
            "name": table_name, "description": f"Work table of cell {w}.", "position_x": x0, "position_y": y0,
            "position_z": 0.38, "size_x": 0.8, "size_y": 0.8, "size_z": 0.04, "colour": "brown", "friction": 1.0})
        self._rel(rels, "IS_A", table, self.concept["Table"])
        bin_name = f"bin_{w}"
        bin_ = self._node(nodes, ("Entity",), {
            "name": bin_name, "description": f"The bin of cell {w}.", "position_x": x0 + 0.2,
            "position_y": y0 - 0.2, "position_z": 0.44, "size_x": 0.16, "size_y": 0.16, "size_z": 0.08,
            "colour": "grey", "mass": 0.5, "friction": 1.0})
        self._rel(rels, "IS_A", bin_, self.concept["Bin"])
        self._rel(rels, "LOCATED_AT", bin_, table)
        home_name = f"home_{w}"
        home = self._node(nodes, ("Entity",), {
            "name": home_name, "description": f"Home pose of cell {w}.", "position_x": x0, "position_y": y0,
            "position_z": 0.7})
        self._rel(rels, "IS_A", home, self.concept["Pose"])
        gripper_name = f"gripper_{w}"
        gripper = self._node(nodes, ("Entity",), {
            "name": gripper_name, "description": f"The gripper of cell {w}.", "position_x": x0,
            "position_y": y0, "position_z": 0.7, "size_x": 0.1, "size_y": 0.04, "size_z": 0.08,
            "colour": "dark_grey", "friction": 1.5})
        self._rel(rels, "IS_A", gripper, self.concept["Gripper"])
        self.targets.append((gripper, gripper_name, home_name))
        blocks: list[tuple[str, str]] = []
        for i in range(4):
            colour = COLOURS[(w + i) % len(COLOURS)]
            name = f"{colour}_block_{w}_{i}"
            block = self._node(nodes, ("Entity",), {
                "name": name, "description": f"A {colour} 4 cm block.", "position_x": x0 - 0.15 + 0.1 * i,
                "position_y": y0 + 0.15, "position_z": 0.42, "size_x": 0.04, "size_y": 0.04, "size_z": 0.04,
                "colour": colour, "mass": 0.05, "friction": round(r.uniform(1.0, 1.6), 3)})
            kind = self.concept["Block"] if (i % 2 == 0 or not self.variants) else self.variants[-1]
            self._rel(rels, "IS_A", block, kind)
            self._rel(rels, "LOCATED_AT", block, table)
            blocks.append((block, name))
            self.targets.append((block, name, table_name))

        stamp = f"2026-12-{1 + w % 28:02d}T{w % 24:02d}:00:00Z"

        def state(owner: str, predicate: str, args: list[str], current: bool) -> str:
            uid = self._node(nodes, ("State",), {
                "name": f"{predicate}({', '.join(args)})", "predicate": predicate, "args": args,
                "observed_at": stamp})
            self._rel(rels, "HAS_STATE", owner, uid, current=current)
            return uid

        b0, b0_name = blocks[0]
        arm_home = state(gripper, "arm_at", [gripper_name, home_name], False)
        empty = state(gripper, "gripper_empty", [gripper_name], True)
        arm_b0 = state(gripper, "arm_at", [gripper_name, b0_name], False)
        holding = state(gripper, "holding", [gripper_name, b0_name], False)
        arm_bin = state(gripper, "arm_at", [gripper_name, bin_name], True)
        on_b0 = state(b0, "on", [b0_name, table_name], False)
        in_b0 = state(b0, "in", [b0_name, bin_name], True)
        for block, name in blocks[1:]:
            state(block, "on", [name, table_name], True)
            state(block, "clear", [name], True)

        plan = self._node(nodes, ("Plan",), {
            "name": f"plan_{w}", "goal": [f"in({b0_name}, {bin_name})"], "cost": 4.0, "status": "done",
            "created_at": stamp})
        steps = (
            ("MoveToPreGrasp", [gripper_name, home_name, b0_name], [arm_home, empty], [arm_b0], [arm_home]),
            ("Grasp", [gripper_name, b0_name, table_name], [arm_b0, empty, on_b0], [holding], [empty, on_b0]),
            ("MoveToPlace", [gripper_name, b0_name, b0_name, bin_name], [holding, arm_b0], [arm_bin], [arm_b0]),
            ("Release", [gripper_name, b0_name, bin_name], [holding, arm_bin], [in_b0, empty], [holding]),
        )
        previous = None
        for index, (action, args, requires, causes, deletes) in enumerate(steps):
            step = self._node(nodes, ("PlanStep",), {
                "name": f"{action}_{w}", "action": action, "args": args, "index": index,
                "planned_time": 2.0 * index, "status": "done", "cost": 1.0})
            self._rel(rels, "HAS_STEP", plan, step)
            self._rel(rels, "INSTANCE_OF", step, self.schema[action])
            self._rel(rels, "PERFORMED_BY", step, gripper)
            for rel_type, targets in (("REQUIRES", requires), ("CAUSES", causes), ("DELETES", deletes)):
                for target in targets:
                    self._rel(rels, rel_type, step, target)
            if previous is not None:
                self._rel(rels, "PRECEDES", previous, step)
            previous = step
        return nodes, rels

    def new_state(self, named: bool = True, warmup: bool = False) -> tuple[GraphChange, str, str]:
        """A one-node change as the executor writes it: a new current State of an existing entity."""
        entity, name, place = self.rng.choice(self.domain_targets if warmup else self.targets)
        predicate = "arm_at" if name.startswith("gripper_") else "on"
        props: dict = {"predicate": predicate, "args": [name, place], "observed_at": "2026-12-31T12:00:00Z"}
        if named:
            props["name"] = f"{predicate}({name}, {place})"
        uid = self.uuid()
        change = GraphChange(
            upsert_nodes=(NodeRecord(uuid=uid, labels=("State",), properties=props),),
            upsert_rels=(RelRecord(type="HAS_STATE", start=entity, end=uid,
                                   properties={"current": True, "since": "2026-12-31T12:00:00Z"}),),
        )
        return change, entity, uid

    def new_hub_entity(self, i: int) -> GraphChange:
        """A one-node change that touches a hub: a newly seen block IS_A the domain's Block concept."""
        uid = self.uuid()
        return GraphChange(
            upsert_nodes=(NodeRecord(uuid=uid, labels=("Entity",), properties={
                "name": f"seen_block_{i}", "colour": "red", "size_x": 0.04, "size_y": 0.04, "size_z": 0.04}),),
            upsert_rels=(RelRecord(type="IS_A", start=uid, end=self.concept["Block"]),),
        )


# ------------------------------------------------------------------------------------------------
# Neo4j helpers (the bench's own driver: bulk load, export, and the breakdown)
# ------------------------------------------------------------------------------------------------
def count_nodes(driver: neo4j.Driver, db: str) -> int:
    records, _, _ = driver.execute_query("MATCH (n:Node) RETURN count(n) AS c", database_=db)
    return records[0]["c"]


def bulk_grow(driver: neo4j.Driver, db: str, content: Content, target: int) -> dict:
    """Add work cells until the graph holds `target` nodes; nodes first, then relationships."""
    have = count_nodes(driver, db)
    node_rows: list[dict] = []
    rel_rows: list[dict] = []
    while have + len(node_rows) < target:
        nodes, rels = content.cell()
        node_rows.extend(nodes)
        rel_rows.extend(rels)
    result = {"nodes": len(node_rows), "rels": len(rel_rows), "node_s": 0.0, "rel_s": 0.0}
    if not node_rows:
        return result
    with driver.session(database=db) as session:
        started = time.perf_counter()
        for i in range(0, len(node_rows), BATCH):
            session.execute_write(lambda tx, rows: tx.run(_CREATE_NODES, rows=rows).consume(),
                                  node_rows[i:i + BATCH])
        result["node_s"] = time.perf_counter() - started
        started = time.perf_counter()
        for i in range(0, len(rel_rows), BATCH):
            session.execute_write(lambda tx, rows: tx.run(_CREATE_RELS, rows=rows).consume(),
                                  rel_rows[i:i + BATCH])
        result["rel_s"] = time.perf_counter() - started
    total = result["node_s"] + result["rel_s"]
    result["nodes_per_s"] = len(node_rows) / total
    result["nodes_only_per_s"] = len(node_rows) / result["node_s"]
    result["rels_per_s"] = len(rel_rows) / result["rel_s"]
    return result


def export_records(driver: neo4j.Driver, db: str) -> tuple[list[NodeRecord], list[RelRecord]]:
    """The whole graph as records, as a full-graph validator would have to see it."""
    nodes: list[NodeRecord] = []
    rels: list[RelRecord] = []
    with driver.session(database=db, default_access_mode=neo4j.READ_ACCESS) as session:
        for rec in session.run("MATCH (n:Node) RETURN n.uuid AS uuid, labels(n) AS labels, properties(n) AS props"):
            props = dict(rec["props"])
            props.pop("uuid", None)
            nodes.append(NodeRecord(uuid=rec["uuid"], labels=tuple(sorted(l for l in rec["labels"] if l != BASE_LABEL)),
                                    properties=props))
        for rec in session.run("MATCH (a:Node)-[r]->(b:Node) "
                               "RETURN type(r) AS type, a.uuid AS start, b.uuid AS end, properties(r) AS props"):
            rels.append(RelRecord(type=rec["type"], start=rec["start"], end=rec["end"], properties=dict(rec["props"])))
    return nodes, rels


# ------------------------------------------------------------------------------------------------
# Measurements at one size
# ------------------------------------------------------------------------------------------------
def commit(bus: Bus, change: GraphChange) -> hmsg.Committed | hmsg.Rejected:
    return bus.call(hmsg.COMMIT, hmsg.Commit(change=change, reason="bench"), timeout=120)


def measure_commits(bus: Bus, content: Content, n: int, named: bool,
                    warmup: int = 20) -> tuple[dict, GraphChange, str, str]:
    for _ in range(warmup):  # warm-up: Neo4j's JIT and query caches, the validator, Milvus
        commit(bus, content.new_state(named)[0])
    samples: list[float] = []
    rejected: list[str] = []
    last = None
    for _ in range(n):
        change, entity, state = content.new_state(named)
        started = time.perf_counter()
        reply = commit(bus, change)
        samples.append(time.perf_counter() - started)
        if isinstance(reply, hmsg.Rejected):
            rejected.append("; ".join(v.message for v in reply.violations))
        last = (change, entity, state)
    out = summary(samples)
    out["rejected"] = len(rejected)
    if rejected:
        out["first_rejection"] = rejected[0]
    return out, *last


def measure_breakdown(bus: Bus, store: GraphStore, validator: ShapeValidator, embedder, content: Content,
                      n: int) -> dict:
    """The commit's stages, each timed apart on fresh changes of the same kind."""
    hood_s, bus_validate_s, local_validate_s, apply_s, embed_s, hood_nodes, hood_rels = [], [], [], [], [], [], []
    for _ in range(n):
        change, _, _ = content.new_state(True)
        t0 = time.perf_counter()
        hood = store.commit_context(change)
        t1 = time.perf_counter()
        reply = bus.call(vmsg.VALIDATE_CHANGE, vmsg.ValidateChange(change=change, neighbourhood=hood), timeout=120)
        t2 = time.perf_counter()
        local = validator.validate(change, hood)
        t3 = time.perf_counter()
        store.apply(change)
        t4 = time.perf_counter()
        embedder.embed([records.words_of(change.upsert_nodes[0]).name])
        t5 = time.perf_counter()
        assert reply.report.conforms and local.conforms, (reply.report, local)
        hood_s.append(t1 - t0)
        bus_validate_s.append(t2 - t1)
        local_validate_s.append(t3 - t2)
        apply_s.append(t4 - t3)
        embed_s.append(t5 - t4)
        hood_nodes.append(len(hood.nodes))
        hood_rels.append(len(hood.rels))
    return {
        "neighbourhood_query": summary(hood_s),
        "validator_over_bus": summary(bus_validate_s),
        "validator_in_process": summary(local_validate_s),
        "apply": summary(apply_s),
        "embed_one_text": summary(embed_s),
        "neighbourhood_nodes_median": statistics.median(hood_nodes),
        "neighbourhood_rels_median": statistics.median(hood_rels),
    }


def measure_hub(bus: Bus, store: GraphStore, content: Content, n: int, budget_s: float = 90.0) -> dict:
    """A new Entity IS_A Block: the neighbourhood holds every entity of that concept."""
    samples, hood_s, validate_s, sizes, errors = [], [], [], [], []
    began = time.perf_counter()
    for i in range(n):
        if samples and time.perf_counter() - began > budget_s:
            break
        change = content.new_hub_entity(content.cells * 10 + i)
        t0 = time.perf_counter()
        hood = store.commit_context(change)
        t1 = time.perf_counter()
        bus.call(vmsg.VALIDATE_CHANGE, vmsg.ValidateChange(change=change, neighbourhood=hood), timeout=300)
        t2 = time.perf_counter()
        hood_s.append(t1 - t0)
        validate_s.append(t2 - t1)
        sizes.append((len(hood.nodes), len(hood.rels)))
        change = content.new_hub_entity(content.cells * 10 + n + i)
        started = time.perf_counter()
        try:
            reply = commit(bus, change)
            if isinstance(reply, hmsg.Rejected):
                errors.append("rejected: " + "; ".join(v.message for v in reply.violations))
        except Exception as exc:  # e.g. hcg-store's own call to the validator timing out
            errors.append(f"{type(exc).__name__}: {exc}")
        samples.append(time.perf_counter() - started)
    return {"commit": summary(samples), "neighbourhood_query": summary(hood_s), "validator_over_bus": summary(validate_s),
            "neighbourhood_nodes": sizes[-1][0], "neighbourhood_rels": sizes[-1][1], "errors": len(errors),
            "first_error": errors[0] if errors else None}


class ExactSearch:
    """Exact top-k over every named node of the graph: the recall baseline, built beside hcg-store.

    Nodes are exported from Neo4j and embedded here with the model hcg-store uses; scope and labels
    (with their superclasses, as Neo4j stores them) filter as hcg-store's search does.
    """

    def __init__(self, embedder) -> None:
        self.embedder = embedder
        self.rows: dict[str, tuple[str, frozenset[str]]] = {}
        self.vectors: dict[str, np.ndarray] = {}

    def refresh(self, driver: neo4j.Driver, db: str) -> dict:
        """Embed the nodes added since the last refresh; (seconds, rows)."""
        started = time.perf_counter()
        new: list[NodeRecord] = []
        with driver.session(database=db, default_access_mode=neo4j.READ_ACCESS) as session:
            for rec in session.run("MATCH (n:Node) RETURN n.uuid AS uuid, labels(n) AS labels, properties(n) AS p"):
                if rec["uuid"] in self.rows:
                    continue
                node = NodeRecord(uuid=rec["uuid"], labels=tuple(l for l in rec["labels"] if l != BASE_LABEL),
                                  properties={k: v for k, v in rec["p"].items() if k != "uuid"})
                if node_text(node):
                    new.append(node)
        for i in range(0, len(new), BATCH):
            chunk = new[i:i + BATCH]
            for node, vec in zip(chunk, self.embedder.embed([node_text(n) for n in chunk])):
                self.rows[node.uuid] = (records.scope_of(node), frozenset(node.labels))
                self.vectors[node.uuid] = vec
        self._matrix = np.stack([self.vectors[u] for u in self.rows]) if self.rows else None
        self._uuids = list(self.rows)
        return {"seconds": time.perf_counter() - started, "rows": len(self.rows), "embedded_now": len(new)}

    def top(self, vector, labels: tuple[str, ...], scope) -> tuple[set[str], float, dict[str, float]]:
        """(uuids of the exact top k, the k-th score, every eligible node's score by uuid)."""
        keep = [i for i, u in enumerate(self._uuids) if self._matches(self.rows[u], labels, scope)]
        if not keep:
            return set(), 1.0, {}
        scores = self._matrix[keep] @ vector
        order = np.argsort(-scores)[:RECALL_K]
        by_uuid = {self._uuids[keep[i]]: float(scores[i]) for i in range(len(keep))}
        return {self._uuids[keep[i]] for i in order}, float(scores[order[-1]]), by_uuid

    @staticmethod
    def _matches(row: tuple[str, frozenset[str]], labels: tuple[str, ...], scope) -> bool:
        node_scope, node_labels = row
        if isinstance(scope, hmsg.WorldScope) and node_scope:
            return False
        if isinstance(scope, hmsg.PddlScope) and node_scope != scope.name:
            return False
        return not labels or bool(node_labels & set(labels))


def measure_search(bus: Bus, n: int, exact: ExactSearch, embedder) -> dict:
    """Latency through the bus and recall@k against `exact`, for each of SEARCH_FILTERS."""
    for text in SEARCH_TEXTS[:5]:  # warm-up
        bus.call(hmsg.SEARCH, hmsg.Search(text=text, limit=RECALL_K), timeout=60)
    out: dict = {}
    vectors = dict(zip(SEARCH_TEXTS, embedder.embed(list(SEARCH_TEXTS))))
    for name, (labels, scope) in SEARCH_FILTERS.items():
        samples, recalls, hits, exact_s = [], [], [], []
        for i in range(n):
            text = SEARCH_TEXTS[i % len(SEARCH_TEXTS)]
            started = time.perf_counter()
            reply = bus.call(hmsg.SEARCH, hmsg.Search(text=text, limit=RECALL_K, labels=labels, scope=scope),
                             timeout=60)
            samples.append(time.perf_counter() - started)
            hits.append(len(reply.hits))
            if i < len(SEARCH_TEXTS):
                started = time.perf_counter()
                _, kth, scores = exact.top(vectors[text], labels, scope)
                exact_s.append(time.perf_counter() - started)
                # a hit counts when its exact score reaches the k-th exact score (equal scores tie)
                wanted = min(RECALL_K, len(scores))
                good = sum(1 for h in reply.hits if scores.get(h.uuid, -2.0) >= kth - 1e-4)
                recalls.append(good / wanted if wanted else 1.0)
        out[name] = {**summary(samples), "recall_at_10": statistics.fmean(recalls), "hits_min": min(hits),
                     "exact_p50_ms": summary(exact_s)["p50_ms"]}
    return out


def measure_full_graph(driver: neo4j.Driver, db: str, validator: ShapeValidator, change: GraphChange,
                       entity: str, state: str, repeats: int, budget_s: float) -> dict:
    """pyshacl over the whole graph (which already holds `change`), then with the change's nodes as focus."""
    t0 = time.perf_counter()
    nodes, rels = export_records(driver, db)
    t1 = time.perf_counter()
    graph = records_to_rdf(nodes, rels, validator.ontology)
    t2 = time.perf_counter()
    assert any(n.uuid == state for n in nodes), "the measured change is not in the exported graph"
    out: dict = {"nodes": len(nodes), "rels": len(rels), "triples": len(graph), "export_s": t1 - t0,
                 "to_rdf_s": t2 - t1}
    del nodes, rels
    full, conforms, violations = [], None, 0
    spent = 0.0
    for _ in range(repeats):
        if full and spent > budget_s:
            break
        started = time.perf_counter()
        report = validator.validate_rdf(graph)
        full.append(time.perf_counter() - started)
        spent += full[-1]
        conforms, violations = report.conforms, len(report.violations)
        if not report.conforms:
            out["first_violations"] = [f"{v.shape} {v.path}: {v.message}" for v in report.violations[:5]]
        log(f"  full-graph validate_rdf: {full[-1]:.2f} s (conforms={conforms}, {violations} results)")
    out["full_validate"] = summary(full)
    out["full_conforms"] = conforms
    out["full_results"] = violations
    focus = {node_iri(entity), node_iri(state), rel_statement_iri("HAS_STATE", entity, state)}
    focused = []
    for _ in range(max(3, repeats)):
        started = time.perf_counter()
        report = validator.validate_rdf(graph, focus=focus)
        focused.append(time.perf_counter() - started)
        if spent + sum(focused) > 2 * budget_s:
            break
    out["focus_validate"] = summary(focused)
    out["focus_conforms"] = report.conforms
    return out


def measure_search_point(res: dict, args, home: Path, bus: Bus, driver: neo4j.Driver, db: str,
                         exact: ExactSearch, embedder) -> dict:
    res["store_mb"] = {part: sum(f.stat().st_size for f in (home / part).rglob("*") if f.is_file()) / 2**20
                       for part in ("neo4j", "milvus.db")}
    res["exact_baseline"] = exact.refresh(driver, db)
    log(f"  exact baseline: {res['exact_baseline']['rows']} embeddings "
        f"({res['exact_baseline']['embedded_now']} new, {res['exact_baseline']['seconds']:.1f} s)")
    res["search"] = measure_search(bus, args.searches, exact, embedder)
    for name, figures in res["search"].items():
        log(f"  search [{name}]: p50 {figures['p50_ms']:.1f} ms, p99 {figures['p99_ms']:.1f} ms, "
            f"recall@10 {figures['recall_at_10']:.3f}")
    return res


def measure_size(size: int, args, home: Path, bus: Bus, driver: neo4j.Driver, db: str, store: GraphStore,
                 validator: ShapeValidator, embedder, content: Content, exact: ExactSearch) -> dict:
    res: dict = {"size": size}
    log(f"== {size} nodes: bulk load")
    res["bulk_load"] = bulk_grow(driver, db, content, size)
    res["nodes_before_commits"] = count_nodes(driver, db)
    bl = res["bulk_load"]
    if bl["nodes"]:
        log(f"  +{bl['nodes']} nodes, +{bl['rels']} rels in {bl['node_s'] + bl['rel_s']:.1f} s "
            f"({bl['nodes_per_s']:.0f} nodes/s with their rels)")
    if size <= args.embed_max:
        started = time.perf_counter()
        reply = bus.call(hmsg.RESYNC, hmsg.Resync(), timeout=3600)
        res["resync"] = {"seconds": time.perf_counter() - started, "embedded": reply.embedded,
                         "removed": reply.removed, "total": reply.total}
        res["embedded"] = "all named nodes (RESYNC)"
        log(f"  RESYNC: embedded {reply.embedded} of {reply.total} in {res['resync']['seconds']:.1f} s")
    else:
        res["resync"] = None
        res["embedded"] = f"only nodes embedded at sizes <= {args.embed_max} and committed since (no RESYNC)"
        log(f"  no RESYNC at this size (--embed-max {args.embed_max})")

    if args.search_only:
        return measure_search_point(res, args, home, bus, driver, db, exact, embedder)
    log(f"  {args.commits} commits through the bus")
    res["commit"], change, entity, state = measure_commits(bus, content, args.commits, named=True)
    log(f"  commit p50 {res['commit']['p50_ms']:.1f} ms, p99 {res['commit']['p99_ms']:.1f} ms")
    res["commit_unnamed"], *_ = measure_commits(bus, content, max(10, args.commits // 2), named=False, warmup=3)
    res["breakdown"] = measure_breakdown(bus, store, validator, embedder, content, max(10, args.commits // 2))
    log(f"  breakdown: neighbourhood {res['breakdown']['neighbourhood_query']['p50_ms']:.1f} ms, "
        f"validator {res['breakdown']['validator_over_bus']['p50_ms']:.1f} ms, "
        f"apply {res['breakdown']['apply']['p50_ms']:.1f} ms")
    if args.hub:
        log(f"  {args.hub} hub commits (new Entity IS_A Block)")
        res["hub"] = measure_hub(bus, store, content, args.hub)
        log(f"  hub commit p50 {res['hub']['commit']['p50_ms']:.1f} ms "
            f"(neighbourhood of {res['hub']['neighbourhood_nodes']} nodes)")
    measure_search_point(res, args, home, bus, driver, db, exact, embedder)
    repeats = args.full_repeats
    log("  full-graph baseline: export, records_to_rdf, validate_rdf")
    res["full_graph"] = measure_full_graph(driver, db, validator, change, entity, state, repeats, args.full_budget)
    fg = res["full_graph"]
    commit_p50 = res["commit"]["p50_ms"]
    res["ratio_full_validate_to_commit_p50"] = fg["full_validate"]["p50_ms"] / commit_p50
    res["ratio_full_pipeline_to_commit_p50"] = (
        fg["full_validate"]["p50_ms"] + 1e3 * (fg["export_s"] + fg["to_rdf_s"])) / commit_p50
    res["ratio_focus_validate_to_commit_p50"] = fg["focus_validate"]["p50_ms"] / commit_p50
    return res


# ------------------------------------------------------------------------------------------------
# Report
# ------------------------------------------------------------------------------------------------
def start_milvus_server(base: Path) -> tuple[subprocess.Popen, str]:
    """The Milvus standalone server the tests use (scripts/setup puts it in .venv-milvus): (process, URI)."""
    python = ROOT / ".venv-milvus" / "bin" / "python"
    if not python.exists():
        sys.exit(f"{python} is missing: run scripts/setup")
    base.mkdir(parents=True)
    with open(base / "wrapper.log", "ab") as out:
        proc = subprocess.Popen([str(python), str(ROOT / "tests" / "support" / "milvus_server.py"), str(base),
                                 str(free_port())], stdout=out, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 300
    while not (base / "ready").exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            sys.exit(f"the Milvus server did not start: see {base / 'wrapper.log'}")
        time.sleep(0.2)
    uri = (base / "ready").read_text().strip()
    log(f"Milvus server at {uri}")
    return proc, uri


def print_table(results: dict) -> None:
    sizes = results["sizes"]
    width = 14
    head = f"{'':44}" + "".join(f"{s['size']:>{width},}" for s in sizes)
    print()
    print(f"Milvus backend: {results['backend']}")
    print(head)

    def row(label: str, values, fmt: str = "{:.1f}") -> None:
        cells = "".join(f"{(fmt.format(v) if v is not None else '-'):>{width}}" for v in values)
        print(f"{label:44}{cells}")

    row("nodes in graph (before commits)", [s["nodes_before_commits"] for s in sizes], "{:,}")
    row("bulk load: nodes/s (with their rels)", [s["bulk_load"].get("nodes_per_s") for s in sizes], "{:,.0f}")
    row("bulk load: rels/s", [s["bulk_load"].get("rels_per_s") for s in sizes], "{:,.0f}")
    row("RESYNC (s)", [s["resync"]["seconds"] if s["resync"] else None for s in sizes])
    row("store on disk: neo4j / milvus (MB)", [f"{s['store_mb']['neo4j']:.0f} / {s['store_mb']['milvus.db']:.0f}" for s in sizes], "{}")
    row("RESYNC embedded", [s["resync"]["embedded"] if s["resync"] else None for s in sizes], "{:,}")
    print(f"{'-- semantic search (bus, top 10) --':44}")
    for name in SEARCH_FILTERS:
        row(f"[{name}] p50 (ms)", [s["search"][name]["p50_ms"] for s in sizes])
        row(f"[{name}] p99 (ms)", [s["search"][name]["p99_ms"] for s in sizes])
        row(f"[{name}] recall@10", [s["search"][name]["recall_at_10"] for s in sizes], "{:.3f}")
        row(f"[{name}] exact search p50 (ms)", [s["search"][name]["exact_p50_ms"] for s in sizes])
    for s in sizes:
        print(f"embedded at {s['size']:,}: {s['embedded']}")
    print(f"searches answered by {results['searches_answered_by']}")
    search = results.get("search_target")
    if search:
        print(f"target: search p50 < {TARGET_SEARCH['p50_ms']:g} ms, p99 < {TARGET_SEARCH['p99_ms']:g} ms, "
              f"recall@10 >= {TARGET_SEARCH['recall']:g} at {search['size']:,} nodes, every filter: "
              f"{'met' if search['met'] else 'MISSED'}")
    if "commit" in sizes[0]:
        print_commit_table(results, row)


def print_commit_table(results: dict, row) -> None:
    sizes = results["sizes"]
    print(f"{'-- neighbourhood commit (bus, validated) --':44}")
    row(f"commit p50 (ms)  [target < {TARGET_COMMIT_P50_MS:g} at 100k]", [s["commit"]["p50_ms"] for s in sizes])
    row("commit p99 (ms)", [s["commit"]["p99_ms"] for s in sizes])
    row("commit, unnamed state (no embed) p50 (ms)", [s["commit_unnamed"]["p50_ms"] for s in sizes])
    row("  neighbourhood query p50 (ms)", [s["breakdown"]["neighbourhood_query"]["p50_ms"] for s in sizes])
    row("  neighbourhood nodes (median)", [s["breakdown"]["neighbourhood_nodes_median"] for s in sizes], "{:.0f}")
    row("  validator over bus p50 (ms)", [s["breakdown"]["validator_over_bus"]["p50_ms"] for s in sizes])
    row("  validator in process p50 (ms)", [s["breakdown"]["validator_in_process"]["p50_ms"] for s in sizes])
    row("  apply p50 (ms)", [s["breakdown"]["apply"]["p50_ms"] for s in sizes])
    row("  embed one text p50 (ms)", [s["breakdown"]["embed_one_text"]["p50_ms"] for s in sizes])
    row("  re-index (named - unnamed commit) (ms)",
        [s["commit"]["p50_ms"] - s["commit_unnamed"]["p50_ms"] for s in sizes])
    print(f"{'-- baseline: pyshacl over the whole graph --':44}")
    row("triples", [s["full_graph"]["triples"] for s in sizes], "{:,}")
    row("export from Neo4j (s)", [s["full_graph"]["export_s"] for s in sizes], "{:.2f}")
    row("records_to_rdf (s)", [s["full_graph"]["to_rdf_s"] for s in sizes], "{:.2f}")
    row("full validate_rdf p50 (ms)", [s["full_graph"]["full_validate"]["p50_ms"] for s in sizes], "{:,.0f}")
    row("full validate_rdf runs", [s["full_graph"]["full_validate"]["n"] for s in sizes], "{}")
    row("full graph conforms", [str(s["full_graph"]["full_conforms"]) for s in sizes], "{}")
    row("validate_rdf with focus p50 (ms)", [s["full_graph"]["focus_validate"]["p50_ms"] for s in sizes], "{:,.1f}")
    row("ratio full validate / commit p50", [s["ratio_full_validate_to_commit_p50"] for s in sizes], "{:,.0f}x")
    row("ratio export+rdf+validate / commit p50", [s["ratio_full_pipeline_to_commit_p50"] for s in sizes], "{:,.0f}x")
    row("ratio focus validate / commit p50", [s["ratio_focus_validate_to_commit_p50"] for s in sizes], "{:,.1f}x")
    if all("hub" in s for s in sizes):
        print(f"{'-- hub change: new Entity IS_A Block --':44}")
        row("hub commit p50 (ms)", [s["hub"]["commit"]["p50_ms"] for s in sizes], "{:,.1f}")
        row("  neighbourhood nodes", [s["hub"]["neighbourhood_nodes"] for s in sizes], "{:,}")
        row("  neighbourhood query p50 (ms)", [s["hub"]["neighbourhood_query"]["p50_ms"] for s in sizes], "{:,.1f}")
        row("  validator over bus p50 (ms)", [s["hub"]["validator_over_bus"]["p50_ms"] for s in sizes], "{:,.1f}")
        row("  failed commits", [s["hub"]["errors"] for s in sizes], "{}")
    target = results.get("target")
    if target:
        print(f"target: validated commit p50 < {TARGET_COMMIT_P50_MS:g} ms at {target['size']:,} nodes: "
              f"{target['p50_ms']:.1f} ms -> {'met' if target['met'] else 'MISSED'}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="1000,10000,100000", help="graph sizes in nodes, ascending")
    parser.add_argument("--commits", type=int, default=50, help="measured commits per size")
    parser.add_argument("--searches", type=int, default=50, help="measured searches per size")
    parser.add_argument("--hub", type=int, default=5, help="hub commits per size (0: skip)")
    parser.add_argument("--full-repeats", type=int, default=3, help="full-graph validations per size")
    parser.add_argument("--full-budget", type=float, default=240.0,
                        help="seconds of full-graph validation per size after which no new repeat starts")
    parser.add_argument("--embed-max", type=int, default=100_000,
                        help="largest size at which bulk nodes are embedded (RESYNC)")
    parser.add_argument("--heap", default="2g", help="Neo4j heap")
    parser.add_argument("--pagecache", default="1g", help="Neo4j page cache (the launcher's default is 128m)")
    parser.add_argument("--quick", action="store_true", help="1k nodes only, fewer repeats")
    parser.add_argument("--backend", choices=("lite", "server"), default="lite",
                        help="Milvus Lite in the home, or a Milvus 2.3 standalone server from .venv-milvus")
    parser.add_argument("--search-only", action="store_true",
                        help="measure bulk load, RESYNC and search only (no commits, no full-graph validation)")
    parser.add_argument("--million", action="store_true",
                        help="add the 1M-node point (bulk load, RESYNC and search; takes hours here)")
    parser.add_argument("--warmup", type=int, default=300, help="warm-up commits before the first size")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--keep", action="store_true", help="keep the temporary LOGOS_HOME")
    parser.add_argument("--out", default=None, help="default: bench-results/hcg.json (hcg-server.json with --backend server)")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    if args.quick:
        sizes, args.commits, args.searches, args.full_repeats, args.hub, args.warmup = [1000], 20, 20, 2, 2, 100
    if args.search_only:
        args.warmup = 0
    if args.million:
        sizes = [s for s in sizes if s < 1_000_000] + [1_000_000]
        args.embed_max = max(args.embed_max, 1_000_000)
    if sizes != sorted(sizes):
        parser.error("--sizes must be ascending (the graph only grows)")

    home = tempfile.mkdtemp(prefix="logos-bench-hcg-")
    os.environ.update(LOGOS_HOME=home, LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}",
                      LOGOS_NEO4J_PORT=str(free_port()), LOGOS_NEO4J_HEAP=args.heap,
                      LOGOS_NEO4J_PAGECACHE=args.pagecache)
    logs = Path(home) / "logs"
    components = []
    results: dict = {"sizes": [], "backend": args.backend,
                     "searches_answered_by": SEARCH_ANSWERED_BY[args.backend]}
    started_all = time.perf_counter()
    milvus_server = start_milvus_server(Path(home) / "milvus-server") if args.backend == "server" else None
    try:
        if milvus_server is not None:
            os.environ["LOGOS_MILVUS_URI"] = milvus_server[1]
        config = load_config()
        log(f"starting Neo4j (heap {args.heap}), router, validator, hcg-store under {home}")
        components.append(start_neo4j(config, logs / "neo4j.log"))
        components.append(start_router(config, logs / "router.log"))
        with Bus(config.bus) as bus:
            for name in ("validator", "hcg-store"):
                components.append(start_service(config, service(name), logs / f"{name}.log", bus))
            driver = neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth())
            try:
                db = config.neo4j.database
                domain = load_domain(default_domain_path())
                started = time.perf_counter()
                reply = commit(bus, domain)
                assert isinstance(reply, hmsg.Committed), reply
                results["domain_load"] = {"nodes": len(domain.upsert_nodes), "rels": len(domain.upsert_rels),
                                          "commit_s": time.perf_counter() - started}
                log(f"domain committed: {len(domain.upsert_nodes)} nodes in {results['domain_load']['commit_s']:.2f} s")
                content = Content(domain, args.seed)
                # Neo4j's JIT, the query caches and both services need a few hundred calls before their
                # latency settles; warm them on the domain's own entities, before the graph is grown.
                started = time.perf_counter()
                for _ in range(args.warmup):
                    commit(bus, content.new_state(warmup=True)[0])
                results["warmup"] = {"commits": args.warmup, "seconds": time.perf_counter() - started}
                log(f"warm-up: {args.warmup} commits on the domain entities in {results['warmup']['seconds']:.1f} s")
                validator = ShapeValidator()
                store = GraphStore(driver, db, validator.ontology)
                from logos_shared.embedding import UniversalSentenceEncoder

                embedder = UniversalSentenceEncoder()
                exact = ExactSearch(embedder)
                for size in sizes:
                    results["sizes"].append(
                        measure_size(size, args, Path(home), bus, driver, db, store, validator, embedder, content,
                                     exact))
            finally:
                driver.close()
    finally:
        for comp in reversed(components):
            stop_pid(comp.pid, comp.marker)
        if milvus_server is not None:
            milvus_server[0].terminate()
            milvus_server[0].wait(60)
        if not args.keep:
            shutil.rmtree(home, ignore_errors=True)
    if not results["sizes"]:
        return 1
    largest = results["sizes"][-1]
    results["search_target"] = {"size": largest["size"], **TARGET_SEARCH, "met": all(
        f["p50_ms"] < TARGET_SEARCH["p50_ms"] and f["p99_ms"] < TARGET_SEARCH["p99_ms"]
        and f["recall_at_10"] >= TARGET_SEARCH["recall"] for f in largest["search"].values())}
    if "commit" in largest:
        results["target"] = {"size": largest["size"], "p50_ms": largest["commit"]["p50_ms"],
                             "target_ms": TARGET_COMMIT_P50_MS,
                             "met": largest["commit"]["p50_ms"] < TARGET_COMMIT_P50_MS}
    results["total_s"] = time.perf_counter() - started_all
    results["machine"] = {"cpus": os.cpu_count(), "python": platform.python_version(),
                          "loadavg_end": os.getloadavg(), "neo4j_heap": args.heap,
                          "neo4j_pagecache": args.pagecache}
    results["options"] = {k: v for k, v in vars(args).items() if k != "out"}
    out = Path(args.out or ROOT / "bench-results" / ("hcg.json" if args.backend == "lite" else "hcg-server.json"))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2, default=str) + "\n")
    print_table(results)
    print(f"wrote {out} (total {results['total_s'] / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
