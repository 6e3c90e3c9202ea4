"""The Hybrid Causal Graph across processes: hcg-store on the real Neo4j, the validator guarding every
commit, `logos ontology load`, typed reads and semantic search.

Every test runs twice: with hcg-store on Milvus Lite and on a Milvus standalone server started for
the tests (``milvus_server``), each time on a private bus of its own."""

from __future__ import annotations

import subprocess
import sys
import threading
import uuid as uuid_mod
from dataclasses import dataclass
from pathlib import Path

import neo4j
import pytest
from conftest import HARNESS, ServiceProcess

from logos_apollo.supervisor import start_router, stop_pid
from logos_shared import records
from logos_shared.bus import Bus
from logos_shared.config import Config, load_config
from logos_shared.errors import BadRequest, NotFound, Timeout, Unavailable
from logos_shared.facts import Fact
from logos_shared.graph import GraphChange, NodeRecord, RelRecord
from logos_shared.messages import hcg_store as hcg
from logos_shared.ontology import default_domain_path, load_domain
from support.waiting import wait_subscribed, wait_until


PDDL = Path(__file__).resolve().parent / "data" / "pddl"


@dataclass
class Backend:
    name: str
    milvus_uri: str
    config: Config
    """The private bus's configuration (Neo4j is the session's)."""
    services: dict


@pytest.fixture(scope="module", params=["lite", "server"])
def backend(request, config, neo4j_server, tmp_path_factory):
    """The validator and hcg-store, with Milvus Lite or the Milvus server behind it, on a private bus."""
    from conftest import ServiceProcess, _wait_present, free_port

    uri = (str(tmp_path_factory.mktemp("milvus-lite") / "milvus.db") if request.param == "lite"
           else request.getfixturevalue("milvus_server"))
    logs = config.home_path / "logs" / f"hcg-{request.param}"
    with pytest.MonkeyPatch.context() as env:
        env.setenv("LOGOS_ZENOH_ENDPOINT", f"tcp/127.0.0.1:{free_port()}")
        env.setenv("LOGOS_MILVUS_URI", uri)
        private = load_config()
        router = start_router(private, logs / "router.log")
        started = {}
        try:
            for service, module in (("validator", "logos_validator.node"), ("hcg-store", "logos_hcg_store.node"),
                                    ("talos", "logos_talos.node")):
                started[service] = ServiceProcess(["-m", module], logs / f"{service}.log")
                _wait_present(private, service, started[service])
            yield Backend(request.param, uri, private, started)
        finally:
            for proc in reversed(list(started.values())):
                proc.stop()
            stop_pid(router.pid, router.marker)


@pytest.fixture(scope="module")
def hcg_services(backend):
    return backend.services


@pytest.fixture()
def bus(backend):
    with Bus(backend.config.bus, role=HARNESS) as b:
        yield b


def uid() -> str:
    return str(uuid_mod.uuid4())


def node_count(config) -> int:
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        records, _, _ = driver.execute_query("MATCH (n) RETURN count(n) AS c")
        return records[0]["c"]


@pytest.fixture(scope="module")
def talos_proc(backend):
    """talos, which `logos ontology load` asks to check a domain against its skills."""
    return backend.services["talos"]


@pytest.fixture(scope="module")
def loaded(config, hcg_services, talos_proc):
    """The pick-and-place domain loaded through `logos ontology load`, as a user would."""
    result = subprocess.run([sys.executable, "-m", "logos_apollo.cli", "ontology", "load"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "loaded pick_and_place:" in result.stdout
    return load_domain(default_domain_path())


def entity_uuid(change: GraphChange, name: str) -> str:
    return next(n.uuid for n in change.upsert_nodes if n.properties.get("name") == name and "Entity" in n.labels)


def concept_uuid(change: GraphChange, name: str) -> str:
    return next(n.uuid for n in change.upsert_nodes if n.properties.get("name") == name and "Concept" in n.labels)


def test_ontology_load_is_idempotent(config, loaded):
    before = node_count(config)
    again = subprocess.run([sys.executable, "-m", "logos_apollo.cli", "--json", "ontology", "load"],
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    assert node_count(config) == before
    assert before >= len(loaded.upsert_nodes)


def test_domain_model_for_the_planner(bus, loaded):
    reply = bus.call(hcg.GET_DOMAIN_MODEL, hcg.GetDomainModel(), timeout=10)
    model = reply.model
    assert {s.name for s in model.schemas} >= {"MoveToPreGrasp", "Grasp", "MoveToPlace",
                                              "MoveToPlaceViaWaypoint", "Release"}
    grasp = next(s for s in model.schemas if s.name == "Grasp")
    assert [p.type for p in grasp.parameters] == ["Gripper", "Block", "Surface"]
    assert Fact("on", ("?b", "?s")) in grasp.deletes and Fact("holding", ("?g", "?b")) in grasp.causes
    move = next(s for s in model.schemas if s.name == "MoveToPreGrasp")
    assert ("?from", "?b") in move.distinct
    kinds = {e.name: e.type for e in model.entities}
    assert kinds["red_block"] == "Block" and kinds["gripper"] == "Gripper"
    parents = {t.name: t.parent for t in model.types}
    assert parents["Block"] == "Place"
    assert {Fact("on", ("red_block", "table")), Fact("arm_at", ("gripper", "home")),
            Fact("gripper_empty", ("gripper",))} <= set(model.facts)


def test_typed_reads(bus, loaded):
    red = entity_uuid(loaded, "red_block")
    node = bus.call(hcg.GET_NODE, hcg.GetNode(uuid=red)).node
    assert node.properties["colour"] == "red" and node.labels == ("Entity",)
    hood = bus.call(hcg.GET_NEIGHBOURHOOD, hcg.GetNeighbourhood(uuid=red, depth=1))
    assert any(r.type == "HAS_STATE" and r.start == red for r in hood.rels)
    states = bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState(entity="red_block")).facts
    assert set(states) == {Fact("on", ("red_block", "table")), Fact("clear", ("red_block",))}
    causes = bus.call(hcg.FIND_CAUSES, hcg.FindCauses(state=Fact("in", ("red_block", "target_bin")))).processes
    assert [p.properties["name"] for p in causes] == ["Release"]
    required = bus.call(hcg.GET_REQUIREMENTS, hcg.GetRequirements(process=causes[0].uuid)).facts
    assert {f.predicate for f in required} == {"holding", "arm_at"}
    entities = bus.call(hcg.GET_ENTITIES, hcg.GetEntities())
    names = {n.properties["name"] for n in entities.nodes if "Entity" in n.labels}
    assert {"red_block", "blue_block", "green_block", "target_bin", "table", "gripper"} <= names
    # the whole taxonomy, also the Concepts no entity is (a Cup), with their words and parents
    taxonomy = bus.call(hcg.GET_CONCEPTS, hcg.GetConcepts())
    assert all("Concept" in n.labels for n in taxonomy.nodes)
    concepts = {c.name: c for c in records.concepts(taxonomy.nodes, taxonomy.rels)}
    assert concepts["Cup"].parent == "Container" and "mug" in concepts["Cup"].synonyms
    assert concepts["Block"].parent == "Place" and concepts["Object"].parent is None
    assert "Cup" not in {c.name for c in records.concepts(entities.nodes, entities.rels)}


def test_unknown_ids_and_malformed_requests(bus, loaded):
    ghost = uid()
    with pytest.raises(NotFound, match=ghost):
        bus.call(hcg.GET_NODE, hcg.GetNode(uuid=ghost))
    with pytest.raises(NotFound, match="no entity named 'unicorn'"):
        bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState(entity="unicorn"))
    with pytest.raises(BadRequest) as info:
        bus.call(hcg.GET_NODE, hcg.GetNode(uuid="not-a-uuid"))
    assert info.value.detail["path"] == "$.uuid"


def test_invalid_change_is_rejected_and_writes_nothing(config, bus, loaded):
    before = node_count(config)
    process = NodeRecord(uid(), ("Process", "PlanStep"), {"name": "bad step", "action": "Grasp"})
    camera = entity_uuid(loaded, "camera")
    change = GraphChange(
        upsert_nodes=(process,),
        upsert_rels=(RelRecord("PERFORMED_BY", process.uuid, camera),),
    )
    refusals = []
    with bus.subscribe(hcg.REJECTIONS, refusals.append):
        wait_subscribed(bus.config, hcg.REJECTIONS)
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason="a step of no plan"), timeout=30)
        assert isinstance(reply, hcg.Rejected)
        wait_until(lambda: refusals, 30, "the refusal published on hcg/rejections")
    assert refusals == [hcg.ChangeRejected(violations=reply.violations, reason="a step of no plan", nodes=1, rels=1)]
    paths = {v.path for v in reply.violations if v.focus_node == process.uuid}
    assert {"CAUSES|DELETES|HAS_EFFECT", "^HAS_STEP"} <= paths  # no effect, and in no plan
    assert node_count(config) == before
    with pytest.raises(NotFound):
        bus.call(hcg.GET_NODE, hcg.GetNode(uuid=process.uuid))


def test_labels_outside_the_allow_list_are_rejected(bus, loaded):
    robot = NodeRecord(uid(), ("Entity", "Robot"), {"name": "r2"})
    reply = bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(robot,))), timeout=30)
    assert isinstance(reply, hcg.Rejected)
    assert any("Robot" in v.message for v in reply.violations)


def test_dangling_reference_is_rejected(bus, loaded):
    state = NodeRecord(uid(), ("State",), {"name": "on(red_block, x)", "predicate": "on", "args": ["red_block", "x"]})
    ghost = uid()
    red = entity_uuid(loaded, "red_block")
    owned = RelRecord("HAS_STATE", red, state.uuid, {"current": False})
    change = GraphChange(upsert_nodes=(state,), upsert_rels=(owned, RelRecord("HAS_STATE", ghost, state.uuid)))
    reply = bus.call(hcg.COMMIT, hcg.Commit(change=change), timeout=30)
    assert isinstance(reply, hcg.Rejected)
    dangling = [v for v in reply.violations if v.shape == "ExistingNodeShape"]
    assert [v.focus_node for v in dangling] == [ghost] and "does not exist" in dangling[0].message
    assert all(ghost in (v.focus_node, v.value) for v in reply.violations), reply.violations  # nothing else
    # the same change without the dangling relationship is accepted: that relationship alone was refused
    fine = GraphChange(upsert_nodes=(state,), upsert_rels=(owned,))
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=fine), timeout=30), hcg.Committed)
    undo = GraphChange(delete_nodes=(state.uuid,), delete_rels=(owned,))
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=undo), timeout=30), hcg.Committed)


def test_commit_indexes_searches_and_deletes(bus, loaded):
    events = []
    got = threading.Event()
    mug = NodeRecord(uid(), ("Entity",), {"name": "blue_mug", "colour": "blue",
                                          "description": "A blue ceramic mug on the shelf."})
    cup = concept_uuid(loaded, "Cup")
    change = GraphChange(upsert_nodes=(mug,), upsert_rels=(RelRecord("IS_A", mug.uuid, cup),))
    with bus.subscribe(hcg.CHANGES, lambda ev: (events.append(ev), got.set())):
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason="test"), timeout=30)
        assert isinstance(reply, hcg.Committed), reply
        assert got.wait(5)
    assert events[0].change_id == reply.change_id and mug.uuid in events[0].upserted

    hits = bus.call(hcg.SEARCH, hcg.Search(text="a coffee cup", limit=3, labels=("Entity",))).hits
    assert hits[0].uuid == mug.uuid
    concepts = bus.call(hcg.SEARCH, hcg.Search(text="mug", limit=1, labels=("Concept",))).hits
    assert concepts[0].name == "Cup"

    delete = GraphChange(delete_nodes=(mug.uuid,), delete_rels=(RelRecord("IS_A", mug.uuid, cup),))
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=delete), timeout=30), hcg.Committed)
    hits = bus.call(hcg.SEARCH, hcg.Search(text="a blue ceramic mug", limit=5)).hits
    assert mug.uuid not in {h.uuid for h in hits}


def test_resync_repairs_drift(config, bus, loaded):
    stray = uid()
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        driver.execute_query("CREATE (:Node:Concept {uuid: $u, name: 'Teapot', description: 'a teapot for tea'})",
                             u=stray)
    try:
        before = bus.call(hcg.SEARCH, hcg.Search(text="teapot", limit=3)).hits
        assert stray not in {h.uuid for h in before}
        result = bus.call(hcg.RESYNC, hcg.Resync(), timeout=120)
        assert result.embedded >= 1 and result.total == node_count(config)
        after = bus.call(hcg.SEARCH, hcg.Search(text="teapot", limit=3)).hits
        assert after[0].uuid == stray
    finally:
        with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
            driver.execute_query("MATCH (n {uuid: $u}) DELETE n", u=stray)
        bus.call(hcg.RESYNC, hcg.Resync(), timeout=120)


def test_commit_without_the_validator_writes_nothing(config, backend, bus, loaded, hcg_services):
    validator = hcg_services["validator"]
    validator.stop()
    try:
        before = node_count(config)
        lonely = NodeRecord(uid(), ("Concept",), {"name": "Lonely"})
        with pytest.raises(Unavailable, match="validator"):
            bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(lonely,))), timeout=30)
        assert node_count(config) == before
    finally:
        from conftest import ServiceProcess, _wait_present

        hcg_services["validator"] = ServiceProcess(["-m", "logos_validator.node"], validator.log)
        _wait_present(backend.config, "validator", hcg_services["validator"])


def graph_dump(config) -> tuple[list, list]:
    """Every node and relationship with all properties, sorted: a byte-level view of the graph."""
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        nodes, _, _ = driver.execute_query("MATCH (n) RETURN n.uuid AS u, labels(n) AS l, properties(n) AS p")
        rels, _, _ = driver.execute_query(
            "MATCH (a)-[r]->(b) RETURN a.uuid AS a, type(r) AS t, b.uuid AS b, properties(r) AS p")
    return (sorted(repr((r["u"], sorted(r["l"]), sorted(r["p"].items()))) for r in nodes),
            sorted(repr((r["a"], r["t"], r["b"], sorted(r["p"].items()))) for r in rels))


def test_rejected_changes_leave_the_graph_byte_for_byte(config, bus, loaded):
    before = graph_dump(config)
    red = entity_uuid(loaded, "red_block")
    bad_changes = [
        GraphChange(upsert_nodes=(NodeRecord(red, ("Entity",), {"name": "red_block", "mass": -1.0}),)),
        GraphChange(upsert_nodes=(NodeRecord(uid(), ("Entity", "Robot"), {"name": "r2"}),)),
        GraphChange(delete_nodes=(red,)),
        GraphChange(upsert_rels=(RelRecord("CAUSES", red, uid()),)),
        GraphChange(upsert_nodes=(NodeRecord(uid(), ("Process", "PlanStep"), {"name": "s", "action": "Grasp"}),)),
    ]
    for change in bad_changes:
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=change), timeout=30)
        assert isinstance(reply, hcg.Rejected), change
        assert all(v.message for v in reply.violations)
    assert graph_dump(config) == before


def test_cypher_injection_is_stored_as_text(config, bus, loaded):
    before = node_count(config)
    nasty = "x'}) MATCH (n) DETACH DELETE n //"
    node = NodeRecord(uid(), ("Concept",), {"name": nasty, "description": "\") DETACH DELETE n; //"})
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(node,))), timeout=30), hcg.Committed)
    assert node_count(config) == before + 1
    assert bus.call(hcg.GET_NODE, hcg.GetNode(uuid=node.uuid)).node.properties["name"] == nasty
    with pytest.raises(NotFound):
        bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState(entity="red_block' OR 1=1 //"))


def test_query_is_read_only(config, bus, loaded):
    before = node_count(config)
    result = bus.call(hcg.QUERY, hcg.Query(cypher="MATCH (e:Entity) RETURN e.name AS name ORDER BY name"))
    assert result.columns == ("name",) and '"red_block"' in {r[0] for r in result.rows}
    with pytest.raises(BadRequest, match="query refused"):
        bus.call(hcg.QUERY, hcg.Query(cypher="CREATE (:Concept {uuid: 'x', name: 'sneaky'})"))
    assert node_count(config) == before


SLOW_QUERY = "UNWIND range(1, 10000000000) AS x WITH x WHERE x < 0 RETURN count(x) AS c"


def user_transactions(config) -> list[str]:
    """The queries of the transactions running in Neo4j now (besides this one)."""
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        records, _, _ = driver.execute_query("SHOW TRANSACTIONS YIELD currentQuery RETURN currentQuery")
    return [r["currentQuery"] for r in records if "SHOW TRANSACTIONS" not in r["currentQuery"]]


@pytest.mark.parametrize("attack", [
    "LOAD CSV FROM 'file:///etc/passwd' AS r RETURN r",
    "MATCH (n) WITH n LIMIT 1 LOAD CSV FROM 'file:///etc/passwd' AS r RETURN r",
    "SHOW TRANSACTIONS",
    "TERMINATE TRANSACTIONS 'neo4j-transaction-1'",
    "MATCH (n) CALL db.labels() YIELD label RETURN label",
    "match (n) /* x */ cAlL dbms.components() yield name return name",
])
def test_query_refuses_files_urls_procedures_and_administration(bus, loaded, attack):
    with pytest.raises(BadRequest, match="query refused"):
        bus.call(hcg.QUERY, hcg.Query(cypher=attack))


def test_slow_queries_are_stopped_by_neo4j_and_cannot_block_the_store(config, backend, bus, loaded):
    run_once(backend)
    with pytest.raises(Timeout):
        bus.call(hcg.QUERY, hcg.Query(cypher=SLOW_QUERY, timeout_s=1.0), timeout=30)
    outcomes: list = []

    def slow():
        try:
            bus.call(hcg.QUERY, hcg.Query(cypher=SLOW_QUERY, timeout_s=20.0), timeout=40)
        except Exception as exc:  # noqa: BLE001 - the outcome is asserted below
            outcomes.append(exc)

    threads = [threading.Thread(target=slow) for _ in range(2)]
    for t in threads:
        t.start()

    def refused() -> Unavailable | None:
        try:
            bus.call(hcg.QUERY, hcg.Query(cypher="RETURN 1 AS one"), timeout=30)
        except Unavailable as exc:
            return exc
        return None

    def ended_early() -> str | None:
        return f"a slow query ended before the check: {outcomes}" if outcomes else None

    wait_until(lambda: user_transactions(config).count(SLOW_QUERY) == 2, 60,
               "both slow queries running in Neo4j", abort=ended_early)
    # both query slots taken: a third query is refused at once, not queued
    refusal = refused()
    assert refusal is not None, f"a third query ran while two held the slots ({outcomes})"
    assert refusal.detail.get("limit") == "query_slots"
    assert bus.call(hcg.LIST_PLANS, hcg.ListPlans()) is not None  # other callers are still served
    for t in threads:
        t.join()
    assert len(outcomes) == 2 and all(isinstance(e, Timeout) for e in outcomes), outcomes
    assert SLOW_QUERY not in user_transactions(config)  # Neo4j stopped them, not only the caller
    assert bus.call(hcg.QUERY, hcg.Query(cypher="RETURN 1 AS one")).rows == (("1",),)


def test_oversized_and_non_finite_values_are_refused_and_nothing_is_written(config, bus, loaded):
    """A 5.4 MB description once took hcg-store to 19 GB; a NaN position was stored as it came."""
    before = node_count(config)
    node = NodeRecord(uid(), ("Concept",), {"name": "Huge", "description": "x" * 5_400_000})
    with pytest.raises(BadRequest, match="length <= 50000") as caught:
        bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(node,))), timeout=60)
    assert "upsert_nodes[0].properties" in caught.value.detail.get("path", str(caught.value))
    nan = NodeRecord(uid(), ("Concept",), {"name": "NotANumber", "size_x": float("nan")})
    with pytest.raises(BadRequest, match="float"):
        bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(nan,))), timeout=60)
    assert node_count(config) == before
    assert bus.call(hcg.LIST_PLANS, hcg.ListPlans()) is not None  # the store is still serving


def test_an_entity_cannot_be_relabelled_a_concept(config, bus, loaded):
    block = next(n for n in loaded.upsert_nodes if n.properties.get("name") == "red_block" and "Entity" in n.labels)
    relabelled = NodeRecord(block.uuid, ("Concept",), dict(block.properties))
    reply = bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(relabelled,))), timeout=60)
    assert isinstance(reply, hcg.Rejected)
    assert any(v.shape == "KindChange" and v.focus_node == block.uuid for v in reply.violations)
    assert "Entity" in bus.call(hcg.GET_NODE, hcg.GetNode(uuid=block.uuid)).node.labels


def test_concurrent_commits_do_not_corrupt_each_other(config, bus, loaded):
    concepts = [NodeRecord(uid(), ("Concept",), {"name": f"Concurrent{i}"}) for i in range(8)]
    replies: list = []

    def commit(node):
        replies.append(bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(node,))), timeout=60))

    threads = [threading.Thread(target=commit, args=(n,)) for n in concepts]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(replies) == 8 and all(isinstance(r, hcg.Committed) for r in replies)
    assert len({r.change_id for r in replies}) == 8
    for node in concepts:
        assert bus.call(hcg.GET_NODE, hcg.GetNode(uuid=node.uuid)).node.properties == node.properties


def restart_store(backend) -> None:
    from conftest import ServiceProcess, _wait_present

    backend.services["hcg-store"].stop()
    backend.services["hcg-store"] = ServiceProcess(["-m", "logos_hcg_store.node"], backend.services["hcg-store"].log)
    _wait_present(backend.config, "hcg-store", backend.services["hcg-store"])


def test_restart_loses_nothing(config, backend, bus, loaded):
    # the text names the backend: the other backend's run left its own kettle in the shared Neo4j
    kept = NodeRecord(uid(), ("Concept",), {"name": "Kettle", "description": f"a kettle, kept over a {backend.name} restart"})
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(kept,))), timeout=30), hcg.Committed)
    before = graph_dump(config)
    restart_store(backend)
    assert graph_dump(config) == before
    hits = bus.call(hcg.SEARCH, hcg.Search(text=f"kettle. a kettle, kept over a {backend.name} restart", limit=1)).hits
    assert hits[0].uuid == kept.uuid


def test_a_second_store_on_one_milvus_lite_folder_is_refused(config, backend, loaded):
    from conftest import ServiceProcess

    if backend.name != "lite":
        pytest.skip("a Milvus server takes any number of clients: only Milvus Lite's folder lock refuses a second store")
    second = ServiceProcess(["-m", "logos_hcg_store.node"], config.home_path / "logs" / "hcg-store-second.log")
    assert second.proc.wait(120) == 1
    assert "is another hcg-store running?" in second.log.read_text()
    second.stop()


def import_blocks(bus) -> tuple[str, set[str]]:
    """Commit the IPC problem BLOCKS-4-0 in its own scope: (the scope, the uuids of its objects)."""
    from logos_sophia import pddl_import
    from logos_sophia.planning import pddl

    problem = pddl.parse_problem((PDDL / "blocks" / "probBLOCKS-4-0.pddl").read_text())
    model, goal = pddl.to_model(pddl.parse_domain((PDDL / "blocks" / "domain.pddl").read_text()), problem)
    scope = pddl_import.scope_of(model, problem.name)
    change, _ = pddl_import.import_change(model, goal, scope)
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=change), timeout=60), hcg.Committed)
    return scope, {n.uuid for n in change.upsert_nodes if "Entity" in n.labels}


def test_search_is_scoped(bus, loaded):
    scope, objects = import_blocks(bus)
    world = bus.call(hcg.SEARCH, hcg.Search(text="block", limit=30, labels=("Entity",))).hits
    assert {"red_block", "blue_block", "green_block"} <= {h.name for h in world}
    assert all(h.scope == "" for h in world) and not objects & {h.uuid for h in world}

    imported = bus.call(hcg.SEARCH, hcg.Search(text="block", limit=30, labels=("Entity",),
                                               scope=hcg.PddlScope(name=scope))).hits
    assert {h.uuid for h in imported} == objects and all(h.scope == scope for h in imported)

    everywhere = bus.call(hcg.SEARCH, hcg.Search(text="block", limit=100, labels=("Entity",),
                                                 scope=hcg.AllScopes())).hits
    assert objects <= {h.uuid for h in everywhere} and {h.uuid for h in world} <= {h.uuid for h in everywhere}
    unknown = bus.call(hcg.SEARCH, hcg.Search(text="block", scope=hcg.PddlScope(name="pddl:none/such"))).hits
    assert unknown == ()


def test_search_labels_take_in_subclasses(bus, loaded):
    hits = bus.call(hcg.SEARCH, hcg.Search(text="grasp the block", limit=10, labels=("Process",))).hits
    assert "Grasp" in {h.name for h in hits}
    assert all("Process" in h.labels for h in hits)


def test_a_scope_selector_that_is_not_one_is_refused(bus, loaded):
    with pytest.raises(BadRequest) as info:
        bus.call(hcg.SEARCH, hcg.Search(text="block", scope=hcg.PddlScope(name='pddl:x" or scope != "')))
    assert info.value.detail["path"] == "$.scope.name"


OLD_LAYOUT = """
import sys
from pymilvus import DataType, MilvusClient
uri, name, stray = sys.argv[1:]
client = MilvusClient(uri)
if client.has_collection(name):
    client.drop_collection(name)
schema = MilvusClient.create_schema(auto_id=False, enable_dynamic_field=False)
schema.add_field("uuid", DataType.VARCHAR, is_primary=True, max_length=64)
schema.add_field("name", DataType.VARCHAR, max_length=512)
schema.add_field("labels", DataType.VARCHAR, max_length=512)
schema.add_field("embedding", DataType.FLOAT_VECTOR, dim=512)
index = client.prepare_index_params()
index.add_index("embedding", index_type="FLAT", metric_type="COSINE")
client.create_collection(name, schema=schema, index_params=index)
client.insert(name, [{"uuid": stray, "name": "stale_teapot", "labels": "Entity", "embedding": [1.0] + [0.0] * 511}])
client.close()
"""


def test_an_index_of_the_previous_layout_is_rebuilt_from_neo4j(backend, bus, loaded):
    """A home made by the previous version (labels as one string, a FLAT index) opens: the index is
    made anew and re-embedded from Neo4j, and what only the old index held is gone."""
    stray = uid()
    backend.services["hcg-store"].stop()
    subprocess.run([sys.executable, "-c", OLD_LAYOUT, backend.milvus_uri, backend.config.milvus.collection, stray],
                   check=True, timeout=120)
    restart_store(backend)
    hits = bus.call(hcg.SEARCH, hcg.Search(text="the red block", limit=3, labels=("Entity",))).hits
    assert hits[0].name == "red_block" and hits[0].scope == ""
    everything = bus.call(hcg.SEARCH, hcg.Search(text="stale teapot", limit=100, scope=hcg.AllScopes())).hits
    assert stray not in {h.uuid for h in everything}


def run_once(backend) -> None:
    """For a test of Neo4j's side alone: it runs with one Milvus backend."""
    if backend.name != "lite":
        pytest.skip("tests Neo4j's side only: run with Milvus Lite")


def test_a_commit_cut_between_neo4j_and_milvus_is_repaired_at_start(config, backend, bus, loaded,
                                                                    hcg_services):
    from conftest import ServiceProcess, _wait_present

    kettle = NodeRecord(uid(), ("Concept",), {"name": "Kettle", "description": "a kettle for boiling water"})
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(kettle,))), timeout=30),
                      hcg.Committed)
    hcg_services["hcg-store"].stop()
    # what a commit killed after its Neo4j transaction leaves: the new text in Neo4j, the old embedding
    # in Milvus, and the commit's journal entry naming the node
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        driver.execute_query("MATCH (n {uuid: $u}) SET n.name = 'Samovar', n.description = 'a russian samovar'",
                             u=kettle.uuid)
    journal = config.home_path / "hcg-store" / "reindex-pending"
    (journal / "cut-short").write_text(kettle.uuid)
    hcg_services["hcg-store"] = ServiceProcess(["-m", "logos_hcg_store.node"], hcg_services["hcg-store"].log)
    _wait_present(backend.config, "hcg-store", hcg_services["hcg-store"])
    try:
        hits = list(bus.call(hcg.SEARCH, hcg.Search(text="samovar", limit=5, labels=("Concept",))).hits)
        # the graph is shared by both Milvus backends' runs: another run's samovar may rank beside it
        ranks = [h.uuid for h in hits if h.name == "Samovar"]
        assert kettle.uuid in ranks and hits[:len(ranks)] == [h for h in hits if h.name == "Samovar"], hits
        assert not list(journal.iterdir())
    finally:
        bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(delete_nodes=(kettle.uuid,))), timeout=30)


def test_neo4j_down_is_a_typed_error(config, backend, bus, loaded, neo4j_server):
    from logos_apollo.supervisor import start_neo4j, stop_pid

    run_once(backend)

    red = entity_uuid(loaded, "red_block")
    stop_pid(neo4j_server.pid, neo4j_server.marker)
    try:
        with pytest.raises(Unavailable, match="Neo4j is unreachable"):
            bus.call(hcg.GET_NODE, hcg.GetNode(uuid=red), timeout=20)
        change = GraphChange(upsert_nodes=(NodeRecord(uid(), ("Concept",), {"name": "Ghost"}),))
        with pytest.raises(Unavailable):
            bus.call(hcg.COMMIT, hcg.Commit(change=change), timeout=20)
    finally:
        restarted = start_neo4j(config, config.home_path / "logs" / "neo4j.log")
        neo4j_server.pid = restarted.pid
    assert bus.call(hcg.GET_NODE, hcg.GetNode(uuid=red), timeout=20).node.properties["name"] == "red_block"


def commits_are_validated(bus, tag: str) -> None:
    good = NodeRecord(uid(), ("Concept",), {"name": f"Shared{tag}"})
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(good,))), timeout=60),
                      hcg.Committed)
    bad = NodeRecord(uid(), ("Entity", "Robot"), {"name": f"r{tag}"})
    reply = bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(bad,))), timeout=60)
    assert isinstance(reply, hcg.Rejected) and any("Robot" in v.message for v in reply.violations)


@pytest.fixture()
def second_validator(config, backend, bus, hcg_services):
    """A second validator process beside the session's; the session's one is running again afterwards."""
    from conftest import ServiceProcess, _wait_present

    second = ServiceProcess(["-m", "logos_validator.node"], config.home_path / "logs" / "validator-second.log")
    first = hcg_services["validator"]
    try:
        wait_until(lambda: len(bus.present("validator")) >= 2, 90, "a second validator present",
                   abort=lambda: second.proc.poll() is not None and second.log.read_text())
        yield second
    finally:
        second.stop()
        if first.proc.poll() is not None:
            hcg_services["validator"] = ServiceProcess(["-m", "logos_validator.node"], first.log)
            _wait_present(backend.config, "validator", hcg_services["validator"])


def test_several_validators_can_be_present_at_once(bus, loaded, second_validator):
    for i in range(3):
        commits_are_validated(bus, f"both{i}")


def test_the_second_validator_serves_when_the_first_leaves(bus, loaded, hcg_services, second_validator):
    commits_are_validated(bus, "before")
    hcg_services["validator"].stop()
    alone = wait_until(lambda: len(present := bus.present("validator")) == 1 and present, 30,
                       "only one validator present")
    assert alone[0][1].endswith(str(second_validator.proc.pid)), alone
    commits_are_validated(bus, "second")


def test_a_commit_killed_between_neo4j_and_milvus_is_reconciled_at_restart(config, backend, bus, loaded,
                                                                            hcg_services):
    """kill -9 hcg-store once a large commit's Neo4j transaction is visible (Milvus is still embedding it);
    the restarted hcg-store brings Milvus back into agreement with Neo4j before it serves."""
    import os
    import signal

    from conftest import ServiceProcess, _wait_present

    batch = [NodeRecord(uid(), ("Concept",), {"name": f"Gadget{i}", "description": f"gadget number {i}, a small "
                                              f"brass instrument for measuring tide height at harbour {i}"})
             for i in range(600)]
    store = hcg_services["hcg-store"]
    outcome: list = []

    def commit():
        try:
            outcome.append(bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=tuple(batch))), timeout=120))
        except Exception as exc:  # noqa: BLE001 - the killed store never answers
            outcome.append(exc)

    writer = threading.Thread(target=commit)
    writer.start()
    uuids = [n.uuid for n in batch]
    with neo4j.GraphDatabase.driver(config.neo4j_uri, auth=config.neo4j_auth()) as driver:
        def committed() -> bool:
            records, _, _ = driver.execute_query("MATCH (n:Node) WHERE n.uuid IN $u RETURN count(n) AS c", u=uuids)
            return records[0]["c"] == len(uuids)

        wait_until(committed, 120, "the batch committed in Neo4j", abort=lambda: outcome and f"reply {outcome}")
    os.kill(store.proc.pid, signal.SIGKILL)
    writer.join()
    store.stop()
    assert not isinstance(outcome[0], hcg.Committed), "hcg-store finished the commit before it was killed"

    hcg_services["hcg-store"] = ServiceProcess(["-m", "logos_hcg_store.node"], store.log)
    _wait_present(backend.config, "hcg-store", hcg_services["hcg-store"], 180)
    started = store.log.read_text().rsplit("Milvus reconciled with Neo4j:", 1)[1].split("\n", 1)[0]
    assert int(started.split()[0]) > 0, f"nothing was missing from Milvus: {started}"
    again = bus.call(hcg.RESYNC, hcg.Resync(), timeout=120)
    assert (again.embedded, again.removed) == (0, 0) and again.total == node_count(config)
    hits = bus.call(hcg.SEARCH, hcg.Search(text=batch[-1].properties["description"], limit=1)).hits
    assert hits[0].uuid == batch[-1].uuid
    delete = GraphChange(delete_nodes=tuple(uuids))
    assert isinstance(bus.call(hcg.COMMIT, hcg.Commit(change=delete), timeout=120), hcg.Committed)
