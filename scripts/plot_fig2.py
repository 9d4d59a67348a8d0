"""The paper's Fig. 2 from simulation: accelerometer-only and gyro-only angles vs the filter.

Run: ``pushbench plot-fig2 --out DIR [--duration 12] [--seed 0]``. Left column: the
accelerometer angle (dashed, "very noisy") against the integer Kalman filter (solid); right
column: the integrated gyro (dashed, drifting) against the same filter; the thin line is
MuJoCo's ground truth, which the paper could not show. One row per axis (roll, pitch). The
data come from :func:`pushbench.envs.sensing.recording.record` with the default IMU, so
the figure and the report describe the same run.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: files only, never a window
import matplotlib.pyplot as plt
import numpy as np

from pushbench.envs.sensing.recording import (
    ACC_ONLY,
    AXES,
    GYRO_ONLY,
    INTEGER_INT,
    WALK_COMMAND,
    record,
    run_all,
)
from pushbench.scripts.cli_support import ArgumentParser, out_folder

FILTER_COLOR = "tab:blue"
RAW_COLORS = ("tab:red", "tab:orange")  # accelerometer, gyro
TRUTH_COLOR = "black"


def make_figure(out_dir: Path, duration: float = 12.0, seed: int = 0) -> list[Path]:
    """Simulate ``duration`` s of walking, draw the figure, write PNG and PDF into ``out_dir``."""
    rec = record(duration, seed, "walk", WALK_COMMAND)
    est = run_all(rec)
    t = rec.t
    truth = np.degrees(rec.truth[:, :2])
    filt = np.degrees(est[INTEGER_INT][0])
    sources = (
        (np.degrees(est[ACC_ONLY][0]), "accelerometer only, arcsin(a/g)"),
        (np.degrees(est[GYRO_ONLY][0]), "gyro integrated"),
    )
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True, constrained_layout=True)
    for row, axis_name in enumerate(AXES):
        for col, (raw, raw_label) in enumerate(sources):
            ax = axes[row, col]
            ax.plot(t, raw[:, row], "--", color=RAW_COLORS[col], lw=0.9, label=raw_label)
            ax.plot(t, filt[:, row], "-", color=FILTER_COLOR, lw=1.8, label="integer Kalman filter")
            ax.plot(t, truth[:, row], "-", color=TRUTH_COLOR, lw=0.7, label="MuJoCo ground truth")
            ax.set_ylabel(f"{axis_name} (deg)")
            ax.grid(alpha=0.3)
            if col == 0:
                # Foot impacts spike the accelerometer angle to ±90° (clipped arcsin); a view
                # scaled to the 95th percentile keeps the filter and the truth legible.
                span = 1.1 * max(
                    np.percentile(np.abs(raw[:, row]), 95), np.max(np.abs(filt[:, row]))
                )
                off = int(np.sum(np.abs(raw[:, row]) > span))
                ax.set_ylim(-span, span)
                ax.text(
                    0.99,
                    0.02,
                    f"{off} accelerometer samples beyond ±{span:.0f}° not shown",
                    transform=ax.transAxes,
                    ha="right",
                    va="bottom",
                    fontsize=8,
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
                )
            if row == 0:
                ax.set_title(
                    "left: orientation from accelerometers (dashed) vs filter (solid)"
                    if col == 0
                    else "right: orientation from gyroscopes (dashed) vs filter (solid)",
                    fontsize=10,
                )
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    handles = [h for col in (0, 1) for h in axes[0, col].get_lines()[:1]]
    handles += axes[0, 0].get_lines()[1:]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=9, frameon=False)
    vx = WALK_COMMAND[0]
    fig.suptitle(
        f"Radkhah et al. (CLAWAR 2010), Fig. 2, reproduced in simulation: walking at "
        f"{vx:g} m/s, 10-bit IMU model, seed {seed}"
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / "fig2_sensor_chain.png", out_dir / "fig2_sensor_chain.pdf"]
    fig.savefig(paths[0], dpi=150)
    fig.savefig(paths[1])
    plt.close(fig)
    return paths


def main(argv: list[str] | None = None) -> int:
    """Write the figure and print its paths."""
    parser = ArgumentParser(prog="pushbench plot-fig2", description=__doc__)
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--duration", type=float, default=12.0, help="seconds of walking")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if not args.duration > 0:
        parser.error(f"--duration must be > 0 s, got {args.duration}")
    if out_folder("pushbench plot-fig2", args.out) is None:
        return 2
    for path in make_figure(args.out, args.duration, args.seed):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
