"""Benchmark of Talos's imagination: real-time factor of `World.simulate` for the pick-and-place plan.

Ceilings measured in the same run, on the same model:
- replay: raw `mujoco.mj_step` (10 steps per call) replaying the exact control sequence the plan's
  controllers produced, with no monitoring or control logic: the physics cost of the same motion;
- idle: raw `mujoco.mj_step` from the initial state with constant controls (nothing moving).

- without physical sensing: the same `World.simulate` with the slip and overload monitors off (the
  extra sensing of the imagination that knows physics), on a world of its own.

Targets: simulate >= 20x real time, within 3x of the replay ceiling, and at most 1.5x the time of
simulate without the physical sensing.
The three are interleaved repeat by repeat, so they share the machine's load; medians are reported.
Writes bench-results/talos.json at the repository root.

Usage: .venv/bin/python scripts/bench/talos.py [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from logos_talos.scenarios import pick_and_place
from logos_talos.world import World

PLAN = pick_and_place()


def without_physical_sensing() -> World:
    world = World()
    world.layout.sense_physics = False
    return world


def simulate_rate(world: World) -> tuple[float, float]:
    t = time.perf_counter()
    result = world.simulate(PLAN)
    wall = time.perf_counter() - t
    if not result.success:
        raise SystemExit(f"the plan failed in simulation: {result.outcomes[-1].failure}")
    sim_s = sum(o.sim_duration for o in result.outcomes)
    return sim_s / wall, sim_s


def record_controls(world: World) -> np.ndarray:
    controls: list[np.ndarray] = []
    world.simulate(PLAN, tick=lambda data: controls.append(data.ctrl.copy()))
    return np.array(controls)


def replay_rate(world: World, d: mujoco.MjData, controls: np.ndarray) -> float:
    m = world.model
    nstep = world.scene.physics.control_every
    mujoco.mj_copyData(d, m, world.data)
    t = time.perf_counter()
    for c in controls:
        d.ctrl[:] = c
        mujoco.mj_step(m, d, nstep=nstep)
    return len(controls) * nstep * m.opt.timestep / (time.perf_counter() - t)


def idle_rate(world: World, d: mujoco.MjData, steps: int = 5000) -> float:
    m = world.model
    mujoco.mj_copyData(d, m, world.data)
    t = time.perf_counter()
    for _ in range(steps // 10):
        mujoco.mj_step(m, d, nstep=10)
    return steps * m.opt.timestep / (time.perf_counter() - t)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[2] / "bench-results" / "talos.json")
    args = parser.parse_args()

    world = World()
    plain = without_physical_sensing()
    world.simulate(PLAN)  # warm-up
    plain.simulate(PLAN)
    controls = record_controls(world)
    scratch = mujoco.MjData(world.model)
    # Interleaved, so that all three see the same load on a shared machine.
    sim_rates, replay_rates, idle_rates, ratios, plain_rates, sensing_ratios = [], [], [], [], [], []
    for _ in range(args.repeats):
        rate, sim_s = simulate_rate(world)
        sim_rates.append(rate)
        plain_rates.append(simulate_rate(plain)[0])
        sensing_ratios.append(plain_rates[-1] / rate)
        replay_rates.append(replay_rate(world, scratch, controls))
        idle_rates.append(idle_rate(world, scratch))
        ratios.append(replay_rates[-1] / rate)

    simulate_rtf = statistics.median(sim_rates)
    replay_rtf = statistics.median(replay_rates)
    idle_rtf = statistics.median(idle_rates)
    plain_rtf = statistics.median(plain_rates)
    sensing_cost = statistics.median(sensing_ratios)
    result = {
        "benchmark": "talos simulate, four-step pick-and-place",
        "plan": [str(s) for s in PLAN],
        "simulated_seconds": round(sim_s, 4),
        "repeats": args.repeats,
        "timestep": world.model.opt.timestep,
        "control_every": world.scene.physics.control_every,
        "simulate_rtf_median": round(simulate_rtf, 2),
        "simulate_rtf_all": [round(r, 2) for r in sim_rates],
        "raw_mj_step_replay_rtf_median": round(replay_rtf, 2),
        "raw_mj_step_idle_rtf_median": round(idle_rtf, 2),
        "ceiling_over_simulate": round(replay_rtf / simulate_rtf, 3),
        "ceiling_over_simulate_per_repeat_median": round(statistics.median(ratios), 3),
        "idle_ceiling_over_simulate": round(idle_rtf / simulate_rtf, 3),
        "simulate_without_physical_sensing_rtf_median": round(plain_rtf, 2),
        "time_with_over_without_physical_sensing_per_repeat_median": round(sensing_cost, 3),
        "targets": {"simulate_rtf_min": 20.0, "ceiling_over_simulate_max": 3.0,
                    "with_over_without_physical_sensing_max": 1.5},
        "meets_targets": simulate_rtf >= 20.0 and replay_rtf / simulate_rtf <= 3.0 and sensing_cost <= 1.5,
        "mujoco": mujoco.__version__,
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {__import__('os').cpu_count()} cpus",
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"simulate:               {simulate_rtf:7.1f}x real time (median of {args.repeats}, {sim_s:.2f} s simulated)")
    print(f"simulate, no slip/load: {plain_rtf:7.1f}x real time  (with sensing takes {sensing_cost:.2f}x the time)")
    print(f"raw mj_step, replay:    {replay_rtf:7.1f}x real time  (ceiling; ratio {replay_rtf / simulate_rtf:.2f})")
    print(f"raw mj_step, idle:      {idle_rtf:7.1f}x real time  (ratio {idle_rtf / simulate_rtf:.2f})")
    print(f"targets met: {result['meets_targets']}  -> {args.out}")


if __name__ == "__main__":
    main()
