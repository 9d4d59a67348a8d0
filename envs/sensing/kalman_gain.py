"""Offline steady-state Kalman gain for the paper's per-axis attitude model (§2.1, §2.3).

Per axis the state is ``x = (Φ, ω)`` (angle, rate), the model is a constant-rate
integrator ``A = [[1, δt], [0, 1]]`` and both components are measured (accelerometer angle,
gyro rate), so ``H = I``. With constant ``Q`` and ``R`` the gain converges, and the paper
computes it once offline "starting with a random error covariance P0" — here by iterating
the Riccati recursion until it stops changing. The microcontroller then only ever applies
the constant ``K``.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "DEFAULT_BIAS_Q",
    "DEFAULT_BIAS_R",
    "DEFAULT_DT",
    "DEFAULT_Q",
    "DEFAULT_R",
    "GainResult",
    "attitude_gain",
    "attitude_model",
    "bias_model",
    "steady_state_gain",
]

DEFAULT_DT = 0.01
"""The paper's sample period: new sensor data every 10 ms (§2.2, footnote a)."""

# The filter's process noise Q and measurement noise R per axis, in SI units (rad, rad/s):
# diag(Q_ΦΦ rad², Q_ωω (rad/s)²) and diag(R_ΦΦ rad², R_ωω (rad/s)²). Only the ratios of Q and
# R set K; R_ωω is the gyro's noise plus one-count quantisation, (0.02 rad/s)².
# * Q_ΦΦ / R_ΦΦ: K11 ≈ 0.0105, the accelerometer pulls the gyro-integrated angle back with a
#   time constant δt/K11 ≈ 0.95 s.
# * Q_ωω = 40 (rad/s)²: the constant-rate model is not trusted at all, K22 = 1 − 1e-5 and
#   K21 ≈ 0, so the filtered rate is the gyro's, without lag (any larger value gives the same
#   K to 1e-5).
# How these were chosen (`pushbench tune-filter`, the training split): docs/tuning.md.
DEFAULT_Q: NDArray[np.float64] = np.diag([5.88e-7, 40.0])
DEFAULT_R: NDArray[np.float64] = np.diag([5.66e-3, 4.0e-4])

# The bias filter's (:func:`bias_model`): diag(Q_ΦΦ, Q_ωω, Q_ββ) and diag(R_ΦΦ, R_ωω), SI units.
# Only the ratios set K = [[0.0067, 0], [0.0022, 1 − 1e-5], [−0.0022, 0]]: the accelerometer
# pulls the angle back (δt/K11 ≈ 1.5 s) and the same angle innovation moves the bias estimate;
# the closed loop's angle and bias modes settle together (poles 0.9967, about 3 s), and the
# rate is the gyro's minus the bias. Q_ΦΦ is negligible: once the bias is estimated, the
# gyro's integral needs no angle noise of its own. How these were chosen (`pushbench
# tune-filter --filter fixed_point_bias`, the training split): docs/tuning.md.
DEFAULT_BIAS_Q: NDArray[np.float64] = np.diag([1e-11, 40.0, 1e-6])
DEFAULT_BIAS_R: NDArray[np.float64] = np.diag([0.2, 4.0e-4])


class GainResult(NamedTuple):
    """Steady-state gain ``K`` and the converged *a-priori* error covariance ``P``.

    ``P`` solves the filter DARE, i.e. ``scipy.linalg.solve_discrete_are(A.T, H.T, Q, R)``,
    and ``K = P Hᵀ (H P Hᵀ + R)⁻¹``.
    """

    K: NDArray[np.float64]
    P: NDArray[np.float64]
    iterations: int


def attitude_model(dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(A, H)`` of the paper's per-axis model for sample period ``dt`` seconds."""
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)):
        raise ValueError(f"dt={dt!r} must be a real number of seconds in (0, inf)")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt={dt!r} is outside the allowed range (0, inf) seconds")
    A = np.array([[1.0, float(dt)], [0.0, 1.0]])
    H = np.eye(2)
    return A, H


def bias_model(dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(A, H)`` of the per-axis model with a gyro bias, state ``(Φ, ω, β)``: the bias is
    constant (a random walk through ``Q``) and the gyro reads ``ω + β``."""
    A2, _ = attitude_model(dt)
    A = np.eye(3)
    A[:2, :2] = A2
    H = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    return A, H


def _matrix(name: str, value: ArrayLike, shape: tuple[int, int]) -> NDArray[np.float64]:
    try:
        m = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real {shape[0]}x{shape[1]} matrix: {exc}") from None
    if m.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} must be finite, got {m.tolist()}")
    return m


def _check_covariance(name: str, m: NDArray[np.float64], *, definite: bool) -> None:
    """Symmetric and PSD (or PD): otherwise the Riccati recursion has no meaning."""
    scale = max(float(np.max(np.abs(m))), 1e-300)
    if not np.allclose(m, m.T, rtol=0.0, atol=1e-12 * scale):
        raise ValueError(f"{name} must be symmetric, got {m.tolist()}")
    eig = np.linalg.eigvalsh(0.5 * (m + m.T))
    kind = "positive definite" if definite else "positive semidefinite"
    bad = eig.min() <= 0 if definite else eig.min() < -1e-12 * scale
    if bad:
        raise ValueError(
            f"{name} must be symmetric {kind}, got eigenvalues {eig.tolist()} "
            f"(allowed: all {'> 0' if definite else '>= 0'})"
        )


def steady_state_gain(
    A: ArrayLike,
    H: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    P0: ArrayLike | None = None,
    tol: float = 1e-14,
    max_iter: int = 200_000,
) -> GainResult:
    """Iterate the Riccati recursion from ``P0`` until the a-priori covariance is stationary.

        One iteration is the filter's own update: ``K = P⁻Hᵀ(HP⁻Hᵀ+R)⁻¹``, the Joseph-form
    a-posteriori ``P = (I-KH)P⁻(I-KH)ᵀ + KRKᵀ`` (stays symmetric PSD in floating point), then
    ``P⁻ ← A P Aᵀ + Q``. It stops when the estimated error still left in every element,
    ``change / (1 - q)`` with ``q`` the observed contraction ratio of successive changes, is
    below ``tol`` relative to that element. ``P0`` defaults to the identity: the limit
    does not depend on it when the model is detectable, which the paper's "random P0" relies
    on. Raises ``ValueError`` naming the argument for malformed input or no convergence.
    """
    A_shape = np.shape(A)
    if len(A_shape) != 2 or A_shape[0] != A_shape[1] or A_shape[0] == 0:
        raise ValueError(f"A must be a square (n, n) matrix, got shape {A_shape}")
    n = A_shape[0]
    A = _matrix("A", A, (n, n))
    H_shape = np.shape(H)
    if len(H_shape) != 2 or H_shape[1] != n or H_shape[0] == 0:
        raise ValueError(f"H must have shape (m, {n}), got shape {H_shape}")
    m = H_shape[0]
    H = _matrix("H", H, (m, n))
    Q = _matrix("Q", Q, (n, n))
    R = _matrix("R", R, (m, m))
    _check_covariance("Q", Q, definite=False)
    _check_covariance("R", R, definite=True)
    P = np.eye(n) if P0 is None else _matrix("P0", P0, (n, n))
    _check_covariance("P0", P, definite=False)
    if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol={tol!r} is outside the allowed range (0, inf)")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter={max_iter!r} must be an integer >= 1")

    eye = np.eye(n)
    # Below ~32 ulp the change is rounding noise, not convergence progress.
    threshold = max(float(tol), 32 * np.finfo(np.float64).eps)
    diverged = ""
    prev_change = np.inf
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for it in range(1, int(max_iter) + 1):
            K = _gain(P, H, R)
            IKH = eye - K @ H
            P_post = IKH @ P @ IKH.T + K @ R @ K.T
            P_next = A @ P_post @ A.T + Q
            P_next = 0.5 * (P_next + P_next.T)
            delta = np.abs(P_next - P)
            P = P_next
            if not np.all(np.isfinite(P)):
                diverged = f" (covariance diverged after {it} iterations)"
                break
            # Relative per element, not to max|P|: a small element (P_ΦΦ next to a large
            # P_ωω) sets a small gain entry that must be as accurate as the large ones.
            floor = 32 * np.finfo(np.float64).eps * max(float(np.max(np.abs(P))), 1e-300)
            change = float(np.max(delta / np.maximum(np.abs(P), floor)))
            # The recursion contracts geometrically with ratio q ≈ ρ² near the fixed point,
            # so the error still left is about change·q/(1-q), large when ρ is close to 1
            # (slow filters: tiny Q_ΦΦ against a large R_ΦΦ).
            q = change / prev_change if prev_change > 0 else 0.0
            prev_change = change
            # At the rounding floor the ratio is noise and more iterations cannot help.
            at_floor = change <= 4 * np.finfo(np.float64).eps
            if at_floor or (q < 1.0 and change / (1.0 - q) <= threshold):
                return GainResult(K=_gain(P, H, R), P=P, iterations=it)
    raise ValueError(
        f"Riccati iteration did not converge within max_iter={max_iter} (tol={tol}){diverged}; "
        "is (A, H) detectable and (A, Q) stabilisable?"
    )


def _gain(P: NDArray[np.float64], H: NDArray[np.float64], R: NDArray[np.float64]) -> Any:
    S = H @ P @ H.T + R
    # K = P Hᵀ S⁻¹, via a solve on the symmetric S rather than an explicit inverse.
    return np.linalg.solve(S, H @ P).T


def attitude_gain(
    dt: float = DEFAULT_DT,
    Q: ArrayLike | None = None,
    R: ArrayLike | None = None,
) -> GainResult:
    """Steady-state gain of the paper's attitude model (defaults: :data:`DEFAULT_Q`, ``R``)."""
    A, H = attitude_model(dt)
    return steady_state_gain(A, H, DEFAULT_Q if Q is None else Q, DEFAULT_R if R is None else R)
