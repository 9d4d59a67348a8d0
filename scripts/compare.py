"""``pushbench compare``: evaluation folders side by side, with paired differences.

The first folder is the baseline: every other run is compared with it *paired*, on the same
episodes (survival: paired bootstrap and exact McNemar test) and the same bisection samples
(max impulse: stratified paired bootstrap), and called better, worse or no detectable
difference by its 95 % interval. Writes ``headline.txt``, ``paired.json``,
``comparison.md`` / ``.csv`` (every figure, per direction) and ``comparison_polar.png``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from pushbench.scripts.cli_support import ArgumentParser, fail, out_folder

PROG = "pushbench compare"


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog=PROG, description=__doc__)
    parser.add_argument(
        "runs", nargs="+", type=Path, help="folders written by pushbench evaluate (baseline first)"
    )
    parser.add_argument("--out", required=True, type=Path, help="where the comparison goes")
    args = parser.parse_args(argv)
    from pushbench.baselines.comparison import (
        headline_rows,
        headline_text,
        load_run,
        paired,
        paired_lines,
    )
    from pushbench.baselines.evaluation.plots import compare

    try:
        runs = [load_run(r) for r in args.runs]
        results = [paired(runs[0], r) for r in runs[1:]]
    except ValueError as exc:
        return fail(PROG, str(exc))
    if out_folder(PROG, args.out) is None:
        return 2
    files = compare(args.runs, args.out)
    first = runs[0].label
    table = headline_text(headline_rows(runs), "no reflex" if first == "no-reflex" else first)
    (args.out / "headline.txt").write_text(table, encoding="utf-8")
    (args.out / "paired.json").write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    print(table)
    for res in results:
        print("\n".join(paired_lines(res)))
    written = [args.out / "headline.txt", args.out / "paired.json", *files.values()]
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
