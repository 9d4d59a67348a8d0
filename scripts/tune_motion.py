"""Tune a robot's walk: an Optuna study over ``WalkConfig`` fields, scored by ``bench-motion``.

Each trial runs the walking scenarios of ``pushbench bench-motion`` (its commands scaled to
the robot, the start-stop plan included) for ``--seeds`` seeds of ``--duration`` s with that
robot and the candidate walk, on seeds from ``--seed-start`` (default 1000: ``bench-motion``
reports seeds 0-9, so the tuning never sees them). A candidate is admissible with no fall and
every commanded axis within bench-motion's +-30 % of its command (and an uncommanded turn
below 30 % of the yaw range); its value is the mean over runs of ``1 - error / 0.6`` (0 for a
fall), the error being the worst relative velocity error of the run. Each field's grid is
``--spread`` x its current value either side (``--fields`` picks them); ``--sampler grid``
runs exactly that grid, TPE (default) or random search sample its range.

    pushbench tune-motion --robot teensize --trials 40 --best-out runs/teen_walk.json
"""

from __future__ import annotations

import dataclasses
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from pushbench.baselines.tuning_study import (
    DEFAULT_STORAGE,
    SAMPLERS,
    Outcome,
    Param,
    best_admissible,
    completed,
    open_study,
    params_block,
    run_study,
    study_name,
    trial_params,
    write_best,
)
from pushbench.envs.motion_scenarios import VELOCITY_TOLERANCE, robot_scenarios, run_scenario
from pushbench.envs.robot.motion_config import WalkConfig
from pushbench.envs.robots import DEFAULT_ROBOT, get_robot, robot_names
from pushbench.scripts.cli_support import ArgumentParser

FIELDS: tuple[str, ...] = (
    "step_frequency",
    "swing_fraction",
    "foot_lift",
    "lateral_sway",
    "foot_spread",
    "trunk_lean",
    "lean_per_vx",
)
SCORE_SCALE = 2.0 * VELOCITY_TOLERANCE  # a run's score reaches 0 at twice the tolerance


def run_error(scenario: Any, outcome: Any, yaw_range: float) -> float:
    """Worst relative velocity error of one run (``inf`` for a fall)."""
    if outcome.fell_at is not None:
        return math.inf
    if scenario.kind != "walk":
        return 0.0
    v, cmd = outcome.velocity, scenario.command
    errors = [abs(v[k] - cmd[k]) / abs(cmd[k]) for k in range(3) if cmd[k]]
    if not cmd[2]:  # an uncommanded turn, against the yaw range
        errors.append(abs(v[2]) / yaw_range)
    return max(errors, default=0.0)


def _job(args: tuple[Any, int, float, str, WalkConfig]) -> float:
    scenario, seed, duration, robot, walk = args
    out = run_scenario(scenario, seed, duration, robot, walk=walk)
    return run_error(scenario, out, max(abs(r) for r in walk.yaw_rate_range))


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench tune-motion", description=__doc__)
    parser.add_argument("--robot", choices=robot_names(), default=DEFAULT_ROBOT)
    parser.add_argument("--fields", nargs="+", choices=FIELDS, default=list(FIELDS))
    parser.add_argument("--spread", type=float, default=0.2, help="grid: value x (1 +- spread)")
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--seed-start", type=int, default=1000)
    parser.add_argument("--duration", type=float, default=20.0, help="seconds per run")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--sampler", choices=SAMPLERS, default="tpe")
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--storage", default=DEFAULT_STORAGE)
    parser.add_argument("--study", default=None)
    parser.add_argument("--seed", type=int, default=0, help="the sampler's seed")
    parser.add_argument("--best-out", type=Path, default=None)
    args = parser.parse_args(argv)
    if not 0.0 < args.spread < 1.0:
        parser.error(f"--spread must be in (0, 1), got {args.spread}")
    if args.seeds < 1 or args.workers < 1 or args.trials < 1 or args.duration <= 0:
        parser.error("--seeds, --workers and --trials must be >= 1 and --duration > 0")

    robot = get_robot(args.robot)
    base = robot.walk
    space = [
        Param(f, (getattr(base, f) * (1 - args.spread), getattr(base, f) * (1 + args.spread)))
        for f in args.fields
    ]
    scenarios = [s for s in robot_scenarios(robot) if s.kind in ("walk", "start-stop")]
    seeds = range(args.seed_start, args.seed_start + args.seeds)
    settings = {
        "robot": args.robot,
        "base": dataclasses.asdict(base),
        "space": [(p.name, p.grid) for p in space],
        "seeds": list(seeds),
        "duration": args.duration,
    }
    name = args.study or study_name(f"motion-{args.robot}", args.sampler, settings)
    study = open_study(name, args.storage, args.sampler, space, settings, seed=args.seed)
    pool = ProcessPoolExecutor(args.workers) if args.workers > 1 else None

    def objective(params: dict[str, float]) -> Outcome:
        walk = dataclasses.replace(base, **params)
        jobs = [(s, seed, args.duration, args.robot, walk) for s in scenarios for seed in seeds]
        errors = list(pool.map(_job, jobs) if pool else map(_job, jobs))
        falls = sum(math.isinf(e) for e in errors)
        worst = max((e for e in errors if math.isfinite(e)), default=0.0)
        value = sum(max(0.0, 1.0 - e / SCORE_SCALE) for e in errors) / len(errors)
        return Outcome(
            value=value,
            admissible=falls == 0 and worst <= VELOCITY_TOLERANCE,
            violations=(falls / len(errors), max(0.0, worst - VELOCITY_TOLERANCE)),
            info={"falls": falls, "runs": len(errors), "worst_error": worst},
        )

    def report(number: int, params: dict[str, float], out: Outcome) -> None:
        shown = ", ".join(f"{k}={v:.4g}" for k, v in params.items())
        ok = "ok" if out.admissible else "--"
        print(
            f"trial {number}: value {out.value:.3f} falls {out.info['falls']}/{out.info['runs']} "
            f"worst error {out.info['worst_error']:.2f} {ok}: {shown}",
            flush=True,
        )

    try:
        run_study(study, args.sampler, space, objective, args.trials, on_trial=report)
    finally:
        if pool is not None:
            pool.shutdown()
    best = best_admissible(completed(study))
    if best is None:
        print("no admissible walk found: widen --spread or change the robot's base walk")
        return 1
    params = trial_params(best)
    print(f"\nbest admissible trial {best.number}: value {best.user_attrs['value']:.3f}")
    print(params_block({"WalkConfig": params}))
    if args.best_out is not None:
        write_best(args.best_out, study, best, {"WalkConfig": params})
    return 0


if __name__ == "__main__":
    sys.exit(main())
