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
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_discrete_are
from scipy.optimize import differential_evolution, minimize
from scipy.signal import lfilter, ss2tf

from pushbench.envs.disturbances.events import is_mechanical
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter, bias_gain_for
from pushbench.envs.sensing.fixed_point_filter import FixedPointKalmanFilter
from pushbench.envs.sensing.imu import ImuModel, ImuParams
from pushbench.envs.sensing.imu_calibration import ImuCalibration, tilt_and_rate_counts
from pushbench.envs.sensing.kalman_gain import (
    DEFAULT_BIAS_Q,
    DEFAULT_BIAS_R,
    DEFAULT_DT,
    DEFAULT_Q,
    DEFAULT_R,
    attitude_gain,
    attitude_model,
    bias_model,
)

GROUPS: tuple[str, ...] = ("walk", "stand", "kick", "push")
UNDISTURBED_SUITE = "train-undisturbed-v0"
PUSH_SUITE = "train-push-v0"
MAX_ANGLE_RAD = math.radians(20.0)  # the paper: only [-20°, 20°] matters for detection
SKIP_S = 0.5  # the first half second is the filter's start from 0, not its accuracy
PUSH_WINDOW_S = 0.5  # rate lag: from each push's start for this long
MAX_LAG_STEPS = 10
# The search box, log10 of (Q_ΦΦ rad², Q_ωω (rad/s)², R_ΦΦ rad²), fixed so that a rerun from
# the pasted defaults searches the same box. Q_ωω = 40 already gives K22 = 1 − 1e-5 (the rate
# is the gyro's): larger values cannot change the filter.
LOG_BOUNDS: tuple[tuple[float, float], ...] = ((-10.0, -2.0), (-4.0, math.log10(40.0)), (-5.0, 1.0))
# The bias filter's box: log10 of (Q_ΦΦ, Q_ωω, Q_ββ (rad/s)² per step, R_ΦΦ); Q_ββ from a bias
# that is constant for hours (1e-13) to one that wanders by 0.6 °/s a second (1e-4). Q_ΦΦ
# down to 1e-14: with the bias state, trusting the gyro's integral is no longer capped by
# its drift, and the optimum may sit where the angle's own process noise is negligible.
BIAS_LOG_BOUNDS: tuple[tuple[float, float], ...] = (
    (-14.0, -2.0),
    (-4.0, math.log10(40.0)),
    (-13.0, -4.0),
    (-5.0, 1.0),
)
FILTERS: tuple[str, ...] = ("fixed_point", "fixed_point_bias")  # what --filter tunes


# ----------------------------------------------------------------------------- recording
@dataclass(frozen=True)
class Episode:
    """One recorded episode: SI sensor values (T, 3), truth (T, 4), times (T,)."""

    id: str
    group: str
    seed: int
    t: NDArray[np.float64]
    acc_si: NDArray[np.float64]
    gyro_si: NDArray[np.float64]
    truth: NDArray[np.float64]  # roll, pitch (rad), roll rate, pitch rate (rad/s)
    fall_time: float  # nan: no fall
    pushes: tuple[float, ...]  # start times (s)


def select_jobs(walk: int, stand: int, kick: int, push: int) -> list[tuple[str, int, str]]:
    """The first ``walk``/``stand``/``kick`` undisturbed and ``push`` pushed training episodes,
    in suite order: (suite, index, group)."""
    from pushbench.envs.suites import load_suite

    for name, n in (("walk", walk), ("stand", stand), ("kick", kick), ("push", push)):
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"{name}={n!r} must be an integer >= 0 (episodes of that group)")
    want = {"walk": walk, "stand": stand, "kick": kick}
    jobs: list[tuple[str, int, str]] = []
    for i, ep in enumerate(load_suite(UNDISTURBED_SUITE).episodes):
        if want.get(ep.motion, 0) > 0:
            want[ep.motion] -= 1
            jobs.append((UNDISTURBED_SUITE, i, ep.motion))
    pushed = load_suite(PUSH_SUITE).episodes
    jobs += [(PUSH_SUITE, i, "push") for i in range(min(push, len(pushed)))]
    return jobs


def record_episode(job: tuple[str, int, str]) -> Episode:
    """Simulate one training episode open loop and keep the SI sensor values and the truth."""
    from pushbench.baselines.evaluation import EpisodeSpec, make_env
    from pushbench.envs.sensing.imu import MujocoImuReader
    from pushbench.envs.suites import load_suite

    suite_name, index, group = job
    suite = load_suite(suite_name)
    ep = suite.episodes[index]
    # The protocol's env of that episode, open loop (the runner's own construction).
    env = make_env(EpisodeSpec.from_suite(suite, index, "no-reflex")).unwrapped
    reader = MujocoImuReader.from_spec(env.model, env.sim.spec)
    _, info = env.reset(seed=ep.seed)
    reader.start_period(env.data)  # in step with the env's own reader
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    t, acc, gyro, truth = [], [], [], []
    for _ in range(round(suite.episode_duration_s / env.control_dt)):
        _, _, terminated, truncated, info = env.step(zero)
        if info["physics_diverged"]:
            break
        a, w = reader.read_period_mean(env.data, env.control_dt)  # what the env's IMU read
        t.append(info["time"])
        acc.append(a)
        gyro.append(w)
        truth.append(
            [info["true_roll"], info["true_pitch"], info["true_roll_rate"], info["true_pitch_rate"]]
        )
        if terminated or truncated:
            break
    env.close()
    pushes = tuple(float(d["start_time"]) for d in info["disturbances"] if is_mechanical(d["type"]))
    return Episode(
        id=ep.id,
        group=group,
        seed=int(ep.seed),
        t=np.asarray(t),
        acc_si=np.asarray(acc),
        gyro_si=np.asarray(gyro),
        truth=np.asarray(truth),
        fall_time=float(info["fall_time"]) if info["fallen"] else math.nan,
        pushes=pushes,
    )


def _cache_path(cache_dir: Path, jobs: list[tuple[str, int, str]]) -> Path:
    from pushbench.envs.suites import content_hash, load_suite

    suites = (UNDISTURBED_SUITE, PUSH_SUITE)
    # The recording holds the period-mean accelerometer (ImuParams.acc_period_mean).
    key = json.dumps([[content_hash(load_suite(s)) for s in suites], jobs, "period-mean"])
    return cache_dir / f"filter_truth_{hashlib.sha256(key.encode()).hexdigest()[:12]}.npz"


def record(
    jobs: list[tuple[str, int, str]], cache_dir: Path, workers: int = 1
) -> tuple[list[Episode], bool]:
    """The episodes from the cache, or simulated and cached (the sensor values do not depend
    on the filter: the motions are open loop)."""
    path = _cache_path(cache_dir, jobs)
    if path.exists():
        return load_episodes(path), True
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as pool:
            episodes = list(pool.map(record_episode, jobs))
    else:
        episodes = [record_episode(j) for j in jobs]
    save_episodes(path, episodes)
    return episodes, False


def save_episodes(path: Path, episodes: Sequence[Episode]) -> None:
    """One compressed ``.npz`` (written to a temporary name, then moved: never half a file)."""
    arrays: dict[str, NDArray] = {}
    meta = []
    for i, e in enumerate(episodes):
        for name in ("t", "acc_si", "gyro_si", "truth"):
            arrays[f"{i}_{name}"] = getattr(e, name)
        meta.append([e.id, e.group, e.seed, e.fall_time, list(e.pushes)])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **arrays)
    os.replace(tmp, path)


def load_episodes(path: Path) -> list[Episode]:
    z = np.load(path, allow_pickle=False)
    out = []
    for i, (eid, group, seed, fall, pushes) in enumerate(json.loads(str(z["meta"]))):
        out.append(
            Episode(
                eid,
                group,
                int(seed),
                *(z[f"{i}_{n}"] for n in ("t", "acc_si", "gyro_si", "truth")),
                fall_time=float(fall),
                pushes=tuple(pushes),
            )
        )
    return out


# ----------------------------------------------------------------------------- measurements
@dataclass(frozen=True)
class Measured:
    """One episode as the filter sees it: linearised accelerometer angle and gyro rate (T, 2),
    per axis, decoded from the counts with the nominal calibration; the truth; the scored
    samples; the push windows."""

    group: str
    z_angle: NDArray[np.float64]
    z_rate: NDArray[np.float64]
    acc_counts: NDArray[np.int32]
    gyro_counts: NDArray[np.int32]
    truth: NDArray[np.float64]
    scored: NDArray[np.bool_]
    push_windows: tuple[tuple[int, int], ...]


def digitise(
    episodes: Sequence[Episode],
    imu: ImuParams | None = None,
    calibration: ImuCalibration | None = None,
) -> list[Measured]:
    """Counts of each episode from a fresh IMU unit seeded with the episode's seed."""
    imu = imu or ImuParams()
    cal = calibration or imu.nominal_calibration()
    out = []
    for e in episodes:
        seq = ImuModel(imu, np.random.default_rng(e.seed)).sample_sequence(e.acc_si, e.gyro_si)
        tilt, rate = tilt_and_rate_counts(cal, seq.acc_counts, seq.gyro_counts, len(e.t))
        alive = np.ones(len(e.t), dtype=bool)
        if math.isfinite(e.fall_time):
            alive = e.t < e.fall_time
        # Once the trunk has passed 20° the sample stays out (a fall in progress).
        upright = np.cumprod(np.all(np.abs(e.truth[:, :2]) <= MAX_ANGLE_RAD, axis=1)) > 0
        scored = alive & upright & (e.t >= SKIP_S)
        dt = float(e.t[1] - e.t[0]) if len(e.t) > 1 else DEFAULT_DT
        windows = []
        for p in e.pushes:
            lo = int(np.searchsorted(e.t, p))
            hi = int(np.searchsorted(e.t, p + PUSH_WINDOW_S))
            hi = min(hi, int(np.sum(alive & upright)))
            if hi - lo > 2 * MAX_LAG_STEPS:
                windows.append((lo, hi))
        del dt
        out.append(
            Measured(
                e.group,
                tilt / cal.f_a,
                rate / cal.f_omega,
                seq.acc_counts,
                seq.gyro_counts,
                e.truth,
                scored,
                tuple(windows),
            )
        )
    return out


# ----------------------------------------------------------------------------- the filter
def gain(q_angle: float, q_rate: float, r_angle: float, r_rate: float) -> NDArray[np.float64]:
    """Steady-state K for diagonal Q = diag(q_angle, q_rate), R = diag(r_angle, r_rate)."""
    return attitude_gain(DEFAULT_DT, np.diag([q_angle, q_rate]), np.diag([r_angle, r_rate])).K


def transfer_functions(K: NDArray[np.float64], dt: float = DEFAULT_DT) -> list[list[tuple]]:
    """``tf[out][inp] = (num, den)``: the steady-state filter from a zero start as IIR filters
    from input (0 accelerometer angle, 1 gyro rate) to output (0 angle, 1 rate).

    With s_k = x_{k-1}: s_{k+1} = F s_k + K z_k and x_k = F s_k + K z_k, F = (I − KH)A — the
    filters' own predict/correct recursion. A 2×2 K is the paper's filter (H = I), a 3×2 K
    the bias filter's (state angle, rate, gyro bias)."""
    K = np.asarray(K, dtype=np.float64)
    A, H = bias_model(dt) if K.shape == (3, 2) else attitude_model(dt)
    n = A.shape[0]
    F = (np.eye(n) - K @ H) @ A
    out = []
    for row in range(2):
        C = np.eye(n)[row : row + 1]
        tfs = []
        for col in range(2):
            num, den = ss2tf(F, K[:, col : col + 1], C @ F, C @ K[:, col : col + 1])
            tfs.append((num[0], den))
        out.append(tfs)
    return out


def linear_filter(
    K: NDArray[np.float64], z_angle: NDArray[np.float64], z_rate: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Angle and rate (T,) of one axis: the float64 filter with the linearised measurement,
    from a zero start (what the integer filter computes, up to its rounding)."""
    tf = transfer_functions(K)
    return _apply(tf, z_angle, z_rate)


def _apply(tf: list[list[tuple]], z_angle: NDArray, z_rate: NDArray) -> tuple[NDArray, NDArray]:
    angle = lfilter(*tf[0][0], z_angle) + lfilter(*tf[0][1], z_rate)
    rate = lfilter(*tf[1][0], z_angle) + lfilter(*tf[1][1], z_rate)
    return angle, rate


def lag_ms(est: NDArray[np.float64], truth: NDArray[np.float64], dt: float = DEFAULT_DT) -> float:
    """Delay (ms) of ``est`` behind ``truth``: the shift minimising their RMS difference,
    refined between steps by a parabola through the three best shifts."""
    n = len(truth)
    m = MAX_LAG_STEPS
    cost = np.array([np.mean((est[m:] - truth[m - d : n - d]) ** 2) for d in range(m + 1)])
    d = int(np.argmin(cost))
    frac = 0.0
    if 0 < d < m:
        c0, c1, c2 = cost[d - 1], cost[d], cost[d + 1]
        denom = c0 - 2 * c1 + c2
        frac = 0.5 * (c0 - c2) / denom if denom > 0 else 0.0
    return 1000.0 * dt * (d + frac)


@dataclass(frozen=True)
class Score:
    """Angle RMSE (deg) overall (groups weighted alike), per group and per axis; push lags."""

    rmse: float
    by_group: dict[str, float]
    by_axis: tuple[float, float]
    mean_error: tuple[float, float]  # deg, roll / pitch, over every scored sample
    rate_lag_ms: float  # median delay of the filtered rate behind the true rate in pushes
    angle_lag_ms: float
    rate_rmse_push: float  # deg/s during pushes


Outputs = list[tuple[NDArray[np.float64], NDArray[np.float64]]]


def linear_outputs(
    data: Sequence[Measured],
    K: NDArray[np.float64] | Sequence[NDArray[np.float64]],
    axes: Sequence[int] = (0, 1),
) -> Outputs:
    """(T, 2) angle and rate per episode of the linear filter, one 2×2 gain for both axes or
    one per axis; axes not in ``axes`` are NaN."""
    Ks = [K, K] if np.ndim(K) == 2 else list(K)
    tfs = {ax: transfer_functions(np.asarray(Ks[ax])) for ax in axes}
    out = []
    for m in data:
        angle = np.full((len(m.truth), 2), np.nan)
        rate = np.full((len(m.truth), 2), np.nan)
        for ax in axes:
            angle[:, ax], rate[:, ax] = _apply(tfs[ax], m.z_angle[:, ax], m.z_rate[:, ax])
        out.append((angle, rate))
    return out


def integer_filter(cal: ImuCalibration, Q: NDArray, R: NDArray) -> Any:
    """The env's integer filter for (Q, R): the paper's (2×2 Q) or the bias filter (3×3 Q)."""
    if np.shape(Q) == (3, 3):
        return FixedPointBiasKalmanFilter(1, cal, Q=Q, R=R)
    return FixedPointKalmanFilter(1, cal, Q=Q, R=R)


def integer_outputs(data: Sequence[Measured], Q: NDArray, R: NDArray) -> Outputs:
    """(T, 2) angle and rate per episode of the real integer filter (``gain="paper"``, as in
    the env) on the same counts; a 3×3 Q is the bias filter's."""
    cal = ImuParams().nominal_calibration()
    out = []
    for m in data:
        f = integer_filter(cal, Q, R)
        angle = np.empty((len(m.truth), 2))
        rate = np.empty((len(m.truth), 2))
        for k, (a, w) in enumerate(zip(m.acc_counts.tolist(), m.gyro_counts.tolist(), strict=True)):
            angle[k], rate[k] = f.update_one(a, w)
        out.append((angle, rate))
    return out


def score_outputs(
    data: Sequence[Measured], outputs: Outputs, axes: Sequence[int] = (0, 1), with_lag: bool = True
) -> Score:
    """The figures of filter outputs against the truth (the tuning objective is ``rmse``)."""
    axes = list(axes)
    sq = {g: [0.0, 0] for g in GROUPS}
    ax_sq, ax_n, ax_sum = np.zeros(2), np.zeros(2), np.zeros(2)
    rate_lags, angle_lags, rate_sq, rate_n = [], [], 0.0, 0
    for m, (angle, rate) in zip(data, outputs, strict=True):
        es = (angle[:, axes] - m.truth[:, axes])[m.scored]
        sq[m.group][0] += float(np.sum(es**2))
        sq[m.group][1] += es.size
        ax_sq[axes] += np.sum(es**2, axis=0)
        ax_n[axes] += len(es)
        ax_sum[axes] += es.sum(axis=0)
        if not with_lag:
            continue
        for lo, hi in m.push_windows:
            for ax in axes:
                rate_lags.append(lag_ms(rate[lo:hi, ax], m.truth[lo:hi, 2 + ax]))
                angle_lags.append(lag_ms(angle[lo:hi, ax], m.truth[lo:hi, ax]))
                er = rate[lo:hi, ax] - m.truth[lo:hi, 2 + ax]
                rate_sq += float(er @ er)
                rate_n += len(er)
    by_group = {g: math.degrees(math.sqrt(s / n)) for g, (s, n) in sq.items() if n > 0}
    # Every group weighted alike: the mean of the groups' mean squared errors.
    ms = [math.radians(v) ** 2 for v in by_group.values()]
    with np.errstate(invalid="ignore", divide="ignore"):
        by_axis = np.degrees(np.sqrt(ax_sq / ax_n))
        mean_err = np.degrees(ax_sum / ax_n)
    return Score(
        rmse=math.degrees(math.sqrt(sum(ms) / len(ms))) if ms else math.nan,
        by_group=by_group,
        by_axis=(float(by_axis[0]), float(by_axis[1])),
        mean_error=(float(mean_err[0]), float(mean_err[1])),
        rate_lag_ms=float(np.median(rate_lags)) if rate_lags else math.nan,
        angle_lag_ms=float(np.median(angle_lags)) if angle_lags else math.nan,
        rate_rmse_push=math.degrees(math.sqrt(rate_sq / rate_n)) if rate_n else math.nan,
    )


def score(
    data: Sequence[Measured],
    K: NDArray[np.float64] | Sequence[NDArray[np.float64]],
    axes: Sequence[int] = (0, 1),
    with_lag: bool = True,
) -> Score:
    """:func:`score_outputs` of the linear filter with gain ``K``."""
    return score_outputs(data, linear_outputs(data, K, axes), axes, with_lag)


# ----------------------------------------------------------------------------- optimisation
def dare_gain(Q: NDArray[np.float64], R: NDArray[np.float64]) -> NDArray[np.float64]:
    """The steady-state K from ``scipy.linalg.solve_discrete_are``: the same K as
    :func:`~pushbench.envs.sensing.kalman_gain.attitude_gain` (its tests check that), without the
    Riccati iteration's many steps for slow filters — the optimiser calls this thousands of
    times; the chosen Q and R go through ``attitude_gain`` like every default."""
    A = np.array([[1.0, DEFAULT_DT], [0.0, 1.0]])
    P = solve_discrete_are(A.T, np.eye(2), Q, R)
    return np.linalg.solve(P + R, P).T


def bias_dare_gain(Q: NDArray[np.float64], R: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`dare_gain` of the bias filter's model (the same K as
    :func:`~pushbench.envs.sensing.bias_filter.bias_gain_for`, without its cache)."""
    A, H = bias_model(DEFAULT_DT)
    P = solve_discrete_are(A.T, H.T, Q, R)
    return np.linalg.solve(H @ P @ H.T + R, H @ P).T


def _params_to_qr(x: NDArray[np.float64], r_rate: float) -> tuple[NDArray, NDArray]:
    q_angle, q_rate, r_angle = 10.0 ** np.asarray(x, dtype=np.float64)
    return np.diag([q_angle, q_rate]), np.diag([r_angle, r_rate])


def _bias_params_to_qr(x: NDArray[np.float64], r_rate: float) -> tuple[NDArray, NDArray]:
    q_angle, q_rate, q_bias, r_angle = 10.0 ** np.asarray(x, dtype=np.float64)
    return np.diag([q_angle, q_rate, q_bias]), np.diag([r_angle, r_rate])


def optimise(
    data: Sequence[Measured],
    Q0: NDArray[np.float64] = DEFAULT_Q,
    R0: NDArray[np.float64] = DEFAULT_R,
    axes: Sequence[int] = (0, 1),
    max_lag_ms: float = math.inf,
    seed: int = 0,
    maxiter: int = 40,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Q, R (diagonal) minimising :func:`score`'s RMSE over ``axes``, the push rate lag at
    most ``max_lag_ms``: differential evolution over log10(Q_ΦΦ, Q_ωω, R_ΦΦ) in
    :data:`LOG_BOUNDS` from (Q0, R0), R_ωω = R0's (only ratios set K), then Nelder–Mead.
    A 3×3 ``Q0`` tunes the bias filter: log10(Q_ΦΦ, Q_ωω, Q_ββ, R_ΦΦ) in
    :data:`BIAS_LOG_BOUNDS`. Returns (Q, R, objective evaluations)."""
    bias = np.shape(Q0) == (3, 3)
    bounds = list(BIAS_LOG_BOUNDS if bias else LOG_BOUNDS)
    lo, hi = np.array(bounds).T
    diag = [Q0[i, i] for i in range(len(Q0))] + [R0[0, 0]]
    x0 = np.clip(np.log10(diag), lo, hi)
    r_rate = float(R0[1, 1])
    to_qr, to_gain = (_bias_params_to_qr, bias_dare_gain) if bias else (_params_to_qr, dare_gain)
    calls = 0
    lagged = math.isfinite(max_lag_ms)

    def objective(x: NDArray[np.float64]) -> float:
        nonlocal calls
        calls += 1
        x = np.clip(x, lo, hi)  # Nelder–Mead may step outside the box
        K = to_gain(*to_qr(x, r_rate))
        s = score(data, K, axes, with_lag=lagged)
        penalty = 10.0 * max(0.0, s.rate_lag_ms - max_lag_ms) if lagged else 0.0
        return s.rmse + penalty  # deg, + 10° per ms of lag beyond the limit

    res = differential_evolution(
        objective, bounds, seed=seed, maxiter=maxiter, popsize=8, tol=1e-3, polish=False,
        x0=x0,
    )  # fmt: skip
    polished = minimize(objective, res.x, method="Nelder-Mead", options={"xatol": 1e-3})
    best = polished.x if polished.fun <= res.fun else res.x
    Q, R = to_qr(np.clip(best, lo, hi), r_rate)
    return Q, R, calls


# ----------------------------------------------------------------------------- Fig. 3
def neutral_settle_s(
    K: NDArray[np.float64],
    beta: float,
    alpha_phi: float = 1.0,
    alpha_omega: float = 0.1,
    duration: float = 5.0,
    dt: float = DEFAULT_DT,
) -> tuple[float, float]:
    """Noise-free Fig. 3: an accelerometer offset present from the zero start. Returns the
    times (s) after which the filtered angle, and the classifier's neutral N_L (EMA with
    ``beta`` of L = α_Φ·Φ + α_ω·ω, one axis), stay within 10 % of the offset."""
    n = round(duration / dt)
    angle, rate = linear_filter(K, np.ones(n), np.zeros(n))
    L = alpha_phi * angle + alpha_omega * rate
    N = lfilter([beta], [1.0, -(1.0 - beta)], L)
    t = dt * np.arange(1, n + 1)

    def settle(x: NDArray) -> float:
        bad = np.flatnonzero(np.abs(x - 1.0) > 0.1)
        return float(t[bad[-1] + 1]) if len(bad) and bad[-1] + 1 < n else float(t[0])

    return settle(angle), settle(N)


# ----------------------------------------------------------------------------- detection
def detection_figures(episodes: Sequence[Episode], outputs: Outputs) -> dict[str, float]:
    """The default classifier (paper §3) on filter outputs of the recorded training episodes,
    scored by ``tune-classifier``'s own rule: share of falls detected, median lead, false
    alarms per minute of undisturbed motion. The recording is open loop, so every filter
    sees the same falls; this tells whether the classifier's bounds still fit a new filter
    without looking at any evaluation suite."""
    from pushbench.baselines import detection_rollouts as tc
    from pushbench.baselines.classifier import ClassifierParams, InstabilityClassifier

    lengths = np.array([len(e.t) for e in episodes])
    stop = np.cumsum(lengths)
    data = tc.Data(
        obs=np.concatenate([np.hstack([a, r]) for a, r in outputs]),
        t=np.concatenate([e.t for e in episodes]),
        start=stop - lengths,
        stop=stop,
        undisturbed=np.array([e.group != "push" for e in episodes]),
        fall_time=np.array([e.fall_time for e in episodes]),
        pushes=[list(e.pushes) for e in episodes],
        ids=[e.id for e in episodes],
        motions=[e.group for e in episodes],
    )
    return tc.check_with_detector(
        lambda: InstabilityClassifier(ClassifierParams(), DEFAULT_DT), data, tc.windows(data)
    )


# ----------------------------------------------------------------------------- held-out check
CALIBRATED_IMU = ImuParams(
    acc_offset_error_std_mps2=0.0,
    acc_scale_error_std=0.0,
    gyro_bias_std_radps=0.0,
    gyro_scale_error_std=0.0,
)
CHECK_UNITS: tuple[tuple[str, ImuParams], ...] = (
    ("default IMU", ImuParams()),
    ("calibrated IMU", CALIBRATED_IMU),
    ("calibrated IMU, instantaneous acc", replace(CALIBRATED_IMU, acc_period_mean=False)),
)
# The defaults before this tuning existed (hand-picked), for the before/after figures.
HAND_PICKED: tuple[NDArray[np.float64], NDArray[np.float64]] = (
    np.diag([1.0e-5, 4.0e-2]),
    np.diag([2.5e-2, 4.0e-4]),
)
CHECK_RUNS: tuple[tuple[str, str, tuple[float, float, float]], ...] = (
    ("walk 0.1 m/s", "walk", (0.1, 0.0, 0.0)),
    ("walk 0.2 m/s", "walk", (0.2, 0.0, 0.0)),
    ("stand", "stand", (0.0, 0.0, 0.0)),
    ("kick", "kick", (0.0, 0.0, 0.0)),
)


def accuracy_check(
    candidates: dict[str, tuple[NDArray, NDArray]],
    seeds: Sequence[int],
    duration: float,
    skip_s: float = 2.0,
) -> list[dict]:
    """Not used for tuning: the integer filter (env's form) on fresh simulations (``seeds``,
    the sensor report's recording) read by the units of :data:`CHECK_UNITS` (calibrated:
    per-unit calibration residuals off, noise and drift on). Per row (run, seed, unit,
    candidate Q/R): RMSE of roll and pitch together and mean error per axis over
    ``t >= skip_s``, and the RMSE once the unit's accelerometer offset angle — a tilt no
    filter can tell from a real one — is taken off the error."""
    from pushbench.envs.sensing.recording import record as record_run

    cal = ImuParams().nominal_calibration()
    names, params = zip(*CHECK_UNITS, strict=True)
    rows = []
    for label, motion, command in CHECK_RUNS:
        for seed in seeds:
            rec = record_run(duration, seed, motion, command, units=params)
            keep = rec.t >= skip_s
            for unit_name, unit in zip(names, rec.units, strict=True):
                off = unit.acc_offset_mps2
                offset_deg = np.degrees([math.asin(off[1] / cal.g), -math.asin(off[0] / cal.g)])
                for name, (Q, R) in candidates.items():
                    f = integer_filter(cal, Q, R)
                    angle = np.array(
                        [
                            f.update_one(a, w)[0]
                            for a, w in zip(unit.acc.tolist(), unit.gyro.tolist(), strict=True)
                        ]
                    )
                    e = np.degrees(angle - rec.truth[:, :2])[keep]
                    rows.append(
                        {
                            "run": label,
                            "seed": seed,
                            "unit": unit_name,
                            "filter": name,
                            "rmse": float(np.sqrt(np.mean(e**2))),
                            "rmse_no_offset": float(np.sqrt(np.mean((e - offset_deg) ** 2))),
                            "mean": e.mean(axis=0).tolist(),
                            "fell": rec.fell is not None,
                        }
                    )
    return rows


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


def main(argv: list[str] | None = None) -> int:
    """Record (or load), optimise, print the figures and the paste block."""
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
    print(f"(tune-filter took {time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
