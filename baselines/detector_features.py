"""The learned detector's features and model: a window of filtered IMU relative to a slow
running mean, its positive and negative parts and the newest step's products, and the
logistic regression fitted on them (:func:`fit_logistic`). The detector, its file and its
training are :mod:`pushbench.baselines.learned_detector` (which re-exports these names).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import minimize
from scipy.signal import lfilter
from scipy.special import expit, log_expit

CHANNELS: tuple[str, ...] = ("roll", "pitch", "roll_rate", "pitch_rate")
N_CHANNELS = len(CHANNELS)
N_EXTRA = 4  # angle², rate², roll·roll_rate, pitch·pitch_rate at the newest step


def n_features(window: int) -> int:
    """Feature count for a window of ``window`` steps."""
    return 2 * N_CHANNELS * window + N_EXTRA


# ----------------------------------------------------------------------------- features
def neutral_deviation(obs: np.ndarray, alpha: float) -> np.ndarray:
    """``obs`` (n, 4) minus its running mean ``n_k = α·x_k + (1 − α)·n_{k−1}``, ``n_0 = x_0``.

    The same recursion, in the same floating-point order, as :meth:`LearnedDetector.update`.
    """
    obs = np.asarray(obs, dtype=np.float64)
    if len(obs) == 0:
        return obs.copy()
    zi = ((1.0 - alpha) * obs[0])[None, :]
    neutral, _ = lfilter([alpha], [1.0, alpha - 1.0], obs, axis=0, zi=zi)
    return obs - neutral


def window_features(windows: np.ndarray) -> np.ndarray:
    """Raw (unstandardised) features of deviation windows ``(..., window, 4)``, oldest first."""
    w = np.asarray(windows, dtype=np.float64)
    lead = w.shape[:-2]
    pos = np.maximum(w, 0.0).reshape(*lead, -1)
    neg = np.maximum(-w, 0.0).reshape(*lead, -1)
    d = w[..., -1, :]
    extra = np.stack(
        [
            d[..., 0] ** 2 + d[..., 1] ** 2,
            d[..., 2] ** 2 + d[..., 3] ** 2,
            d[..., 0] * d[..., 2],
            d[..., 1] * d[..., 3],
        ],
        axis=-1,
    )
    return np.concatenate([pos, neg, extra], axis=-1)


def episode_features(obs: np.ndarray, window: int, alpha: float) -> np.ndarray:
    """Raw features of every step of one episode ``(n, 4)`` -> ``(n, n_features(window))``.

    Before the episode's first step the deviation is taken as 0 (the window is zero-padded),
    as the per-step detector starts with an empty, zeroed window.
    """
    dev = neutral_deviation(obs, alpha)
    padded = np.concatenate([np.zeros((window - 1, N_CHANNELS)), dev], axis=0)
    views = np.lib.stride_tricks.sliding_window_view(padded, window, axis=0)  # (n, 4, W)
    return window_features(np.swapaxes(views, -1, -2))


# ----------------------------------------------------------------------------- the model
def log_loss(
    params: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    sample_weight: np.ndarray,
    l2: float,
) -> tuple[float, np.ndarray]:
    """Weighted mean log loss of ``σ(x·w + b)`` plus ``l2/2·|w|²`` and its gradient.

    ``params = [w..., b]``. Written with ``log_expit`` so that confident predictions do not
    overflow (``log(1 + e^z)`` for large ``z``).
    """
    w, b = params[:-1], params[-1]
    z = x @ w + b
    s = sample_weight / sample_weight.sum()
    # -[y log σ(z) + (1 - y) log σ(-z)]
    loss = -float(np.dot(s, y * log_expit(z) + (1.0 - y) * log_expit(-z)))
    loss += 0.5 * l2 * float(np.dot(w, w))
    r = s * (expit(z) - y)
    grad = np.empty_like(params)
    grad[:-1] = x.T @ r + l2 * w
    grad[-1] = r.sum()
    return loss, grad


def fit_logistic(
    x: np.ndarray,
    y: np.ndarray,
    sample_weight: np.ndarray | None = None,
    l2: float = 1e-4,
    max_iter: int = 1000,
    tol: float = 1e-10,
) -> tuple[np.ndarray, float, Any]:
    """Regularised logistic regression; returns ``(w, b, scipy OptimizeResult)``.

    The objective is strictly convex for ``l2 > 0``, so L-BFGS from zero reaches the unique
    minimum; it fails loudly (ValueError) rather than returning a half-fitted model.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or y.shape != (len(x),):
        raise ValueError(f"x must be (n, d) and y (n,), got {x.shape} and {y.shape}")
    if not np.all((y == 0.0) | (y == 1.0)):
        raise ValueError("y must hold 0/1 labels")
    sw = np.ones(len(x)) if sample_weight is None else np.asarray(sample_weight, np.float64)
    if sw.shape != y.shape or np.any(sw < 0) or not sw.sum() > 0:
        raise ValueError("sample_weight must be (n,), >= 0, not all zero")
    if not (math.isfinite(l2) and l2 >= 0):
        raise ValueError(f"l2 must be a finite number >= 0, got {l2!r}")
    res = minimize(
        log_loss,
        np.zeros(x.shape[1] + 1),
        args=(x, y, sw, float(l2)),
        jac=True,
        method="L-BFGS-B",
        options={"maxiter": max_iter, "ftol": tol, "gtol": 1e-8},
    )
    if not np.all(np.isfinite(res.x)):
        raise ValueError(f"logistic regression diverged: {res.message}")
    return res.x[:-1].copy(), float(res.x[-1]), res
