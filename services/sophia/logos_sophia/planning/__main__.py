"""Command line: ``python -m logos_sophia.planning DOMAIN PROBLEM [--out PLAN]``.

Prints the plan in IPC format (or writes it to ``--out``) and a summary on stderr.
Exit status: 0 plan found, 1 unsolvable, 2 limit reached, 3 bad input.

By default the first plan of the greedy search is written (shortened). ``--anytime`` keeps
improving it until the time limit with weighted A* searches of falling weight (``anytime``), and
writes the cheapest; ``--optimal`` runs A* with the admissible h-max heuristic (a cheapest plan, or
a limit).
"""

from __future__ import annotations

import os
import sys
import time

from logos_sophia.planning.errors import PddlError, PlanningModelError
from logos_sophia.planning.grounding import GroundingFailure, GroundingInterrupted, ground
from logos_sophia.planning.pddl import cost_line, load
from logos_sophia.planning.search import greedy_search, shorten

# The command line grounds and searches directly over light model values (``lite=True``) and
# writes the operator sequence: the same search as ``solve``, without the plan's causal structure
# (which only library callers use) and without importing the bus value types at start-up.


USAGE = (
    "usage: python -m logos_sophia.planning DOMAIN PROBLEM [--out PLAN] [--time-limit S] "
    "[--node-limit N] [--memory-limit MB] [--no-shorten] [--anytime | --optimal]"
)


_VALUED = ("--out", "--time-limit", "--node-limit", "--memory-limit")

# the anytime search stops this long before the time limit, to write its plan in time
WRITE_MARGIN_S = 0.1


class _Args:
    domain = problem = out = None
    time_limit: float | None = None
    node_limit: int | None = None
    memory_limit: int | None = None
    no_shorten = False
    anytime = False
    optimal = False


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
        elif a == "--anytime":
            args.anytime = True
        elif a == "--optimal":
            args.optimal = True
        elif a.split("=")[0] in _VALUED:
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
                elif key == "--memory-limit":
                    args.memory_limit = int(float(val) * 2**20)
                else:
                    args.node_limit = int(val)
            except ValueError:
                raise SystemExit(f"{USAGE}\nerror: bad value for {key}: {val!r}") from None
        elif a.startswith("-"):
            raise SystemExit(f"{USAGE}\nerror: unknown option {a}")
        else:
            positional.append(a)
    if args.anytime and args.optimal:
        raise SystemExit(f"{USAGE}\nerror: --anytime and --optimal exclude each other")
    if len(positional) != 2:
        raise SystemExit(f"{USAGE}\nerror: expected DOMAIN and PROBLEM")
    args.domain, args.problem = positional
    return args


def main(argv: list[str] | None = None) -> int:
    args = _parse(sys.argv[1:] if argv is None else argv)
    t0 = time.perf_counter()
    deadline = None if args.time_limit is None else t0 + args.time_limit
    try:
        model, goal = load(args.domain, args.problem, lite=True)
        t_parse = time.perf_counter()
        task = ground(model, goal, deadline=deadline)
    except GroundingInterrupted:
        print("limit reached: time (while grounding)", file=sys.stderr)
        return 2
    except (PddlError, PlanningModelError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    t1 = time.perf_counter()
    if isinstance(task, GroundingFailure):
        print(f"unsolvable: {task.reason}", file=sys.stderr)
        return 1
    if deadline is not None and t1 > deadline:
        print("limit reached: time", file=sys.stderr)
        return 2
    general_cost = model.general_cost
    # as LAMA's first search: count actions while looking for a first plan, whatever they cost
    if args.optimal:
        from logos_sophia.planning.optimal import astar_search

        outcome = astar_search(task, deadline=deadline, node_limit=args.node_limit, memory_limit=args.memory_limit)
    else:
        outcome = greedy_search(task, deadline=deadline, node_limit=args.node_limit, unit_costs=general_cost,
                                memory_limit=args.memory_limit)
    if outcome.status == "exhausted":
        print(
            f"unsolvable: search space exhausted ({outcome.expanded} states): no sequence of actions reaches the goal",
            file=sys.stderr,
        )
        return 1
    if outcome.status in ("time", "nodes", "memory"):
        print(f"limit reached: {outcome.status}", file=sys.stderr)
        return 2
    ops = outcome.plan if args.no_shorten or args.optimal else shorten(task, outcome.plan)
    if args.anytime:
        from logos_sophia.planning.anytime import improve

        ops = improve(task, ops, deadline=None if deadline is None else deadline - WRITE_MARGIN_S,
                      memory_limit=args.memory_limit)
    t2 = time.perf_counter()
    lines = ["(" + " ".join((task.names[o], *task.args[o])) + ")" for o in ops]
    cost = sum(task.costs[o] for o in ops) if general_cost else None
    lines.append(cost_line(len(ops), cost))
    text = "\n".join(lines) + "\n"
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
    else:
        sys.stdout.write(text)
    print(
        f"plan found: {len(ops)} steps{f', cost {cost:g}' if cost is not None else ''}, {outcome.expanded} expanded, {task.num_ops} ground actions, "
        f"parsing {t_parse - t0:.3f}s, grounding {t1 - t_parse:.3f}s, search {t2 - t1:.3f}s, total {t2 - t0:.3f}s",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # skip freeing the search's states one by one at exit (it can take a noticeable fraction of a
    # second after a large search): the plan is written and the streams are flushed
    os._exit(code)
