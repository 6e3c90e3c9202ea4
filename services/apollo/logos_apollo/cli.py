"""``logos``: the LOGOS command line."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import msgspec

from logos_apollo.output import Output
from logos_apollo.supervisor import Component, Supervisor
from logos_shared.access import dashboard_url
from logos_shared.config import ConfigError, load_config
from logos_shared.errors import LogosError
from logos_shared.messages import dashboard

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_UNAVAILABLE = 3

_STATE_STYLE = {
    "running": "green", "external": "cyan", "stopped": "dim", "crashed": "bold red", "unresponsive": "yellow",
}


def _dashboard(config, names: list[str]) -> str | None:
    """The dashboard's address with this home's token, when the run has a dashboard."""
    return dashboard_url(config) if dashboard.SERVICE in names else None


def cmd_up(args, out: Output) -> int:
    config = load_config()
    sup = Supervisor(config)

    started = []

    def progress(comp: Component) -> None:
        started.append(comp.name)
        out.say(f"[green]started[/] {comp.name:<10} pid {comp.pid}  log {comp.log}")

    state = sup.up(progress)
    out.say(f"LOGOS is up; logs in {state.run_dir}" if started else
            f"LOGOS is already running, nothing had stopped; logs in {state.run_dir}")
    url = _dashboard(config, [c.name for c in state.components if not c.stopped])
    if url:
        out.say(f"dashboard: {url}")
    out.data({**msgspec.to_builtins(state), "dashboard": url})
    return EXIT_OK


def cmd_status(args, out: Output) -> int:
    config = load_config()
    sup = Supervisor(config)
    statuses = sup.status()
    url = _dashboard(config, [s.name for s in statuses if s.state == "running"])
    out.data({"components": statuses, "dashboard": url})
    if not statuses:
        out.say("LOGOS is not running (no run recorded); start it with 'logos up'")
        return EXIT_UNAVAILABLE
    rows = [
        [s.name, f"[{_STATE_STYLE.get(s.state, 'white')}]{s.state}[/]", str(s.pid or ""), s.version, s.detail]
        for s in statuses
    ]
    out.table("LOGOS components", ["component", "state", "pid", "version", "detail"], rows)
    if url:
        out.say(f"dashboard: {url}")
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
    from logos_apollo.domains import DomainMismatch, DomainRejected, load_checked
    from logos_shared.bus import Bus
    from logos_shared.domains import DomainError

    try:
        with Bus(load_config().bus) as bus:
            loaded = load_checked(bus, args.domain)
    except DomainError as exc:
        out.error(f"domain {args.domain}: {exc}")
        return EXIT_USAGE if not Path(args.domain).exists() and exc.item == args.domain else EXIT_FAILED
    except DomainMismatch as exc:
        out.data({"mismatches": exc.problems})
        out.error(exc.message)
        return EXIT_FAILED
    except DomainRejected as exc:
        out.data({"rejected": exc.violations})
        out.error(exc.message)
        for v in exc.violations:
            out.say(f"  {v.focus_node} {v.path or ''}: {v.message}")
        return EXIT_FAILED
    reply, checked = loaded.reply, loaded.checked
    out.data({"committed": reply, "skills": checked.skills, "sensors": checked.sensors})
    out.say(f"checked {loaded.name} against talos: {len(checked.skills)} skills, {len(checked.sensors)} sensors")
    out.say(f"loaded {loaded.name}: {reply.nodes_written} nodes, {reply.rels_written} relationships "
            f"(commit {reply.change_id})")
    return EXIT_OK


def _scenarios():
    from logos_shared.scenarios import all_scenarios

    return all_scenarios()


def _bus():
    from logos_shared.bus import Bus

    return Bus(load_config().bus)


def cmd_demo(args, out: Output) -> int:
    from logos_apollo.demo import Demo

    scenario = _scenarios()[args.scenario]
    ok = Demo(load_config(), out, use_language=not args.formal).run(scenario)
    if ok:
        out.say(f"[bold green]scenario {scenario.name}: success[/]")
        return EXIT_OK
    out.error(f"scenario {scenario.name} did not succeed")
    return EXIT_FAILED


def _achieve(args, out: Output, execute: bool) -> int:
    from logos_apollo.client import GoalFollower, parse_goal
    from logos_apollo.demo import Demo
    from logos_apollo.language import understand

    formal = parse_goal(args.request) if args.formal else None
    with _bus() as bus:
        goal = formal or understand(bus, args.request, out, assume_yes=args.yes, choose=args.choose)
        if goal is None:
            return EXIT_FAILED
        shower = Demo(load_config(), out)
        final = "unknown"
        with GoalFollower(bus) as follower:
            follower.achieve(goal, request="" if args.formal else args.request, execute=execute)
            for event in follower.events(args.timeout):
                shower.show(event)
                if event.stage in ("achieved", "failed"):
                    final = event.stage
                if not execute and event.stage == "rehearsed":
                    final = "rehearsed"
    return EXIT_OK if final in ("achieved", "rehearsed") else EXIT_FAILED


def cmd_goal(args, out: Output) -> int:
    return _achieve(args, out, execute=True)


def cmd_plan(args, out: Output) -> int:
    if args.pddl:
        return _plan_pddl(args, out)
    if not args.request:
        out.error('give a request ("put the red block in the bin") or --pddl DOMAIN PROBLEM')
        return EXIT_USAGE
    return _achieve(args, out, execute=False)


def _plan_pddl(args, out: Output) -> int:
    from logos_shared.messages import sophia

    domain_path, problem_path = (Path(p) for p in args.pddl)
    try:
        request = sophia.PlanPddl(domain=domain_path.read_text(), problem=problem_path.read_text(),
                                  time_limit_s=args.time_limit)
    except OSError as exc:
        out.error(f"cannot read {exc.filename}: {exc.strerror}")
        return EXIT_USAGE
    with _bus() as bus:
        reply = bus.call(sophia.PLAN_PDDL, request, timeout=args.time_limit + 120)
    out.data(reply)
    if isinstance(reply, sophia.NoPlan):
        out.error(f"no plan ({reply.kind}): {reply.reason}")
        return EXIT_FAILED
    if args.out:
        Path(args.out).write_text(reply.ipc)
    out.say(f"plan {reply.plan_id} ({len(reply.plan.steps)} steps, written to the HCG in scope {reply.scope})")
    if not args.json:
        sys.stdout.write(reply.ipc)
    return EXIT_OK


def cmd_why(args, out: Output) -> int:
    from logos_shared.messages import sophia

    if args.instead is not None and args.step is None:
        out.error('--instead needs a STEP: logos why PLAN STEP --instead "<step>"')
        return EXIT_USAGE
    if (args.before is not None) + (args.instead is not None) + args.replan > 1:
        out.error("give one of --before, --instead and --replan")
        return EXIT_USAGE
    with _bus() as bus:
        if args.replan:
            reply = bus.call(sophia.EXPLAIN_REPLAN, sophia.ExplainReplan(plan_id=args.plan), timeout=60)
            answers = [reply.answer]
        elif args.instead is not None:
            from logos_apollo.language import alternative_step

            instead, achieving = alternative_step(bus, args.instead)
            reply = bus.call(sophia.EXPLAIN_INSTEAD, sophia.ExplainInstead(
                plan_id=args.plan, step=args.step, instead=instead, achieving=achieving), timeout=60)
            answers = [reply.answer]
        elif args.before is not None:
            if args.step is None:
                out.error("--before needs a STEP: logos why PLAN STEP_A --before STEP_B")
                return EXIT_USAGE
            reply = bus.call(sophia.EXPLAIN_ORDER, sophia.ExplainOrder(plan_id=args.plan, before=args.step,
                                                                       after=args.before))
            answers = [reply.answer]
        elif args.step is not None:
            reply = bus.call(sophia.EXPLAIN_STEP, sophia.ExplainStep(plan_id=args.plan, step=args.step))
            answers = [reply.answer]
        else:
            first = bus.call(sophia.EXPLAIN_STEP, sophia.ExplainStep(plan_id=args.plan, step=0))
            answers = [first.answer] + [
                bus.call(sophia.EXPLAIN_STEP, sophia.ExplainStep(plan_id=args.plan, step=i)).answer
                for i in range(1, len(first.plan.steps))
            ]
            reply = first
        from logos_apollo.language import render

        sentences = [line for answer in answers for line in render(bus, reply.plan, answer)]
        instead_of = reply.instead_of if args.step is not None and args.before is None else ()
        sentences += [f"It is there instead of {r}." for r in instead_of]
    out.data({"plan": reply.plan, "answers": answers, "sentences": sentences, "instead_of": instead_of})
    for line in sentences:
        out.say(line)
    return EXIT_OK


def _answer(out: Output, bus, goal, reply) -> int:
    """Print one of sophia's answers about a goal, in English through hermes."""
    from logos_apollo.language import render

    sentences = render(bus, reply.plan, reply.answer)
    out.data({"goal": goal, "answer": reply.answer, "sentences": sentences})
    for line in sentences:
        out.say(line)
    return EXIT_OK


def _goal_of(args, bus, out: Output):
    from logos_apollo.client import parse_goal
    from logos_apollo.language import understand

    if args.formal:
        return parse_goal(args.request)
    return understand(bus, args.request, out, assume_yes=args.yes, choose=args.choose)


def cmd_why_not(args, out: Output) -> int:
    from logos_shared.messages import sophia

    with _bus() as bus:
        goal = _goal_of(args, bus, out)
        if goal is None:
            return EXIT_FAILED
        reply = bus.call(sophia.EXPLAIN_NO_PLAN, sophia.ExplainNoPlan(goal=goal), timeout=120)
        return _answer(out, bus, goal, reply)


def cmd_what_if(args, out: Output) -> int:
    from logos_apollo.language import supposed_change
    from logos_shared.messages import sophia

    with _bus() as bus:
        added, removed = supposed_change(bus, args.change)
        goal = _goal_of(args, bus, out)
        if goal is None:
            return EXIT_FAILED
        reply = bus.call(sophia.EXPLAIN_WHAT_IF, sophia.ExplainWhatIf(goal=goal, added=added, removed=removed),
                         timeout=120)
        return _answer(out, bus, goal, reply)


def cmd_state(args, out: Output) -> int:
    from logos_shared.messages import hcg_store as hcg

    with _bus() as bus:
        facts = bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState(entity=args.entity or "")).facts
    out.data({"entity": args.entity, "facts": [str(f) for f in facts]})
    out.table(f"current state of {args.entity or 'the world'}", ["fact"], [[str(f)] for f in facts])
    return EXIT_OK


def cmd_plans(args, out: Output) -> int:
    from logos_shared.messages import hcg_store as hcg
    from logos_shared.records import plan_headers

    with _bus() as bus:
        plans = bus.call(hcg.LIST_PLANS, hcg.ListPlans()).nodes
    out.data({"plans": plans})
    rows = [[p.plan_id, p.status, ", ".join([str(f) for f in p.goal.facts] + [f"not {f}" for f in p.goal.facts_not]),
             p.created_at] for p in plan_headers(plans)]
    out.table("plans", ["plan", "status", "goal", "created"], rows)
    return EXIT_OK


def cmd_scene_load(args, out: Output) -> int:
    from logos_shared.errors import BadRequest
    from logos_shared.messages import talos
    from logos_shared.world import SceneSpec

    path = Path(args.file)
    try:
        raw = path.read_bytes()
        scene = (msgspec.toml.decode(raw, type=SceneSpec) if path.suffix == ".toml"
                 else msgspec.json.decode(raw, type=SceneSpec))
    except (OSError, msgspec.DecodeError) as exc:
        out.error(f"cannot read the scene {path}: {exc}")
        return EXIT_USAGE
    try:
        with _bus() as bus:
            obs = bus.call(talos.LOAD_SCENE, talos.LoadScene(scene=scene), timeout=60)
    except BadRequest as exc:
        out.error(f"{path}: {exc.message}; nothing loaded")
        return EXIT_FAILED
    out.data(obs)
    out.say(f"scene loaded: {', '.join(sorted(obs.state.poses))}")
    out.say("facts: " + ", ".join(map(str, obs.state.facts)))
    return EXIT_OK


def cmd_query(args, out: Output) -> int:
    from logos_shared.messages import hcg_store as hcg

    with _bus() as bus:
        result = bus.call(hcg.QUERY, hcg.Query(cypher=args.cypher, limit=args.limit, timeout_s=args.timeout),
                          timeout=args.timeout + 5)
    out.data(result)
    out.table("query", list(result.columns), [list(r) for r in result.rows])
    if result.truncated:
        out.say(f"[yellow](first {args.limit} rows)[/]")
    return EXIT_OK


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
    load.add_argument("--domain", default="pick_and_place", help="a domain: a name in ontology/domains, a domain folder, or a .ttl file")
    load.set_defaults(run=cmd_ontology_load)
    demo = sub.add_parser("demo", help="run the pick-and-place demo through all six processes")
    demo.add_argument("--scenario", default="pick-and-place",
                      choices=sorted(_scenarios()))
    demo.add_argument("--formal", action="store_true", help="send the formal goal, not the sentence")
    demo.set_defaults(run=cmd_demo)
    for name, fn, text in (("goal", cmd_goal, "understand a request and achieve it, with live progress"),
                           ("plan", cmd_plan, "understand a request, plan and rehearse it; do not execute")):
        cmd = sub.add_parser(name, help=text)
        cmd.add_argument("request", nargs="?" if name == "plan" else None,
                         help='e.g. "put the red block in the bin"')
        cmd.add_argument("--formal", action="store_true", help="the request is a formal goal: in(red_block, target_bin)")
        cmd.add_argument("-y", "--yes", action="store_true", help="do not ask for confirmation")
        cmd.add_argument("--choose", action="append", default=[], metavar="NAME",
                         help="answer the next clarifying question with this entity (repeat for later questions)")
        cmd.add_argument("--timeout", type=float, default=120.0, help="seconds without progress before giving up")
        cmd.set_defaults(run=fn)
        if name == "plan":
            cmd.add_argument("--pddl", nargs=2, metavar=("DOMAIN", "PROBLEM"),
                             help="import a PDDL domain and problem into the HCG and plan for it")
            cmd.add_argument("--out", help="with --pddl: write the plan in IPC format to this file")
            cmd.add_argument("--time-limit", type=float, default=60.0, help="with --pddl: planner time limit (s)")
    why = sub.add_parser("why", help="explain a plan's steps and orderings by their causal links")
    why.add_argument("plan", help="plan id")
    why.add_argument("step", nargs="?", type=int, help="step index (all steps when omitted)")
    why.add_argument("--before", type=int, metavar="STEP_B", help="why STEP comes before STEP_B")
    why.add_argument("--instead", metavar="STEP",
                     help='why STEP rather than this step: a signature ("MoveToPreGrasp(gripper, home, blue_block)") '
                          'or a sentence ("go straight to the blue block")')
    why.add_argument("--replan", action="store_true", help="why the plan's goal was replanned, each replacement")
    why.set_defaults(run=cmd_why)
    for name, fn, text in (("why-not", cmd_why_not, "why there is no plan for a request (or the plan there is)"),
                           ("what-if", cmd_what_if, "the plan for a request if the current state were changed; "
                                                    "nothing executed or written")):
        cmd = sub.add_parser(name, help=text)
        if name == "what-if":
            cmd.add_argument("change", help='facts ("in(blue_block, target_bin); not on(blue_block, table)") or a '
                                            'sentence ("the blue block is in the bin")')
        cmd.add_argument("request", help='e.g. "put all the blocks in the bin"')
        cmd.add_argument("--formal", action="store_true", help="the request is a formal goal")
        cmd.add_argument("-y", "--yes", action="store_true", help="do not ask for confirmation")
        cmd.add_argument("--choose", action="append", default=[], metavar="NAME",
                         help="answer the next clarifying question with this entity")
        cmd.set_defaults(run=fn)
    state = sub.add_parser("state", help="the current state of an entity, or of the world")
    state.add_argument("entity", nargs="?")
    state.set_defaults(run=cmd_state)
    sub.add_parser("plans", help="the plans in the HCG, newest first").set_defaults(run=cmd_plans)
    scene = sub.add_parser("scene", help="the simulated world")
    scene_sub = scene.add_subparsers(dest="action", required=True, metavar="ACTION")
    scene_load = scene_sub.add_parser("load", help="load a scene file (TOML or JSON SceneSpec) into talos")
    scene_load.add_argument("file")
    scene_load.set_defaults(run=cmd_scene_load)
    query = sub.add_parser("query", help="a read-only Cypher query against the HCG")
    query.add_argument("cypher")
    query.add_argument("--limit", type=int, default=200)
    query.add_argument("--timeout", type=float, default=10.0,
                       help="seconds after which Neo4j stops the query (at most 120)")
    query.set_defaults(run=cmd_query)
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
    except ValueError as exc:  # a malformed argument: a formal goal, a scene file's content
        if args.debug:
            raise
        out.error(str(exc))
        return EXIT_USAGE
    except KeyboardInterrupt:
        out.error("interrupted")
        return 130
    except Exception as exc:
        if args.debug:
            raise
        out.error(f"{type(exc).__name__}: {exc} (run with --debug for the traceback)")
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
