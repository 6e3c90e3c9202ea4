"""``logos``: the LOGOS command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import msgspec

from logos_apollo.output import Output
from logos_apollo.supervisor import Component, Supervisor
from logos_shared.config import ConfigError, load_config
from logos_shared.errors import LogosError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_UNAVAILABLE = 3

_STATE_STYLE = {
    "running": "green", "external": "cyan", "stopped": "dim", "crashed": "bold red", "unresponsive": "yellow",
}


def cmd_up(args, out: Output) -> int:
    sup = Supervisor(load_config())

    def progress(comp: Component) -> None:
        out.say(f"[green]started[/] {comp.name:<10} pid {comp.pid}  log {comp.log}")

    state = sup.up(progress)
    out.say(f"LOGOS is up; logs in {state.run_dir}")
    out.data(state)
    return EXIT_OK


def cmd_status(args, out: Output) -> int:
    sup = Supervisor(load_config())
    statuses = sup.status()
    out.data({"components": statuses})
    if not statuses:
        out.say("LOGOS is not running (no run recorded); start it with 'logos up'")
        return EXIT_UNAVAILABLE
    rows = [
        [s.name, f"[{_STATE_STYLE.get(s.state, 'white')}]{s.state}[/]", str(s.pid or ""), s.version, s.detail]
        for s in statuses
    ]
    out.table("LOGOS components", ["component", "state", "pid", "version", "detail"], rows)
    if all(s.state in ("stopped", "external") for s in statuses):
        return EXIT_UNAVAILABLE
    healthy = all(s.state in ("running", "external") for s in statuses)
    return EXIT_OK if healthy else EXIT_FAILED


def cmd_down(args, out: Output) -> int:
    sup = Supervisor(load_config())
    results = sup.down()
    out.data({"stopped": [{"name": n, "clean": clean} for n, clean in results]})
    if not results:
        out.say("nothing to stop")
    for name, clean in results:
        out.say(f"stopped {name}" + ("" if clean else " [yellow](killed after the stop timeout)[/]"))
    return EXIT_OK


def cmd_schema(args, out: Output) -> int:
    from logos_shared.messages import json_schema

    text = msgspec.json.format(msgspec.json.encode(json_schema())).decode()
    if args.output:
        Path(args.output).write_text(text + "\n")
        out.say(f"wrote {args.output}")
    else:
        sys.stdout.write(text + "\n")
    return EXIT_OK


def cmd_ontology_load(args, out: Output) -> int:
    from logos_shared.bus import Bus
    from logos_shared.messages import hcg_store as hcg
    from logos_shared.ontology import default_domain_path, load_domain

    path = Path(args.domain) if args.domain.endswith(".ttl") else default_domain_path(args.domain)
    if not path.exists():
        out.error(f"no domain file {path}")
        return EXIT_USAGE
    change = load_domain(path)
    config = load_config()
    with Bus(config.bus) as bus:
        reply = bus.call(hcg.COMMIT, hcg.Commit(change=change, reason=f"ontology load {path.name}"), timeout=60)
    if isinstance(reply, hcg.Rejected):
        out.data({"rejected": reply.violations})
        out.error(f"the HCG rejected {path.name}: {len(reply.violations)} violation(s)")
        for v in reply.violations:
            out.say(f"  {v.focus_node} {v.path or ''}: {v.message}")
        return EXIT_FAILED
    out.data(reply)
    out.say(f"loaded {path.name}: {reply.nodes_written} nodes, {reply.rels_written} relationships "
            f"(commit {reply.change_id})")
    return EXIT_OK


def cmd_demo(args, out: Output) -> int:
    out.error("the pick-and-place demo is not available yet: its services (sophia, talos, hermes) are being built")
    return EXIT_FAILED


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="logos", description="LOGOS: plan by reasoning over a causal graph.")
    parser.add_argument("--json", action="store_true", help="machine-readable output")
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sub.add_parser("up", help="start Neo4j, the Zenoh router and every service").set_defaults(run=cmd_up)
    sub.add_parser("status", help="show each component's presence and version").set_defaults(run=cmd_status)
    sub.add_parser("down", help="stop everything 'logos up' started").set_defaults(run=cmd_down)
    schema = sub.add_parser("schema", help="export the JSON Schema of every bus message")
    schema.add_argument("-o", "--output", help="write to this file instead of standard output")
    schema.set_defaults(run=cmd_schema)
    onto = sub.add_parser("ontology", help="the ontology and domain knowledge in the HCG")
    onto_sub = onto.add_subparsers(dest="action", required=True, metavar="ACTION")
    load = onto_sub.add_parser("load", help="load a domain (with the core vocabulary it uses) into the HCG")
    load.add_argument("--domain", default="pick_and_place", help="a domain name in ontology/domains or a .ttl path")
    load.set_defaults(run=cmd_ontology_load)
    demo = sub.add_parser("demo", help="run the pick-and-place demo through all six processes")
    demo.set_defaults(run=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    out = Output(args.json)
    try:
        return args.run(args, out)
    except (LogosError, ConfigError) as exc:
        if args.debug:
            raise
        out.error(str(exc))
        return EXIT_UNAVAILABLE if getattr(exc, "code", None) == "unavailable" else EXIT_FAILED
    except KeyboardInterrupt:
        out.error("interrupted")
        return 130


if __name__ == "__main__":
    sys.exit(main())
