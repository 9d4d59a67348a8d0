"""Choose the Kalman filter's Q and R against MuJoCo's ground truth, on the training split only.

Run: ``pushbench tune-filter [--walk 16 --stand 6 --kick 6 --push 32] [--cache runs/tune_cache]
[--per-axis] [--plot runs/figs] [--filter fixed_point_bias]``.

The paper determines Q and R "experimentally" (§2.3); this is that experiment.

1. **Record once.** Open-loop episodes (zero actions, no reaction) of the training suites —
   walking at the commands of ``train-undisturbed-v0``, standing, kicking, and the pushed
   episodes of ``train-push-v0`` — each step MuJoCo's IMU-site specific force and body
   rates (SI, before the ADC) and the true attitude. Cached under ``--cache``; the evaluation
   suites are never run.
2. **Digitise offline** with :class:`~pushbench.envs.sensing.imu.ImuModel` (the benchmark's default
   IMU, per-unit calibration residuals included, one unit per episode seeded from the
   episode's seed), so the filter is tuned for the sensor it will see.
3. **Optimise offline.** The steady-state filter is linear time-invariant, so its angle and
   rate for any (Q, R) are two ``scipy.signal.lfilter`` passes over the counts (the integer
   filter differs from it by its proven rounding bound, ≈ 0.02°). ``scipy.optimize.
   differential_evolution`` (global, seeded) then polishing minimises the angle RMSE (roll
   and pitch together) over the samples while upright (|true angle| ≤ 20°, the paper's
   relevant interval, before any fall), every group (walk, stand, kick, push) weighted
   alike so that calm walking does not set the filter alone. Only ratios of Q and R change
   the gain, so R_ωω stays at the gyro's noise and the three others are searched
   (log-scale). A candidate whose filtered rate lags the truth during pushes by more than the
   current defaults' lag (+ ``--lag-slack-ms``) is penalised out (10° of RMSE per ms): a
   filter that smooths the angle but delays the fall signal is worse for this benchmark.
4. **Check** the chosen Q and R with the real integer filter (``gain="paper"``, the env's)
   on the same counts, and print the block to paste into ``envs/sensing/kalman_gain.py`` with the
   figures before (current defaults) and after.

The library (recording, digitising, the offline filter, scoring, the optimiser and the checks)
is :mod:`pushbench.baselines.filter_tuning`; this command parses the arguments and prints.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pushbench.baselines.filter_tuning import (
    BIAS_LOG_BOUNDS,
    CALIBRATED_IMU,
    CHECK_RUNS,
    CHECK_UNITS,
    FILTERS,
    GROUPS,
    HAND_PICKED,
    LOG_BOUNDS,
    MAX_ANGLE_RAD,
    MAX_LAG_STEPS,
    PUSH_SUITE,
    PUSH_WINDOW_S,
    SKIP_S,
    UNDISTURBED_SUITE,
    Episode,
    Measured,
    Outputs,
    Score,
    accuracy_check,
    bias_dare_gain,
    dare_gain,
    detection_figures,
    digitise,
    gain,
    integer_filter,
    integer_outputs,
    lag_ms,
    linear_filter,
    linear_outputs,
    load_episodes,
    neutral_settle_s,
    optimise,
    record,
    record_episode,
    save_episodes,
    score,
    score_outputs,
    select_jobs,
    transfer_functions,
)
from pushbench.baselines.filter_tuning.data import _cache_path
from pushbench.baselines.filter_tuning.linear import _apply, _bias_params_to_qr, _params_to_qr
from pushbench.envs.sensing.bias_filter import bias_gain_for
from pushbench.envs.sensing.kalman_gain import (
    DEFAULT_BIAS_Q,
    DEFAULT_BIAS_R,
    DEFAULT_DT,
    DEFAULT_Q,
    DEFAULT_R,
    attitude_gain,
)

# The library moved to baselines/filter_tuning/; its names stay importable from here.
__all__ = [
    "BIAS_LOG_BOUNDS",
    "CALIBRATED_IMU",
    "CHECK_RUNS",
    "CHECK_UNITS",
    "FILTERS",
    "GROUPS",
    "HAND_PICKED",
    "LOG_BOUNDS",
    "MAX_ANGLE_RAD",
    "MAX_LAG_STEPS",
    "PUSH_SUITE",
    "PUSH_WINDOW_S",
    "SKIP_S",
    "UNDISTURBED_SUITE",
    "Episode",
    "Measured",
    "Outputs",
    "Score",
    "_apply",
    "_bias_params_to_qr",
    "_cache_path",
    "_params_to_qr",
    "accuracy_check",
    "bias_dare_gain",
    "dare_gain",
    "detection_figures",
    "digitise",
    "format_check",
    "format_scores",
    "gain",
    "integer_filter",
    "integer_outputs",
    "lag_ms",
    "linear_filter",
    "linear_outputs",
    "load_episodes",
    "main",
    "neutral_settle_s",
    "optimise",
    "plot",
    "record",
    "record_episode",
    "save_episodes",
    "score",
    "score_outputs",
    "select_jobs",
    "transfer_functions",
    "tune_bias_filter",
]


# ----------------------------------------------------------------------------- output
def _fmt_matrix(M: NDArray[np.float64]) -> str:
    return f"np.diag([{M[0, 0]:.3g}, {M[1, 1]:.3g}])"


def format_scores(rows: dict[str, Score]) -> str:
    groups = [g for g in GROUPS if any(g in s.by_group for s in rows.values())]
    head = (
        "| filter | RMSE (groups alike) | "
        + " | ".join(groups)
        + " | roll / pitch | mean err roll / pitch | rate lag in pushes | angle lag in pushes "
        "| rate RMSE in pushes |"
    )
    lines = [head, "|---|" + "---:|" * (len(groups) + 6)]
    for name, s in rows.items():
        cells = [f"{s.by_group.get(g, math.nan):.3f}°" for g in groups]
        lines.append(
            f"| {name} | {s.rmse:.3f}° | "
            + " | ".join(cells)
            + f" | {s.by_axis[0]:.3f}° / {s.by_axis[1]:.3f}° "
            f"| {s.mean_error[0]:+.3f}° / {s.mean_error[1]:+.3f}° "
            f"| {s.rate_lag_ms:.2f} ms | {s.angle_lag_ms:.1f} ms | {s.rate_rmse_push:.2f} °/s |"
        )
    return "\n".join(lines)


def format_check(rows: list[dict]) -> str:
    """Mean over seeds per run, unit and filter."""
    keys = list(dict.fromkeys((r["run"], r["unit"], r["filter"]) for r in rows))
    lines = [
        "| run | IMU | filter | RMSE roll+pitch (°, mean over seeds) | per seed | "
        "mean err roll / pitch (°) | RMSE without the unit's acc offset (°) | fell |",
        "|---|---|---|---:|---|---|---:|---|",
    ]
    for run, unit, filt in keys:
        sel = [r for r in rows if (r["run"], r["unit"], r["filter"]) == (run, unit, filt)]
        rm = [r["rmse"] for r in sel]
        me = np.mean([r["mean"] for r in sel], axis=0)
        lines.append(
            f"| {run} | {unit} | {filt} | {np.mean(rm):.3f} | "
            + " / ".join(f"{v:.2f}" for v in rm)
            + f" | {me[0]:+.3f} / {me[1]:+.3f} "
            f"| {np.mean([r['rmse_no_offset'] for r in sel]):.3f} | {sum(r['fell'] for r in sel)} |"
        )
    return "\n".join(lines)


def plot(out_dir: Path, data: Sequence[Measured], candidates: dict[str, NDArray]) -> Path:
    """Before/after: the pitch error of one walking and one pushed episode per candidate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    picks = [next(m for m in data if m.group == g) for g in ("walk", "push") if any(
        m.group == g for m in data)]  # fmt: skip
    fig, axes = plt.subplots(len(picks), 1, figsize=(11, 3.2 * len(picks)), squeeze=False)
    for ax, m in zip(axes[:, 0], picks, strict=True):
        t = DEFAULT_DT * np.arange(1, len(m.truth) + 1)
        ax.plot(t, np.degrees(m.truth[:, 1]), color="black", lw=0.8, label="true pitch")
        for (name, K), color in zip(candidates.items(), ("tab:red", "tab:blue"), strict=False):
            angle, _ = linear_filter(K, m.z_angle[:, 1], m.z_rate[:, 1])
            ax.plot(t, np.degrees(angle), color=color, lw=1.0, label=f"filter, {name}")
        ax.set_title(f"{m.group} episode (training split)", fontsize=10, loc="left")
        ax.set_ylabel("pitch (deg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "tune_filter_before_after.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _fmt_diag(M: NDArray[np.float64]) -> str:
    return "np.diag([" + ", ".join(f"{M[i, i]:.3g}" for i in range(len(M))) + "])"


def tune_bias_filter(
    args: argparse.Namespace, episodes: Sequence[Episode], data: Sequence[Measured]
) -> None:
    """``--filter fixed_point_bias``: tune the bias filter's Q_ΦΦ, Q_ωω, Q_ββ and R_ΦΦ on the
    same episodes and objective, the push rate lag limited by the paper filter's (+ slack);
    print the figures beside the paper filter's and the block for ``DEFAULT_BIAS_Q/R``."""
    K_paper = attitude_gain(DEFAULT_DT, DEFAULT_Q, DEFAULT_R).K
    max_lag = score(data, K_paper).rate_lag_ms + args.lag_slack_ms
    t1 = time.perf_counter()
    Q, R, calls = optimise(data, DEFAULT_BIAS_Q, DEFAULT_BIAS_R, max_lag_ms=max_lag, seed=args.seed)
    print(
        f"Optimiser (bias filter): differential evolution + Nelder–Mead over "
        f"log10(Q_ΦΦ, Q_ωω, Q_ββ, R_ΦΦ), {calls} evaluations in {time.perf_counter() - t1:.1f} "
        f"s; push rate lag limit {max_lag:.2f} ms.\n"
    )
    K = bias_gain_for(DEFAULT_DT, Q, R)
    rows = {
        "bias filter, current defaults (linear)": score(
            data, bias_gain_for(DEFAULT_DT, None, None)
        ),
        "bias filter, tuned (linear)": score(data, K),
    }
    int_outputs = {
        "paper filter, its defaults": integer_outputs(data, DEFAULT_Q, DEFAULT_R),
        "bias filter, current defaults": integer_outputs(data, DEFAULT_BIAS_Q, DEFAULT_BIAS_R),
        "bias filter, tuned": integer_outputs(data, Q, R),
    }
    for name, out in int_outputs.items():
        rows[f"{name} (integer filter)"] = score_outputs(data, out)
    print(format_scores(rows), "\n")
    print("Detection on the same training episodes, default classifier bounds:\n")
    for name, out in int_outputs.items():
        m = detection_figures(episodes, out)
        print(
            f"- {name}: {100 * m['tpr']:.1f} % of falls detected, median lead "
            f"{1000 * m['lead']:.0f} ms, {m['fa']:.3f} false alarms/min undisturbed"
        )
    print(f"\ntuned: K = {np.round(K, 6).tolist()}")
    print("\nPaste into envs/sensing/kalman_gain.py:\n")
    print(f"DEFAULT_BIAS_Q: NDArray[np.float64] = {_fmt_diag(Q)}")
    print(f"DEFAULT_BIAS_R: NDArray[np.float64] = {_fmt_diag(R)}\n")
    if args.check_seeds:
        cands = {
            "paper filter": (DEFAULT_Q, DEFAULT_R),
            "bias filter, current defaults": (DEFAULT_BIAS_Q, DEFAULT_BIAS_R),
            "bias filter, tuned now": (Q, R),
        }
        rows_c = accuracy_check(cands, args.check_seeds, args.check_duration)
        print(
            f"Held-out check (not used for tuning): integer filters, seeds {args.check_seeds}, "
            f"{args.check_duration:g} s, t ≥ 2 s\n"
        )
        print(format_check(rows_c), "\n")


def _parser() -> argparse.ArgumentParser:
    """The command's arguments."""
    ap = argparse.ArgumentParser(prog="pushbench tune-filter", description=__doc__.splitlines()[0])
    ap.add_argument("--walk", type=int, default=16, help="walking episodes (train-undisturbed)")
    ap.add_argument("--stand", type=int, default=6, help="standing episodes (train-undisturbed)")
    ap.add_argument("--kick", type=int, default=6, help="kicking episodes (train-undisturbed)")
    ap.add_argument("--push", type=int, default=32, help="pushed episodes (train-push)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--cache", type=Path, default=Path("runs/tune_cache"), help="cache folder")
    ap.add_argument("--lag-slack-ms", type=float, default=0.5,
                    help="allowed push rate lag beyond the current defaults' (ms)")  # fmt: skip
    ap.add_argument("--per-axis", action="store_true", help="also tune roll and pitch apart")
    ap.add_argument("--seed", type=int, default=0, help="seed of the optimiser")
    ap.add_argument(
        "--check-seeds",
        type=int,
        nargs="*",
        default=[],
        help="held-out check: sensor-report runs with these seeds, e.g. 7 8 9",
    )
    ap.add_argument("--check-duration", type=float, default=60.0, help="s per check run")
    ap.add_argument("--plot", type=Path, default=None, help="folder for the before/after PNG")
    ap.add_argument(
        "--filter",
        choices=FILTERS,
        default="fixed_point",
        help="the filter to tune: the paper's (default) or the one with a gyro-bias state",
    )
    return ap


def tune_paper_filter(
    args: argparse.Namespace, episodes: Sequence[Episode], data: Sequence[Measured]
) -> None:
    """The default ``--filter fixed_point``: tune the paper filter's Q_ΦΦ, Q_ωω and R_ΦΦ (and
    per axis with ``--per-axis``); print the figures before and after, the detection, the
    Fig. 3 settling times, the paste block, the held-out check and the plot."""
    K0 = attitude_gain(DEFAULT_DT, DEFAULT_Q, DEFAULT_R).K
    base = score(data, K0)
    max_lag = base.rate_lag_ms + args.lag_slack_ms
    t1 = time.perf_counter()
    Q, R, calls = optimise(data, max_lag_ms=max_lag, seed=args.seed)
    K = attitude_gain(DEFAULT_DT, Q, R).K
    t_opt = time.perf_counter() - t1
    rows = {"current defaults (linear)": base, "tuned (linear)": score(data, K)}
    per_axis = None
    if args.per_axis:
        per_axis = [optimise(data, axes=(ax,), max_lag_ms=max_lag, seed=args.seed) for ax in (0, 1)]
        Ks = [attitude_gain(DEFAULT_DT, q, r).K for q, r, _ in per_axis]
        rows["tuned per axis (linear)"] = score(data, Ks)
    int_outputs = {
        "hand-picked (before tuning)": integer_outputs(data, *HAND_PICKED),
        "current defaults": integer_outputs(data, DEFAULT_Q, DEFAULT_R),
        "tuned": integer_outputs(data, Q, R),
    }
    for name, out in int_outputs.items():
        rows[f"{name} (integer filter)"] = score_outputs(data, out)
    print(
        f"Optimiser: differential evolution + Nelder–Mead, {calls} evaluations in {t_opt:.1f} s; "
        f"push rate lag limit {max_lag:.2f} ms (current {base.rate_lag_ms:.2f} ms + "
        f"{args.lag_slack_ms:g}).\n"
    )
    print(format_scores(rows), "\n")
    print("Detection on the same training episodes, default classifier bounds (tune-classifier's")
    print("scoring rule; the recording is open loop, so every filter sees the same falls):\n")
    for name, out in int_outputs.items():
        m = detection_figures(episodes, out)
        print(
            f"- {name}: {100 * m['tpr']:.1f} % of falls detected, median lead "
            f"{1000 * m['lead']:.0f} ms, {m['fa']:.3f} false alarms/min undisturbed"
        )
    print()
    if per_axis is not None:
        for ax, (q, r, _) in zip(("roll", "pitch"), per_axis, strict=True):
            print(f"per axis, {ax}: Q = {_fmt_matrix(q)}, R = {_fmt_matrix(r)}")
        print()
    from pushbench.baselines.classifier import ClassifierParams

    params = ClassifierParams()
    for name, gain_ in (("current defaults", K0), ("tuned", K)):
        ts_angle, ts_n = neutral_settle_s(
            gain_, params.beta, params.alpha_phi[1], params.alpha_omega[1]
        )
        print(
            f"{name}: K = {np.round(gain_, 6).tolist()}, accelerometer time constant "
            f"δt/K11 = {DEFAULT_DT / gain_[0, 0]:.2f} s; noise-free Fig. 3 (offset from the "
            f"zero start, pitch): angle within 10 % after {ts_angle:.2f} s, neutral (β = "
            f"{params.beta:g}) after {ts_n:.2f} s"
        )
    print("\nPaste into envs/sensing/kalman_gain.py:\n")
    print(f"DEFAULT_Q: NDArray[np.float64] = {_fmt_matrix(Q)}")
    print(f"DEFAULT_R: NDArray[np.float64] = {_fmt_matrix(R)}\n")
    if args.check_seeds:
        cands = {
            "hand-picked (before tuning)": HAND_PICKED,
            "current defaults": (DEFAULT_Q, DEFAULT_R),
            "tuned now": (Q, R),
        }
        rows_c = accuracy_check(cands, args.check_seeds, args.check_duration)
        print(
            f"Held-out check (not used for tuning): integer filter, seeds {args.check_seeds}, "
            f"{args.check_duration:g} s, t ≥ 2 s\n"
        )
        print(format_check(rows_c), "\n")
    if args.plot is not None:
        K_hand = attitude_gain(DEFAULT_DT, *HAND_PICKED).K
        print(plot(args.plot, data, {"hand-picked (before tuning)": K_hand, "tuned": K}))


def main(argv: list[str] | None = None) -> int:
    """Record (or load), optimise, print the figures and the paste block."""
    ap = _parser()
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers must be >= 1, got {args.workers}")
    if not args.lag_slack_ms >= 0:
        ap.error(f"--lag-slack-ms must be >= 0, got {args.lag_slack_ms}")

    t0 = time.perf_counter()
    jobs = select_jobs(args.walk, args.stand, args.kick, args.push)
    if not jobs:
        ap.error("no episodes selected")
    episodes, cached = record(jobs, args.cache, args.workers)
    t_rec = time.perf_counter() - t0
    data = digitise(episodes)
    n_scored = sum(int(m.scored.sum()) for m in data)
    counts = {g: sum(m.group == g for m in data) for g in GROUPS}
    print(
        f"## tune-filter: {len(data)} training episodes {counts}, {n_scored} scored samples, "
        f"{'from cache' if cached else 'simulated'} in {t_rec:.1f} s\n"
    )
    if args.filter == "fixed_point_bias":
        tune_bias_filter(args, episodes, data)
        print(f"(tune-filter took {time.perf_counter() - t0:.1f} s)")
        return 0
    tune_paper_filter(args, episodes, data)
    print(f"(tune-filter took {time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
