"""Float references and the paper's Fig. 2 argument: gyro drifts, accelerometer is noisy,
the Kalman filter (float and integer) rejects both."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from pushbench.envs.sensing.fixed_point_filter import (
    AttitudeFilter,
    FilterOutput,
    FixedPointKalmanFilter,
    ImuCalibration,
)
from pushbench.envs.sensing.reference_filters import (
    AccelerometerEstimator,
    FloatKalmanFilter,
    GyroIntegrator,
)

CAL = ImuCalibration()
DT = 0.01
ZERO = np.full((1, 3), 512)


def counts(
    roll: np.ndarray,
    pitch: np.ndarray,
    roll_rate: np.ndarray,
    pitch_rate: np.ndarray,
    acc_noise: np.ndarray | float = 0.0,
    gyro_bias: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Ideal IMU counts (T, N, 3) per the agreed convention (local, independent of imu.py)."""
    g = CAL.g
    acc = np.stack(
        [
            -g * np.sin(pitch) + acc_noise,
            g * np.cos(pitch) * np.sin(roll) + acc_noise,
            g * np.cos(pitch) * np.cos(roll),
        ],
        axis=-1,
    )
    gyr = np.stack([roll_rate + gyro_bias, pitch_rate + gyro_bias, 0 * roll], axis=-1)
    a = np.clip(np.rint(512 + CAL.acc_counts_per_mps2 * acc), 0, CAL.adc_max).astype(np.int32)
    w = np.clip(np.rint(512 + CAL.gyro_counts_per_radps * gyr), 0, CAL.adc_max).astype(np.int32)
    return a, w


def run(filt: Any, acc: np.ndarray, gyro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Feed (T, N, 3) counts; stacked angles and rates (T, N, 2)."""
    out = [filt.update(a, w) for a, w in zip(acc, gyro, strict=True)]
    return np.array([o.angle for o in out]), np.array([o.rate for o in out])


def test_gyro_integrator_drifts_linearly_under_constant_bias() -> None:
    """If this fails the integrator is not Φ += ω δt (e.g. missing δt, or it is secretly
    corrected): at rest with a +5 count bias the angle must grow as k·δt·5/f_ω, exactly."""
    n = 1000
    acc = np.broadcast_to(ZERO, (n, 1, 3))
    gyro = np.broadcast_to(ZERO + [5, -3, 0], (n, 1, 3))
    angle, rate = run(GyroIntegrator(1), acc, gyro)
    k = np.arange(1, n + 1)[:, None]
    expected = k * DT * np.array([5, -3]) / CAL.gyro_counts_per_radps
    np.testing.assert_allclose(angle[:, 0], expected, rtol=1e-9)
    np.testing.assert_allclose(rate[-1, 0], [5 / CAL.f_omega, -3 / CAL.f_omega])


def test_accelerometer_estimator_unbiased_at_rest_but_noisy_under_vibration() -> None:
    """If this fails the accelerometer angle is biased at rest (wrong zero or sign) or the
    vibration test is vacuous: σ = 1.5 m/s² of vibration must give ≈ 0.15 rad of angle noise,
    mean within 3 standard errors of 0."""
    rng = np.random.default_rng(0)
    n = 4000
    z = np.zeros((n, 1))
    acc, gyro = counts(z, z, z, z)
    angle, rate = run(AccelerometerEstimator(1), acc, gyro)
    assert np.all(angle == 0) and np.all(rate == 0)
    noise = rng.normal(0, 1.5, size=(n, 1))
    acc, gyro = counts(z, z, z, z, acc_noise=noise)
    angle, rate = run(AccelerometerEstimator(1), acc, gyro)
    std = angle[:, 0].std(axis=0)
    assert np.all(np.abs(angle[:, 0].mean(axis=0)) < 3 * std / math.sqrt(n))
    assert np.all(std > 0.1)
    # The finite-difference rate is even worse (noise / δt): useless without filtering.
    assert rate[0, 0, 0] == 0.0  # no previous sample after reset
    assert rate[1:, 0].std() > 10


def test_accelerometer_estimator_gyro_rate_source_and_validation() -> None:
    """If this fails the "raw" observation mode does not pass the gyro through, or a bad
    option is accepted silently."""
    acc, gyro = counts(np.zeros((2, 1)), np.zeros((2, 1)), np.full((2, 1), 0.5), np.zeros((2, 1)))
    _, rate = run(AccelerometerEstimator(1, rate_source="gyro"), acc, gyro)
    np.testing.assert_allclose(rate[-1, 0], [0.5, 0.0], atol=0.6 / CAL.f_omega)
    with pytest.raises(ValueError, match="rate_source='x'"):
        AccelerometerEstimator(rate_source="x")  # type: ignore[arg-type]


def test_exact_arcsin_is_clipped_beyond_one_g_not_nan() -> None:
    """If this fails an impact reading |a/g| > 1 on a tilt axis produces NaN (arcsin's
    domain) that would poison the filter state forever, instead of the clipped ±90°."""
    acc = np.array([[0, 1023, 512]])  # roll axis +5.4 g, pitch axis -5.4 g (x at 0)
    est = AccelerometerEstimator(1)
    out = est.update(acc, ZERO)
    np.testing.assert_allclose(out.angle[0], [math.pi / 2, math.pi / 2])
    assert est.clipped_count == 2
    kf = FloatKalmanFilter(1)
    for _ in range(10):
        out = kf.update(acc, ZERO)
    assert np.all(np.isfinite(out.angle)) and kf.clipped_count == 20


def test_float_filter_exact_arcsin_recovers_large_static_tilt_linearised_does_not() -> None:
    """If this fails the exact and linearised measurement are swapped: at a static 40° roll
    the exact filter converges to 40° (within a count) and the linearised one to sin 40°."""
    n = 1500
    z = np.zeros((n, 1))
    acc, gyro = counts(z + math.radians(40), z, z, z)
    exact, _ = run(FloatKalmanFilter(1), acc, gyro)
    lin, _ = run(FloatKalmanFilter(1, linearize=True), acc, gyro)
    assert abs(exact[-1, 0, 0] - math.radians(40)) < 1.0 / CAL.f_a
    assert abs(lin[-1, 0, 0] - math.sin(math.radians(40))) < 1.0 / CAL.f_a


def _walking_signal(seed: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """20 s of walking-like sway (roll ±5° at 1 Hz + harmonics, pitch ±3° at 2 Hz), foot-impact
    vibration (σ 1.5 m/s² plus a 25 Hz ringing) on the accelerometer, 0.03 rad/s gyro bias."""
    rng = np.random.default_rng(seed)
    t = np.arange(2000)[:, None] * DT
    w1, w2 = 2 * math.pi * 1.0, 2 * math.pi * 2.0
    roll = math.radians(5) * np.sin(w1 * t) + math.radians(1.5) * np.sin(3 * w1 * t)
    roll_rate = math.radians(5) * w1 * np.cos(w1 * t) + math.radians(1.5) * 3 * w1 * np.cos(
        3 * w1 * t
    )
    pitch = math.radians(3) * np.sin(w2 * t + 0.5) + math.radians(4)  # forward lean
    pitch_rate = math.radians(3) * w2 * np.cos(w2 * t + 0.5)
    vib = rng.normal(0, 1.5, size=t.shape) + 1.0 * np.sin(2 * math.pi * 25 * t)
    acc, gyro = counts(roll, pitch, roll_rate, pitch_rate, acc_noise=vib, gyro_bias=0.03)
    truth = np.stack([roll, pitch], axis=-1)
    return acc, gyro, truth


def test_kalman_filter_rejects_both_vibration_and_gyro_drift() -> None:
    """If this fails the filter does not do what the paper's Fig. 2 shows: on a walking-like
    signal with vibration and gyro bias, its angle RMSE must be well below both the
    accelerometer-only estimate (noisy) and the gyro integrator (drifting); the integer
    filter, with the paper's real-valued gain and with the all-integer one, must match the
    float one (an error of either form that the other hides, e.g. a broken paper-gain path,
    fails here)."""
    acc, gyro, truth = _walking_signal()

    def rmse(filt: object) -> float:
        angle, _ = run(filt, acc, gyro)
        return float(np.sqrt(np.mean((angle - truth) ** 2)))

    # Same start as the truth for the integrators, so the gyro's error is drift alone.
    gyro_only = GyroIntegrator(1)
    gyro_only.reset(truth[0])
    e_gyro = rmse(gyro_only)
    e_acc = rmse(AccelerometerEstimator(1))
    e_kf = rmse(FloatKalmanFilter(1))
    e_fixed = {
        "paper": rmse(FixedPointKalmanFilter(1)),  # the default form, gain="paper"
        "integer": rmse(FixedPointKalmanFilter(1, gain="integer")),
    }
    assert e_kf < 0.25 * e_acc, (e_kf, e_acc)
    assert e_kf < 0.25 * e_gyro, (e_kf, e_gyro)
    assert e_kf < math.radians(2)
    for form, e in e_fixed.items():  # both measured 0.04-0.07° from the float filter's 1.77°
        assert abs(e - e_kf) < math.radians(0.2), (form, e, e_kf)


def test_reference_filters_are_batched_like_the_integer_filter() -> None:
    """If this fails a batched reference filter mixes robots or differs from N scalar ones."""
    rng = np.random.default_rng(5)
    n, steps = 5, 200
    acc = rng.integers(300, 700, size=(steps, n, 3))
    gyro = rng.integers(0, 1024, size=(steps, n, 3))
    for cls in (FloatKalmanFilter, AccelerometerEstimator, GyroIntegrator):
        batch = run(cls(n), acc, gyro)
        for i in range(n):
            single = run(cls(1), acc[:, i : i + 1], gyro[:, i : i + 1])
            assert np.array_equal(single[0][:, 0], batch[0][:, i]), cls
            assert np.array_equal(single[1][:, 0], batch[1][:, i]), cls


@pytest.mark.parametrize("cls", [FloatKalmanFilter, AccelerometerEstimator, GyroIntegrator])
def test_reference_filters_validate_like_the_integer_filter(cls: type) -> None:
    """If this fails a reference filter accepts data the integer filter refuses, so
    comparisons between them would not be on the same inputs."""
    f = cls(2)
    with pytest.raises(ValueError, match=r"acc_counts values must be in .*\[0, 1023\]"):
        f.update(np.full((2, 3), 1024), np.full((2, 3), 512))
    with pytest.raises(ValueError, match="gyro_counts must have an integer dtype"):
        f.update(np.full((2, 3), 512), np.full((2, 3), 512.0))
    with pytest.raises(ValueError, match=r"acc_counts must have shape \(2, 3\)"):
        f.update(np.full((1, 3), 512), np.full((2, 3), 512))
    with pytest.raises(ValueError, match="dt"):
        cls(2, dt=0.0)
    with pytest.raises(ValueError, match="batch_size"):
        cls(0)
    with pytest.raises(ValueError, match="initial_angle"):
        f.reset([4.0, 0.0])


def test_float_filter_rejects_bad_gain() -> None:
    """If this fails a malformed override gain is used silently."""
    with pytest.raises(ValueError, match="gain must be a finite 2x2 matrix"):
        FloatKalmanFilter(gain=np.eye(3))


@pytest.mark.parametrize(
    "make",
    [
        lambda: FixedPointKalmanFilter(2, calibration=CAL, dt=DT),
        lambda: FloatKalmanFilter(2, calibration=CAL, dt=DT),
        lambda: AccelerometerEstimator(2, calibration=CAL, dt=DT, rate_source="gyro"),
        lambda: GyroIntegrator(2, calibration=CAL, dt=DT),
    ],
)
def test_every_estimator_is_an_attitude_filter(make: Any) -> None:
    """If this fails, an estimator lost the interface the env drives through
    ``AttitudeFilter`` (``imu_filter=...`` would break at reset or step), or its output is
    not N rows of (roll, pitch)."""
    filt = make()
    assert isinstance(filt, AttitudeFilter)
    for out in (
        filt.reset(np.zeros((2, 2))),
        filt.update(np.repeat(ZERO, 2, 0), ZERO[:, :2].repeat(2, 0)),
    ):
        assert isinstance(out, FilterOutput)
        assert out.angle.shape == out.rate.shape == (2, 2)
        assert np.all(np.isfinite(out.angle)) and np.all(np.isfinite(out.rate))
