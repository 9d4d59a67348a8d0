"""The offline filter of ``pushbench tune-filter``: the steady-state Kalman filter as IIR filters,
its figures against the truth, and the (Q, R) search.

The steady-state filter is linear time-invariant, so its angle and rate for any (Q, R) are two
``scipy.signal.lfilter`` passes over the counts (the integer filter differs from it by its
proven rounding bound). :func:`optimise` minimises the angle RMSE (every group weighted alike)
with ``scipy.optimize.differential_evolution`` then Nelder–Mead, a push rate lag beyond a
limit penalised out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_discrete_are
from scipy.optimize import differential_evolution, minimize
from scipy.signal import lfilter, ss2tf

from pushbench.baselines.filter_tuning.data import GROUPS, MAX_LAG_STEPS, Measured
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter
from pushbench.envs.sensing.fixed_point_filter import FixedPointKalmanFilter
from pushbench.envs.sensing.imu import ImuParams
from pushbench.envs.sensing.imu_calibration import ImuCalibration
from pushbench.envs.sensing.kalman_gain import (
    DEFAULT_DT,
    DEFAULT_Q,
    DEFAULT_R,
    attitude_gain,
    attitude_model,
    bias_model,
)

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
