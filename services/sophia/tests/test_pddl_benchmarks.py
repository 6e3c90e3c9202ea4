"""IPC benchmark problems solved through the CLI and checked by VAL plus an arity check."""

from __future__ import annotations

import subprocess
import sys

import pytest

from logos_sophia.planning import PlanFound, solve, validate
from logos_sophia.planning.pddl import load, parse_domain, parse_ipc_plan, plan_to_ipc

SELECTION = [
    ("blocks", "probBLOCKS-4-0"),
    ("blocks", "probBLOCKS-9-0"),
    ("gripper", "prob01"),
    ("gripper", "prob04"),
    ("logistics00", "probLOGISTICS-4-0"),
    ("logistics00", "probLOGISTICS-7-0"),
    ("depot", "p01"),
    ("depot", "p02"),
    ("satellite", "p01-pfile1"),
    ("satellite", "p04-pfile4"),
]


def run_val(validate_bin, domain, problem, plan_path) -> subprocess.CompletedProcess:
    return subprocess.run([str(validate_bin), str(domain), str(problem), str(plan_path)],
                          capture_output=True, text=True, timeout=60)


def check_arity(domain_path, plan_text: str) -> None:
    arity = {a.name: len(a.parameters) for a in parse_domain(domain_path.read_text()).actions}
    for name, args in parse_ipc_plan(plan_text):
        assert name in arity, f"unknown action {name}"
        assert len(args) == arity[name], f"({name} {' '.join(args)}) has {len(args)} arguments, expected {arity[name]}"


@pytest.mark.parametrize("dom, prob", SELECTION)
def test_cli_plan_is_valid(dom, prob, bench_dir, validate_bin, tmp_path):
    domain = bench_dir / dom / "domain.pddl"
    problem = bench_dir / dom / f"{prob}.pddl"
    out = tmp_path / "plan.txt"
    proc = subprocess.run([sys.executable, "-m", "logos_sophia.planning", str(domain), str(problem), "--out", str(out),
                           "--time-limit", "60"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    check_arity(domain, text)
    val = run_val(validate_bin, domain, problem, out)
    assert "Plan valid" in val.stdout, val.stdout + val.stderr
    # the library's own checker agrees
    model, goal = load(domain, problem)
    assert validate(parse_ipc_plan(text), model, goal).valid


def test_broken_plans_are_rejected(bench_dir, validate_bin, tmp_path):
    domain = bench_dir / "blocks" / "domain.pddl"
    problem = bench_dir / "blocks" / "probBLOCKS-4-0.pddl"
    model, goal = load(domain, problem)
    result = solve(model, goal)
    assert isinstance(result, PlanFound)
    lines = plan_to_ipc(result.plan).splitlines()
    good = tmp_path / "good.plan"
    good.write_text("\n".join(lines) + "\n")
    assert "Plan valid" in run_val(validate_bin, domain, problem, good).stdout
    # drop a step: a precondition or the goal fails
    broken = tmp_path / "broken.plan"
    broken.write_text("\n".join(lines[1:]) + "\n")
    out = run_val(validate_bin, domain, problem, broken)
    assert "Plan valid" not in out.stdout and "Plan failed to execute" in out.stdout
    assert out.returncode != 0
    # drop the last step: every step executes but the goal fails
    short = tmp_path / "short.plan"
    short.write_text("\n".join(lines[:-2]) + "\n")
    out = run_val(validate_bin, domain, problem, short)
    assert "Plan valid" not in out.stdout and "Goal not satisfied" in out.stdout
    assert not validate(parse_ipc_plan(broken.read_text()), model, goal).valid
    # an extra argument: VAL accepts it, so the arity check must catch it
    extra = tmp_path / "extra.plan"
    first = lines[0][:-1] + " a)"
    extra.write_text("\n".join([first] + lines[1:]) + "\n")
    with pytest.raises(AssertionError, match="arguments"):
        check_arity(domain, extra.read_text())
    assert not validate(parse_ipc_plan(extra.read_text()), model, goal).valid


def test_cli_reports_unsolvable_and_bad_input(tmp_path):
    dom = tmp_path / "d.pddl"
    dom.write_text("(define (domain d) (:predicates (p) (q)) (:action a :parameters () :precondition (p) :effect (q)))")
    prob = tmp_path / "p.pddl"
    prob.write_text("(define (problem x) (:domain d) (:init) (:goal (q)))")
    proc = subprocess.run([sys.executable, "-m", "logos_sophia.planning", str(dom), str(prob)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "goal fact q() is unreachable" in proc.stderr
    prob.write_text("(define (problem x) (:domain d) (:init) (:goal (q))")
    proc = subprocess.run([sys.executable, "-m", "logos_sophia.planning", str(dom), str(prob)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3 and "line 1" in proc.stderr
