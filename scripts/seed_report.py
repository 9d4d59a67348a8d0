"""``pushbench seed-report RUN [RUN ...]``: one learned agent over its training seeds.

Each ``RUN`` is an evaluation folder (``pushbench evaluate ... --bisect``) of the same agent
trained with another seed, on the same suite. Prints, and with ``--out`` writes as JSON, the
interquartile mean over the seeds with its stratified-bootstrap 95 % interval (rliable's
aggregate, :func:`pushbench.baselines.comparison.iqm_over_seeds`) of the bisection max
impulse (the 8 push directions are the tasks) and of the survival rate.

    pushbench seed-report runs/res-s0 runs/res-s1 runs/res-s2 --out runs/res-seeds.json

With ``--baseline RUN`` (a deterministic policy's evaluation with the same bisection
settings, e.g. ``paper-reflex``) it also reports the paired difference seed − baseline: per
seed and push direction the mean difference over the shared bisection samples, then the IQM
of that (seeds x directions) matrix with its stratified-bootstrap interval, so the interval
holds the variation between training seeds.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from pushbench.scripts.cli_support import ArgumentParser, fail, out_file

PROG = "pushbench seed-report"
KEYS = (
    ("max impulse N·s (bisection)", "max_impulse_bisection_by_direction"),
    ("survival", "survival_rate"),
)


def paired_over_seeds(baseline: Any, runs: list[Any]) -> dict[str, Any]:
    """IQM over (seeds x directions) of the per-direction mean paired difference run −
    baseline on their shared bisection samples, with the stratified-bootstrap interval."""
    from pushbench.baselines import comparison, confidence

    base = comparison._bisection_strata(baseline)
    rows, dirs = [], None
    for run in runs:
        strata = comparison._bisection_strata(run)
        shared = sorted(k for k in strata if k in base and strata[k][0] == base[k][0])
        if not shared:
            raise ValueError(f"{run.folder} shares no bisection sample with {baseline.folder}")
        d = sorted({k[0] for k in shared}, key=float)
        if dirs is not None and d != dirs:
            raise ValueError("the seeds' evaluations share different push directions")
        dirs = d
        rows.append([
            sum(strata[k][1] - base[k][1] for k in shared if k[0] == x)
            / sum(1 for k in shared if k[0] == x)
            for x in d
        ])  # fmt: skip
    agg = confidence.iqm_ci(rows)
    return {**agg, "directions": len(dirs or []), "verdict": confidence.verdict(agg["ci95"])}


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog=PROG, description=__doc__)
    p.add_argument("runs", nargs="+", type=Path, help="evaluation folders, one per seed")
    p.add_argument("--out", type=Path, default=None, help="JSON file to write")
    p.add_argument("--baseline", type=Path, default=None, help="evaluation folder to pair with")
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    if args.out is not None and out_file(PROG, args.out) is None:
        return 2
    from pushbench.baselines.comparison import iqm_over_seeds, load_run

    try:
        summaries = [load_run(r).summary for r in args.runs]
        report = {"runs": [str(r) for r in args.runs]}
        for label, key in KEYS:
            agg = iqm_over_seeds(summaries, key)
            report[key] = agg
            lo, hi = agg["ci95"] or (float("nan"), float("nan"))
            print(f"{label}: IQM {agg['iqm']:.3f} [{lo:.3f}, {hi:.3f}] over {agg['runs']} seeds")
        if args.baseline is not None:
            agg = paired_over_seeds(load_run(args.baseline), [load_run(r) for r in args.runs])
            report["vs_baseline"] = {"baseline": str(args.baseline), **agg}
            lo, hi = agg["ci95"] or (float("nan"), float("nan"))
            print(f"max impulse vs {args.baseline}: IQM {agg['iqm']:+.3f} [{lo:+.3f}, {hi:+.3f}] "
                  f"N·s over {agg['runs']} seeds x {agg['directions']} directions: "
                  f"{agg['verdict']}")  # fmt: skip
    except ValueError as exc:
        return fail(PROG, str(exc))
    if args.out is not None:
        args.out.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
