"""How often the float classifier and its integer twin disagree on the benchmark suites.

Run: ``pushbench classifier-agreement [--suite NAME ...] [--workers 1] [--limit N]``
(default: every evaluation suite). Each episode runs open loop (zero actions, the detection
track) and every IMU sample goes through three chains:

* ``float/paper``: the env's own observation (the paper-form integer filter, real K, as
  float32) into :class:`~pushbench.baselines.classifier.InstabilityClassifier`: what the
  benchmark's ``paper-reflex`` sees;
* ``float/int-filter``: the integer-gain filter's state ÷ S into the same float classifier;
* ``integer``: the same integer-gain filter into
  :class:`~pushbench.baselines.integer_classifier.IntegerInstabilityClassifier`: what the
  exported C computes.

Printed per suite: the share of samples whose ``unstable`` flag differs (integer against
each float chain) and the share of episodes whose first alarm time differs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from pushbench.baselines.classifier import InstabilityClassifier
from pushbench.baselines.evaluation import EpisodeSpec, make_env
from pushbench.baselines.integer_classifier import IntegerDetector
from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs.suites import list_suites, load_suite
from pushbench.scripts.cli_support import ArgumentParser


def episode_flags(suite_name: str, index: int) -> dict[str, Any]:
    """Per-sample unstable flags of the three chains for one open-loop suite episode."""
    spec = EpisodeSpec.from_suite(load_suite(suite_name), index, "no-reflex", detection=True)
    env = make_env(spec)
    try:
        sl = PolicyContext.from_env(env).slices()
        dt = float(env.unwrapped.control_dt)
        cal = env.unwrapped.phases.sensors.calibration  # what the env's own filter believes
        det = IntegerDetector(calibration=cal, dt=dt)
        S = det.state_scale
        f_paper, f_int = InstabilityClassifier(dt=dt), InstabilityClassifier(dt=dt)
        obs, info = env.reset(seed=spec.seed)
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        flags: list[tuple[bool, bool, bool]] = []
        done = False
        while True:  # the reset sample, then one per step, as the env's filter sees them
            c = info["imu_counts"]
            v = det.update(c["acc"].tolist(), c["gyro"].tolist())
            a = f_paper.from_observation(obs, sl).unstable
            b = f_int.update(v.phi[0] / S, v.phi[1] / S, v.omega[0] / S, v.omega[1] / S)
            flags.append((a, b.unstable, v.verdict.unstable))
            if done:
                break
            obs, _r, terminated, truncated, info = env.step(zero)
            done = terminated or truncated
    finally:
        env.close()
    arr = np.array(flags, dtype=bool)
    return {"suite": suite_name, "index": index, "flags": arr}


def _first(col: np.ndarray) -> int:
    hits = np.flatnonzero(col)
    return int(hits[0]) if hits.size else -1


def summarise(results: Sequence[dict[str, Any]]) -> dict[str, float]:
    """Disagreement rates over samples and over episodes' first alarms."""
    n = sum(r["flags"].shape[0] for r in results)
    d_paper = sum(int(np.sum(r["flags"][:, 0] != r["flags"][:, 2])) for r in results)
    d_int = sum(int(np.sum(r["flags"][:, 1] != r["flags"][:, 2])) for r in results)
    fa_paper = sum(_first(r["flags"][:, 0]) != _first(r["flags"][:, 2]) for r in results)
    fa_int = sum(_first(r["flags"][:, 1]) != _first(r["flags"][:, 2]) for r in results)
    alarmed = sum(bool(r["flags"][:, 2].any()) for r in results)
    return {
        "episodes": len(results),
        "samples": n,
        "alarmed_episodes": alarmed,
        "unstable_samples": sum(int(r["flags"][:, 2].sum()) for r in results),
        "sample_disagree_vs_float_paper": d_paper / n if n else math.nan,
        "sample_disagree_vs_float_int_filter": d_int / n if n else math.nan,
        "first_alarm_differs_vs_float_paper": fa_paper / len(results) if results else math.nan,
        "first_alarm_differs_vs_float_int_filter": fa_int / len(results) if results else math.nan,
    }


def _run(task: tuple[str, int]) -> dict[str, Any]:
    return episode_flags(*task)


def main(argv: Sequence[str] | None = None) -> int:
    ap = ArgumentParser(prog="pushbench classifier-agreement", description=__doc__)
    ap.add_argument("--suite", action="append", default=None, help="suite (repeatable)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--limit", type=int, default=None, help="first N episodes per suite")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers must be >= 1, got {args.workers}")
    names = args.suite or [s.name for s in list_suites() if s.split == "eval"]
    tasks = []
    for name in names:
        n = len(load_suite(name))
        tasks += [(name, i) for i in range(n if args.limit is None else min(n, args.limit))]
    if args.workers == 1:
        results = [_run(t) for t in tasks]
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            results = list(pool.map(_run, tasks, chunksize=4))
    print(
        "samples whose unstable flag differs from the integer chain's, and episodes whose "
        "first alarm differs (count, share)"
    )
    head = (
        f"{'suite':<22}{'episodes':>9}{'samples':>9}{'unstable':>9}"
        f"{'≠ float/paper':>20}{'≠ float/int':>20}{'1st alarm ≠ paper':>19}{'1st alarm ≠ int':>17}"
    )
    print(head)
    groups = [(n, [r for r in results if r["suite"] == n]) for n in names] + [("all", results)]
    for name, rs in groups:
        s = summarise(rs)
        n, e = s["samples"], s["episodes"]
        cells = [
            f"{round(s['sample_disagree_vs_float_paper'] * n)} "
            f"({s['sample_disagree_vs_float_paper']:.1e})",
            f"{round(s['sample_disagree_vs_float_int_filter'] * n)} "
            f"({s['sample_disagree_vs_float_int_filter']:.1e})",
            f"{round(s['first_alarm_differs_vs_float_paper'] * e)} "
            f"({s['first_alarm_differs_vs_float_paper']:.3f})",
            f"{round(s['first_alarm_differs_vs_float_int_filter'] * e)} "
            f"({s['first_alarm_differs_vs_float_int_filter']:.3f})",
        ]
        print(
            f"{name:<22}{e:>9}{n:>9}{s['unstable_samples']:>9}"
            f"{cells[0]:>20}{cells[1]:>20}{cells[2]:>19}{cells[3]:>17}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
