"""``pushbench reference``: the main job: the paper's reflex against no reflex, with 95 % intervals.

The paper's reflex (classifier + lunge) against no reflex on the default suite, recovery
track with the 8-direction bisection (several gait phases per direction), then the compact
headline table (survival, mean max impulse, the paired difference to no reflex, lunges per
minute undisturbed, each with its 95 % interval) and the survival polar plot:

    pushbench reference --out runs/reference [--suite walk-push-v0] [--workers 2]

Each policy's run is a resumable ``pushbench evaluate`` folder under ``--out``; the full
per-direction tables land in ``--out/comparison.{md,csv}`` and each run's ``summary.md``,
the polar plot in ``--out/comparison_polar.png``.
"""

from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

from pushbench.scripts.cli_support import (
    ArgumentParser,
    add_backend_options,
    backend_checked,
    fail,
    out_folder,
)

DEFAULT_SUITE = "walk-push-v0"
POLICIES = ("no-reflex", "paper-reflex")
"""The runs of the main job, no reflex first: the others are compared against it."""
PROG = "pushbench reference"


def run_folder_name(policy: str) -> str:
    """The run's folder under ``--out``: the name, with what a path cannot hold as ``_``."""
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", policy).strip("_")


def main(argv: list[str] | None = None) -> int:
    from pushbench.baselines.evaluation import BISECT_REL_TOL, BISECT_SAMPLES

    parser = ArgumentParser(prog=PROG, description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("runs/reference"), help="results folder")
    parser.add_argument("--suite", default=DEFAULT_SUITE, help="suite name or suite .json file")
    parser.add_argument(
        "--workers", type=int, default=min(2, os.cpu_count() or 1), help="parallel processes"
    )
    parser.add_argument(
        "--episodes", type=int, default=None, help="only the first N episodes (None: all)"
    )
    parser.add_argument("--no-bisect", action="store_true", help="skip the max-impulse bisection")
    parser.add_argument(
        "--bisect-samples",
        type=int,
        default=BISECT_SAMPLES,
        help="bisections per push direction (gait phases k/N, one seed each)",
    )
    parser.add_argument(
        "--bisect-rel-tol",
        type=float,
        default=BISECT_REL_TOL,
        help="bisection resolution as a fraction of the value",
    )
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="NAME",
        help="one more policy beside the two (repeatable): any policy evaluate takes, e.g. "
        "your own path/to/file.py:factory",
    )
    add_backend_options(parser)
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    if args.workers < 1:
        return fail(PROG, f"--workers must be >= 1, got {args.workers}")
    if args.bisect_samples < 1:
        return fail(PROG, f"--bisect-samples must be >= 1, got {args.bisect_samples}")
    if not backend_checked(PROG, args.backend, args.workers, args.address):
        return 2
    from pushbench.baselines.policies import check_policy_name

    try:  # each parsed once, here; evaluate gets the specs
        extra = [check_policy_name(name, "--policy") for name in args.policy]
    except ValueError as exc:
        return fail(PROG, str(exc))
    if out_folder(PROG, args.out) is None:
        return 2
    from pushbench.baselines.comparison import headline_rows, headline_text, load_run
    from pushbench.baselines.evaluation import evaluate
    from pushbench.baselines.evaluation.plots import compare

    t0 = time.perf_counter()
    runs = []
    for policy in (*POLICIES, *extra):
        run = args.out / run_folder_name(str(policy))
        try:
            evaluate(
                policy,
                args.suite,
                run,
                workers=args.workers,
                episodes=args.episodes,
                bisect=not args.no_bisect,
                progress=not args.no_progress,
                bisect_samples=args.bisect_samples,
                bisect_rel_tol=args.bisect_rel_tol,
                backend=args.backend,
                address=args.address,
            )
        except ValueError as exc:
            return fail(PROG, str(exc))
        runs.append(run)
    files = compare(runs, args.out)
    loaded = [load_run(r) for r in runs]
    table = headline_text(headline_rows(loaded))
    (args.out / "headline.txt").write_text(table, encoding="utf-8")
    s = loaded[0].summary
    print(f"\n{s['suite']}, {s['track']} track, {s['episodes']} episodes per policy\n")
    print(table)
    print("wrote " + ", ".join(str(p) for p in [args.out / "headline.txt", *files.values()]))
    print("per-run details: " + ", ".join(str(r / "summary.md") for r in runs))
    print(f"wall time {time.perf_counter() - t0:.0f} s ({args.workers} workers)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
