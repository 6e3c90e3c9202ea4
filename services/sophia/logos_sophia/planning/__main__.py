"""Command line: ``python -m logos_sophia.planning DOMAIN PROBLEM [--out PLAN]``.

Prints the plan in IPC format (or writes it to ``--out``) and a summary on stderr.
Exit status: 0 plan found, 1 unsolvable, 2 limit reached, 3 bad input.
"""

from __future__ import annotations

import sys

from logos_sophia.planning.errors import PddlError, PlanningModelError
from logos_sophia.planning.pddl import load, plan_to_ipc
from logos_sophia.planning.plan import LimitReached, PlanFound
from logos_sophia.planning.planner import solve


USAGE = (
    "usage: python -m logos_sophia.planning DOMAIN PROBLEM [--out PLAN] [--time-limit S] "
    "[--node-limit N] [--no-shorten]"
)


class _Args:
    domain = problem = out = None
    time_limit: float | None = None
    node_limit: int | None = None
    no_shorten = False


def _parse(argv: list[str]) -> _Args:
    # a hand-rolled reader: argparse alone costs a noticeable share of a small run's start-up
    args = _Args()
    positional = []
    it = iter(argv)
    for a in it:
        if a in ("-h", "--help"):
            print(USAGE + "\n\n" + (__doc__ or ""))
            raise SystemExit(0)
        if a == "--no-shorten":
            args.no_shorten = True
        elif a in ("--out", "--time-limit", "--node-limit") or a.split("=")[0] in ("--out", "--time-limit", "--node-limit"):
            key, _, val = a.partition("=")
            if not val:
                val = next(it, None)
                if val is None:
                    raise SystemExit(f"{USAGE}\nerror: {key} needs a value")
            try:
                if key == "--out":
                    args.out = val
                elif key == "--time-limit":
                    args.time_limit = float(val)
                else:
                    args.node_limit = int(val)
            except ValueError:
                raise SystemExit(f"{USAGE}\nerror: bad value for {key}: {val!r}") from None
        elif a.startswith("-"):
            raise SystemExit(f"{USAGE}\nerror: unknown option {a}")
        else:
            positional.append(a)
    if len(positional) != 2:
        raise SystemExit(f"{USAGE}\nerror: expected DOMAIN and PROBLEM")
    args.domain, args.problem = positional
    return args


def main(argv: list[str] | None = None) -> int:
    args = _parse(sys.argv[1:] if argv is None else argv)
    try:
        model, goal = load(args.domain, args.problem)
        result = solve(
            model, goal, time_limit=args.time_limit, node_limit=args.node_limit, shorten_plan=not args.no_shorten
        )
    except (PddlError, PlanningModelError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    if isinstance(result, PlanFound):
        text = plan_to_ipc(result.plan)
        if args.out:
            with open(args.out, "w") as fh:
                fh.write(text)
        else:
            sys.stdout.write(text)
        s = result.stats
        print(
            f"plan found: {len(result.plan)} steps, {s.expanded} expanded, {s.ground_actions} ground actions, "
            f"grounding {s.grounding_s:.3f}s, search {s.search_s:.3f}s, total {s.total_s:.3f}s",
            file=sys.stderr,
        )
        return 0
    if isinstance(result, LimitReached):
        print(f"limit reached: {result.which}", file=sys.stderr)
        return 2
    print(f"unsolvable: {result.reason}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
