#!/usr/bin/env python3
"""Hermes benchmark: parse latency (p50/p99) and accuracy over the request set, two ways.

* ``in_process``: the parser itself, on the pick-and-place domain read from the Turtle file, with the
  real embedding model and in-process semantic search (no services).
* ``bus``: PARSE calls through the Zenoh router to a hermes process, against a stack this script starts
  (Neo4j, router, validator, hcg-store, hermes; the domain committed as ``logos ontology load`` does).

Latency is reported for the first pass (each request new: its clauses are embedded) and for repeats
(the embedding cache answers). Accuracy is the share of requests whose reply matches its expected outcome in tests/data/requests.toml,
over all and apart for the tuning split and the held-back split (never tuned on); every failure is listed. Writes bench-results/hermes.json. ``--no-stack`` measures in-process only.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import free_port, percentile

ROOT = Path(__file__).resolve().parents[2]
REQUESTS = ROOT / "tests" / "data" / "requests.toml"
TARGET_P50_MS = 30.0


def log(text: str) -> None:
    print(f"[bench-hermes] {text}", file=sys.stderr, flush=True)


def measure(parse, entries: list[dict], repeats: int) -> dict:
    from logos_hermes.evaluation import check

    first: list[float] = []
    for e in entries:  # first pass: every request new to the embedding cache (what a user sees)
        t0 = time.perf_counter()
        parse(e["text"])
        first.append((time.perf_counter() - t0) * 1000)
    samples: list[float] = []
    failures: dict[str, str] = {}
    outcomes: dict[str, int] = {}
    for _ in range(repeats):
        for e in entries:
            t0 = time.perf_counter()
            result = parse(e["text"])
            samples.append((time.perf_counter() - t0) * 1000)
            problem = check(e, result)
            if problem:
                failures[e["text"]] = problem
            outcomes[type(result).__name__] = outcomes.get(type(result).__name__, 0) + 1
    correct = len(entries) - len(failures)
    splits = {}
    for split in sorted({e["split"] for e in entries}):
        part = [e for e in entries if e["split"] == split]
        right = sum(e["text"] not in failures for e in part)
        splits[split] = {"requests": len(part), "correct": right, "accuracy": round(right / len(part), 4)}
    return {
        "accuracy_by_split": splits,
        "requests": len(entries), "repeats": repeats, "samples": len(samples),
        "p50_ms": round(percentile(samples, 0.5), 3), "p99_ms": round(percentile(samples, 0.99), 3),
        "mean_ms": round(statistics.fmean(samples), 3), "max_ms": round(max(samples), 3),
        "accuracy": round(correct / len(entries), 4), "correct": correct,
        "failures": [{"text": t, "problem": p} for t, p in failures.items()],
        "first_pass": {"p50_ms": round(percentile(first, 0.5), 3), "p99_ms": round(percentile(first, 0.99), 3),
                       "max_ms": round(max(first), 3),
                       "note": "each request parsed for the first time (its clauses embedded); the other "
                               "figures are repeats, served from the embedding cache"},
        "outcomes_per_repeat": {k: v // repeats for k, v in sorted(outcomes.items())},
    }


def in_process(entries: list[dict], repeats: int) -> dict:
    from logos_shared.records import domain_model  # the model hcg-store would serve
    from logos_hermes.model import LocalIndex, default_model
    from logos_hermes.parser import Parser
    from logos_hermes.world import World
    from logos_shared.ontology import default_domain_path, load_domain

    change = load_domain(default_domain_path())
    nodes, rels = list(change.upsert_nodes), list(change.upsert_rels)
    t0 = time.perf_counter()
    model = default_model()
    world = World.from_records(nodes, rels, domain_model(nodes, rels, "pick_and_place"))
    parser = Parser(world, model, LocalIndex(model, [n for n in nodes if {"Entity", "Concept"} & set(n.labels)]))
    setup = time.perf_counter() - t0
    result = measure(parser.parse, entries, repeats)
    result["setup_s"] = round(setup, 3)
    return result


def over_the_bus(entries: list[dict], repeats: int, keep: bool) -> dict:
    from logos_apollo.supervisor import start_neo4j, start_router, start_service, stop_pid
    from logos_shared.bus import Bus
    from logos_shared.config import load_config
    from logos_shared.messages import hermes as msg
    from logos_shared.topology import service

    home = tempfile.mkdtemp(prefix="logos-bench-hermes-")
    os.environ.update(LOGOS_HOME=home, LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}",
                      LOGOS_NEO4J_PORT=str(free_port()), LOGOS_NEO4J_HEAP=os.environ.get("LOGOS_NEO4J_HEAP", "384m"))
    config = load_config()
    logs = Path(home) / "logs"
    components = []
    try:
        log(f"starting Neo4j, router, validator, hcg-store under {home}")
        components.append(start_neo4j(config, logs / "neo4j.log"))
        components.append(start_router(config, logs / "router.log"))
        with Bus(config.bus) as bus:
            for name in ("validator", "hcg-store"):
                components.append(start_service(config, service(name), logs / f"{name}.log", bus))
            load = subprocess.run([sys.executable, "-m", "logos_apollo.cli", "ontology", "load"],
                                  capture_output=True, text=True, timeout=300)
            if load.returncode != 0:
                raise RuntimeError(f"ontology load failed:\n{load.stdout}{load.stderr}")
            components.append(start_service(config, service("hermes"), logs / "hermes.log", bus))

            def parse(text: str):
                return bus.call(msg.PARSE, msg.Parse(utterance=text), timeout=30)

            return measure(parse, entries, repeats)
    finally:
        for comp in reversed(components):
            stop_pid(comp.pid, comp.marker)
        if not keep:
            shutil.rmtree(home, ignore_errors=True)


def _splits(result: dict) -> str:
    return ", ".join(f"{k} {v['correct']}/{v['requests']}" for k, v in result["accuracy_by_split"].items())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5, help="passes over the request set (default 5)")
    parser.add_argument("--no-stack", action="store_true", help="in-process only (no Neo4j, no bus)")
    parser.add_argument("--keep", action="store_true", help="keep the stack's home directory")
    parser.add_argument("-o", "--output", type=Path, default=ROOT / "bench-results" / "hermes.json")
    args = parser.parse_args()

    from logos_hermes.evaluation import load_requests

    entries = load_requests(REQUESTS)
    results: dict = {
        "benchmark": "hermes parse", "request_set": str(REQUESTS.relative_to(ROOT)),
        "host": {"python": platform.python_version(), "machine": platform.machine(), "cpus": os.cpu_count()},
        "target_p50_ms": TARGET_P50_MS,
    }
    log(f"in-process: {len(entries)} requests x {args.repeats}")
    results["in_process"] = in_process(entries, args.repeats)
    log(f"in-process p50 {results['in_process']['p50_ms']} ms, accuracy {results['in_process']['accuracy']} "
        f"({_splits(results['in_process'])})")
    if not args.no_stack:
        log(f"over the bus: {len(entries)} requests x {args.repeats}")
        results["bus"] = over_the_bus(entries, args.repeats, args.keep)
        log(f"bus p50 {results['bus']['p50_ms']} ms, accuracy {results['bus']['accuracy']} ({_splits(results['bus'])})")
    headline = results.get("bus", results["in_process"])
    results["target_met"] = headline["first_pass"]["p50_ms"] < TARGET_P50_MS and headline["p50_ms"] < TARGET_P50_MS
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(results, indent=2) + "\n")
    log(f"wrote {args.output}")
    return 0 if results["target_met"] else 1


if __name__ == "__main__":
    sys.exit(main())
