"""Benchmark: does the undisturbed robot stay up, and does it walk at the commanded velocity?

Runs every motion of the engine for ``--seeds`` seeds of ``--duration`` seconds with small reset
noise, and prints a Markdown table: falls, measured velocity against the command, and the
physics throughput of the model on one core. Exit status 1 if any row fails its criterion
(zero falls; walking velocity within +-30 % of the command on each commanded axis).

    python -m pushbench.scripts.bench_motion --seeds 10 --duration 60 --workers 2
"""

from __future__ import annotations

import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.simulation import HumanoidSim
from pushbench.scripts.cli_support import ArgumentParser

VELOCITY_TOLERANCE = 0.30
SETTLE_S = 5.0  # velocity is averaged after the start transition and the command ramp


@dataclass(frozen=True)
class Scenario:
    name: str
    kind: str  # "stand", "walk", "start-stop", "kick"
    command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    leg: str = "left"


SCENARIOS = (
    Scenario("stand", "stand"),
    Scenario("walk in place", "walk", (0.0, 0.0, 0.0)),
    Scenario("walk vx=0.1", "walk", (0.1, 0.0, 0.0)),
    Scenario("walk vx=0.2", "walk", (0.2, 0.0, 0.0)),
    Scenario("walk vx=-0.1", "walk", (-0.1, 0.0, 0.0)),
    Scenario("walk vy=0.05", "walk", (0.0, 0.05, 0.0)),
    Scenario("walk yaw=0.5", "walk", (0.0, 0.0, 0.5)),
    Scenario("start-walk-stop-start", "start-stop"),
    Scenario("kick left", "kick", leg="left"),
    Scenario("kick right", "kick", leg="right"),
)


@dataclass
class Outcome:
    fell_at: float | None
    cause: str | None
    velocity: tuple[float, float, float]
    cycles: int  # completed kicks or completed stop-start cycles


def run_episode(scenario: Scenario, seed: int, duration: float) -> Outcome:
    sim = HumanoidSim()
    rng = np.random.default_rng(seed)
    motion = {"start-stop": "stand"}.get(scenario.kind, scenario.kind)
    sim.reset(rng, motion=motion, command=scenario.command, kick_leg=scenario.leg)
    engine = sim.engine
    steps = round(duration / sim.control_dt)
    vel_sum = np.zeros(3)
    vel_n = 0
    cycles = 0
    # start-stop: walk forward, stop, stand, walk backward, stop, stand, ...
    plan_t = 0.0
    plan_i = 0
    plan = (((0.15, 0.0, 0.0), 6.0), ((-0.1, 0.0, 0.0), 6.0), ((0.0, 0.04, 0.3), 6.0))
    walking = False
    stand_since: float | None = 0.0
    for i in range(steps):
        t = i * sim.control_dt
        if scenario.kind == "start-stop":
            if not walking and stand_since is not None and t - stand_since >= 1.0:
                engine.start_walking(plan[plan_i % len(plan)][0])
                walking, plan_t, stand_since = True, t, None
            elif walking and t - plan_t >= plan[plan_i % len(plan)][1]:
                engine.stop_walking()
                walking = False
                plan_i += 1
            elif not walking and stand_since is None and engine.motion == "stand":
                stand_since = t
                cycles += 1
        elif scenario.kind == "kick" and engine.kick_done:
            if stand_since is None:
                stand_since = t
                cycles += 1
            elif t - stand_since >= 1.0:
                engine.start_kick(scenario.leg)
                stand_since = None
        if scenario.kind == "kick" and i == 0:
            stand_since = None
        sim.step()
        cause = sim.fall_cause()
        if cause is not None:
            return Outcome(sim.time, cause, (math.nan,) * 3, cycles)
        if t >= SETTLE_S:
            vel_sum += sim.trunk_heading_velocity()
            vel_n += 1
    return Outcome(None, None, tuple(vel_sum / max(vel_n, 1)), cycles)


def physics_throughput(seconds: float = 20.0) -> tuple[float, float]:
    """Simulated seconds per wall second: bare ``mj_step`` standing, and sim + walk engine."""
    sim = HumanoidSim()
    sim.reset(np.random.default_rng(0), motion="stand")
    n = round(seconds / sim.model.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(sim.model, sim.data, nstep=n)
    bare = seconds / (time.perf_counter() - t0)
    sim.reset(np.random.default_rng(0), motion="walk", command=(0.1, 0.0, 0.0))
    steps = round(seconds / sim.control_dt)
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step()
    engine = seconds / (time.perf_counter() - t0)
    return bare, engine


def _job(args: tuple[Scenario, int, float]) -> tuple[str, int, Outcome]:
    scenario, seed, duration = args
    return scenario.name, seed, run_episode(scenario, seed, duration)


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench bench-motion", description=__doc__)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--duration", type=float, default=60.0, help="seconds per episode")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.duration <= 0 or args.workers < 1:
        parser.error("--seeds and --workers must be >= 1 and --duration > 0")

    bare, with_engine = physics_throughput()
    jobs = [(s, seed, args.duration) for s in SCENARIOS for seed in range(args.seeds)]
    results: dict[str, list[Outcome]] = {s.name: [] for s in SCENARIOS}
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        for name, _seed, outcome in pool.map(_job, jobs):
            results[name].append(outcome)
    wall = time.perf_counter() - t0

    print(f"## Undisturbed motions: {args.seeds} seeds x {args.duration:.0f} s each\n")
    print("| motion | falls | command (vx, vy, yaw) | measured (seed mean) | error | cycles | ok |")
    print("|---|---|---|---|---|---|---|")
    all_ok = True
    for s in SCENARIOS:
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
