"""Write the integer filter + classifier as a C99 module (``pushbench_detector.h`` / ``.c``).

Run: ``pushbench export-c --out DIR [--params FILE] [--filter fixed_point|fixed_point_bias]``.
Without ``--params`` the module has the package's current defaults (filter Q/R, calibration,
tuned classifier bounds), read from the Python objects; the parameters file format is
:func:`pushbench.baselines.c_export.load_params`'s. ``--filter fixed_point_bias`` exports the
integer filter with a gyro-bias state per axis instead of the paper's (over the file's
``filter.kind``). The same parameters give the same files; both carry the parameters'
SHA-256, printed here.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from pushbench.baselines.c_export import DETECTOR_FILTERS, export_c
from pushbench.scripts.cli_support import ArgumentParser, out_folder


def main(argv: Sequence[str] | None = None) -> int:
    ap = ArgumentParser(prog="pushbench export-c", description=__doc__)
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--params", type=Path, default=None, help="parameters JSON")
    ap.add_argument(
        "--filter",
        choices=DETECTOR_FILTERS,
        default=None,
        help="integer filter (default: the params file's filter.kind, else fixed_point)",
    )
    args = ap.parse_args(argv)
    if out_folder("pushbench export-c", args.out) is None:
        return 2
    try:
        paths, digest = export_c(args.out, args.params, args.filter)
    except ValueError as exc:
        ap.error(str(exc))
    print(f"params sha256 {digest}")
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
