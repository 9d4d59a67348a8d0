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

import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.robot.motion_config import KickConfig, WalkConfig
from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robots import DEFAULT_ROBOT, Robot, get_robot, robot_names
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


KID_WALK_SPEED = 0.1  # m/s, the kid-size walk_command the scenarios are written for


def scaled_command(robot: Robot, command: tuple[float, float, float]) -> tuple[float, ...]:
    """A kid-size scenario command for ``robot`` (module docstring), within its ranges."""
    k = robot.walk_command[0] / KID_WALK_SPEED
    cfg = robot.walk
    out = []
    for value, factor, (low, high) in zip(
        command, (k, k, 1.0 / k), (cfg.vx_range, cfg.vy_range, cfg.yaw_rate_range), strict=True
    ):
        # Rounded, then clamped: a limit that is not a 4-digit number stays the limit.
        out.append(min(max(round(value * factor, 4), low), high))
    return tuple(out)


def robot_scenarios(robot: Robot) -> tuple[Scenario, ...]:
    """:data:`SCENARIOS` with their commands scaled to ``robot`` (names keep the kid-size
    commands, the table prints the scaled ones)."""
    return tuple(
        Scenario(s.name, s.kind, scaled_command(robot, s.command), s.leg) for s in SCENARIOS
    )


def run_episode(
    scenario: Scenario,
    seed: int,
    duration: float,
    robot: str = DEFAULT_ROBOT,
    walk: WalkConfig | None = None,
    kick: KickConfig | None = None,
) -> Outcome:
    """One scenario on ``robot`` (``walk`` / ``kick``: configs to try instead of its own)."""
    entry = get_robot(robot)
    sim = HumanoidSim(entry, walk=walk, kick=kick)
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
    plan = tuple(
        (scaled_command(entry, cmd), t)
        for cmd, t in (((0.15, 0.0, 0.0), 6.0), ((-0.1, 0.0, 0.0), 6.0), ((0.0, 0.04, 0.3), 6.0))
    )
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
    return scenario.name, seed, run_episode(scenario, seed, duration, robot)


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
