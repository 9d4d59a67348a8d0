"""Sensor-chain report: every attitude estimator against MuJoCo's ground truth (paper §2, Fig. 2).

Run: ``pushbench sensor-report [--duration 60] [--seed 0]``. Simulates walking, standing and
kicking, digitises the MuJoCo accelerometer and gyro with
:class:`~pushbench.envs.sensing.imu.ImuModel` every control step, runs the integer Kalman
filter (both gain forms), the integer filter with a gyro-bias state (both forms), the float64
filter (exact arcsin), the accelerometer-only and the gyro-only estimators and, with the
optional ``ahrs`` package, its Mahony, Madgwick and complementary filters on the *same*
counts, and prints Markdown tables of their errors against
:func:`~pushbench.envs.sensing.imu.attitude_ground_truth`.

Conventions, so that every estimator is judged alike:

* The filters decode with what the robot *believes* (``ImuParams.nominal_calibration()``),
  never with the unit's realised errors: those are what the estimators must survive.
* Every estimator starts from angle 0 and rate 0. That is the ground truth at reset (the home
  keyframe holds the trunk upright; the report prints the truth at t = 0 to show it), so no
  estimator gets a head start, and the gyro integrator's error is drift alone. Starting from
  the first accelerometer reading instead would inject that sample's foot-impact noise.
* Sample ``k`` is read after control step ``k + 1``; MuJoCo's sensors, ``site_xmat`` and the
  site velocity then all describe the state at the start of the last physics substep, so
  counts and truth belong to the same instant (see ``MujocoImuReader.read``).
* Rates are compared with the true *body* rates of the IMU site (what an ideal gyro reads).

Exit status 1 if a walking target of the issue fails for the first walking command.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from pushbench.envs.sensing.ahrs_peers import ahrs_available, peer_angles
from pushbench.envs.sensing.fixed_point_filter import gain_for
from pushbench.envs.sensing.imu import ImuParams
from pushbench.envs.sensing.kalman_gain import DEFAULT_DT
from pushbench.envs.sensing.recording import (
    ACC_ONLY,
    BIAS_PAPER,
    ESTIMATORS,
    FLOAT,
    GYRO_ONLY,
    INTEGER_FILTERS,
    WALK_COMMAND,
    Recording,
    UnitCounts,
    record,
    run_all,
    run_estimator,
)
from pushbench.envs.sensing.reference_filters import FloatKalmanFilter
from pushbench.scripts.cli_support import ArgumentParser

EXTRA_WALK_VX = (0.2,)
MISCALIBRATED_OFFSET_MPS2 = (0.5, -0.5, 0.0)
GYRO_WINDOWS_S = ((0.0, 10.0), (10.0, 30.0), (30.0, 60.0))
# Standing statistics skip the filters' convergence from the zero start onto the unit's
# biased reading: after six accelerometer time constants δt/K11 (≈ 1 s each for the default
# gain) less than e^-6 (0.25 %) of the initial error is left.
SETTLE_S = round(6.0 * DEFAULT_DT / gain_for(DEFAULT_DT, None, None)[0, 0], 1)

# The issue's targets for walking.
MAX_INTEGER_VS_FLOAT_DEG = 0.5
MAX_INTEGER_RMSE_DEG = 2.0
MIN_ACC_OVER_INTEGER_RMSE = 3.0


# --------------------------------------------------------------------------- statistics


@dataclass(frozen=True)
class ErrorStats:
    """Per-axis (roll, pitch) error statistics in degrees (rates in °/s)."""

    rmse: NDArray[np.float64]
    max_abs: NDArray[np.float64]
    mean: NDArray[np.float64]
    std: NDArray[np.float64]
    rate_rmse: NDArray[np.float64]


def error_stats(
    angle: NDArray[np.float64], rate: NDArray[np.float64], truth: NDArray[np.float64]
) -> ErrorStats:
    """Errors of (T, 2) angle/rate estimates against the (T, 4) ground truth."""
    e = np.degrees(angle - truth[:, :2])
    er = np.degrees(rate - truth[:, 2:])
    return ErrorStats(
        rmse=np.sqrt(np.mean(e**2, axis=0)),
        max_abs=np.max(np.abs(e), axis=0),
        mean=np.mean(e, axis=0),
        std=np.std(e, axis=0),
        rate_rmse=np.sqrt(np.mean(er**2, axis=0)),
    )


def window_rmse(
    t: NDArray[np.float64],
    angle: NDArray[np.float64],
    truth: NDArray[np.float64],
    windows: Sequence[tuple[float, float]],
) -> list[tuple[tuple[float, float], NDArray[np.float64]]]:
    """Angle RMSE (deg, per axis) over each time window that holds samples."""
    out = []
    for lo, hi in windows:
        sel = (t >= lo) & (t < hi)
        if sel.any():
            e = np.degrees(angle[sel] - truth[sel, :2])
            out.append(((lo, hi), np.sqrt(np.mean(e**2, axis=0))))
    return out


@dataclass(frozen=True)
class Target:
    """One pass/fail line of the issue."""

    name: str
    passed: bool
    detail: str


@dataclass
class WalkResult:
    """Everything the walking section prints."""

    command: tuple[float, float, float]
    rec: Recording
    stats: dict[str, ErrorStats]
    int_vs_float_deg: dict[str, NDArray[np.float64]]
    gyro_windows: list[tuple[tuple[float, float], NDArray[np.float64]]]
    # Diagnostic: against a float64 filter with the same effective K and the same arcsin x ≈ x,
    # i.e. integer arithmetic alone (the rest of int_vs_float_deg is the linearisation).
    int_vs_linear_deg: dict[str, NDArray[np.float64]]
    acc_beyond_deg: NDArray[np.float64]  # fraction of samples with |a/g| ≥ sin 20° per axis
    targets: list[Target] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return self.rec.fell is None and all(t.passed for t in self.targets)


def evaluate_walk(
    rec: Recording,
    command: tuple[float, float, float],
    windows: Sequence[tuple[float, float]] = GYRO_WINDOWS_S,
) -> WalkResult:
    """Estimators, statistics and the issue's targets for one walking recording."""
    est = run_all(rec)
    stats = {name: error_stats(a, r, rec.truth) for name, (a, r) in est.items()}
    float_angle = est[FLOAT][0]
    diff = {n: np.degrees(np.max(np.abs(est[n][0] - float_angle), axis=0)) for n in INTEGER_FILTERS}
    gyro_win = window_rmse(rec.t, est[GYRO_ONLY][0], rec.truth, windows)
    cal = ImuParams().nominal_calibration()
    linear = {}
    for n in INTEGER_FILTERS:
        K = ESTIMATORS[n](cal).effective_gain  # type: ignore[attr-defined]
        lin = run_estimator(lambda c, K=K: FloatKalmanFilter(1, c, gain=K, linearize=True), cal,
                            rec.units[0])[0]  # fmt: skip
        linear[n] = np.degrees(np.max(np.abs(est[n][0] - lin), axis=0))
    ratio = np.abs(est[ACC_ONLY][0])
    beyond = np.mean(ratio >= math.radians(20), axis=0)
    res = WalkResult(command, rec, stats, diff, gyro_win, linear, beyond)
    acc = stats[ACC_ONLY].rmse
    for n in INTEGER_FILTERS:
        d, rmse = diff[n], stats[n].rmse
        res.targets += [
            Target(
                f"{n}: max |integer − float| ≤ {MAX_INTEGER_VS_FLOAT_DEG}°",
                bool(np.all(d <= MAX_INTEGER_VS_FLOAT_DEG)),
                _pair(d, "°"),
            ),
            Target(
                f"{n}: RMSE ≤ {MAX_INTEGER_RMSE_DEG}°",
                bool(np.all(rmse <= MAX_INTEGER_RMSE_DEG)),
                _pair(rmse, "°"),
            ),
            Target(
                f"{n}: RMSE ≥ {MIN_ACC_OVER_INTEGER_RMSE:g}× below accelerometer-only",
                bool(np.all(acc >= MIN_ACC_OVER_INTEGER_RMSE * rmse)),
                _pair(acc / rmse, "×"),
            ),
        ]
    growth = [w for _, w in gyro_win]
    grows = len(growth) >= 2 and all(
        bool(np.all(later > earlier)) for earlier, later in itertools.pairwise(growth)
    )
    res.targets.append(
        Target(
            "gyro only: RMSE grows window to window (drift)",
            grows,
            " → ".join(_pair(w, "°") for w in growth) if growth else "no windows",
        )
    )
    if rec.fell is not None:
        res.targets.append(
            Target("robot stays up", False, f"fell at {rec.fell[0]:.2f} s ({rec.fell[1]})")
        )
    return res


@dataclass
class MiscalibrationResult:
    """Standing, healthy vs miscalibrated unit (same noise): the filter's bias is the offset."""

    rec: Recording
    healthy: dict[str, ErrorStats]
    faulty: dict[str, ErrorStats]
    offset_mps2: tuple[float, float, float]
    settle_s: float

    @property
    def offset_angle_deg(self) -> NDArray[np.float64]:
        """Tilt error (roll, pitch) that the fixed offset alone implies, from the §2.2 axes.

        Roll reads arcsin(a_y/g), pitch arcsin(−a_x/g), so an offset (o_x, o_y) shifts them by
        arcsin(o_y/g) and −arcsin(o_x/g) (the robot stands near upright).
        """
        g = ImuParams().nominal_calibration().g
        ox, oy = self.offset_mps2[0], self.offset_mps2[1]
        return np.degrees([math.asin(oy / g), -math.asin(ox / g)])

    def expected_bias_deg(self, unit: int) -> NDArray[np.float64]:
        """Steady-state Kalman-filter bias of a unit: its offset angle plus its gyro bias.

        A constant rate error ``b`` leaves the filter's angle off by ``M01·b`` with
        ``M = (I − (I−K)A)⁻¹ K`` (≈ δt/K11 ≈ 0.5 s): the constant-rate model trusts the gyro.
        The gyro bias used is the one at reset; it random-walks, so this is approximate.
        """
        g = ImuParams().nominal_calibration().g
        u = self.rec.units[unit]
        off, bias = u.acc_offset_mps2, u.gyro_bias_radps
        M = _dc_gain()
        return np.degrees(
            [math.asin(off[1] / g) + M[0, 1] * bias[0], -math.asin(off[0] / g) + M[0, 1] * bias[1]]
        )

    @property
    def unit_offset_angle_deg(self) -> NDArray[np.float64]:
        """The same for the faulty unit's *total* realised offset (fixed + per-unit random)."""
        g = ImuParams().nominal_calibration().g
        off = self.rec.units[1].acc_offset_mps2
        return np.degrees([math.asin(off[1] / g), -math.asin(off[0] / g)])


def _dc_gain(dt: float = DEFAULT_DT) -> NDArray[np.float64]:
    """Steady-state map from constant measurement errors (angle, rate) to the estimate's."""
    K = gain_for(dt, None, None)
    A = np.array([[1.0, dt], [0.0, 1.0]])
    return np.linalg.solve(np.eye(2) - (np.eye(2) - K) @ A, K)


def evaluate_miscalibration(
    duration: float,
    seed: int,
    offset: tuple[float, float, float] = MISCALIBRATED_OFFSET_MPS2,
    settle_s: float = SETTLE_S,
) -> MiscalibrationResult:
    """Standing run read by a healthy and a miscalibrated unit built from the same seed.

    Statistics cover ``t >= settle_s`` (all samples if the run is shorter than that).
    """
    units = (ImuParams(), ImuParams(acc_offset_error_mps2=offset))
    rec = record(duration, seed, "stand", units=units)
    keep = rec.t >= settle_s
    if not keep.any():
        keep[:], settle_s = True, 0.0
    truth = rec.truth[keep]
    stats = [
        {n: error_stats(a[keep], r[keep], truth) for n, (a, r) in run_all(rec, j).items()}
        for j in (0, 1)
    ]
    return MiscalibrationResult(rec, stats[0], stats[1], offset, settle_s)


def time_scalar_filters(unit: UnitCounts, steps: int = 2000, repeats: int = 5) -> dict[str, float]:
    """Best-of-``repeats`` µs per ``update`` of the scalar (N=1) integer filters."""
    cal = ImuParams().nominal_calibration()
    steps = min(steps, len(unit.acc))
    acc = [unit.acc[k : k + 1] for k in range(steps)]
    gyro = [unit.gyro[k : k + 1] for k in range(steps)]
    out = {}
    for name in (*INTEGER_FILTERS, FLOAT):
        update = ESTIMATORS[name](cal).update  # type: ignore[attr-defined]
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            for a, w in zip(acc, gyro, strict=True):
                update(a, w)
            best = min(best, (time.perf_counter() - t0) / steps)
        out[name] = best * 1e6
    return out


PEER_RUNS = ("walk", "stand", "kick")


def compare_peers(recordings: dict[str, Recording]) -> dict[str, dict[str, float]]:
    """Angle RMSE (°, roll and pitch together, t ≥ ``SETTLE_S``) of the integer filters and the
    ``ahrs`` peers on each run's default unit: ``{run: {estimator: rmse}}``."""
    cal = ImuParams().nominal_calibration()
    out: dict[str, dict[str, float]] = {}
    for run, rec in recordings.items():
        keep = rec.t >= min(SETTLE_S, float(rec.t[-1]))
        angles = {n: run_estimator(ESTIMATORS[n], cal, rec.units[0])[0] for n in ESTIMATORS}
        angles |= peer_angles(cal, rec.units[0].acc, rec.units[0].gyro)
        out[run] = {
            n: float(np.degrees(np.sqrt(np.mean((a[keep] - rec.truth[keep, :2]) ** 2))))
            for n, a in angles.items()
        }
    return out


def format_peers(rmse: dict[str, dict[str, float]]) -> str:
    """Markdown section: integer filters beside the float AHRS peers, and the bias filter's
    standing against the best peer on each run."""
    runs = list(rmse)
    names = list(rmse[runs[0]])
    lines = [
        f"### The integer filters beside the float AHRS peers (default unit, t ≥ {SETTLE_S:g} s)",
        "",
        "| estimator | " + " | ".join(f"{r} RMSE (°)" for r in runs) + " |",
        "|---|" + "---:|" * len(runs),
    ]
    for n in names:
        lines.append(f"| {n} | " + " | ".join(f"{rmse[r][n]:.3f}" for r in runs) + " |")
    lines += ["", "| run | best peer | its RMSE (°) | " + BIAS_PAPER + " (°) | result |"]
    lines.append("|---|---|---:|---:|---|")
    for r in runs:
        peers = {n: v for n, v in rmse[r].items() if "(ahrs" in n}
        best = min(peers, key=peers.__getitem__)
        ok = rmse[r][BIAS_PAPER] <= peers[best]
        lines.append(
            f"| {r} | {best} | {peers[best]:.3f} | {rmse[r][BIAS_PAPER]:.3f} | "
            f"{'no worse' if ok else 'WORSE'} |"
        )
    return "\n".join(lines)


# --------------------------------------------------------------------------- formatting


def _pair(v: NDArray[np.float64], unit: str, fmt: str = ".2f") -> str:
    return f"{v[0]:{fmt}}{unit} / {v[1]:{fmt}}{unit}"


def _unit_line(rec: Recording, unit: int = 0) -> str:
    u = rec.units[unit]
    return (
        f"realised unit errors: acc offset {np.round(u.acc_offset_mps2[:2], 3).tolist()} m/s², "
        f"gyro bias {np.round(u.gyro_bias_radps[:2], 4).tolist()} rad/s (x, y; bias also "
        "random-walks)"
    )


def format_walk(res: WalkResult) -> str:
    """Markdown section for one walking command."""
    rec = res.rec
    vx, vy, wz = res.command
    lines = [
        f"### Walking, command ({vx:g}, {vy:g}, {wz:g}), {rec.t[-1] + 0.01:.1f} s simulated",
        "",
        f"Truth at reset (roll, pitch, rates): {np.round(rec.truth_at_reset, 6).tolist()}; "
        "all estimators start from 0. " + _unit_line(rec),
        "",
    ]
    if rec.fell is not None:
        lines += [
            f"**The robot fell at {rec.fell[0]:.2f} s ({rec.fell[1]}); statistics cover the "
            "samples before the fall.**",
            "",
        ]
    lines += [
        "| estimator | RMSE roll (°) | RMSE pitch (°) | max roll (°) | max pitch (°) "
        "| rate RMSE roll (°/s) | rate RMSE pitch (°/s) |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, s in res.stats.items():
        lines.append(
            f"| {name} | {s.rmse[0]:.2f} | {s.rmse[1]:.2f} | {s.max_abs[0]:.2f} | "
            f"{s.max_abs[1]:.2f} | {s.rate_rmse[0]:.2f} | {s.rate_rmse[1]:.2f} |"
        )
    versus = ", ".join(f"{n}: {_pair(d, '°', '.3f')}" for n, d in res.int_vs_float_deg.items())
    alone = ", ".join(f"{n}: {_pair(d, '°', '.3f')}" for n, d in res.int_vs_linear_deg.items())
    beyond = _pair(100 * res.acc_beyond_deg, " %", ".1f")
    lines += [
        "",
        f"Max |integer − float| (roll / pitch): {versus}. Diagnostic, integer arithmetic alone "
        f"(vs float64 with the same effective K and arcsin x ≈ x): {alone}. Accelerometer "
        f"samples outside the paper's ±20° (|arcsin(a/g)| ≥ 20°, where arcsin and its "
        f"linearisation part): {beyond}.",
        "",
    ]
    lines += ["| gyro-only window | RMSE roll (°) | RMSE pitch (°) |", "|---|---:|---:|"]
    for (lo, hi), w in res.gyro_windows:
        lines.append(f"| [{lo:g}, {hi:g}) s | {w[0]:.2f} | {w[1]:.2f} |")
    lines += ["", "| target (roll / pitch) | value | result |", "|---|---|---|"]
    for t in res.targets:
        name = t.name.replace("|", "\\|")  # a literal bar would split the Markdown cell
        lines.append(f"| {name} | {t.detail} | {'PASS' if t.passed else 'FAIL'} |")
    return "\n".join(lines)


def format_miscalibration(res: MiscalibrationResult) -> str:
    """Markdown section: bias (mean error) and noise (std) of each estimator, both units."""
    rec = res.rec
    exp, unit_exp = res.offset_angle_deg, res.unit_offset_angle_deg
    lines = [
        f"### Standing {rec.t[-1] + 0.01:.1f} s, accelerometer offset "
        f"{list(res.offset_mps2)} m/s² unknown to the calibration (Fig. 3)",
        "",
        "Both units use the same seed (same noise draws); the faulty one adds the fixed offset. "
        f"Healthy {_unit_line(rec, 0)}. Faulty {_unit_line(rec, 1)}. Statistics over "
        f"t ≥ {res.settle_s:g} s (after the filters' convergence from the zero start).",
        "",
        f"Expected bias from the fixed offset alone: roll {exp[0]:+.3f}°, pitch {exp[1]:+.3f}° "
        f"(arcsin(offset/g)); from the faulty unit's total offset: roll {unit_exp[0]:+.3f}°, "
        f"pitch {unit_exp[1]:+.3f}°. Kalman filters add the gyro bias × {_dc_gain()[0, 1]:.3f} s "
        f"(steady state of the constant-rate model): expected filter bias healthy "
        f"{_pair(res.expected_bias_deg(0), '°', '+.3f')}, offset "
        f"{_pair(res.expected_bias_deg(1), '°', '+.3f')} (roll / pitch).",
        "",
        "| estimator | unit | mean err roll (°) | std roll (°) | mean err pitch (°) "
        "| std pitch (°) | rate RMSE roll / pitch (°/s) |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for name in res.healthy:
        for label, s in (("healthy", res.healthy[name]), ("offset", res.faulty[name])):
            lines.append(
                f"| {name} | {label} | {s.mean[0]:+.3f} | {s.std[0]:.3f} | {s.mean[1]:+.3f} "
                f"| {s.std[1]:.3f} | {s.rate_rmse[0]:.2f} / {s.rate_rmse[1]:.2f} |"
            )
    lines += [
        "",
        "| estimator | bias shift offset − healthy, roll / pitch (°) | minus expected (°) "
        "| std change (°) |",
        "|---|---|---|---|",
    ]
    for name in (*INTEGER_FILTERS, FLOAT, ACC_ONLY):
        h, f = res.healthy[name], res.faulty[name]
        shift = f.mean - h.mean
        lines.append(
            f"| {name} | {_pair(shift, '', '+.3f')} | {_pair(shift - exp, '', '+.3f')} "
            f"| {_pair(f.std - h.std, '', '+.3f')} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print the report; exit status 1 if a walking target fails."""
    parser = ArgumentParser(prog="pushbench sensor-report", description=__doc__)
    parser.add_argument("--duration", type=float, default=60.0, help="seconds per run")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--extra-vx",
        type=float,
        nargs="*",
        default=list(EXTRA_WALK_VX),
        help="further forward speeds to report (informational; no value: none)",
    )
    args = parser.parse_args(argv)
    if not args.duration > 0:
        parser.error(f"--duration must be > 0 s, got {args.duration}")

    t0 = time.perf_counter()
    print(f"## Sensor chain report (seed {args.seed}, {args.duration:g} s per run)\n")
    print(
        "Estimators decode with the nominal calibration; all start from angle 0, rate 0 "
        "(= truth at reset). Errors against MuJoCo's IMU-site attitude and body rates.\n"
    )
    main_res = evaluate_walk(record(args.duration, args.seed, "walk", WALK_COMMAND), WALK_COMMAND)
    print(format_walk(main_res), "\n")
    for vx in args.extra_vx:
        cmd = (vx, 0.0, 0.0)
        res = evaluate_walk(record(args.duration, args.seed, "walk", cmd), cmd)
        print(format_walk(res).replace("### Walking", "### (informational) Walking", 1), "\n")
    miscal = evaluate_miscalibration(args.duration, args.seed)
    print(format_miscalibration(miscal), "\n")
    if ahrs_available():
        runs = {"walk": main_res.rec, "stand": miscal.rec}
        runs["kick"] = record(min(args.duration, 20.0), args.seed, "kick")
        print(format_peers(compare_peers(runs)), "\n")
    else:
        print("(The float AHRS peers need the optional ahrs package: pip install "
              "'pushbench[ahrs]'.)\n")  # fmt: skip
    cost = time_scalar_filters(main_res.rec.units[0])
    print(
        "Per-update cost, scalar (N=1), this machine: "
        + ", ".join(f"{n} {us:.1f} µs" for n, us in cost.items())
        + " (batched costs: `python -m pushbench.scripts.bench_filters`)."
    )
    verdict = "all walking targets PASS" if main_res.passed else "walking targets FAIL"
    print(f"\n{verdict} (report took {time.perf_counter() - t0:.1f} s)")
    return 0 if main_res.passed else 1


if __name__ == "__main__":
    raise SystemExit(main())
