"""Offline steady-state gain (paper §2.3) against scipy's independent DARE solver."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import example, given, settings
from hypothesis import strategies as st

from pushbench.envs.sensing.kalman_gain import (
    DEFAULT_Q,
    DEFAULT_R,
    attitude_gain,
    attitude_model,
    steady_state_gain,
)

CASES = [
    (0.01, DEFAULT_Q, DEFAULT_R),
    (0.01, np.diag([1e-6, 1e-2]), np.diag([1e-2, 4e-4])),
    (0.005, np.array([[2e-6, 1e-6], [1e-6, 3e-3]]), np.array([[4e-2, 1e-3], [1e-3, 1e-3]])),
    (0.02, np.diag([0.0, 1e-3]), np.diag([1e-2, 1e-3])),  # Q only PSD: still converges
    (0.1, np.diag([1e-4, 1e-2]), np.diag([1e-1, 1e-2])),
]


def _scipy_gain(dt: float, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The filter DARE is the dual of the control one: solve_discrete_are(Aᵀ, Hᵀ, Q, R)."""
    A, H = attitude_model(dt)
    P = scipy.linalg.solve_discrete_are(A.T, H.T, Q, R)
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
    return K, P


@pytest.mark.parametrize(("dt", "Q", "R"), CASES)
def test_riccati_gain_matches_scipy_dare(dt: float, Q: np.ndarray, R: np.ndarray) -> None:
    """If this fails the Riccati iteration converges to the wrong P (e.g. a-posteriori
    instead of a-priori, a transposed A, or a stopping rule that quits too early), so the
    microcontroller would run a suboptimal constant gain."""
    A, H = attitude_model(dt)
    res = steady_state_gain(A, H, Q, R)
    K_ref, P_ref = _scipy_gain(dt, Q, R)
    np.testing.assert_allclose(res.K, K_ref, rtol=1e-9, atol=0)
    np.testing.assert_allclose(res.P, P_ref, rtol=1e-9, atol=0)


@settings(max_examples=15, deadline=None)
@given(
    q_phi=st.floats(-7, -3),
    q_omega=st.floats(-4, -1),
    r_phi=st.floats(-3, -1),
    r_omega=st.floats(-4, -2),
)
# The slowest corner of the box (tiny Q_ΦΦ, large R_ΦΦ: closed-loop ρ ≈ 0.9986); a stopping
# rule relative to max|P| quit here with K_ΦΦ 2.5e-9 off.
@example(q_phi=-7.0, q_omega=-1.0, r_phi=-1.0, r_omega=-3.0)
@example(q_phi=-7.0, q_omega=-4.0, r_phi=-1.0, r_omega=-2.0)
@example(q_phi=-3.0, q_omega=-1.0, r_phi=-3.0, r_omega=-4.0)
def test_riccati_gain_matches_scipy_over_random_diagonal_covariances(
    q_phi: float, q_omega: float, r_phi: float, r_omega: float
) -> None:
    """If this fails the iteration disagrees with scipy somewhere in the experimentally
    plausible range of Q and R (log-uniform), not only at the hand-picked cases."""
    Q = np.diag([10**q_phi, 10**q_omega])
    R = np.diag([10**r_phi, 10**r_omega])
    res = attitude_gain(0.01, Q, R)
    K_ref, _ = _scipy_gain(0.01, Q, R)
    np.testing.assert_allclose(res.K, K_ref, rtol=1e-9, atol=0)


def test_gain_does_not_depend_on_random_initial_covariance() -> None:
    """If this fails the paper's "starting with a random P0" would give a P0-dependent K,
    i.e. the iteration has not reached the unique stabilising solution."""
    A, H = attitude_model(0.01)
    rng = np.random.default_rng(3)
    K_ref = steady_state_gain(A, H, DEFAULT_Q, DEFAULT_R).K
    for _ in range(3):
        M = rng.normal(size=(2, 2)) * 10 ** rng.uniform(-3, 2)
        K = steady_state_gain(A, H, DEFAULT_Q, DEFAULT_R, P0=M @ M.T).K
        np.testing.assert_allclose(K, K_ref, rtol=1e-9)


def test_converged_covariance_is_a_riccati_fixed_point_and_filter_is_stable() -> None:
    """If this fails P is not stationary under one more predict/correct cycle, or the
    closed loop (I-K)A is unstable, which would make the integer filter's overflow proof void."""
    A, H = attitude_model(0.01)
    res = steady_state_gain(A, H, DEFAULT_Q, DEFAULT_R)
    P = res.P
    P_next = A @ (P - P @ H.T @ np.linalg.solve(H @ P @ H.T + DEFAULT_R, H @ P)) @ A.T + DEFAULT_Q
    np.testing.assert_allclose(P_next, P, rtol=1e-10)
    assert np.max(np.abs(np.linalg.eigvals((np.eye(2) - res.K @ H) @ A))) < 1
    # Default gain is in the intended regime: slow accelerometer pull, gyro-dominated rate.
    assert 0.005 < res.K[0, 0] < 0.05
    assert 0.9 < res.K[1, 1] < 1.0


def test_attitude_model_is_the_papers_integrator() -> None:
    """If this fails the model is not Φ⁻ = Φ + ω δt, ω⁻ = ω with both states measured."""
    A, H = attitude_model(0.01)
    np.testing.assert_array_equal(A, [[1.0, 0.01], [0.0, 1.0]])
    np.testing.assert_array_equal(H, np.eye(2))


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan"), float("inf"), "0.01", True])
def test_attitude_model_rejects_bad_dt(dt: object) -> None:
    """If this fails a non-positive or non-numeric δt silently builds a meaningless model."""
    with pytest.raises(ValueError, match="dt"):
        attitude_model(dt)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"Q": [[1e-5, 1e-3], [0.0, 4e-2]]}, "Q must be symmetric"),
        ({"Q": np.diag([1e-5, -4e-2])}, "Q must be symmetric positive semidefinite"),
        ({"R": np.diag([2.5e-2, 0.0])}, "R must be symmetric positive definite"),
        ({"R": [[1.0, 2.0], [2.0, 1.0]]}, "R must be symmetric positive definite"),
        ({"Q": np.eye(3)}, r"Q must have shape \(2, 2\)"),
        ({"R": np.eye(3)}, r"R must have shape \(2, 2\)"),
        ({"A": np.eye(2)[:1]}, "A must be a square"),
        ({"H": np.eye(3)}, "H must have shape"),
        ({"P0": -np.eye(2)}, "P0 must be symmetric positive semidefinite"),
        ({"Q": [[np.nan, 0], [0, 1]]}, "Q must be finite"),
        ({"max_iter": 1}, "max_iter"),
        ({"max_iter": 0}, "max_iter"),
        ({"tol": -1.0}, "tol"),
    ],
)
def test_steady_state_gain_rejects_bad_arguments(kwargs: dict, match: str) -> None:
    """If this fails a malformed covariance or a non-converged iteration would hand the
    microcontroller a gain with no optimality (or stability) guarantee, without telling."""
    A, H = attitude_model(0.01)
    args = {"A": A, "H": H, "Q": DEFAULT_Q, "R": DEFAULT_R} | kwargs
    with pytest.raises(ValueError, match=match):
        steady_state_gain(**args)


def test_undetectable_model_fails_to_converge() -> None:
    """If this fails an undetectable system (nothing measured, unstable mode) would return a
    "gain" from a diverging covariance instead of raising."""
    A = np.array([[1.1, 0.0], [0.0, 1.0]])
    H = np.array([[0.0, 1.0]])
    with pytest.raises(ValueError, match="did not converge"):
        steady_state_gain(A, H, np.eye(2), np.eye(1), max_iter=5000)
