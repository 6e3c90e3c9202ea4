"""``logos``: the LOGOS command line."""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

import msgspec

from logos_apollo.output import Output
from logos_apollo.render import short_id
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
        usage = not Path(args.domain).exists() and exc.item == args.domain
        out.error(f"domain {args.domain}: {exc}", code="usage" if usage else "failed")
        return EXIT_USAGE if usage else EXIT_FAILED
    except DomainMismatch as exc:
        out.error(exc.message, code="bad_request", mismatches=exc.problems)
        return EXIT_FAILED
    except DomainRejected as exc:
        out.error(exc.message, code="invalid_change", violations=exc.violations)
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
    from logos_apollo.results import CommandError, GoalResult

    scenario = _scenarios()[args.scenario]
    demo = Demo(load_config(), out, use_language=not args.formal)
    try:
        result = demo.run(scenario)
    except LogosError as exc:
        if not out.json_mode:
            raise
        out.data(GoalResult(command="demo", ok=False, outcome="error", scenario=scenario.name, goal_id=demo.goal_id,
                            goal=demo.goal, parse=demo.parse, plan_id=demo.watch.plan_id, facts=demo.watch.facts,
                            error=CommandError(code=exc.code.value, message=exc.message, detail=exc.detail)))
        return EXIT_UNAVAILABLE if exc.code.value == "unavailable" else EXIT_FAILED
    out.data(result)
    if result.recording:
        out.say(f"open the goal's recording with: rerun {result.recording}")
    if result.ok:
        out.say(f"[bold green]scenario {scenario.name}: success[/]")
        return EXIT_OK
    if not out.json_mode:
        out.error(f"scenario {scenario.name} did not succeed")
    return EXIT_FAILED


def _achieve(args, out: Output, execute: bool) -> int:
    from logos_apollo.client import GoalFollower, GoalWatch, parse_goal, stored_plan
    from logos_apollo.demo import Demo
    from logos_apollo.language import understand
    from logos_apollo.results import CommandError, GoalResult

    command = "goal" if execute else "plan"
    formal = parse_goal(args.request) if args.formal else None
    watch, parsed, goal, goal_id = GoalWatch(execute), None, formal, ""
    try:
        with _bus() as bus:
            if formal is None:
                understood = understand(bus, args.request, out, assume_yes=args.yes, choose=args.choose)
                parsed, goal = understood.reply, understood.goal
                if goal is None:
                    out.data(GoalResult(command=command, ok=False, outcome=understood.outcome, parse=parsed))
                    return EXIT_FAILED
            shower = Demo(load_config(), out)
            with GoalFollower(bus) as follower:
                goal_id = follower.achieve(goal, request="" if args.formal else args.request, execute=execute)
                out.event(follower.accepted)
                for event in follower.events(args.timeout):
                    watch.see(event)
                    shower.show(event)
            plan = stored_plan(bus, watch.plan_id) if watch.plan_id else None
    except LogosError as exc:
        if not out.json_mode:
            raise
        out.data(GoalResult(command=command, ok=False, outcome="error", goal_id=goal_id, goal=goal,
                            parse=parsed, plan_id=watch.plan_id, facts=watch.facts,
                            error=CommandError(code=exc.code.value, message=exc.message, detail=exc.detail)))
        return EXIT_UNAVAILABLE if exc.code.value == "unavailable" else EXIT_FAILED
    ok = watch.outcome == ("achieved" if execute else "rehearsed")
    out.data(GoalResult(command=command, ok=ok, outcome=watch.outcome, goal_id=goal_id, goal=goal, parse=parsed,
                        facts=watch.facts, plan_id=watch.plan_id, plan=plan, failure=watch.failure,
                        recording=watch.recording))
    shower.summary(watch, plan)
    return EXIT_OK if ok else EXIT_FAILED


def cmd_goal(args, out: Output) -> int:
    return _achieve(args, out, execute=True)


def cmd_plan(args, out: Output) -> int:
    if args.pddl:
        return _plan_pddl(args, out)
    if not args.request:
        out.error('give a request ("put the red block in the bin") or --pddl DOMAIN PROBLEM', code="usage")
        return EXIT_USAGE
    return _achieve(args, out, execute=False)


def _plan_pddl(args, out: Output) -> int:
    from logos_shared.messages import sophia

    domain_path, problem_path = (Path(p) for p in args.pddl)
    try:
        request = sophia.PlanPddl(domain=domain_path.read_text(), problem=problem_path.read_text(),
                                  time_limit_s=args.time_limit)
    except OSError as exc:
        out.error(f"cannot read {exc.filename}: {exc.strerror}", code="usage")
        return EXIT_USAGE
    with _bus() as bus:
        reply = bus.call(sophia.PLAN_PDDL, request, timeout=args.time_limit + 120)
    out.data(reply)
    if isinstance(reply, sophia.NoPlan):
        if not out.json_mode:
            out.error(f"no plan ({reply.kind.replace('_', ' ')}): {reply.reason}")
        return EXIT_FAILED
    if args.out:
        Path(args.out).write_text(reply.ipc)
    out.say(f"plan {short_id(reply.plan_id)} ({len(reply.plan.steps)} steps, written to the HCG in scope {reply.scope})")
    if not args.json:
        sys.stdout.write(reply.ipc)
    return EXIT_OK


def cmd_why(args, out: Output) -> int:
    from logos_apollo.client import resolve_plan
    from logos_apollo.language import render
    from logos_shared.messages import sophia

    if args.instead is not None and args.step is None:
        out.error('--instead needs a STEP: logos why PLAN STEP --instead "<step>"', code="usage")
        return EXIT_USAGE
    if (args.before is not None) + (args.instead is not None) + args.replan > 1:
        out.error("give one of --before, --instead and --replan", code="usage")
        return EXIT_USAGE
    if args.before is not None and args.step is None:
        out.error("--before needs a STEP: logos why PLAN STEP_A --before STEP_B", code="usage")
        return EXIT_USAGE
    with _bus() as bus:
        plan_id = resolve_plan(bus, args.plan)
        if args.replan:
            reply = bus.call(sophia.EXPLAIN_REPLAN, sophia.ExplainReplan(plan_id=plan_id), timeout=60)
            answers = [reply.answer]
        elif args.instead is not None:
            from logos_apollo.language import alternative_step

            instead, achieving = alternative_step(bus, args.instead)
            reply = bus.call(sophia.EXPLAIN_INSTEAD, sophia.ExplainInstead(
                plan_id=plan_id, step=args.step, instead=instead, achieving=achieving), timeout=60)
            answers = [reply.answer]
        elif args.before is not None:
            reply = bus.call(sophia.EXPLAIN_ORDER, sophia.ExplainOrder(plan_id=plan_id, before=args.step,
                                                                       after=args.before))
            answers = [reply.answer]
        elif args.step is not None:
            reply = bus.call(sophia.EXPLAIN_STEP, sophia.ExplainStep(plan_id=plan_id, step=args.step))
            answers = [reply.answer]
        else:
            reply = bus.call(sophia.EXPLAIN_STEP, sophia.ExplainStep(plan_id=plan_id, step=0))
            answers = [reply.answer] + [
                bus.call(sophia.EXPLAIN_STEP, sophia.ExplainStep(plan_id=plan_id, step=i)).answer
                for i in range(1, len(reply.plan.steps))
            ]
        sentences = [line for answer in answers for line in render(bus, reply.plan, answer)]
        instead_of = reply.instead_of if args.step is not None and args.before is None else ()
        sentences += [f"It is there instead of {r}." for r in instead_of]
    out.data({"plan_id": plan_id, "plan": reply.plan, "answers": answers, "sentences": sentences,
              "instead_of": instead_of})
    out.say(f"plan {short_id(plan_id)}:")
    for line in sentences:
        out.say(f"  {out.plain(line)}")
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
    return understand(bus, args.request, out, assume_yes=args.yes, choose=args.choose).goal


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
    from logos_shared.errors import NotFound
    from logos_shared.messages import hcg_store as hcg

    with _bus() as bus:
        try:
            facts = bus.call(hcg.GET_CURRENT_STATE, hcg.GetCurrentState(entity=args.entity or "")).facts
        except NotFound:
            names = _entity_names(bus)
            near = difflib.get_close_matches(args.entity, names, n=3, cutoff=0.5)
            hint = (f"did you mean {' or '.join(repr(n) for n in near)}? " if near else "") + \
                "'logos state' shows every entity's state"
            out.error(f"no entity named {args.entity!r}; {hint}", code="not_found", entity=args.entity,
                      closest=near, entities=names)
            return EXIT_FAILED
    out.data({"entity": args.entity, "facts": [str(f) for f in facts]})
    out.table(f"current state of {args.entity or 'the world'}", ["fact"], [[out.plain(str(f))] for f in facts])
    return EXIT_OK


def _entity_names(bus) -> list[str]:
    from logos_shared import records
    from logos_shared.messages import hcg_store as hcg

    reply = bus.call(hcg.GET_ENTITIES, hcg.GetEntities())
    return sorted(e.name for e in records.entities(reply.nodes, reply.rels))


def _when(created_at: str) -> str:
    """An ISO time stamp as people read it, to the second, in UTC."""
    return created_at[:19].replace("T", " ") if created_at else ""


def _goal_text(goal) -> str:
    return ", ".join([str(f) for f in goal.facts] + [f"not {f}" for f in goal.facts_not])


def cmd_plans(args, out: Output) -> int:
    from logos_apollo.client import resolve_plan, stored_plan
    from logos_shared.messages import hcg_store as hcg
    from logos_shared.records import plan_headers

    with _bus() as bus:
        if args.plan:
            return _show_plan(out, stored_plan(bus, resolve_plan(bus, args.plan)))
        plans = bus.call(hcg.LIST_PLANS, hcg.ListPlans()).nodes
    headers = plan_headers(plans)
    out.data({"plans": plans})
    rows = [[short_id(p.plan_id), p.status, out.plain(_goal_text(p.goal)), f"{p.cost:g}", _when(p.created_at)]
            for p in headers]
    out.table("plans, newest first", ["plan", "status", "goal", "cost", "created (UTC)"], rows, right=("cost",))
    return EXIT_OK


def _show_plan(out: Output, plan) -> int:
    out.data(plan)
    header = plan.header
    out.say(f"plan {header.plan_id}  {header.status}  created {_when(header.created_at)} UTC")
    out.say(f"  goal: {out.plain(_goal_text(header.goal))}")
    if header.description:
        out.say(f"  {out.plain(header.description)}")
    rows = [[str(s.step.index), out.plain(s.step.signature), s.status, out.plain(s.description)] for s in plan.steps]
    out.table("steps", ["step", "action", "status", "detail"], rows, right=("step",))
    return EXIT_OK


def cmd_scene_load(args, out: Output) -> int:
    from logos_apollo.scenes import commit_scene
    from logos_shared.errors import BadRequest
    from logos_shared.messages import hcg_store as hcg
    from logos_shared.messages import talos
    from logos_shared.world import SceneSpec

    path = Path(args.file)
    try:
        raw = path.read_bytes()
        scene = (msgspec.toml.decode(raw, type=SceneSpec) if path.suffix == ".toml"
                 else msgspec.json.decode(raw, type=SceneSpec))
    except (OSError, msgspec.DecodeError) as exc:
        out.error(f"cannot read the scene {path}: {exc}", code="usage")
        return EXIT_USAGE
    with _bus() as bus:
        try:
            obs = bus.call(talos.LOAD_SCENE, talos.LoadScene(scene=scene), timeout=60)
        except BadRequest as exc:
            out.error(f"{path}: {exc.message}; nothing loaded", code="bad_request", **exc.detail)
            return EXIT_FAILED
        committed = commit_scene(bus, obs, reason=f"scene load {path.name}")
    if isinstance(committed.reply, hcg.Rejected):
        violations = committed.reply.violations
        out.error(f"talos loaded {path}, but the HCG rejected its entities and states: "
                  + "; ".join(f"{v.focus_node} {v.path or ''}: {v.message}" for v in violations[:5]),
                  code="invalid_change", violations=violations)
        return EXIT_FAILED
    out.data({"state": obs.state, "scene": obs.scene, "entities": obs.entities, "committed": committed.reply,
              "added": committed.added, "updated": committed.updated, "removed": committed.removed,
              "kept": committed.kept})
    out.say(f"scene loaded into talos and the HCG (commit {committed.reply.change_id})")
    for label, names in (("bodies", sorted(obs.state.poses)), ("added", committed.added),
                         ("removed", committed.removed), ("kept", committed.kept)):
        if names:
            out.say(f"  {label + ':':<8} {out.plain(', '.join(names))}")
    if committed.kept:
        out.say("           (not in the scene, kept without a current state: plans refer to them)")
    out.say(f"  {'facts:':<8} {out.plain(', '.join(map(str, obs.state.facts)))}")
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


def _options(default) -> argparse.ArgumentParser:
    """``--json`` and ``--debug``: the command's own take no default, so one given before the command
    is not undone after it (argparse lets a subcommand's defaults override the main parser's)."""
    options = argparse.ArgumentParser(add_help=False)
    options.add_argument("--json", action="store_true", default=default,
                         help="machine-readable output: one JSON document (JSON lines for live progress)")
    options.add_argument("--debug", action="store_true", default=default, help="show tracebacks")
    return options


def build_parser() -> argparse.ArgumentParser:
    options = _options(argparse.SUPPRESS)
    parser = argparse.ArgumentParser(prog="logos", description="LOGOS: plan by reasoning over a causal graph.",
                                     parents=[_options(False)])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(parent, name: str, **kw) -> argparse.ArgumentParser:
        return parent.add_parser(name, parents=[options], **kw)

    command(sub, "up", help="start Neo4j, the Zenoh router and every service").set_defaults(run=cmd_up)
    command(sub, "status", help="show each component's presence and version").set_defaults(run=cmd_status)
    command(sub, "down", help="stop everything 'logos up' started").set_defaults(run=cmd_down)
    schema = command(sub, "schema", help="export the JSON Schema of every bus message")
    schema.add_argument("-o", "--output", help="write to this file instead of standard output")
    schema.set_defaults(run=cmd_schema)
    onto = command(sub, "ontology", help="the ontology and domain knowledge in the HCG")
    onto_sub = onto.add_subparsers(dest="action", required=True, metavar="ACTION")
    load = command(onto_sub, "load", help="load a domain (with the core vocabulary it uses) into the HCG")
    load.add_argument("--domain", default="pick_and_place", help="a domain: a name in ontology/domains, a domain folder, or a .ttl file")
    load.set_defaults(run=cmd_ontology_load)
    demo = command(sub, "demo", help="run the pick-and-place demo through all six processes")
    demo.add_argument("--scenario", default="pick-and-place",
                      choices=sorted(_scenarios()))
    demo.add_argument("--formal", action="store_true", help="send the formal goal, not the sentence")
    demo.set_defaults(run=cmd_demo)
    for name, fn, text in (("goal", cmd_goal, "understand a request and achieve it, with live progress"),
                           ("plan", cmd_plan, "understand a request, plan and rehearse it; do not execute")):
        cmd = command(sub, name, help=text)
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
    why = command(sub, "why", help="explain a plan's steps and orderings by their causal links")
    why.add_argument("plan", help="plan id, or any unique start of one (as 'logos plans' shows it)")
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
        cmd = command(sub, name, help=text)
        if name == "what-if":
            cmd.add_argument("change", help='facts ("in(blue_block, target_bin); not on(blue_block, table)") or a '
                                            'sentence ("the blue block is in the bin")')
        cmd.add_argument("request", help='e.g. "put all the blocks in the bin"')
        cmd.add_argument("--formal", action="store_true", help="the request is a formal goal")
        cmd.add_argument("-y", "--yes", action="store_true", help="do not ask for confirmation")
        cmd.add_argument("--choose", action="append", default=[], metavar="NAME",
                         help="answer the next clarifying question with this entity")
        cmd.set_defaults(run=fn)
    state = command(sub, "state", help="the current state of an entity, or of the world")
    state.add_argument("entity", nargs="?")
    state.set_defaults(run=cmd_state)
    plans = command(sub, "plans", help="the plans in the HCG, newest first; with PLAN, that plan's steps")
    plans.add_argument("plan", nargs="?", help="plan id, or any unique start of one")
    plans.set_defaults(run=cmd_plans)
    scene = command(sub, "scene", help="the simulated world")
    scene_sub = scene.add_subparsers(dest="action", required=True, metavar="ACTION")
    scene_load = command(scene_sub, "load", help="load a scene file (TOML or JSON SceneSpec) into talos and the HCG")
    scene_load.add_argument("file")
    scene_load.set_defaults(run=cmd_scene_load)
    query = command(sub, "query", help="a read-only Cypher query against the HCG")
    query.add_argument("cypher")
    query.add_argument("--limit", type=int, default=200)
    query.add_argument("--timeout", type=float, default=10.0,
                       help="seconds after which Neo4j stops the query (at most 120)")
    query.set_defaults(run=cmd_query)
    return parser


class _UsageError(Exception):
    """argparse's complaint about the command line."""


def _parse(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """The arguments; with ``--json`` anywhere, a usage error is a JSON document too (exit 2)."""
    argv = sys.argv[1:] if argv is None else argv
    if "--json" not in argv:
        return parser.parse_args(argv)

    def fail(message: str) -> None:
        raise _UsageError(message)

    for each in [parser, *_subparsers(parser)]:
        each.error = fail
    return parser.parse_args(argv)


def _subparsers(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                yield child
                yield from _subparsers(child)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = _parse(parser, argv)
    except _UsageError as exc:
        Output(True).error(str(exc), code="usage")
        return EXIT_USAGE
    out = Output(args.json)
    try:
        return args.run(args, out)
    except (LogosError, ConfigError) as exc:
        if args.debug:
            raise
        code = exc.code.value if isinstance(exc, LogosError) else "failed"
        out.error(str(exc), code=code, **(exc.detail if isinstance(exc, LogosError) else {}))
        return EXIT_UNAVAILABLE if code == "unavailable" else EXIT_FAILED
    except ValueError as exc:  # a malformed argument: a formal goal, a scene file's content
        if args.debug:
            raise
        out.error(str(exc), code="usage")
        return EXIT_USAGE
    except KeyboardInterrupt:
        out.error("interrupted", code="interrupted")
        return 130
    except Exception as exc:
        if args.debug:
            raise
        out.error(f"{type(exc).__name__}: {exc} (run with --debug for the traceback)", code="internal")
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
