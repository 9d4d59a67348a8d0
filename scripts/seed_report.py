"""``pushbench seed-report RUN [RUN ...]``: one learned agent over its training seeds.

Each ``RUN`` is an evaluation folder (``pushbench evaluate ... --bisect``) of the same agent
trained with another seed, on the same suite. Prints, and with ``--out`` writes as JSON, the
interquartile mean over the seeds with its stratified-bootstrap 95 % interval (rliable's
aggregate, :func:`pushbench.baselines.comparison.iqm_over_seeds`) of the bisection max
impulse (the 8 push directions are the tasks) and of the survival rate.

    pushbench seed-report runs/res-s0 runs/res-s1 runs/res-s2 --out runs/res-seeds.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from pushbench.scripts.cli_support import ArgumentParser, fail, out_file

PROG = "pushbench seed-report"
KEYS = (
    ("max impulse N·s (bisection)", "max_impulse_bisection_by_direction"),
    ("survival", "survival_rate"),
)


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog=PROG, description=__doc__)
    p.add_argument("runs", nargs="+", type=Path, help="evaluation folders, one per seed")
    p.add_argument("--out", type=Path, default=None, help="JSON file to write")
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
    except ValueError as exc:
        return fail(PROG, str(exc))
    if args.out is not None:
        args.out.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
