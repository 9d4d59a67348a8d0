"""Benchmark: does the undisturbed robot stay up, and does it walk at the commanded velocity?

Runs every motion of the engine for ``--seeds`` seeds of ``--duration`` seconds with small reset
noise, and prints a Markdown table: falls, measured velocity against the command, and the
physics throughput of the model on one core. Exit status 1 if any row fails its criterion
(zero falls; walking velocity within +-30 % of the command on each commanded axis).

``--robot`` picks a registered robot (default kid-size). The scenarios' commands are the
kid-size ones, scaled to the robot: velocities by its ``walk_command`` over the kid-size 0.1
m/s, yaw rates by the inverse (Froude scaling: a longer leg walks faster and turns slower),
each then capped to the robot's command ranges.

    python -m pushbench.scripts.bench_motion --seeds 10 --duration 60 --workers 2
    pushbench bench-motion --robot teensize
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor

import mujoco
import numpy as np

from pushbench.envs.motion_scenarios import (
    VELOCITY_TOLERANCE,
    Outcome,
    Scenario,
    robot_scenarios,
    run_scenario,
)
from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robots import DEFAULT_ROBOT, get_robot, robot_names
from pushbench.scripts.cli_support import ArgumentParser


def physics_throughput(seconds: float = 20.0, robot: str = DEFAULT_ROBOT) -> tuple[float, float]:
    """Simulated seconds per wall second: bare ``mj_step`` standing, and sim + walk engine."""
    entry = get_robot(robot)
    sim = HumanoidSim(entry)
    sim.reset(np.random.default_rng(0), motion="stand")
    n = round(seconds / sim.model.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(sim.model, sim.data, nstep=n)
    bare = seconds / (time.perf_counter() - t0)
    sim.reset(np.random.default_rng(0), motion="walk", command=entry.walk_command)
    steps = round(seconds / sim.control_dt)
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    engine = seconds / (time.perf_counter() - t0)
    return bare, engine


def _job(args: tuple[Scenario, int, float, str]) -> tuple[str, int, Outcome]:
    scenario, seed, duration, robot = args
    return scenario.name, seed, run_scenario(scenario, seed, duration, robot)


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench bench-motion", description=__doc__)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--duration", type=float, default=60.0, help="seconds per episode")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--robot", choices=robot_names(), default=DEFAULT_ROBOT)
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.duration <= 0 or args.workers < 1:
        parser.error("--seeds and --workers must be >= 1 and --duration > 0")

    scenarios = robot_scenarios(get_robot(args.robot))
    bare, with_engine = physics_throughput(robot=args.robot)
    jobs = [(s, seed, args.duration, args.robot) for s in scenarios for seed in range(args.seeds)]
    results: dict[str, list[Outcome]] = {s.name: [] for s in scenarios}
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        for name, _seed, outcome in pool.map(_job, jobs):
            results[name].append(outcome)
    wall = time.perf_counter() - t0

    print(
        f"## Undisturbed motions of {args.robot}: {args.seeds} seeds x {args.duration:.0f} s each\n"
    )
    print("| motion | falls | command (vx, vy, yaw) | measured (seed mean) | error | cycles | ok |")
    print("|---|---|---|---|---|---|---|")
    all_ok = True
    for s in scenarios:
        outs = results[s.name]
        falls = [o for o in outs if o.fell_at is not None]
        ok = not falls
        cmd = "–"
        measured = "–"
        err = "–"
        if s.kind == "walk":
            v = np.nanmean([o.velocity for o in outs], axis=0)
            cmd = "({:+.2f}, {:+.2f}, {:+.2f})".format(*s.command)
            measured = "({:+.3f}, {:+.3f}, {:+.3f})".format(*v)
            rel = [abs(v[k] - s.command[k]) / abs(s.command[k]) for k in range(3) if s.command[k]]
            err = ", ".join(f"{100 * r:.0f} %" for r in rel)
            ok = ok and all(r <= VELOCITY_TOLERANCE for r in rel)
        cycles = sum(o.cycles for o in outs) if s.kind in ("kick", "start-stop") else "–"
        fall_txt = str(len(falls))
        if falls:
            fall_txt += " (" + ", ".join(f"{o.cause}@{o.fell_at:.1f}s" for o in falls[:3]) + ")"
        all_ok &= ok
        row = (s.name, fall_txt, cmd, measured, err, cycles, "yes" if ok else "NO")
        print("| " + " | ".join(str(c) for c in row) + " |")
    print()
    print(
        f"Physics throughput, one core: bare mj_step {bare:.1f} simulated s per wall s; "
        f"with the walk engine {with_engine:.1f} s/s."
    )
    print(f"Benchmark wall time: {wall:.0f} s on {args.workers} workers.")
    return 0 if all_ok else 1


if __name__ == "__main__":
    sys.exit(main())
