#!/usr/bin/env python3
"""Loop benchmark: the pick-and-place goal through all six processes, stage by stage.

Starts a private stack (embedded Neo4j, router, every service), then for each run: reset the world,
parse the request (hermes), achieve the goal (sophia: plan, validated commit, rehearsal in talos,
execution with monitoring and state commits) and read the stage times from sophia's progress events.
In the same run, the same planning + validation is done in-process (planner library and SHACL engine,
no bus, no Neo4j) as the baseline, so the cost of the microservice split is a ratio.
Writes bench-results/loop.json.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

from benchlib import RESULTS, free_port, percentile, summary, write_result

from logos_apollo.client import GoalFollower, parse_goal
from logos_apollo.supervisor import Supervisor
from logos_shared.bus import Bus
from logos_shared.config import load_config
from logos_shared.graph import Neighbourhood
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import hermes, talos
from logos_shared.ontology import default_domain_path, load_domain

REQUEST = "put the red block in the bin"
FORMAL = "in(red_block, target_bin)"


def one_run(bus: Bus, use_hermes: bool) -> dict[str, float]:
    bus.call(talos.RESET, talos.Reset(), timeout=60)
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    if use_hermes:
        reply = bus.call(hermes.PARSE, hermes.Parse(utterance=REQUEST))
        assert isinstance(reply, hermes.ParsedGoal), reply
        goal = reply.goal
    else:
        goal = parse_goal(FORMAL)
    times["parse"] = time.perf_counter() - t0
    execute = commit = 0.0
    with GoalFollower(bus) as follower:
        sent = time.perf_counter()
        follower.achieve(goal)
        for event in follower.events(120):
            if event.stage == "planned":
                times["plan"] = event.duration_s
            elif event.stage == "validated":
                times["validate"] = event.duration_s
            elif event.stage == "rehearsed":
                times["imagine"] = event.duration_s
                times["request_to_rehearsed"] = times["parse"] + time.perf_counter() - sent
            elif event.stage == "executed":
                execute += event.duration_s
                commit += event.commit_s
            elif event.stage == "failed":
                raise RuntimeError(f"the goal failed: {event.message}")
            elif event.stage == "achieved":
                times["request_to_achieved"] = times["parse"] + time.perf_counter() - sent
    times["execute"] = execute
    times["commit"] = commit
    return times


def in_process(runs: int) -> dict[str, list[float]]:
    """Planning and validation of the same plan without the bus: the library and the SHACL engine."""
    from logos_shared import records
    from logos_sophia.planning import PlanFound, solve
    from logos_validator.engine import ShapeValidator

    domain = load_domain(default_domain_path())
    model = records.domain_model(domain.upsert_nodes, domain.upsert_rels)
    uuids = records.domain_uuids(domain.upsert_nodes)
    context = Neighbourhood(nodes=domain.upsert_nodes, rels=domain.upsert_rels)
    shapes = ShapeValidator()
    goal = parse_goal(FORMAL)
    out: dict[str, list[float]] = {"plan": [], "validate": [], "plan_and_validate": []}
    for _ in range(runs):
        t0 = time.perf_counter()
        result = solve(model, goal)
        t1 = time.perf_counter()
        assert isinstance(result, PlanFound)
        change = records.plan_change(records.PlanHeader.new(records.new_id(), result.plan, goal), result.plan,
                                     model, uuids)
        report = shapes.validate(change, context)
        t2 = time.perf_counter()
        assert report.conforms, report.violations
        out["plan"].append(t1 - t0)
        out["validate"].append(t2 - t1)
        out["plan_and_validate"].append(t2 - t0)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--out", default=str(RESULTS / "loop.json"))
    args = parser.parse_args()

    home = tempfile.mkdtemp(prefix="logos-loop-")
    os.environ.update(LOGOS_HOME=home, LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}",
                      LOGOS_NEO4J_PORT=str(free_port()), LOGOS_UI_PORT=str(free_port()), LOGOS_TALOS_RECORD="0")
    config = load_config()
    supervisor = Supervisor(config)
    print("starting the stack …", flush=True)
    supervisor.up()
    try:
        with Bus(config.bus) as bus:
            reply = bus.call(hcg.COMMIT, hcg.Commit(change=load_domain(default_domain_path())), timeout=60)
            assert isinstance(reply, hcg.Committed), reply
            bus.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
            use_hermes = bus.alive("hermes")
            one_run(bus, use_hermes)  # warm-up: caches, JIT of the first queries
            runs = [one_run(bus, use_hermes) for _ in range(args.runs)]
    finally:
        supervisor.down()
    baseline = in_process(args.runs)
    stages = ["parse", "plan", "validate", "imagine", "execute", "commit", "request_to_rehearsed",
              "request_to_achieved"]
    bus_stats = {s: summary([r[s] for r in runs if s in r]) for s in stages}
    base_stats = {k: summary(v) for k, v in baseline.items()}
    bus_pv = [r["plan"] + r["validate"] for r in runs]
    results = {
        "runs": args.runs,
        "parse_via": "hermes" if use_hermes else "formal goal (hermes not running)",
        "bus": bus_stats,
        "in_process": base_stats,
        "plan_and_validate_ratio_p50": percentile(bus_pv, 0.5) / percentile(baseline["plan_and_validate"], 0.5),
        "target": "request to validated, rehearsed plan under 1000 ms p50",
        "target_met": bus_stats["request_to_rehearsed"]["p50_ms"] < 1000,
    }
    print(f"\n{'stage (through the bus)':32}{'p50 ms':>10}{'p99 ms':>10}")
    for stage in stages:
        print(f"{stage:32}{bus_stats[stage]['p50_ms']:10.1f}{bus_stats[stage]['p99_ms']:10.1f}")
    print(f"\n{'in-process baseline':32}{'p50 ms':>10}{'p99 ms':>10}")
    for key, value in base_stats.items():
        print(f"{key:32}{value['p50_ms']:10.1f}{value['p99_ms']:10.1f}")
    print(f"\nplan + validate, bus / in-process (p50): {results['plan_and_validate_ratio_p50']:.2f}")
    print(f"request → validated, rehearsed plan p50: {bus_stats['request_to_rehearsed']['p50_ms']:.0f} ms "
          f"(target < 1000 ms: {'met' if results['target_met'] else 'missed'})")
    write_result(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
