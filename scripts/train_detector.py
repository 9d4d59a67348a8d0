"""``pushbench train-detector``: fit the learned instability detector on the training split.

Run: ``pushbench train-detector --out baselines/checkpoints/learned_detector_v0.npz
[--episodes N] [--workers 2] [--cache runs/tune_cache]``.

1. Detection-track rollouts (open loop, zero actions) of ``train-push-v0`` and
   ``train-undisturbed-v0`` only, recorded by :func:`pushbench.baselines.detection_rollouts.record`
   into the same cache the classifier's tuning uses (so a cache made by either serves both).
2. :func:`pushbench.baselines.learned_detector.train_detector`: logistic regression on a
   window of the neutral-relative filtered IMU, label "falls within ``--horizon`` s",
   threshold for fewer than ``--fa-target`` false alarms per minute of undisturbed motion on
   the same split (default 0.1, half the benchmark's 0.2, as a margin for unseen episodes).
3. A check that the per-step detector (what the benchmark runs) reproduces the batch
   probabilities the threshold was chosen on, then the file, with the command line, seed and
   the split hashes in its metadata.

The evaluation suites are never run here: evaluate the result with ``pushbench evaluate
--policy learned-detector:FILE --suite walk-push-v0 --detection --out ...``.
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pushbench.scripts.cli_support import ArgumentParser, out_file


def _parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="pushbench train-detector", description=__doc__)
    p.add_argument("--out", required=True, type=Path, help="detector file to write (.npz)")
    p.add_argument("--episodes", type=int, default=None, help="first N episodes of each suite")
    p.add_argument("--workers", type=int, default=2, help="processes for the rollouts (2)")
    p.add_argument("--cache", type=Path, default=Path("runs/tune_cache"), help="rollout cache")
    p.add_argument("--horizon", type=float, default=0.5, help="s: label = falls within this")
    p.add_argument("--window", type=int, default=10, help="steps of IMU history (10 = 100 ms)")
    p.add_argument(
        "--neutral-time-constant", type=float, default=1.0, help="s, running-mean time constant"
    )
    p.add_argument("--l2", type=float, default=1e-4, help="L2 weight on standardised features")
    p.add_argument(
        "--fa-target", type=float, default=0.1, help="false alarms/min allowed on the split"
    )
    p.add_argument(
        "--negative-fraction", type=float, default=0.25, help="share of negative steps fitted"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the negative subsample")
    return p


def episodes_from_data(data: object) -> list:
    """The recorded rollouts' concatenated :class:`~pushbench.baselines.detection_rollouts.Data`
    as per-episode DetectorEpisodes (diverged-physics episodes carry no fall label and stay
    in as non-falls)."""
    from pushbench.baselines.learned_detector import DetectorEpisode

    out = []
    for i, (a, b) in enumerate(zip(data.start, data.stop, strict=True)):  # type: ignore[attr-defined]
        out.append(
            DetectorEpisode(
                obs=data.obs[a:b],  # type: ignore[attr-defined]
                t=data.t[a:b],  # type: ignore[attr-defined]
                fall_time=float(data.fall_time[i]),  # type: ignore[attr-defined]
                pushes=tuple(data.pushes[i]),  # type: ignore[attr-defined]
                undisturbed=bool(data.undisturbed[i]),  # type: ignore[attr-defined]
            )
        )
    return out


def _check_streaming(det: object, episodes: Sequence, n: int = 20) -> float:
    """Largest |p_step - p_batch| over ``n`` episodes (the falling ones first)."""
    chosen = sorted(range(len(episodes)), key=lambda i: not episodes[i].fell)[:n]
    worst = 0.0
    for i in chosen:
        ep = episodes[i]
        batch = det.episode_probabilities(ep.obs)  # type: ignore[attr-defined]
        d = det.copy()  # type: ignore[attr-defined]
        step = np.array([d.update(*row).intensity for row in ep.obs.tolist()])
        worst = max(worst, float(np.max(np.abs(step - batch))))
    return worst


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)

    def fail(msg: str) -> int:
        parser.print_usage(sys.stderr)
        print(f"pushbench train-detector: {msg}", file=sys.stderr)
        return 2

    if args.out.suffix != ".npz":
        return fail(f"--out must name a .npz file, got {str(args.out)!r}")
    if args.episodes is not None and args.episodes < 1:
        return fail(f"--episodes must be >= 1, got {args.episodes}")
    if out_file("pushbench train-detector", args.out) is None:
        return 2
    if args.workers < 1:
        return fail(f"--workers must be >= 1, got {args.workers}")
    if args.window < 1:
        return fail(f"--window must be >= 1, got {args.window}")
    for flag, v in (
        ("--horizon", args.horizon),
        ("--neutral-time-constant", args.neutral_time_constant),
        ("--fa-target", args.fa_target),
    ):
        if not (math.isfinite(v) and v > 0):
            return fail(f"{flag} must be a finite number > 0, got {v}")
    if not (math.isfinite(args.l2) and args.l2 >= 0):
        return fail(f"--l2 must be a finite number >= 0, got {args.l2}")
    if not 0 < args.negative_fraction <= 1:
        return fail(f"--negative-fraction must be in (0, 1], got {args.negative_fraction}")

    import pushbench
    from pushbench.baselines.detection_rollouts import SUITES, record
    from pushbench.baselines.learned_detector import train_detector
    from pushbench.envs.suites import content_hash, load_suite

    t0 = time.perf_counter()
    data, t_rec, cached = record(args.episodes, args.workers, args.cache)
    episodes = episodes_from_data(data)
    n_ud = sum(ep.undisturbed for ep in episodes)
    print(
        f"rollouts: {len(episodes)} episodes ({len(episodes) - n_ud} pushed, {n_ud} undisturbed),"
        f" {len(data.t)} steps, {'from cache' if cached else 'simulated'} in {t_rec:.1f} s"
    )
    argv_used = sys.argv[1:] if argv is None else list(argv)
    meta = {
        "command": shlex.join(["pushbench", "train-detector", *argv_used]),
        "training_split": {name: content_hash(load_suite(name)) for name in SUITES},
        "episodes_per_suite": args.episodes,
        "episodes": len(episodes),
        "steps": len(data.t),
        "window": args.window,
        "neutral_time_constant": args.neutral_time_constant,
        "pushbench_version": pushbench.__version__,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    t1 = time.perf_counter()
    try:
        det, report = train_detector(
            episodes,
            horizon_s=args.horizon,
            window=args.window,
            neutral_time_constant=args.neutral_time_constant,
            l2=args.l2,
            fa_target=args.fa_target,
            negative_fraction=args.negative_fraction,
            seed=args.seed,
            metadata=meta,
            log=print,
        )
    except ValueError as exc:
        return fail(str(exc))
    t_fit = time.perf_counter() - t1
    worst = _check_streaming(det, episodes)
    if worst > 1e-9:
        return fail(f"per-step detector differs from the batch features by {worst:.3g}")
    det.metadata["fit_time_s"] = round(t_fit, 2)
    det.metadata["recording_time_s"] = round(t_rec, 1)
    det.metadata["recording_cached"] = cached
    det.save(args.out)
    print(
        f"fit + threshold sweep: {t_fit:.1f} s ({report.fit_iterations} L-BFGS iterations: "
        f"{report.fit_message})"
    )
    lead = "–" if not math.isfinite(report.lead_median_s) else f"{1000 * report.lead_median_s:.0f}"
    print(
        f"training split: threshold p > {report.threshold:.4g}: detected "
        f"{100 * report.tpr:.1f} % of {report.falls} falls, median lead {lead} ms, "
        f"{report.false_alarms_per_min:.3f} false alarms/min undisturbed"
        + ("" if report.feasible else f"  [fa target {args.fa_target}/min NOT met]")
    )
    print(f"per-step check: max |p_step - p_batch| = {worst:.2g}")
    print(f"wrote {args.out} ({args.out.stat().st_size} bytes)")
    print(f"total run time: {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
