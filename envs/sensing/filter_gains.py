"""The filters' steady-state Kalman gains, memoised: filters are built often, K is offline.

:func:`gain_for` (the paper's two states, by the Riccati iteration of
:mod:`~pushbench.envs.sensing.kalman_gain`) and :func:`bias_gain_for` (angle, rate and gyro
bias, by the filter DARE).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from pushbench.envs.sensing.kalman_gain import (
    DEFAULT_BIAS_Q,
    DEFAULT_BIAS_R,
    DEFAULT_Q,
    DEFAULT_R,
    attitude_gain,
    bias_model,
)

__all__ = ["bias_gain_for", "gain_for"]


def gain_for(dt: float, Q: ArrayLike | None, R: ArrayLike | None) -> NDArray[np.float64]:
    """Steady-state K for (dt, Q, R), memoised: filters are built often, K is offline."""
    Qt = _as_key(DEFAULT_Q if Q is None else Q, "Q")
    Rt = _as_key(DEFAULT_R if R is None else R, "R")
    return _gain_cached(float(dt), Qt, Rt).copy()


def _as_key(m: ArrayLike, name: str) -> tuple[float, ...]:
    arr = np.asarray(m, dtype=np.float64)
    if arr.shape != (2, 2):
        raise ValueError(f"{name} must have shape (2, 2), got {arr.shape}")
    return tuple(float(v) for v in arr.ravel())


_GAIN_CACHE: dict[tuple[Any, ...], NDArray[np.float64]] = {}


def _gain_cached(dt: float, Q: tuple[float, ...], R: tuple[float, ...]) -> NDArray[np.float64]:
    key = (dt, Q, R)
    if key not in _GAIN_CACHE:
        K = attitude_gain(dt, np.reshape(Q, (2, 2)), np.reshape(R, (2, 2))).K
        K.setflags(write=False)
        _GAIN_CACHE[key] = K
    return _GAIN_CACHE[key]


_BIAS_GAIN_CACHE: dict[tuple[Any, ...], NDArray[np.float64]] = {}


def bias_gain_for(dt: float, Q: ArrayLike | None, R: ArrayLike | None) -> NDArray[np.float64]:
    """Steady-state K (3×2) of the bias model for ``(dt, Q, R)``, memoised (K is offline).

    The a-priori covariance solves the filter DARE (``scipy.linalg.solve_discrete_are``; the
    Riccati iteration of :func:`~pushbench.envs.sensing.kalman_gain.steady_state_gain` reaches
    the same K but needs ~10⁴ iterations for the slow bias state)."""
    Qa = _covariance("Q", DEFAULT_BIAS_Q if Q is None else Q, 3, "(angle, rate, bias)")
    Ra = _covariance("R", DEFAULT_BIAS_R if R is None else R, 2, "(accelerometer, gyro)")
    if not np.all(np.linalg.eigvalsh(Ra) > 0):
        raise ValueError(f"R={Ra.tolist()} must be positive definite")
    key = (float(dt), Qa.tobytes(), Ra.tobytes())
    if key not in _BIAS_GAIN_CACHE:
        A, H = bias_model(dt)
        try:
            P = scipy.linalg.solve_discrete_are(A.T, H.T, Qa, Ra)
        except (ValueError, np.linalg.LinAlgError) as exc:
            msg = f"Q={Qa.tolist()}, R={Ra.tolist()}: no steady-state gain ({exc})"
            raise ValueError(msg) from None
        K = np.linalg.solve(H @ P @ H.T + Ra, H @ P).T
        K.setflags(write=False)
        _BIAS_GAIN_CACHE[key] = K
    return _BIAS_GAIN_CACHE[key].copy()


def _covariance(name: str, value: ArrayLike, n: int, axes: str) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (n, n):
        raise ValueError(f"{name} must have shape ({n}, {n}) {axes}, got {arr.shape}")
    if not np.all(np.isfinite(arr)) or not np.allclose(arr, arr.T):
        raise ValueError(f"{name}={arr.tolist()} must be a finite symmetric matrix")
    if np.linalg.eigvalsh(arr).min() < 0:
        raise ValueError(f"{name}={arr.tolist()} must be positive semi-definite")
    return arr
