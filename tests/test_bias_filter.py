"""The integer filter with a gyro-bias state (``imu_filter="fixed_point_bias"``).

Checked against independent references: the gain against the Riccati iteration of
``kalman_gain`` (scipy's DARE solves it in the filter), the integer arithmetic against its
float64 twin and its proven rounding bound, the overflow proof against adversarial ADC input
in int64, the bias estimate against a unit with a known gyro bias.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pushbench  # noqa: F401  (registers the ids)
from pushbench.envs.sensing.bias_filter import (
    FixedPointBiasKalmanFilter,
    bias_gain_for,
    blocked_closed_loop_sums,
)
from pushbench.envs.sensing.fixed_point_filter import FixedPointKalmanFilter, closed_loop_sums
from pushbench.envs.sensing.imu_calibration import ImuCalibration
from pushbench.envs.sensing.kalman_gain import (
    DEFAULT_BIAS_Q,
    DEFAULT_BIAS_R,
    bias_model,
    steady_state_gain,
)
from pushbench.envs.sensing.reference_filters import FloatBiasKalmanFilter
from pushbench.tests.test_vector_env import HARSH, run_against_singles

GAINS = ("paper", "integer")


def _random_counts(rng: np.random.Generator, n: int, batch: int = 1) -> tuple:
    """Counts around the zero with slow tilt, vibration and a gyro offset, inside the ADC."""
    cal = ImuCalibration()
    t = np.arange(n)[:, None]
    tilt = 40 * np.sin(2 * np.pi * t / 700) + rng.normal(0, 6, (n, 2))
    rate = 30 * np.cos(2 * np.pi * t / 90) + 4 + rng.normal(0, 2, (n, 2))
    acc = np.zeros((n, batch, 3), dtype=np.int64)
    gyro = np.zeros((n, batch, 3), dtype=np.int64)
    z_acc, z_gyro = np.array(cal.acc_zero), np.array(cal.gyro_zero)
    for b in range(batch):
        acc[:, b, 0] = z_acc[0] - np.rint(tilt[:, 1] + b)
        acc[:, b, 1] = z_acc[1] + np.rint(tilt[:, 0] - b)
        acc[:, b, 2] = z_acc[2] + 90
        gyro[:, b, 0] = z_gyro[0] + np.rint(rate[:, 0] + b)
        gyro[:, b, 1] = z_gyro[1] + np.rint(rate[:, 1] - b)
        gyro[:, b, 2] = z_gyro[2]
    return np.clip(acc, 0, cal.adc_max), np.clip(gyro, 0, cal.adc_max)


def test_gain_is_the_riccati_fixed_point() -> None:
    """scipy's DARE and kalman_gain's own Riccati iteration give the same K: a wrong model
    (A, H) or a transposed solve would give another gain."""
    A, H = bias_model(0.01)
    Q = np.diag([5.88e-8, 40.0, 1e-8])
    ref = steady_state_gain(A, H, Q, DEFAULT_BIAS_R).K
    np.testing.assert_allclose(bias_gain_for(0.01, Q, DEFAULT_BIAS_R), ref, rtol=1e-9, atol=1e-12)
    # The bias is seen only through the angle: the gyro innovation goes to the rate (K ≈ 1),
    # and the bias and rate entries of the angle innovation are equal and opposite.
    K = bias_gain_for(0.01, DEFAULT_BIAS_Q, DEFAULT_BIAS_R)
    assert K[1, 1] == pytest.approx(1.0, abs=1e-4)
    assert K[2, 0] == pytest.approx(-K[1, 0], rel=1e-3)


def test_blocked_sums_match_the_one_product_at_a_time_bound() -> None:
    """The blocked impulse-response sums equal the paper filter's (one power per product) on
    the same stable matrix: a block boundary dropped or counted twice would change them."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        M = rng.normal(size=(3, 3))
        F = 0.97 * M / max(abs(np.linalg.eigvals(M)))
        ref_total, ref_sup = closed_loop_sums(F)
        total, sup = blocked_closed_loop_sums(F, block=16)
        np.testing.assert_allclose(total, ref_total, rtol=1e-6)
        assert sup == pytest.approx(ref_sup, rel=1e-12)
    with pytest.raises(ValueError, match="not stable"):
        blocked_closed_loop_sums(np.eye(3) * 1.01, max_blocks=10)


@pytest.mark.parametrize("gain", GAINS)
def test_integer_filter_is_its_float_twin_within_the_rounding_bound(gain: str) -> None:
    """The integer arithmetic is the float64 filter with the same effective gain and the
    linearised arcsin, up to its proven rounding bound: a wrong shift, a dropped bias term
    or a rounding in the wrong place leaves the bound."""
    rng = np.random.default_rng(1)
    acc, gyro = _random_counts(rng, 3000)
    f = FixedPointBiasKalmanFilter(1, gain=gain)
    twin = FloatBiasKalmanFilter(1, gain=f.effective_gain, linearize=True)
    bound = f.rounding_error_bound()
    worst = np.zeros(3)
    for k in range(len(acc)):
        a, w = f.update(acc[k], gyro[k]), twin.update(acc[k], gyro[k])
        d = [np.abs(a.angle - w.angle).max(), np.abs(a.rate - w.rate).max()]
        d.append(np.abs(f.bias - twin.bias).max())
        worst = np.maximum(worst, d)
    assert np.all(worst <= bound), (worst, bound)
    assert math.degrees(worst[0]) < 0.05  # the integer-vs-float target
    assert worst[0] > 0  # it is integer arithmetic, not the float filter again


@pytest.mark.parametrize("gain", GAINS)
def test_overflow_proof_holds_on_adversarial_input(gain: str) -> None:
    """Saturated, alternating and ramping counts at the ends of the ADC range, in int64: no
    intermediate leaves int32 and none exceeds its proven bound (a bound that is not an
    upper bound would let the int32 path wrap)."""
    cal = ImuCalibration()
    hi = cal.adc_max
    f = FixedPointBiasKalmanFilter(1, gain=gain, checked=True)
    patterns = [
        (np.full(3, hi), np.full(3, hi)),
        (np.zeros(3, dtype=int), np.zeros(3, dtype=int)),
    ]
    for k in range(4000):
        acc, gyro = patterns[(k // 37) % 2] if k < 2000 else patterns[k % 2]
        f.update(acc[None], gyro[None] if k % 500 < 400 else np.full((1, 3), hi))
    seen, bound = f.max_abs_seen, f.worst_case
    assert set(seen) <= set(bound)
    for name, value in seen.items():
        assert value <= bound[name], name
    assert seen["bias"] > 1e6  # the input did drive the bias state far from zero


def test_bias_estimate_converges_to_the_units_gyro_bias() -> None:
    """A resting unit whose gyro reads +6 counts: the bias filter estimates 6 counts of bias
    and keeps the angle at the truth (0), where the paper's two-state filter turns the bias
    into a standing tilt of about bias·δt/K11."""
    cal = ImuCalibration()
    acc = np.array([[cal.acc_zero[0], cal.acc_zero[1], cal.acc_zero[2] + 90]])
    gyro = np.array([[cal.gyro_zero[0] + 6, cal.gyro_zero[1] - 6, cal.gyro_zero[2]]])
    bias_f = FixedPointBiasKalmanFilter(1)
    paper_f = FixedPointKalmanFilter(1)
    for _ in range(6000):  # 60 s
        out_b, out_p = bias_f.update(acc, gyro), paper_f.update(acc, gyro)
    expected = np.array([6, -6]) / cal.gyro_counts_per_radps
    np.testing.assert_allclose(bias_f.bias[0], expected, rtol=0.02)
    # Within the integer dead band: a correction rounds to 0 while |K11·y| < ½ state unit,
    # |y| < 1/(2·K11) ≈ 75 units ≈ 0.03° for the default gain.
    dead_band = 1.0 / (2.0 * bias_f.gain[0, 0] * bias_f.state_scale)
    assert np.abs(out_b.angle).max() <= dead_band + 1.0 / bias_f.state_scale
    assert np.abs(out_b.rate).max() < math.radians(0.05)
    K11 = paper_f.gain[0, 0]
    np.testing.assert_allclose(np.abs(out_p.angle[0]), np.abs(expected) * 0.01 / K11, rtol=0.05)


@pytest.mark.parametrize("gain", GAINS)
def test_batch_rows_are_separate_filters(gain: str) -> None:
    """N robots at once, some rows restarted or updated alone, are N separate filters bit for
    bit (the vector env's batched sensing relies on it)."""
    rng = np.random.default_rng(2)
    acc, gyro = _random_counts(rng, 400, batch=3)
    batch = FixedPointBiasKalmanFilter(3, gain=gain)
    singles = [FixedPointBiasKalmanFilter(1, gain=gain) for _ in range(3)]
    for k in range(len(acc)):
        if k == 200:
            batch.reset_rows([1])
            singles[1].reset()
        rows = [0, 2] if k % 3 == 0 else [0, 1, 2]
        out = batch.update_rows(rows, acc[k, rows], gyro[k, rows])
        for j, r in enumerate(rows):
            ref = singles[r].update(acc[k, r : r + 1], gyro[k, r : r + 1])
            assert np.array_equal(out.angle[j], ref.angle[0])
    for r in range(3):
        for mine, theirs in zip(batch.raw_state, singles[r].raw_state, strict=True):
            assert np.array_equal(mine[r], theirs[0])
    restored = FixedPointBiasKalmanFilter(3, gain=gain)
    restored.reset_rows([2], singles[2].raw_state)
    assert np.array_equal(restored.raw_state.bias[2], singles[2].raw_state.bias[0])


def test_bad_arguments_are_refused_naming_them() -> None:
    """One-line errors naming the argument, its value and what is allowed."""
    with pytest.raises(ValueError, match=r"bias_shift=13 is outside the allowed range \[0, 12\]"):
        FixedPointBiasKalmanFilter(bias_shift=13)
    with pytest.raises(ValueError, match=r"bias_shift=12: products can exceed int32"):
        FixedPointBiasKalmanFilter(bias_shift=12)
    with pytest.raises(ValueError, match=r"Q must have shape \(3, 3\)"):
        FixedPointBiasKalmanFilter(Q=np.eye(2))
    with pytest.raises(ValueError, match="positive semi-definite"):
        FixedPointBiasKalmanFilter(Q=np.diag([1e-7, 40.0, -1e-8]))
    with pytest.raises(ValueError, match="gain_frac_bits applies only to gain='integer'"):
        FixedPointBiasKalmanFilter(gain_frac_bits=8)
    with pytest.raises(ValueError, match="gain='fast' is not one of"):
        FixedPointBiasKalmanFilter(gain="fast")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="rows must be distinct indices"):
        FixedPointBiasKalmanFilter(2).reset_rows([0, 0])


def test_integer_constants_reproduce_the_update() -> None:
    """The published integer constants (what a C port bakes in) are the whole update: an
    implementation from them alone matches the filter bit for bit."""
    f = FixedPointBiasKalmanFilter(1, gain="integer")
    k = f.integer_constants
    cal = f.calibration
    rng = np.random.default_rng(3)
    acc, gyro = _random_counts(rng, 500)
    phi, omega, bias = [0, 0], [0, 0], [0, 0]
    for t in range(len(acc)):
        out = f.update(acc[t], gyro[t])
        a, w = acc[t, 0].tolist(), gyro[t, 0].tolist()
        tilt = (a[1] - cal.acc_zero[1], -(a[0] - cal.acc_zero[0]))
        rate = (w[0] - cal.gyro_zero[0], w[1] - cal.gyro_zero[1])
        for ax in range(2):
            prior = phi[ax] + (omega[ax] + k["half_fdt"]) // k["fdt"]
            b_s = (bias[ax] + k["half_sb"]) >> k["sb"]
            y = ((tilt[ax] * k["c_q"] + k["half_c"]) >> k["bc"]) - prior
            y_w = rate[ax] * k["omega_scale"] - omega[ax] - b_s
            c = [
                ((k[f"k{i}0"] * y + k[f"half{i}0"]) >> k[f"b{i}0"])
                + ((k[f"k{i}1"] * y_w + k[f"half{i}1"]) >> k[f"b{i}1"])
                for i in range(3)
            ]
            phi[ax], omega[ax], bias[ax] = prior + c[0], omega[ax] + c[1], bias[ax] + c[2]
        assert [round(v * f.state_scale) for v in out.angle[0]] == phi
    assert bias != [0, 0]


def test_env_runs_the_bias_filter_and_the_vector_rows_agree() -> None:
    """``imu_filter="fixed_point_bias"`` is an env option, and the native vector env's batched
    sensing (the filter's batch rows) gives each single env's episode bit for bit, through
    pushes, falls and autoresets."""
    env = gym.make("pushbench/Walk-v1", imu_filter="fixed_point_bias", disturbances="none")
    obs, _ = env.reset(seed=5)
    for _ in range(50):
        obs, *_ = env.step(np.zeros(env.action_space.shape))
    assert np.all(np.isfinite(obs)) and obs[0] != 0.0  # the filter's roll estimate moved
    env.close()
    ends = run_against_singles(
        "pushbench/Walk-v1",
        8,
        300,
        4,
        {"batched": True},
        imu_filter="fixed_point_bias",
        disturbances=HARSH,
        max_episode_steps=100,
    )
    assert ends["terminated"] > 0 and ends["truncated"] > 0, ends
