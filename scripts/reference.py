"""``pushbench reference``: the quick start's main job.

The paper's reflex (classifier + lunge) against no reflex on the default suite, recovery
track with the 8-direction bisection, then the comparison table and the survival polar plot:

    pushbench reference --out runs/reference [--suite walk-push-v0] [--workers 2]

Each policy's run is a resumable ``pushbench evaluate`` folder under ``--out``; the
comparison lands in ``--out/comparison.{md,csv}`` and ``--out/comparison_polar.png``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

DEFAULT_SUITE = "walk-push-v0"
POLICIES = ("no-reflex", "paper-reflex")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pushbench reference", description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("runs/reference"))
    parser.add_argument("--suite", default=DEFAULT_SUITE)
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--episodes", type=int, default=None, help="only the first N episodes")
    parser.add_argument("--no-bisect", action="store_true", help="skip the bisection")
    parser.add_argument("--no-progress", action="store_true")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    from pushbench.baselines.evaluation import evaluate
    from pushbench.scripts import compare

    t0 = time.perf_counter()
    runs = []
    for policy in POLICIES:
        run = args.out / policy
        print(f"\n# {policy} on {args.suite}\n", flush=True)
        try:
            summary = evaluate(
                policy,
                args.suite,
                run,
                workers=args.workers,
                episodes=args.episodes,
                bisect=not args.no_bisect,
                progress=not args.no_progress,
            )
        except ValueError as exc:
            print(f"pushbench reference: {exc}", file=sys.stderr)
            return 2
        print(summary.to_markdown())
        runs.append(str(run))
    print(f"\n# Comparison ({time.perf_counter() - t0:.0f} s)\n", flush=True)
    return compare.main([*runs, "--out", str(args.out)])


if __name__ == "__main__":
    sys.exit(main())
