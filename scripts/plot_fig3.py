"""The paper's Fig. 3 from simulation: the adaptive neutral absorbs a miscalibrated accelerometer.

Run: ``pushbench plot-fig3 --out DIR [--offset 0.8] [--duration 5] [--seed 0] [--warmup 5]``.
The standing robot (no pushes) carries an accelerometer whose x axis reads ``--offset`` m/s²
too high, so the filtered pitch settles at a wrong angle (≈ −asin(offset/g)). As in the
paper, the classifier starts (N_L,0 = 0) with the filter already running (``--warmup`` s
after reset). The figure shows the instability measure L and its adaptive neutral N_L over
the first seconds, and the deviation L − N_L that the classifier bounds: the neutral takes
the wrong angle as the new upright within about half a second, as the paper states. A third
curve starts filter and classifier together (no warm-up): then the offset reaches L only
through the filter's accelerometer time constant, which adds to β's. The script prints the
measured settling time of the neutral (to within 10 % of the final offset) and of the
deviation (below 10 % of that offset).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: files only, never a window
import matplotlib.pyplot as plt
import numpy as np

from pushbench.baselines.classifier import ClassifierParams
from pushbench.baselines.classifier_trace import classifier_trace
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.scripts.cli_support import ArgumentParser, out_folder

# The paper's Fig. 3 starts the neutral at N_L,0 = 0 with the filter already running: a robot
# switched on, its filter settled on the miscalibrated reading, then the classifier started.
# Started together from zero, the offset reaches L only through the filter's accelerometer
# time constant (δt/K11 ≈ 1 s), which then adds to β's (the "cold start" curve).
WARMUP_S = 5.0


def simulate(
    offset: float, duration: float, seed: int, imu_filter: str, warmup: float = 0.0
) -> dict[str, np.ndarray]:
    """Stand ``duration`` s with the accelerometer x offset; L, N_L, D and truth per step (rad),
    the classifier started after ``warmup`` s of filtering (see ``classifier_trace``)."""
    from pushbench.envs.push_env import PushRecoveryEnv
    from pushbench.envs.sensing.imu import ImuParams

    env = PushRecoveryEnv(
        motion="stand",
        disturbances="none",
        imu_filter=imu_filter,
        imu_params=ImuParams(acc_offset_error_mps2=(offset, 0.0, 0.0)),
    )
    trace, _ = classifier_trace(env, seed, duration, warmup)
    return {k: trace[k] for k in ("t", "L", "N", "D", "truth")}


def _settled(t: np.ndarray, x: np.ndarray, final: float) -> float:
    """First time after which ``x`` stays within 10 % of ``final`` (of ``|final|``)."""
    return _below(t, np.abs(x - final), 0.1 * abs(final))


def offset_response(
    offset: float, duration: float, seed: int, imu_filter: str, warmup: float = 0.0
) -> dict:
    """The offset's own effect: the run with the offset minus the same-seed run without it
    (same noise, same motion), so the settling times are not blurred by sensor noise."""
    rec = simulate(offset, duration, seed, imu_filter, warmup)
    ref = simulate(0.0, duration, seed, imu_filter, warmup)
    n = min(len(rec["t"]), len(ref["t"]))
    t = rec["t"][:n]
    dl = rec["L"][:n, 1] - ref["L"][:n, 1]
    dn = rec["N"][:n, 1] - ref["N"][:n, 1]
    final = float(np.mean(dl[t >= t[-1] - 0.5]))
    return {
        "rec": rec,
        "t": t,
        "dL": dl,
        "dN": dn,
        "final_offset_rad": final,
        "L_settling_s": _settled(t, dl, final),
        "neutral_settling_s": _settled(t, dn, final),
        "deviation_settling_s": _below(t, np.abs(dl - dn), 0.1 * abs(final)),
    }


def _below(t: np.ndarray, x: np.ndarray, level: float) -> float:
    """First time after which ``x`` stays at or below ``level``."""
    bad = np.flatnonzero(x > level)
    if not len(bad):
        return float(t[0])
    return float(t[bad[-1] + 1]) if bad[-1] + 1 < len(t) else float("nan")


FILTERS = (
    ("fixed_point", "the paper's fixed-point Kalman filter"),
    ("none", "unfiltered arcsin(a/g)"),
)


COLD = "fixed_point, cold start"


def make_figure(
    out_dir: Path,
    offset: float = 0.8,
    duration: float = 5.0,
    seed: int = 0,
    warmup: float = WARMUP_S,
) -> tuple[list[Path], dict[str, dict]]:
    res = {f: offset_response(offset, duration, seed, f, warmup) for f, _ in FILTERS}
    # The same filter without the warm-up: the offset reaches L only through the filter.
    res[COLD] = offset_response(offset, duration, seed, "fixed_point", 0.0)
    deg = np.degrees
    beta = ClassifierParams().beta
    fig, axes = plt.subplots(3, 1, figsize=(10.5, 9.5), sharex=True, constrained_layout=True)
    for ax, (filt, label) in zip(axes[:2], FILTERS, strict=True):
        r = res[filt]
        rec = r["rec"]
        t = rec["t"]
        ax.plot(
            t, deg(rec["L"][:, 1]), color="tab:blue", lw=1.1, label="instability measure L_pitch"
        )
        ax.plot(t, deg(rec["N"][:, 1]), color="tab:red", lw=2.0, label="adaptive neutral N_L,pitch")
        ax.plot(t, deg(rec["truth"][:, 1]), color="black", lw=0.9, ls=":", label="true pitch")
        ts = r["neutral_settling_s"]
        ax.axvline(ts, color="tab:red", ls="--", lw=0.8)
        ax.text(
            ts + 0.03,
            0.5 * deg(r["final_offset_rad"]),
            f"N_L within 10 % of the offset after {ts:.2f} s\n"
            f"(L itself after {r['L_settling_s']:.2f} s)",
            color="tab:red",
            fontsize=9,
        )
        ax.set_ylabel("pitch (deg)")
        ax.set_title(f"pitch from {label}", fontsize=10, loc="left")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8.5)
    ax = axes[2]
    curves = (*FILTERS, (COLD, "the fixed-point filter, classifier and filter started together"))
    for (filt, label), color in zip(curves, ("tab:blue", "tab:purple", "tab:green"), strict=True):
        r = res[filt]
        ts = r["neutral_settling_s"]
        ax.plot(
            r["t"], deg(r["dL"] - r["dN"]), color=color, lw=1.4, label=f"{label}, N_L {ts:.2f} s"
        )
    band = 0.1 * abs(deg(res["fixed_point"]["final_offset_rad"]))
    ax.axhspan(-band, band, color="tab:orange", alpha=0.18, label="±10 % of the offset")
    ax.set_ylabel("deviation L − N_L (deg)")
    ax.set_title(
        "the offset's part of the deviation (run with offset − same-seed run without)",
        fontsize=10,
        loc="left",
    )
    ax.set_xlabel("time after the classifier's start (s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8.5)
    fig.suptitle(
        f"Fig. 3 from simulation: standing robot, accelerometer x axis {offset:g} m/s² off\n"
        f"the adaptive neutral (β = {beta:g}, τ = {CONTROL_DT / beta:.2f} s) takes the wrong "
        f"angle as the new upright\n(classifier started after {warmup:g} s of filtering, "
        "as in the paper)",
        fontsize=11,
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / "fig3_adaptive_neutral.png", out_dir / "fig3_adaptive_neutral.pdf"]
    for p in paths:
        fig.savefig(p, dpi=130)
    plt.close(fig)
    return paths, {
        f: {k: v for k, v in r.items() if k.endswith("_s") or k.endswith("_rad")}
        for f, r in res.items()
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = ArgumentParser(prog="pushbench plot-fig3", description=__doc__)
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--offset", type=float, default=0.8, help="accelerometer x offset, m/s²")
    ap.add_argument("--duration", type=float, default=5.0, help="s")
    ap.add_argument(
        "--warmup",
        type=float,
        default=WARMUP_S,
        help="s of filtering before the classifier starts (the filter on since power-up)",
    )
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if not args.duration > 1.0:
        ap.error(f"--duration must be > 1 s, got {args.duration}")
    if out_folder("pushbench plot-fig3", args.out) is None:
        return 2
    if not args.warmup >= 0:
        ap.error(f"--warmup must be >= 0 s, got {args.warmup}")
    paths, res = make_figure(args.out, args.offset, args.duration, args.seed, args.warmup)
    for filt, label in (*FILTERS, (COLD, "the fixed-point filter, cold start (no warm-up)")):
        st = res[filt]
        print(
            f"{label}: offset in L_pitch {np.degrees(st['final_offset_rad']):.2f} deg; L within "
            f"10 % of it after {st['L_settling_s']:.2f} s, neutral N_L after "
            f"{st['neutral_settling_s']:.2f} s, deviation L - N_L below 10 % of it after "
            f"{st['deviation_settling_s']:.2f} s"
        )
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
