"""The fault and load campaign: hostile inputs, kill -9 of each component mid-goal, concurrent goals, a soak.

It starts a private stack (fresh home, private ports) with the supervisor, loads the pick-and-place
domain and scene, then:

- hostile inputs: each must end in a typed error (or a rejection) with every service still running
  and nothing written;
- faults: for each component a goal is started and the component is killed with SIGKILL while a
  step runs; the campaign measures how long the waiting caller takes to notice (and whom it names),
  runs `up` (which restarts what crashed), and checks that nothing committed was lost, that nothing
  stays marked running, and that the next goal is achieved;
- concurrency: goals sent at once (they queue in sophia, one world, one goal at a time);
- soak: goals one after the other, with the resident memory of every service before and after.

Writes ``bench-results/chaos.json``: faults survived, inputs tried, anything lost.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import tempfile
import threading
import time
import uuid as uuid_mod
from pathlib import Path

import msgspec

sys.path.insert(0, str(Path(__file__).resolve().parent / "bench"))
from benchlib import RESULTS, free_port, write_result  # noqa: E402

COMPONENTS = ("hcg-store", "validator", "sophia", "talos", "hermes", "router", "neo4j")
GOALS = [("red_block", "target_bin"), ("blue_block", "target_bin"), ("green_block", "target_bin")]


def _env(home: Path) -> dict[str, str]:
    return {"LOGOS_HOME": str(home), "LOGOS_ZENOH_ENDPOINT": f"tcp/127.0.0.1:{free_port()}",
            "LOGOS_NEO4J_PORT": str(free_port()), "LOGOS_NEO4J_HEAP": "512m", "LOGOS_CALL_TIMEOUT": "30",
            "LOGOS_UI_PORT": str(free_port())}


def raw_call(bus, endpoint, fields: dict, timeout: float = 60.0):
    """Send a request as a hand-made dict (what a client that skips the schema sends) and return the
    typed reply, or raise the typed error the service answered with."""
    from logos_shared.bus import decoder_for
    from logos_shared.errors import raise_error
    from logos_shared.messages.base import SCHEMA_VERSION, Error

    tag = endpoint.request.__struct_config__.tag
    replies = bus.session.get(bus.instance_key(endpoint),
                              payload=msgspec.msgpack.encode({"type": tag, **fields}),
                              attachment=SCHEMA_VERSION.encode(), timeout=timeout)
    for reply in replies:
        result = decoder_for(endpoint.reply | Error).decode(reply.ok.payload.to_bytes())
        if isinstance(result, Error):
            raise_error(result)
        return result
    raise RuntimeError(f"no reply from {endpoint.service}/{endpoint.verb}")


class Campaign:
    def __init__(self, home: Path) -> None:
        os.environ.update(_env(home))
        from logos_apollo.supervisor import Supervisor
        from logos_shared.config import load_config

        self.config = load_config()
        self.supervisor = Supervisor(self.config)
        self.results: dict = {"inputs": [], "faults": [], "lost": []}

    # helpers -------------------------------------------------------------------------------------
    def bus(self, role: str | None = None):
        from logos_shared.bus import Bus

        return Bus(self.config.bus, role=role)

    def up(self) -> float:
        started = time.monotonic()
        self.supervisor.up(lambda c: print(f"  started {c.name}", flush=True))
        return time.monotonic() - started

    def prepare(self) -> None:
        from logos_shared.messages import hcg_store as hcg
        from logos_shared.messages import talos
        from logos_shared.ontology import default_domain_path, load_domain

        with self.bus() as bus:
            reply = bus.call(hcg.COMMIT, hcg.Commit(change=load_domain(default_domain_path()), reason="chaos"),
                             timeout=120)
            assert isinstance(reply, hcg.Committed), reply
            bus.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=120)

    def counts(self) -> dict[str, int]:
        """Nodes and relationships in Neo4j, read with the store's own password over Bolt."""
        import neo4j

        with neo4j.GraphDatabase.driver(self.config.neo4j_uri, auth=self.config.neo4j_auth()) as driver:
            records, _, _ = driver.execute_query(
                "MATCH (n) OPTIONAL MATCH (n)-[r]->() RETURN count(DISTINCT n) AS n, count(r) AS r")
        return {"nodes": records[0]["n"], "rels": records[0]["r"]}

    def running_left(self) -> int:
        import neo4j

        with neo4j.GraphDatabase.driver(self.config.neo4j_uri, auth=self.config.neo4j_auth()) as driver:
            records, _, _ = driver.execute_query(
                "MATCH (n) WHERE (n:Plan OR n:PlanStep) AND n.status = 'running' RETURN count(n) AS c")
        return records[0]["c"]

    def alive_services(self) -> set[str]:
        from logos_apollo.supervisor import is_running

        return {c.name for c in self.supervisor.load_state().components if is_running(c.pid, c.marker)}

    def goal(self, target: tuple[str, str], execute: bool = True, timeout: float = 600) -> str:
        from logos_apollo.client import GoalFollower
        from logos_shared.domain import Goal
        from logos_shared.facts import Fact

        outcome = "none"
        with self.bus() as bus, GoalFollower(bus) as follower:
            follower.achieve(Goal(facts=(Fact("in", target),)), execute=execute)
            for event in follower.events(timeout):
                if event.stage in ("achieved", "failed"):
                    outcome = event.stage
                elif event.stage == "rehearsed" and not execute:
                    outcome = "rehearsed"
        return outcome

    def rss_mb(self) -> dict[str, float]:
        out = {}
        from logos_apollo.supervisor import is_running

        for c in self.supervisor.load_state().components:
            if is_running(c.pid, c.marker):
                for line in Path(f"/proc/{c.pid}/status").read_text().splitlines():
                    if line.startswith("VmRSS:"):
                        out[c.name] = round(int(line.split()[1]) / 1024, 1)
        return out

    # hostile inputs ------------------------------------------------------------------------------
    def hostile_inputs(self) -> None:
        from logos_shared.errors import LogosError
        from logos_shared.graph import GraphChange, NodeRecord
        from logos_shared.messages import hcg_store as hcg
        from logos_shared.messages import sophia, talos

        big = "x" * 5_400_000
        uuid = "0f0f0f0f-0f0f-4f0f-8f0f-0f0f0f0f0f0f"
        objects = " ".join(f"o{i}" for i in range(100_000))
        huge_pddl = f"(define (problem big) (:domain d) (:objects {objects}) (:init) (:goal (and)))"
        domain = "(define (domain d) (:requirements :strips) (:predicates (p ?x)) (:action a :parameters (?x) :precondition (p ?x) :effect (not (p ?x))))"
        cases = [
            ("query LOAD CSV file", lambda b: b.call(hcg.QUERY, hcg.Query(cypher="LOAD CSV FROM 'file:///etc/passwd' AS r RETURN r"))),
            ("query SHOW TRANSACTIONS", lambda b: b.call(hcg.QUERY, hcg.Query(cypher="SHOW TRANSACTIONS"))),
            ("query TERMINATE", lambda b: b.call(hcg.QUERY, hcg.Query(cypher="TERMINATE TRANSACTIONS 'neo4j-transaction-1'"))),
            ("query CALL hidden by case and comment", lambda b: b.call(hcg.QUERY, hcg.Query(cypher="match (n) /*x*/ cAlL db.labels() yield label return label"))),
            ("query write", lambda b: b.call(hcg.QUERY, hcg.Query(cypher="MATCH (n) DETACH DELETE n"))),
            ("query long", lambda b: b.call(hcg.QUERY, hcg.Query(cypher="UNWIND range(1, 10000000000) AS x WITH x WHERE x < 0 RETURN count(x)", timeout_s=2), timeout=30)),
            ("commit 5.4 MB description", lambda b: b.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(NodeRecord(uuid, ("Concept",), {"name": "Huge", "description": big}),))), timeout=60)),
            ("commit NaN position", lambda b: b.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(NodeRecord(uuid, ("Concept",), {"name": "Nan", "size_x": math.nan}),))), timeout=60)),
            ("scene NaN", lambda b: raw_call(b, talos.LOAD_SCENE, {"scene": {"physics": {"timestep": math.nan}}})),
            ("scene control_every 2^31-1", lambda b: raw_call(b, talos.LOAD_SCENE, {"scene": {"physics": {"control_every": 2147483647}}})),
            ("PDDL 10^5 objects", lambda b: b.call(sophia.PLAN_PDDL, sophia.PlanPddl(domain=domain, problem=huge_pddl), timeout=300)),
            ("commit of 20 000 nodes (the most a change holds)", self.big_commit_beside_a_small_one),
        ]
        with self.bus(role="operator") as bus:
            for name, attack in cases:
                before = self.counts()
                started = time.monotonic()
                try:
                    reply = attack(bus)
                    outcome = f"reply {type(reply).__name__}"
                    if isinstance(reply, hcg.Rejected):
                        outcome = "rejected"
                except LogosError as exc:
                    outcome = f"{type(exc).__name__}: {str(exc)[:160]}"
                except Exception as exc:  # noqa: BLE001 - recorded: an untyped failure is a finding
                    outcome = f"UNTYPED {type(exc).__name__}: {str(exc)[:160]}"
                after = self.counts()
                alive = self.alive_services()
                entry = {"input": name, "outcome": outcome, "seconds": round(time.monotonic() - started, 2),
                         "graph_unchanged": before == after, "all_running": set(COMPONENTS) <= alive}
                print(f"  {name}: {outcome[:90]}", flush=True)
                self.results["inputs"].append(entry)
        from logos_shared.errors import Unavailable

        try:
            self.bus().__class__(msgspec.structs.replace(self.config.bus, credentials="")).open()
            anonymous = "OPENED"
        except Unavailable:
            anonymous = "refused"
        self.results["inputs"].append({"input": "bus client without credentials", "outcome": anonymous,
                                       "graph_unchanged": True, "all_running": True})

    def big_commit_beside_a_small_one(self, bus):
        """Commit the largest change a commit may hold and, while the validator checks it, a one-node
        change (recorded as its own input): the small one must not wait for the large one."""
        from logos_shared.errors import LogosError
        from logos_shared.graph import GraphChange, NodeRecord
        from logos_shared.messages import hcg_store as hcg
        from logos_shared.messages import validator
        from logos_shared.messages.base import health_endpoint

        def concepts(n: int, tag: str) -> GraphChange:
            return GraphChange(upsert_nodes=tuple(NodeRecord(str(uuid_mod.uuid4()), ("Concept",), {"name": f"{tag}{i}"})
                                                  for i in range(n)))

        outcome: list = []

        def commit_big() -> None:
            try:
                outcome.append(bus.call(hcg.COMMIT, hcg.Commit(change=concepts(20_000, "Chaos")), timeout=120))
            except LogosError as exc:
                outcome.append(exc)

        health = health_endpoint(validator.SERVICE)
        workers = len(bus.call(health, health.request()).detail["workers"].split(","))
        writer = threading.Thread(target=commit_big)
        writer.start()
        deadline = time.monotonic() + 120
        while (int(bus.call(health, health.request()).detail["idle"]) == workers and not outcome
               and time.monotonic() < deadline):
            time.sleep(0.1)
        started = time.monotonic()
        beside = concepts(1, "Beside")
        try:
            small = f"reply {type(bus.call(hcg.COMMIT, hcg.Commit(change=beside), timeout=10)).__name__}"
        except LogosError as exc:
            small = f"{type(exc).__name__}: {str(exc)[:160]}"
        self.results["inputs"].append({"input": "one-node commit while the 20 000-node change is validated",
                                       "outcome": small, "seconds": round(time.monotonic() - started, 2),
                                       "big_change_still_validating": not outcome, "graph_unchanged": True,
                                       "all_running": True, "expected": "reply Committed"})
        writer.join()
        if small == "reply Committed":  # leave the graph as it was
            bus.call(hcg.COMMIT, hcg.Commit(change=GraphChange(delete_nodes=(beside.upsert_nodes[0].uuid,))), timeout=60)
        if isinstance(outcome[0], Exception):
            raise outcome[0]
        return outcome[0]

    # faults --------------------------------------------------------------------------------------
    def fault(self, component: str) -> dict:
        from logos_apollo.client import GoalFollower
        from logos_shared.domain import Goal
        from logos_shared.errors import LogosError
        from logos_shared.facts import Fact

        self.prepare()
        before = self.counts()
        state = self.supervisor.load_state()
        victim = next(c for c in state.components if c.name == component)
        noticed, blamed = None, ""
        with self.bus() as bus, GoalFollower(bus) as follower:
            follower.achieve(Goal(facts=(Fact("in", GOALS[0]),)))
            killed_at = None
            try:
                for event in follower.events(120):
                    if killed_at is None and event.stage == "executing" and event.step == 1:
                        os.kill(victim.pid, signal.SIGKILL)
                        killed_at = time.monotonic()
                    if event.stage in ("achieved", "failed") and killed_at is not None:
                        noticed, blamed = time.monotonic() - killed_at, f"goal {event.stage}: {event.message[:120]}"
                        break
            except LogosError as exc:
                noticed = time.monotonic() - killed_at if killed_at else None
                blamed = f"{type(exc).__name__}: {exc}"[:200]
        try:
            committed = self.counts()
        except Exception as exc:  # noqa: BLE001 - Neo4j itself was the one killed
            committed = f"unreadable: {type(exc).__name__}"
        restart_s = self.up()
        lost = {k: before[k] - v for k, v in self.counts().items() if v < before[k]}
        try:
            self.prepare()
            next_goal = self.goal(GOALS[1])
        except LogosError as exc:
            next_goal = f"{type(exc).__name__}: {exc}"[:200]
        left = self.running_left()
        entry = {"component": component, "noticed_s": round(noticed, 3) if noticed is not None else None,
                 "caller_saw": blamed, "restart_s": round(restart_s, 1), "lost": lost,
                 "left_running": left, "next_goal": next_goal, "counts_after_kill": committed,
                 "survived": not lost and left == 0 and next_goal == "achieved"}
        print(f"  kill -9 {component}: noticed {entry['noticed_s']} s ({blamed[:70]}); next goal {next_goal}; "
              f"left running {left}; lost {lost}", flush=True)
        if lost:
            self.results["lost"].append({"component": component, **lost})
        return entry

    # load ----------------------------------------------------------------------------------------
    def concurrent(self, n: int) -> dict:
        from logos_shared.domain import Goal
        from logos_shared.facts import Fact
        from logos_shared.messages import sophia

        self.prepare()
        events: list = []
        with self.bus() as bus, bus.subscribe(sophia.PROGRESS, events.append):
            time.sleep(0.2)
            started = time.monotonic()
            ids = []
            lock = threading.Lock()

            def send(i: int) -> None:
                reply = bus.call(sophia.ACHIEVE, sophia.Achieve(goal=Goal(facts=(Fact("in", GOALS[i % 3]),)),
                                                                execute=False))
                with lock:
                    ids.append(reply.goal_id)

            threads = [threading.Thread(target=send, args=(i,)) for i in range(n)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            deadline = time.monotonic() + 60 * n
            while sum(1 for e in events if e.stage == "recorded" and e.goal_id in ids) < n:
                if time.monotonic() > deadline:
                    break
                time.sleep(0.2)
            elapsed = time.monotonic() - started
        mine = [e for e in events if e.goal_id in ids]
        work = [e.goal_id for e in mine if e.stage != "queued"]
        blocks = [g for i, g in enumerate(work) if i == 0 or work[i - 1] != g]
        rehearsed = {e.goal_id for e in mine if e.stage == "rehearsed"}
        return {"goals": n, "recorded": sum(1 for e in mine if e.stage == "recorded"),
                "rehearsed": len(rehearsed), "interleaved": len(blocks) != len(set(work)),
                "max_queue_position": max((e.queue_position or 0 for e in mine if e.stage == "queued"), default=0),
                "seconds": round(elapsed, 1)}

    def soak(self, n: int) -> dict:
        self.prepare()
        rss_before = self.rss_mb()
        outcomes: dict[str, int] = {}
        started = time.monotonic()
        for i in range(n):
            if i % 3 == 0:
                self.prepare()  # a fresh scene: the blocks back on the table
            outcome = self.goal(GOALS[i % 3], execute=(i % 3 == 0) and i < 30)
            outcomes[outcome] = outcomes.get(outcome, 0) + 1
        return {"goals": n, "outcomes": outcomes, "seconds": round(time.monotonic() - started, 1),
                "rss_mb_before": rss_before, "rss_mb_after": self.rss_mb(), "left_running": self.running_left()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--concurrent", type=int, default=32)
    parser.add_argument("--soak", type=int, default=200)
    parser.add_argument("--components", default=",".join(COMPONENTS))
    parser.add_argument("--out", default=str(RESULTS / "chaos.json"))
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="logos-chaos-") as home:
        campaign = Campaign(Path(home))
        results = campaign.results
        results["machine"] = {"cpus": os.cpu_count()}
        try:
            print("starting the stack", flush=True)
            results["first_start_s"] = round(campaign.up(), 1)
            campaign.prepare()
            print("hostile inputs", flush=True)
            campaign.hostile_inputs()
            print("faults", flush=True)
            for component in args.components.split(","):
                results["faults"].append(campaign.fault(component))
            print(f"{args.concurrent} concurrent goals", flush=True)
            results["concurrent"] = campaign.concurrent(args.concurrent)
            print(f"soak of {args.soak} goals", flush=True)
            results["soak"] = campaign.soak(args.soak)
        finally:
            campaign.supervisor.down()
    inputs_ok = sum(1 for e in results["inputs"] if e["graph_unchanged"] and e["all_running"]
                    and (e["outcome"] == e["expected"] if "expected" in e
                         else not e["outcome"].startswith(("reply", "UNTYPED", "OPENED"))))
    results["summary"] = {
        "faults_survived": sum(1 for f in results["faults"] if f["survived"]),
        "faults_tried": len(results["faults"]),
        "inputs_handled": inputs_ok, "inputs_tried": len(results["inputs"]),
        "lost": results["lost"],
    }
    print(msgspec.json.format(msgspec.json.encode(results["summary"])).decode())
    write_result(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
