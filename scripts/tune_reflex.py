"""Tune the reflex's trigger and step size on the training split only.

Run: ``python -m pushbench.scripts.tune_reflex [--motion walk] [--episodes N]
[--executor capture|lunge] [--trigger-scales 0.9 1.0] [--step-gains 0.15 0.25]
[--capture-triggers 0.05 0.06 0.08 inf] [--level-gains 0.3 0.5 0.7] [--workers 2]``.

The detector is fixed (tuned for detection by ``tune_classifier``); what is searched here is
how the reflex uses it: ``trigger_scale`` (step when the detector's score exceeds it, below
its alarm at 1), ``capture_trigger`` (also step when the capture-point estimate is that many
m out; ``inf``: off), ``step_gain`` (× the capture-point offset of the step) and, for the
capture-step executor, its ``level_gain`` (the swing foot levelled against the trunk's
tilt). Each
candidate runs, in closed loop (the paper classifier, step mode, the env's ``--executor``:
the capture-step controller, or the paper's one-shot lunge), the episodes of one motion
(walking by default) of

* ``train-push-v0``: scored by the fraction of episodes survived, against ``no-reflex`` on
  the same episodes;
* ``train-undisturbed-v0``: the reflex must not make undisturbed motion fall, and must not
  step more than ``--max-lunges-per-min`` (default 0.2, the benchmark's false-alarm limit)
  when nothing pushes the robot; a candidate that does is rejected whatever its survival.

The best admissible candidate wins. The evaluation suites are never run here. Prints one
line per candidate (survival; undisturbed falls and lunges per minute; wall time), the best,
and the script's run time.
"""

from __future__ import annotations

import itertools
import math
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from pushbench.scripts.cli_support import ArgumentParser

SUITE = "train-push-v0"
UNDISTURBED = "train-undisturbed-v0"
TRIGGER_SCALES = (0.9, 1.0)
STEP_GAINS = (0.15, 0.25)
CAPTURE_TRIGGERS = (0.05, 0.06, 0.08, math.inf)
LEVEL_GAINS = (0.3, 0.5, 0.7)
# The alarm alone and the full capture point (no capture-point trigger).
PLAIN = {
    "trigger_scale": 1.0,
    "step_gain": 1.0,
    "capture_trigger": math.inf,
    "stand_capture_trigger": math.inf,
}


def _episode(job: tuple[str, int, dict[str, float] | None, str]) -> tuple[bool, int]:
    """One training episode in closed loop: (survived, lunges). ``None``: no reflex."""
    from pushbench.baselines.evaluation import EpisodeSpec, simulate
    from pushbench.baselines.reflex import ReflexParams, ReflexPolicy
    from pushbench.envs.motion_config import CaptureStepConfig
    from pushbench.envs.suites import load_suite

    suite_name, index, params, executor = job
    policy = "paper-reflex" if params is not None else "no-reflex"
    params = dict(params) if params is not None else None
    env_kwargs: dict[str, Any] = {"step_executor": executor}
    level = params.pop("level_gain", None) if params is not None else None
    if level is not None:  # the capture-step executor's swing-foot levelling (env side)
        env_kwargs["capture_config"] = CaptureStepConfig(level_gain=level)
    spec = EpisodeSpec.from_suite(load_suite(suite_name), index, policy, env_kwargs=env_kwargs)
    if params is None:
        record = simulate(spec)
    else:
        reflex = ReflexParams(**params)
        record = simulate(spec, lambda context: ReflexPolicy(context, "paper", reflex))
    return bool(record["survived"]), int(record["lunges"])


def _indices(suite_name: str, motion: str, n: int | None) -> list[int]:
    from pushbench.envs.suites import load_suite

    indices = [i for i, ep in enumerate(load_suite(suite_name).episodes) if ep.motion == motion]
    return indices[:n] if n else indices


def main(argv: list[str] | None = None) -> int:
    from pushbench.envs.suites import load_suite

    parser = ArgumentParser(prog="pushbench tune-reflex", description=__doc__)
    parser.add_argument("--motion", default="walk", choices=("stand", "walk", "kick"))
    parser.add_argument("--episodes", type=int, default=None, help="first N of each suite")
    parser.add_argument("--max-lunges-per-min", type=float, default=0.2)
    parser.add_argument("--trigger-scales", type=float, nargs="+", default=list(TRIGGER_SCALES))
    parser.add_argument("--step-gains", type=float, nargs="+", default=list(STEP_GAINS))
    parser.add_argument(
        "--capture-triggers", type=float, nargs="+", default=list(CAPTURE_TRIGGERS),
        help="m of capture-point excursion that also triggers a step (inf: off)",
    )  # fmt: skip
    parser.add_argument("--executor", default="capture", choices=("capture", "lunge"))
    parser.add_argument(
        "--level-gains", type=float, nargs="+", default=list(LEVEL_GAINS),
        help="CaptureStepConfig.level_gain values (capture executor)",
    )  # fmt: skip
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    for name, values in (
        ("--trigger-scales", args.trigger_scales),
        ("--step-gains", args.step_gains),
    ):
        bad = [v for v in values if not (math.isfinite(v) and v > 0)]
        if bad:
            parser.error(f"{name} must all be > 0, got {bad}")
    bad = [v for v in args.level_gains if not 0.0 <= v <= 1.5]
    if bad:
        parser.error(f"--level-gains must all be in [0, 1.5], got {bad}")
    bad = [v for v in args.capture_triggers if not v > 0]
    if bad:
        parser.error(f"--capture-triggers must all be > 0 m (inf: off), got {bad}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if not args.max_lunges_per_min >= 0:
        parser.error(f"--max-lunges-per-min must be >= 0, got {args.max_lunges_per_min}")
    t0 = time.perf_counter()
    pushed = _indices(SUITE, args.motion, args.episodes)
    calm = _indices(UNDISTURBED, args.motion, args.episodes)
    calm_min = len(calm) * load_suite(UNDISTURBED).episode_duration_s / 60.0
    levels = args.level_gains if args.executor == "capture" else [None]
    # Standing has its own capture-point trigger (no gait sway in it).
    ct_key = "stand_capture_trigger" if args.motion == "stand" else "capture_trigger"
    candidates: list[dict[str, float] | None] = [None, PLAIN] + [
        {"trigger_scale": t, "step_gain": g, ct_key: c} | ({} if lv is None else {"level_gain": lv})
        for t, g, c, lv in itertools.product(
            args.trigger_scales, args.step_gains, args.capture_triggers, levels
        )
    ]
    print(
        f"{SUITE}: {len(pushed)} {args.motion} episodes; {UNDISTURBED}: {len(calm)} "
        f"({calm_min:.1f} min); {len(candidates)} candidates; executor {args.executor!r}"
    )
    results = []
    with ProcessPoolExecutor(args.workers) as pool:
        for params in candidates:
            t = time.perf_counter()
            jobs = [(SUITE, i, params, args.executor) for i in pushed]
            out = list(pool.map(_episode, jobs, chunksize=4))
            jobs = [(UNDISTURBED, i, params, args.executor) for i in calm]
            quiet = list(pool.map(_episode, jobs, chunksize=2))
            survival = float(np.mean([ok for ok, _ in out]))
            falls = sum(not ok for ok, _ in quiet)
            per_min = sum(n for _, n in quiet) / calm_min
            admissible = params is None or (falls == 0 and per_min <= args.max_lunges_per_min)
            results.append((survival, params, admissible))
            name = "no-reflex" if params is None else f"paper-reflex {params}"
            print(
                f"  {name}: survival {survival:.3f}; undisturbed: {falls} falls, "
                f"{per_min:.2f} lunges/min{'' if admissible else ' (rejected)'} "
                f"({time.perf_counter() - t:.0f} s)",
                flush=True,
            )
    ok = [r for r in results if r[1] is not None and r[2]]
    if ok:
        best = max(ok, key=lambda r: r[0])
        print(f"best: {best[1]} survival {best[0]:.3f} (no-reflex {results[0][0]:.3f})")
    else:
        print("best: none admissible")
    print(f"run time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
