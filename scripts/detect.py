"""Replay an IMU log through the integer filter + classifier (the exported C's arithmetic).

Run: ``pushbench detect --log FILE --out DIR [--params FILE] [--units counts|si]
[--columns time=t,acc_x=ax,...] [--acc-zero Z] [--acc-scale S] [--gyro-zero Z] [--gyro-scale S]
[--adc-max N]``. The log format is :mod:`pushbench.baselines.imu_log`'s CSV; the sensor's
zeros (counts) and scales (counts per m/s², counts per rad/s) default to the parameters
file's calibration (``pushbench export-c --params``), else the nominal board. Writes
``DIR/detections.csv`` (per sample: time, the filter's raw state and in rad / rad/s, L, the
neutral, D, unstable, direction, score, intensity) and ``DIR/detections.png``, the paper's
Fig. 4 layout for the log.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from pushbench.baselines.c_export import build_detector, load_params, params_hash
from pushbench.baselines.imu_log import parse_column_map, read_log
from pushbench.baselines.integer_classifier import NEUTRAL_BITS, OUTPUT_FIELDS, RATIO_ONE
from pushbench.envs.sensing.imu_calibration import ImuCalibration
from pushbench.scripts.cli_support import ArgumentParser, out_folder

_CAL_OPTIONS = {
    "acc_zero": "acc_zero",
    "acc_scale": "acc_counts_per_mps2",
    "gyro_zero": "gyro_zero",
    "gyro_scale": "gyro_counts_per_radps",
    "adc_max": "adc_max",
}


def detect(
    log_path: Path,
    out_dir: Path,
    params: Path | None = None,
    units: str = "counts",
    columns: str | None = None,
    calibration_overrides: dict | None = None,
    time_tolerance: float = 0.5,
) -> dict:
    """Replay ``log_path``; write the CSV and the plot; return a summary."""
    filter_kwargs, clf_params = load_params(params)
    cal = filter_kwargs.get("calibration", ImuCalibration())
    if calibration_overrides:
        cal = replace(cal, **calibration_overrides)
    filter_kwargs["calibration"] = cal
    det = build_detector(filter_kwargs, clf_params)
    dt = det.filter.dt
    log = read_log(
        log_path,
        cal,
        units=units,
        columns=parse_column_map(columns),
        dt=dt,
        time_tolerance=time_tolerance,
    )
    out = det.replay(log.counts)
    col = {name: out[:, i] for i, name in enumerate(OUTPUT_FIELDS)}
    S = det.state_scale
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "detections.csv"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["# params_sha256", params_hash(det), "state_counts_per_rad", repr(S)])
        names = [n for n in OUTPUT_FIELDS if n != "status"]
        w.writerow(["time", *names, "roll", "pitch", "roll_rate", "pitch_rate", "direction_deg"])
        si = (
            np.column_stack(
                [col["phi_roll"], col["phi_pitch"], col["omega_roll"], col["omega_pitch"]]
            )
            / S
        )
        for i in range(len(log)):
            d = int(col["direction_cdeg"][i])
            w.writerow(
                [
                    repr(float(log.time[i])),
                    *(int(col[n][i]) for n in names),
                    *(f"{v:.9g}" for v in si[i]),
                    "" if d < 0 else f"{d / 100:.2f}",
                ]
            )
    unstable = col["unstable"].astype(bool)
    onsets = np.flatnonzero(unstable & ~np.concatenate([[False], unstable[:-1]]))
    rec = {
        "t": log.time,
        "att": si[:, :2],
        "L": np.column_stack([col["L_roll"], col["L_pitch"]]) / S,
        "N": np.column_stack([col["neutral_roll"], col["neutral_pitch"]]) / (S * 2**NEUTRAL_BITS),
        "D": np.column_stack([col["D_roll"], col["D_pitch"]]) / S,
        "alarm": unstable,
        "pushes": _pushes(log.comments),
    }
    from pushbench.baselines.instability_figure import draw_instability_figure, plt

    fig = draw_instability_figure(
        rec,
        clf_params,
        f"{log_path.name}: integer filter + classifier ({len(log)} samples, "
        f"{len(onsets)} alarm onsets)",
    )
    png = out_dir / "detections.png"
    fig.savefig(png, dpi=130)
    plt.close(fig)
    return {
        "samples": len(log),
        "unstable_samples": int(unstable.sum()),
        "onsets_s": [float(log.time[i]) for i in onsets],
        "max_score": float(col["score"].max()) / RATIO_ONE,
        "csv": csv_path,
        "plot": png,
        "params_sha256": params_hash(det),
    }


def _pushes(comments: Sequence[str]) -> list[tuple[float, float, float, float]]:
    """(start, end, direction, impulse) of the ``event: type=push ...`` header comments
    that ``record-log`` writes, to shade them in the plot (a robot log has none)."""
    out = []
    for c in comments:
        if not c.startswith("event:"):
            continue
        kv = dict(item.partition("=")[::2] for item in c[len("event:") :].split())
        if kv.get("type") == "push":
            try:
                out.append(
                    tuple(
                        float(kv[k]) for k in ("start_time", "end_time", "direction_deg", "impulse")
                    )
                )
            except (KeyError, ValueError):
                continue  # a comment, not data: an incomplete one is just not drawn
    return out  # type: ignore[return-value]


def main(argv: Sequence[str] | None = None) -> int:
    ap = ArgumentParser(prog="pushbench detect", description=__doc__)
    ap.add_argument("--log", type=Path, required=True, help="IMU log CSV")
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--params", type=Path, default=None, help="parameters JSON (export-c's)")
    ap.add_argument("--units", choices=("counts", "si"), default="counts")
    ap.add_argument("--columns", default=None, help="column map NAME=HEADER,... ")
    ap.add_argument("--acc-zero", type=float, default=None, help="accelerometer zero, counts")
    ap.add_argument("--acc-scale", type=float, default=None, help="counts per m/s²")
    ap.add_argument("--gyro-zero", type=float, default=None, help="gyro zero, counts")
    ap.add_argument("--gyro-scale", type=float, default=None, help="counts per rad/s")
    ap.add_argument("--adc-max", type=int, default=None, help="largest ADC count")
    ap.add_argument("--time-tolerance", type=float, default=0.5, help="allowed dt jitter")
    args = ap.parse_args(argv)
    if out_folder("pushbench detect", args.out) is None:
        return 2
    overrides = {
        field: getattr(args, opt)
        for opt, field in _CAL_OPTIONS.items()
        if getattr(args, opt) is not None
    }
    try:
        s = detect(
            args.log,
            args.out,
            args.params,
            args.units,
            args.columns,
            overrides,
            args.time_tolerance,
        )
    except ValueError as exc:
        ap.error(str(exc))
    onsets = ", ".join(f"{t:.2f}" for t in s["onsets_s"][:10]) or "none"
    print(
        f"{s['samples']} samples; unstable on {s['unstable_samples']}; alarm onsets (s): "
        f"{onsets}{' ...' if len(s['onsets_s']) > 10 else ''}; max score {s['max_score']:.3f}"
    )
    print(f"params sha256 {s['params_sha256']}")
    print(s["csv"])
    print(s["plot"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
