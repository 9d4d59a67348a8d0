"""``pushbench compare``: several evaluation folders side by side (polar plot + table)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pushbench compare", description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="folders written by pushbench evaluate")
    parser.add_argument("--out", required=True, type=Path, help="where the comparison goes")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    from pushbench.baselines.plots import compare

    try:
        files = compare(args.runs, args.out)
    except ValueError as exc:
        print(f"pushbench compare: {exc}", file=sys.stderr)
        return 2
    print(files["md"].read_text(encoding="utf-8"))
    print("wrote " + ", ".join(str(p) for p in files.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
