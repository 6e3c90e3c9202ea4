"""The Neo4j side of the Hybrid Causal Graph: one mapping from records to Cypher, every query parameterised.

Every stored node carries the storage label ``Node`` (the ontology's abstract root class ``logos:Node``,
so one uniqueness constraint on ``uuid`` covers the whole graph) plus its own labels with their
superclasses; records read back never show ``Node``. Labels and relationship types
reach Cypher only as parameters of dynamic labels (``$(...)``) after the allow-list check.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable

import msgspec
import neo4j

from logos_hcg_store.readonly import check_read_query
from logos_shared.errors import BadRequest, InvalidChange, Timeout, Unavailable
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, Neighbourhood, NodeRecord, RelRecord
from logos_shared.ontology import Ontology
from logos_shared.records import fact_of

BASE_LABEL = "Node"

QUERY_SLOTS = 2
"""User queries (`logos query`) that may run at once; the bus has more workers than this."""

_NEIGHBOURHOOD = """
MATCH (n:Node) WHERE n.uuid IN $uuids
OPTIONAL MATCH (n)-[*1..$depth]-(m:Node)
WITH collect(DISTINCT n) + collect(DISTINCT m) AS ring
UNWIND ring AS x
OPTIONAL MATCH (x)-[:IS_A*1..]->(ancestor:Node)
WITH collect(DISTINCT x) + collect(DISTINCT ancestor) AS members
UNWIND members AS y
WITH collect(DISTINCT y) AS nodes
UNWIND nodes AS a
OPTIONAL MATCH (a)-[r]->(b:Node) WHERE b IN nodes
RETURN nodes, collect(DISTINCT r) AS rels
"""

# What the shapes need around a change: every outgoing relationship of a touched node, the incoming
# ones that a shape follows backwards (sh:inversePath in ontology/shapes.ttl) for the touched node's
# class, every incoming one of a deleted node (to catch references left dangling), and the IS_A
# ancestry of all of them. A concept with thousands of instances stays cheap to touch.
_COMMIT_CONTEXT = """
MATCH (n:Node) WHERE n.uuid IN $uuids
OPTIONAL MATCH (n)-[r1]->(m1:Node)
WITH n, collect(r1) AS outs, collect(m1) AS outn
OPTIONAL MATCH (n)<-[r2]-(m2:Node)
WHERE n.uuid IN $deleted
   OR (n:State AND type(r2) = 'HAS_STATE')
   OR (n:StateTemplate AND type(r2) IN ['REQUIRES', 'REQUIRES_NOT', 'CAUSES', 'DELETES', 'HAS_STATE'])
   OR (n:Parameter AND type(r2) = 'HAS_PARAMETER')
   OR (n:PlanStep AND type(r2) IN ['HAS_STEP', 'PRECEDES'])
WITH n, outs, outn, collect(r2) AS ins, collect(m2) AS inn
WITH n, outs + ins AS rs, outn + inn AS ms
WITH collect(n) AS touched, collect(rs) AS rss, collect(ms) AS mss
WITH touched, reduce(acc = [], x IN rss | acc + x) AS rels, reduce(acc = [], x IN mss | acc + x) AS ring
UNWIND touched + ring AS x
OPTIONAL MATCH p = (x)-[:IS_A*1..]->(:Node)
WITH touched, ring, rels, collect(p) AS paths
RETURN touched + ring AS members, rels,
       reduce(acc = [], q IN paths | acc + nodes(q)) AS path_nodes,
       reduce(acc = [], q IN paths | acc + relationships(q)) AS path_rels
"""

_UPSERT_NODES = """
UNWIND $rows AS row
MERGE (n:Node {uuid: row.uuid})
WITH n, row, [l IN labels(n) WHERE NOT l IN row.labels] AS stale
REMOVE n:$(stale)
SET n = row.props, n:$(row.labels)
RETURN count(n) AS written
"""

_UPSERT_RELS = """
UNWIND $rows AS row
MATCH (a:Node {uuid: row.start}), (b:Node {uuid: row.end})
MERGE (a)-[r:$(row.type)]->(b)
SET r = row.props
RETURN count(r) AS written
"""

_DELETE_RELS = """
UNWIND $rows AS row
MATCH (:Node {uuid: row.start})-[r:$(row.type)]->(:Node {uuid: row.end})
DELETE r
RETURN count(r) AS deleted
"""

_DELETE_NODES = """
UNWIND $uuids AS u
MATCH (n:Node {uuid: u})
DELETE n
RETURN count(n) AS deleted
"""


def _plain(value: object) -> object:
    """A query value as plain data: nodes and relationships become their records."""
    if isinstance(value, neo4j.graph.Node):
        return msgspec.to_builtins(node_record(value))
    if isinstance(value, neo4j.graph.Relationship):
        return msgspec.to_builtins(rel_record(value))
    if isinstance(value, neo4j.graph.Path):
        return [_plain(n) for n in value.nodes]
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if hasattr(value, "iso_format"):
        return value.iso_format()
    return value


def node_record(node: neo4j.graph.Node) -> NodeRecord:
    props = dict(node)
    uuid = props.pop("uuid")
    labels = tuple(sorted(l for l in node.labels if l != BASE_LABEL))
    return NodeRecord(uuid=uuid, labels=labels, properties=props)


def rel_record(rel: neo4j.graph.Relationship) -> RelRecord:
    return RelRecord(type=rel.type, start=rel.start_node["uuid"], end=rel.end_node["uuid"], properties=dict(rel))


class GraphStore:
    """Typed reads and atomic writes of the HCG in Neo4j."""

    def __init__(self, driver: neo4j.Driver, database: str, ontology: Ontology) -> None:
        self.driver = driver
        self.database = database
        self.ontology = ontology
        self._query_slots = threading.BoundedSemaphore(QUERY_SLOTS)

    def _read(self, query: str, **params) -> list[neo4j.Record]:
        records, _, _ = self.driver.execute_query(
            query, params, database_=self.database, routing_=neo4j.RoutingControl.READ
        )
        return records

    def ensure_schema(self) -> None:
        """The uuid uniqueness constraint and the indexes the reads use (idempotent)."""
        statements = [
            "CREATE CONSTRAINT node_uuid IF NOT EXISTS FOR (n:Node) REQUIRE n.uuid IS UNIQUE",
            "CREATE INDEX node_name IF NOT EXISTS FOR (n:Node) ON (n.name)",
            "CREATE INDEX state_predicate IF NOT EXISTS FOR (n:State) ON (n.predicate)",
            "CREATE INDEX template_predicate IF NOT EXISTS FOR (n:StateTemplate) ON (n.predicate)",
        ]
        with self.driver.session(database=self.database) as session:
            for statement in statements:
                session.run(statement).consume()

    # writes --------------------------------------------------------------------------------
    def apply(self, change: GraphChange) -> tuple[int, int, int, int]:
        """Apply a change in one transaction: (nodes written, rels written, nodes deleted, rels deleted).

        Raises `InvalidChange` (and writes nothing) if a relationship end does not exist or a deleted
        node still has relationships.
        """
        node_rows = [
            {
                "uuid": n.uuid,
                "labels": [BASE_LABEL, *self.ontology.label_closure(n.labels)],
                "props": {**n.properties, "uuid": n.uuid},
            }
            for n in change.upsert_nodes
        ]
        rel_rows = [
            {"type": r.type, "start": r.start, "end": r.end, "props": dict(r.properties)} for r in change.upsert_rels
        ]
        del_rows = [{"type": r.type, "start": r.start, "end": r.end} for r in change.delete_rels]
        with self.driver.session(database=self.database) as session:
            with session.begin_transaction() as tx:
                try:
                    rels_deleted = tx.run(_DELETE_RELS, rows=del_rows).single()["deleted"] if del_rows else 0
                    nodes_deleted = (
                        tx.run(_DELETE_NODES, uuids=list(change.delete_nodes)).single()["deleted"]
                        if change.delete_nodes else 0
                    )
                    nodes_written = tx.run(_UPSERT_NODES, rows=node_rows).single()["written"] if node_rows else 0
                    rels_written = tx.run(_UPSERT_RELS, rows=rel_rows).single()["written"] if rel_rows else 0
                except neo4j.exceptions.ConstraintError as exc:
                    raise InvalidChange(f"Neo4j refused the change: {exc.message}") from exc
                if rels_written != len(rel_rows):
                    raise InvalidChange(
                        f"{len(rel_rows) - rels_written} relationship(s) point at nodes that do not exist"
                    )
                tx.commit()
        return nodes_written, rels_written, nodes_deleted, rels_deleted

    # reads ---------------------------------------------------------------------------------
    def neighbourhood(self, uuids: Iterable[str], depth: int = 1) -> Neighbourhood:
        """Nodes within `depth` hops of `uuids`, their IS_A ancestry, and the relationships among them."""
        query = _NEIGHBOURHOOD.replace("$depth", str(int(depth)))  # an int, not user text
        records = self._read(query, uuids=list(uuids))
        if not records:
            return Neighbourhood()
        nodes = tuple(node_record(n) for n in records[0]["nodes"])
        rels = tuple(rel_record(r) for r in records[0]["rels"])
        return Neighbourhood(nodes=nodes, rels=rels)

    def commit_context(self, change: GraphChange) -> Neighbourhood:
        """The committed graph a change is validated in (see `_COMMIT_CONTEXT`)."""
        records = self._read(_COMMIT_CONTEXT, uuids=list(change.touched()), deleted=list(change.delete_nodes))
        if not records:
            return Neighbourhood()
        record = records[0]
        nodes = {n.element_id: n for n in [*record["members"], *record["path_nodes"]]}
        rels = {r.element_id: r for r in [*record["rels"], *record["path_rels"]]}
        return Neighbourhood(nodes=tuple(node_record(n) for n in nodes.values()),
                             rels=tuple(rel_record(r) for r in rels.values()))

    def node(self, uuid: str) -> NodeRecord | None:
        records = self._read("MATCH (n:Node {uuid: $uuid}) RETURN n", uuid=uuid)
        return node_record(records[0]["n"]) if records else None

    def all_nodes(self) -> list[NodeRecord]:
        return [node_record(r["n"]) for r in self._read("MATCH (n:Node) RETURN n")]

    def schemas_causing(self, state: Fact) -> list[NodeRecord]:
        """Process schemas with a CAUSES template of the same predicate and arity as `state`."""
        records = self._read(
            "MATCH (p:ProcessSchema)-[:CAUSES]->(t:StateTemplate {predicate: $predicate}) "
            "WHERE size(t.args) = $arity RETURN DISTINCT p ORDER BY p.name",
            predicate=state.predicate, arity=len(state.args),
        )
        return [node_record(r["p"]) for r in records]

    def requirements(self, process: str) -> list[Fact] | None:
        """REQUIRES of a process by uuid; None if there is no such process."""
        records = self._read(
            "MATCH (p:Process {uuid: $uuid}) OPTIONAL MATCH (p)-[:REQUIRES]->(s) "
            "RETURN p, collect(s) AS states",
            uuid=process,
        )
        if not records:
            return None
        return sorted(fact_of(node_record(s)) for s in records[0]["states"])

    def current_states(self, entity: str = "", scope: str = "") -> list[Fact] | None:
        """Current states of an entity by name (None if unknown), or of all entities, in one scope."""
        if entity:
            found = self._read("MATCH (e:Entity {name: $name}) WHERE coalesce(e.scope, '') = $scope RETURN e.uuid",
                               name=entity, scope=scope)
            if not found:
                return None
        records = self._read(
            "MATCH (e:Entity)-[h:HAS_STATE {current: true}]->(s:State) "
            "WHERE ($name = '' OR e.name = $name) AND coalesce(e.scope, '') = $scope "
            "RETURN s",
            name=entity, scope=scope,
        )
        return sorted({fact_of(node_record(r["s"])) for r in records})

    def subgraph(self, query: str, **params) -> tuple[list[NodeRecord], list[RelRecord]]:
        """Nodes and relationships returned by a read query as ``nodes`` and ``rels`` lists."""
        records = self._read(query, **params)
        if not records:
            return [], []
        return [node_record(n) for n in records[0]["nodes"]], [rel_record(r) for r in records[0]["rels"] if r is not None]

    def plan(self, plan: str) -> tuple[list[NodeRecord], list[RelRecord]] | None:
        """A plan with its steps and every relationship that leaves them."""
        nodes, rels = self.subgraph(
            "MATCH (p:Plan {uuid: $uuid}) OPTIONAL MATCH (p)-[:HAS_STEP]->(s:PlanStep) "
            "WITH p, collect(s) AS steps UNWIND [p] + steps AS x OPTIONAL MATCH (x)-[r]->(y) "
            "RETURN collect(DISTINCT x) + collect(DISTINCT y) AS nodes, collect(DISTINCT r) AS rels",
            uuid=plan,
        )
        if not nodes:
            return None
        unique = {n.uuid: n for n in nodes}
        return list(unique.values()), rels

    def read_only(self, cypher: str, parameters: dict, limit: int, timeout_s: float,
                  max_bytes: int) -> tuple[list[str], list[list[object]], bool]:
        """Run a user's query in a read transaction that Neo4j ends after `timeout_s`.

        The query must pass the read gate first; at most `QUERY_SLOTS` such queries run at once (the
        others are refused at once, so inspection cannot tie up the store), and a reply past
        `max_bytes` of JSON is refused rather than built.
        """
        check_read_query(cypher)
        if not self._query_slots.acquire(blocking=False):
            raise Unavailable(f"{QUERY_SLOTS} queries are running already; try again when one ends",
                              limit="query_slots", slots=QUERY_SLOTS)

        @neo4j.unit_of_work(timeout=timeout_s)
        def work(tx):
            result = tx.run(cypher, parameters)
            rows, size = [], 0
            for record in result:
                if len(rows) == limit:
                    return list(result.keys()), rows, True
                row = [_plain(v) for v in record.values()]
                size += len(msgspec.json.encode(row))
                if size > max_bytes:
                    raise BadRequest(f"query refused: its rows pass the reply limit of {max_bytes} bytes",
                                     limit="max_reply_bytes", max_bytes=max_bytes)
                rows.append(row)
            return list(result.keys()), rows, False

        try:
            with self.driver.session(database=self.database, default_access_mode=neo4j.READ_ACCESS) as session:
                return session.execute_read(work)
        except neo4j.exceptions.ClientError as exc:
            if "TransactionTimedOut" in (exc.code or ""):
                raise Timeout(f"the query did not finish within {timeout_s:g} s and was stopped",
                              timeout_s=timeout_s) from exc
            raise BadRequest(f"query refused: {exc.message}", code=exc.code) from exc
        finally:
            self._query_slots.release()

    def plans(self) -> list[NodeRecord]:
        records = self._read("MATCH (p:Plan) RETURN p ORDER BY p.created_at DESC")
        return [node_record(r["p"]) for r in records]

    def entities(self, scope: str = "") -> tuple[list[NodeRecord], list[RelRecord]]:
        """Every Entity of a scope, its IS_A ancestry of Concepts, and those IS_A relationships."""
        return self.subgraph(
            "MATCH (e:Entity) WHERE coalesce(e.scope, '') = $scope OPTIONAL MATCH (e)-[:IS_A*1..]->(c:Concept) "
            "WITH collect(DISTINCT e) + collect(DISTINCT c) AS nodes "
            "UNWIND nodes AS a OPTIONAL MATCH (a)-[r:IS_A]->(b) WHERE b IN nodes "
            "RETURN nodes, collect(r) AS rels",
            scope=scope,
        )

    def concepts(self, scope: str = "") -> tuple[list[NodeRecord], list[RelRecord]]:
        """Every Concept of a scope and the IS_A relationships among them."""
        return self.subgraph(
            "MATCH (c:Concept) WHERE coalesce(c.scope, '') = $scope WITH collect(c) AS nodes "
            "UNWIND nodes AS a OPTIONAL MATCH (a)-[r:IS_A]->(b) WHERE b IN nodes "
            "RETURN nodes, collect(r) AS rels",
            scope=scope,
        )

    def domain_subgraph(self, scope: str = "") -> tuple[list[NodeRecord], list[RelRecord]]:
        """Everything the planner's domain model of a scope is made of: concepts, entities, schemas
        with their parameters and templates, their formulas and conditional effects, axioms,
        cost-function values, and the current states."""
        return self.subgraph(
            "MATCH (x:Node) WHERE coalesce(x.scope, '') = $scope AND (x:Concept OR x:Entity OR x:ProcessSchema "
            "OR x:Parameter OR x:StateTemplate OR x:Formula OR x:ConditionalEffect OR x:Axiom OR x:FunctionValue "
            "OR (x:State AND EXISTS { (:Entity)-[:HAS_STATE {current: true}]->(x) })) "
            "WITH collect(x) AS nodes "
            "UNWIND nodes AS a "
            "OPTIONAL MATCH (a)-[r:IS_A|HAS_PARAMETER|REQUIRES|REQUIRES_NOT|CAUSES|DELETES|HAS_STATE|PRECONDITION"
            "|OPERAND|IF|THEN|BINDS|WHEN|HAS_EFFECT|DERIVES]->(b) "
            "WHERE b IN nodes RETURN nodes, collect(r) AS rels",
            scope=scope,
        )
