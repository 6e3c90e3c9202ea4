#!/usr/bin/env python3
"""Bus benchmark: typed LOGOS calls and events against raw Zenoh, between separate processes.

Round-trip latency (p50/p99) of a small request/reply and pub/sub throughput of 1 KB events, each
measured for raw Zenoh (bytes in, bytes out) and for the LOGOS wrapper (msgspec-typed, versioned,
error-checked) in the same run through the same router; and the two failure paths: how long a call to
a service nobody serves takes to fail (LOGOS: `NoSuchService`; raw: an empty reply set), and how far
past its timeout a call to a slow handler returns (LOGOS: `Timeout`). Writes bench-results/bus.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import zenoh
from benchlib import RESULTS, free_port, percentile, write_result

from logos_apollo.supervisor import start_router, stop_pid
from logos_shared import keys
from logos_shared.bus import Bus, zenoh_config
from logos_shared.config import load_config
from logos_shared.errors import NoSuchService, Timeout
from logos_shared.messages.base import Endpoint, Message, Topic

# raw Zenoh goes through the same authenticated router, on keys the bench's role is granted
RAW_KEY = keys.instance_key("bench", "raw_echo", "raw")
RAW_SLOW_KEY = keys.instance_key("bench", "raw_slow", "raw")
RAW_NOBODY_KEY = keys.instance_key("nobody", "ping", "raw")
SLOW_HANDLER_S = 1.0
RAW_TOPIC = keys.event_key("bench/raw")
BENCH_ROLE = """# every process of the bus benchmark comes as this role
[[roles]]
name = "bench"
serves = ["bench"]
calls = [["bench", "*"], ["nobody", "*"]]
publishes = ["bench/blobs", "bench/raw"]
subscribes = ["bench/blobs", "bench/raw"]
"""


class Ping(Message, tag="ping"):
    seq: int
    text: str


class Pong(Message, tag="pong"):
    seq: int
    text: str


class Blob(Message, tag="blob"):
    seq: int
    data: str


PING = Endpoint("bench", "ping", Ping, Pong)
SLOW_PING = Endpoint("bench", "slow", Ping, Pong)
NOBODY = Endpoint("nobody", "ping", Ping, Pong)
BLOBS = Topic("bench/blobs", Blob)
END = -1


def serve(kind: str) -> None:
    """Child process: answer pings (raw or typed) until stdin closes."""
    config = load_config()
    if kind == "raw":
        session = zenoh.open(zenoh_config(config.bus, "client"))
        queryable = session.declare_queryable(RAW_KEY, lambda q: q.reply(RAW_KEY, q.payload.to_bytes()))
        slow = session.declare_queryable(RAW_SLOW_KEY, lambda q: (time.sleep(SLOW_HANDLER_S), q.reply(RAW_SLOW_KEY, b"")))
        print("ready", flush=True)
        sys.stdin.read()
        slow.undeclare()
        queryable.undeclare()
        session.close()
        return

    def slow_pong(req: Ping) -> Pong:
        time.sleep(SLOW_HANDLER_S)
        return Pong(seq=req.seq, text=req.text)

    with Bus(config.bus) as bus:
        with bus.serve(PING, lambda req: Pong(seq=req.seq, text=req.text)), bus.serve(SLOW_PING, slow_pong):
            with bus.declare_presence("bench"):
                print("ready", flush=True)
                sys.stdin.read()


def count(kind: str) -> None:
    """Child process: count received events until the END marker, print count and seconds."""
    config = load_config()
    import threading

    done = threading.Event()
    state = {"n": 0, "first": 0.0, "last": 0.0}

    def seen(seq: int) -> None:
        if state["n"] == 0:
            state["first"] = time.perf_counter()
        if seq == END:
            state["last"] = time.perf_counter()
            done.set()
            return
        state["n"] += 1

    if kind == "raw":
        session = zenoh.open(zenoh_config(config.bus, "client"))
        sub = session.declare_subscriber(RAW_TOPIC, lambda s: seen(int.from_bytes(s.payload.to_bytes()[:8], "little", signed=True)))
        print("ready", flush=True)
        done.wait(120)
        sub.undeclare()
        session.close()
    else:
        with Bus(config.bus) as bus:
            with bus.subscribe(BLOBS, lambda ev: seen(ev.seq)):
                print("ready", flush=True)
                done.wait(120)
    print(json.dumps({"received": state["n"], "seconds": state["last"] - state["first"]}), flush=True)


def child(mode: str, kind: str) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, __file__, f"--{mode}", kind], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    return proc


def latency(bus: Bus, kind: str, n: int) -> dict:
    server = child("serve", kind)
    try:
        samples = []
        text = "x" * 32
        if kind == "raw":
            payload = text.encode()
            for _ in range(200):
                list(bus.session.get(RAW_KEY, payload=payload, timeout=5))
            for _ in range(n):
                t = time.perf_counter()
                replies = list(bus.session.get(RAW_KEY, payload=payload, timeout=5))
                samples.append(time.perf_counter() - t)
                assert replies and replies[0].ok.payload.to_bytes() == payload
        else:
            for i in range(200):
                bus.call(PING, Ping(seq=i, text=text))
            for i in range(n):
                t = time.perf_counter()
                reply = bus.call(PING, Ping(seq=i, text=text))
                samples.append(time.perf_counter() - t)
                assert reply.seq == i
    finally:
        server.stdin.close()
        server.wait(10)
    return {"n": n, "p50_ms": percentile(samples, 0.5) * 1e3, "p99_ms": percentile(samples, 0.99) * 1e3,
            "mean_ms": statistics.fmean(samples) * 1e3}


def failure_paths(bus: Bus, kind: str, n: int, timeout: float = 0.25) -> dict:
    """Time to learn that nobody serves a key, and how far past `timeout` a slow handler's call ends."""
    server = child("serve", kind)
    missing, overshoot = [], []
    try:
        for i in range(n):
            t = time.perf_counter()
            if kind == "raw":
                assert not list(bus.session.get(RAW_NOBODY_KEY, payload=b"?", timeout=5))
            else:
                try:
                    bus.call(NOBODY, Ping(seq=i, text="?"), timeout=5)
                except NoSuchService:
                    pass
            missing.append(time.perf_counter() - t)
            t = time.perf_counter()
            if kind == "raw":
                replies = list(bus.session.get(RAW_SLOW_KEY, payload=b"?", timeout=timeout))
                assert all(r.ok is None for r in replies)
            else:
                try:
                    bus.call(SLOW_PING, Ping(seq=i, text="?"), timeout=timeout)
                except Timeout:
                    pass
            overshoot.append(time.perf_counter() - t - timeout)
    finally:
        server.stdin.close()
        server.wait(10 + n * SLOW_HANDLER_S)
    return {"n": n, "missing_p50_ms": percentile(missing, 0.5) * 1e3, "missing_max_ms": max(missing) * 1e3,
            "timeout_s": timeout, "timeout_overshoot_p50_ms": percentile(overshoot, 0.5) * 1e3,
            "timeout_overshoot_max_ms": max(overshoot) * 1e3}


def throughput(bus: Bus, kind: str, n: int) -> dict:
    counter = child("count", kind)
    time.sleep(0.3)
    data = "y" * 1000
    started = time.perf_counter()
    if kind == "raw":
        pub = bus.session.declare_publisher(RAW_TOPIC, congestion_control=zenoh.CongestionControl.BLOCK)
        body = data.encode()
        for i in range(n):
            pub.put(i.to_bytes(8, "little", signed=True) + body)
        pub.put(END.to_bytes(8, "little", signed=True))
        pub.undeclare()
    else:
        for i in range(n):
            bus.publish(BLOBS, Blob(seq=i, data=data))
        bus.publish(BLOBS, Blob(seq=END, data=""))
    sent_s = time.perf_counter() - started
    result = json.loads(counter.stdout.readline())
    counter.wait(10)
    received = result["received"]
    return {"sent": n, "received": received, "send_per_s": n / sent_s,
            "received_per_s": received / result["seconds"] if result["seconds"] > 0 else 0.0}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--calls", type=int, default=5000)
    parser.add_argument("--events", type=int, default=100_000)
    parser.add_argument("--failures", type=int, default=20, help="calls on each failure path")
    parser.add_argument("--out", default=str(RESULTS / "bus.json"))
    parser.add_argument("--serve", choices=("raw", "typed"), help=argparse.SUPPRESS)
    parser.add_argument("--count", choices=("raw", "typed"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve(args.serve)
        return 0
    if args.count:
        count(args.count)
        return 0

    home = tempfile.mkdtemp(prefix="logos-bench-")
    roles = Path(home) / "bench-roles.toml"
    roles.write_text(BENCH_ROLE)
    os.environ.update(LOGOS_HOME=home, LOGOS_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}",
                      LOGOS_BUS_ROLE="bench", LOGOS_BUS_ROLES=str(roles))
    config = load_config()
    router = start_router(config, Path(home) / "router.log")
    try:
        with Bus(config.bus) as bus:
            results = {
                "latency": {k: latency(bus, k, args.calls) for k in ("raw", "typed")},
                "throughput": {k: throughput(bus, k, args.events) for k in ("raw", "typed")},
                "failure_paths": {k: failure_paths(bus, k, args.failures) for k in ("raw", "typed")},
            }
    finally:
        stop_pid(router.pid, router.marker)
    lat, thr = results["latency"], results["throughput"]
    results["overhead"] = {
        "latency_p50_ratio": lat["typed"]["p50_ms"] / lat["raw"]["p50_ms"],
        "latency_p99_ratio": lat["typed"]["p99_ms"] / lat["raw"]["p99_ms"],
        "throughput_ratio": thr["typed"]["received_per_s"] / thr["raw"]["received_per_s"],
    }
    results["machine"] = {"cpus": os.cpu_count(), "python": platform.python_version()}
    print(f"{'':28}{'raw Zenoh':>14}{'LOGOS bus':>14}{'ratio':>9}")
    print(f"{'call p50 (ms)':28}{lat['raw']['p50_ms']:14.3f}{lat['typed']['p50_ms']:14.3f}"
          f"{results['overhead']['latency_p50_ratio']:9.2f}")
    print(f"{'call p99 (ms)':28}{lat['raw']['p99_ms']:14.3f}{lat['typed']['p99_ms']:14.3f}"
          f"{results['overhead']['latency_p99_ratio']:9.2f}")
    print(f"{'1 KB events received / s':28}{thr['raw']['received_per_s']:14.0f}{thr['typed']['received_per_s']:14.0f}"
          f"{results['overhead']['throughput_ratio']:9.2f}")
    print(f"{'events received of sent':28}{thr['raw']['received']:>14}{thr['typed']['received']:>14}")
    fail = results["failure_paths"]
    print(f"{'no such service p50 (ms)':28}{fail['raw']['missing_p50_ms']:14.3f}{fail['typed']['missing_p50_ms']:14.3f}")
    print(f"{'no such service max (ms)':28}{fail['raw']['missing_max_ms']:14.3f}{fail['typed']['missing_max_ms']:14.3f}")
    print(f"{'past a 0.25 s timeout p50 (ms)':28}{fail['raw']['timeout_overshoot_p50_ms']:14.3f}"
          f"{fail['typed']['timeout_overshoot_p50_ms']:14.3f}")
    print(f"{'past a 0.25 s timeout max (ms)':28}{fail['raw']['timeout_overshoot_max_ms']:14.3f}"
          f"{fail['typed']['timeout_overshoot_max_ms']:14.3f}")
    write_result(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
