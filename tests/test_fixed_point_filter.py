"""The integer filter of paper §2.3: accuracy vs float64, int32 safety, batching, validation.

Synthetic counts come from a local, deliberately minimal sensor model (below), not from
``envs/sensing/imu.py``, so these tests check the filter against its own stated convention.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pushbench.envs.sensing.fixed_point_filter import (
    GAIN_FORMS,
    INT32_MAX,
    FixedPointKalmanFilter,
    ImuCalibration,
)
from pushbench.envs.sensing.reference_filters import FloatKalmanFilter

CAL = ImuCalibration()
DT = 0.01
GAINS = ["paper", "integer"]


def counts(
    roll: np.ndarray,
    pitch: np.ndarray,
    roll_rate: np.ndarray,
    pitch_rate: np.ndarray,
    cal: ImuCalibration = CAL,
    acc_noise: np.ndarray | float = 0.0,
    gyro_bias: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Ideal IMU counts (T, N, 3) for a trunk tilted by (roll, pitch) with given rates.

    ``f = (-g sinθ, g cosθ sinφ, g cosθ cosφ)`` (+ noise), gyro = (roll rate, pitch rate, 0):
    the convention agreed with the IMU model, rounded and saturated like a 10-bit ADC.
    """
    g = cal.g
    fx = -g * np.sin(pitch) + acc_noise
    fy = g * np.cos(pitch) * np.sin(roll) + acc_noise
    fz = g * np.cos(pitch) * np.cos(roll)
    acc = np.stack([fx, fy, fz], axis=-1)
    gyr = np.stack([roll_rate + gyro_bias, pitch_rate + gyro_bias, np.zeros_like(roll)], axis=-1)
    az, gz = np.array(cal.acc_zero), np.array(cal.gyro_zero)
    a = np.clip(np.rint(az + cal.acc_counts_per_mps2 * acc), 0, cal.adc_max).astype(np.int32)
    w = np.clip(np.rint(gz + cal.gyro_counts_per_radps * gyr), 0, cal.adc_max).astype(np.int32)
    return a, w


def sway(t: np.ndarray, amp_deg: float, freq: float, phase: float = 0.0) -> tuple[np.ndarray, ...]:
    """Sinusoidal angle and its exact rate."""
    amp = math.radians(amp_deg)
    w = 2 * math.pi * freq
    return amp * np.sin(w * t + phase), amp * w * np.cos(w * t + phase)


def run(filt: object, acc: np.ndarray, gyro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Feed (T, N, 3) counts; return stacked angles and rates (T, N, 2)."""
    angles, rates = [], []
    for a, w in zip(acc, gyro, strict=True):
        out = filt.update(a, w)  # type: ignore[attr-defined]
        angles.append(out.angle)
        rates.append(out.rate)
    return np.array(angles), np.array(rates)


def scenario_signals(n_steps: int = 1500, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Three robots: ±15° sway (roll 1 Hz, pitch 0.7 Hz) with vibration noise; ±15° steps
    every 2 s; a mix of both. Returns counts (T, 3, 3)."""
    rng = np.random.default_rng(seed)
    roll, pitch, rroll, rpitch = scenario_attitude(n_steps)
    noise = rng.normal(0, 0.5, size=roll.shape)
    return counts(roll, pitch, rroll, rpitch, acc_noise=noise)


def scenario_attitude(n_steps: int = 1500) -> tuple[np.ndarray, ...]:
    """The true roll, pitch and their rates (T, 3) of :func:`scenario_signals`' robots."""
    t = np.arange(n_steps) * DT
    r1, rr1 = sway(t, 15, 1.0)
    p1, pr1 = sway(t, 15, 0.7, 1.0)
    step = np.radians(15) * np.where((t // 2) % 2 == 0, 1.0, -1.0)
    zeros = np.zeros_like(t)
    roll = np.stack([r1, step, 0.5 * r1 + 0.5 * step], axis=1)
    pitch = np.stack([p1, -step, 0.5 * p1 - 0.5 * step], axis=1)
    rroll = np.stack([rr1, zeros, 0.5 * rr1], axis=1)
    rpitch = np.stack([pr1, zeros, 0.5 * pr1], axis=1)
    return roll, pitch, rroll, rpitch


# --------------------------------------------------------------------------- accuracy


@pytest.mark.parametrize("gain", GAINS)
def test_integer_filter_tracks_linearised_float_filter_within_proven_rounding_bound(
    gain: str,
) -> None:
    """If this fails the integer steps are not the float filter's steps up to rounding
    (wrong scale factor, a truncating instead of rounding division, a sign error in ∓, or
    a wrong integer-gain shift): the deviation exceeds the worst-case rounding bound (≈ 0.33°)."""
    acc, gyro = scenario_signals()
    fx = FixedPointKalmanFilter(3, gain=gain)  # type: ignore[arg-type]
    ref = FloatKalmanFilter(3, gain=fx.effective_gain, linearize=True)
    a_int, r_int = run(fx, acc, gyro)
    a_ref, r_ref = run(ref, acc, gyro)
    bound = fx.rounding_error_bound()
    assert np.degrees(bound[0]) < 0.5
    dev_a = np.max(np.abs(a_int - a_ref))
    dev_r = np.max(np.abs(r_int - r_ref))
    assert dev_a <= bound[0], (dev_a, bound)
    assert dev_r <= bound[1], (dev_r, bound)
    # Typical rounding errors do not align: far inside the worst case.
    assert np.degrees(dev_a) < 0.05


@pytest.mark.parametrize("gain", GAINS)
def test_integer_filter_tracks_exact_arcsin_float_filter_within_half_degree(gain: str) -> None:
    """If this fails the paper's claim that arcsin x ≈ x is harmless on [-20°, 20°] does not
    hold for this implementation: against the float64 filter with exact arcsin and the real
    K the deviation must stay below 0.5° (linearisation costs ≈ 0.4° at 20°)."""
    acc, gyro = scenario_signals()
    fx = FixedPointKalmanFilter(3, gain=gain)  # type: ignore[arg-type]
    ref = FloatKalmanFilter(3, linearize=False)
    # Both start at the true attitude: from 0 the start-up transient (time constant ≈ 1 s)
    # would carry the estimate beyond ±20°, outside the interval the claim is about.
    roll, pitch, _, _ = scenario_attitude()
    start = np.stack([roll[0], pitch[0]], axis=1)
    fx.reset(start)
    ref.reset(start)
    a_int, _ = run(fx, acc, gyro)
    a_ref, _ = run(ref, acc, gyro)
    assert np.max(np.abs(a_ref)) < math.radians(20)
    assert np.degrees(np.max(np.abs(a_int - a_ref))) < 0.5
    # Static tilt at the edge of the paper's interval, noise-free: robot 0 rolled +20°,
    # robot 1 pitched -20° (pure single-axis tilts, so arcsin(a/g) is the exact angle).
    edge = math.radians(20)
    z = np.zeros((800, 2))
    acc, gyro = counts(z + [edge, 0.0], z + [0.0, -edge], z, z)
    a_int, _ = run(FixedPointKalmanFilter(2, gain=gain), acc, gyro)  # type: ignore[arg-type]
    a_ref, _ = run(FloatKalmanFilter(2), acc, gyro)
    np.testing.assert_allclose(a_ref[-1], [[edge, 0.0], [0.0, -edge]], atol=2e-3)
    assert np.degrees(np.max(np.abs(a_int[-1] - a_ref[-1]))) < 0.5


def test_axis_signs_follow_the_agreed_convention() -> None:
    """If this fails roll or pitch has the wrong sign (the paper's ∓): a positive roll must
    read f_y = +g sinφ, a positive pitch f_x = -g sinθ, and both converge to +10°."""
    n = 600
    z = np.zeros((n, 1))
    acc, gyro = counts(z + math.radians(10), z + math.radians(10), z, z)
    out = run(FixedPointKalmanFilter(1), acc, gyro)[0][-1, 0]
    # Up to half an ADC count of quantisation, plus the filter's tiny dead band.
    np.testing.assert_allclose(out, math.sin(math.radians(10)), atol=0.5 / CAL.f_a + 1e-3)


# --------------------------------------------------------------------------- int32 safety


def _pattern_stream(
    kind: str, n_steps: int, seed: int, cal: ImuCalibration
) -> tuple[np.ndarray, np.ndarray]:
    """Adversarial count streams (T, 1, 3) anywhere in [0, adc_max]."""
    rng = np.random.default_rng(seed)
    top = cal.adc_max
    if kind == "uniform":
        a = rng.integers(0, top + 1, size=(n_steps, 1, 3))
        w = rng.integers(0, top + 1, size=(n_steps, 1, 3))
    elif kind == "saturated":
        a = np.broadcast_to(rng.choice([0, top], size=(1, 1, 3)), (n_steps, 1, 3))
        w = np.broadcast_to(rng.choice([0, top], size=(1, 1, 3)), (n_steps, 1, 3))
    elif kind == "bang_bang":
        period = int(rng.integers(1, 200))
        sign = ((np.arange(n_steps) // period) % 2).astype(bool)[:, None, None]
        a = np.where(sign, top, 0) * np.ones((1, 1, 3), dtype=np.int64)
        w = np.where(sign ^ bool(rng.integers(2)), top, 0) * np.ones((1, 1, 3), dtype=np.int64)
    else:  # "random_walk": slow wandering with saturation, like a drifting sensor
        steps = rng.integers(-40, 41, size=(n_steps, 2, 3))
        walk = np.clip(np.cumsum(steps, axis=0) + top // 2, 0, top)
        a, w = walk[:, :1], walk[:, 1:]
    return np.asarray(a), np.asarray(w)


@st.composite
def streams(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    """A batch of 4 robots, each fed its own adversarial pattern, up to 3000 steps."""
    n_steps = draw(st.integers(50, 3000))
    parts = [
        _pattern_stream(
            draw(st.sampled_from(["uniform", "saturated", "bang_bang", "random_walk"])),
            n_steps,
            draw(st.integers(0, 2**32 - 1)),
            CAL,
        )
        for _ in range(4)
    ]
    return np.concatenate([p[0] for p in parts], 1), np.concatenate([p[1] for p in parts], 1)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=streams(), gain=st.sampled_from(GAINS), angle=st.floats(-math.pi / 2, math.pi / 2))
def test_no_intermediate_ever_leaves_int32_over_the_whole_adc_range(
    data: tuple[np.ndarray, np.ndarray], gain: str, angle: float
) -> None:
    """If this fails an intermediate exceeded its proven worst case (the overflow analysis
    is wrong) or int32 itself (the int32 path would silently wrap). The checked int64 run
    must also agree bit for bit with the plain int32 run."""
    acc, gyro = data
    checked = FixedPointKalmanFilter(4, gain=gain, checked=True)  # type: ignore[arg-type]
    plain = FixedPointKalmanFilter(4, gain=gain)  # type: ignore[arg-type]
    checked.reset(angle)
    plain.reset(angle)
    for a, w in zip(acc, gyro, strict=True):
        checked.update(a, w)
        plain.update(a, w)
    np.testing.assert_array_equal(checked.raw_state.angle, plain.raw_state.angle)
    np.testing.assert_array_equal(checked.raw_state.rate, plain.raw_state.rate)
    bounds = checked.worst_case
    for name, seen in checked.max_abs_seen.items():
        assert seen <= bounds[name] <= INT32_MAX, (name, seen, bounds[name])


@pytest.mark.parametrize("gain", GAINS)
def test_resonant_worst_case_input_stays_inside_int32_and_bound_is_not_vacuous(
    gain: str,
) -> None:
    """If this fails either the input sequence built to maximise |ω-state| (the sign of
    the closed loop's impulse response, fed at full scale) exceeds the proven bound, or
    the bound is so loose that it is not evidence of anything (< 50 % reached)."""
    f = FixedPointKalmanFilter(1, gain=gain, checked=True)  # type: ignore[arg-type]
    K = f.effective_gain
    F = (np.eye(2) - K) @ np.array([[1.0, DT], [0.0, 1.0]])
    n = 3000
    # Impulse response from measurement j to the ω state, j steps back: (F^j K)[1, :].
    resp = np.empty((n, 2))
    M = K.copy()
    for j in range(n):
        resp[j] = M[1]
        M = F @ M
    sign = np.sign(resp[::-1])  # input at step k drives the state at step n - 1 - k
    top, zero = CAL.adc_max, 512
    acc = np.full((n, 1, 3), zero, dtype=np.int32)
    gyro = np.full((n, 1, 3), zero, dtype=np.int32)
    # roll tilt = +(acc_y - zero) ; roll rate = gyro_x - zero
    acc[:, 0, 1] = np.where(sign[:, 0] > 0, top, 0)
    gyro[:, 0, 0] = np.where(sign[:, 1] > 0, top, 0)
    for a, w in zip(acc, gyro, strict=True):
        f.update(a, w)
    seen = f.max_abs_seen["omega"]
    assert seen <= f.worst_case["omega"]
    assert seen >= 0.5 * f.worst_case["omega"]
    assert max(f.max_abs_seen.values()) <= INT32_MAX


@pytest.mark.parametrize("gain", GAINS)
def test_saturated_forever_is_safe_for_all_corners(gain: str) -> None:
    """If this fails a sensor stuck at a rail (0 or adc_max on every axis, for 5000 steps)
    drives the state out of its bound, e.g. because the closed loop is not actually stable."""
    corners = np.array(np.meshgrid([0, 1023], [0, 1023], [0, 1023], [0, 1023])).reshape(4, -1).T
    n = len(corners)  # 16 robots, one per corner
    acc = np.zeros((n, 3), dtype=np.int32)
    gyro = np.zeros((n, 3), dtype=np.int32)
    acc[:, :2], gyro[:, :2] = corners[:, :2], corners[:, 2:]
    f = FixedPointKalmanFilter(n, gain=gain, checked=True)  # type: ignore[arg-type]
    for _ in range(5000):
        out = f.update(acc, gyro)
    for name, seen in f.max_abs_seen.items():
        assert seen <= f.worst_case[name], name
    # Steady state under a constant input is the input itself (DC gain 1 of a Kalman filter).
    np.testing.assert_allclose(out.rate, (gyro[:, :2] - 512) / CAL.gyro_counts_per_radps, atol=2e-3)


def test_checked_mode_raises_instead_of_wrapping() -> None:
    """If this fails an int32 overflow (only reachable by corrupting the state, since the
    inputs are validated) would wrap silently instead of raising."""
    f = FixedPointKalmanFilter(1, checked=True)
    f._omega[:] = INT32_MAX - 10  # white-box: impossible through the public API
    before = f.raw_state
    with pytest.raises(OverflowError, match="int32"):
        f.update(np.full((1, 3), 512), np.full((1, 3), 1023))
    np.testing.assert_array_equal(f.raw_state.rate, before.rate)


def test_integer_gain_refuses_fractional_bits_that_could_overflow() -> None:
    """If this fails a forced Q15 gain would be accepted although K22·y_ω can reach ≈ 3.8e9
    (> 2³¹) even at the paper's literal scaling (state_shift=0); the analysis must choose
    fewer bits itself, trading gain bits for state bits one for one."""
    with pytest.raises(ValueError, match="gain_frac_bits=15"):
        FixedPointKalmanFilter(gain="integer", gain_frac_bits=15, state_shift=0)
    for shift in range(6):
        f = FixedPointKalmanFilter(gain="integer", state_shift=shift)
        assert f.gain_frac_bits == 14 - shift
        assert f.worst_case["gain_acc_omega"] <= INT32_MAX
        # Bits lost to the compromise cost little: each K entry is within half an LSB.
        np.testing.assert_allclose(f.effective_gain, f.gain, atol=2.0 ** -(f.gain_frac_bits + 1))


def test_too_wide_adc_range_is_rejected_at_construction() -> None:
    """If this fails a 24-bit ADC with sensitive parts (counts ≈ 2^23) would build a filter
    whose worst case exceeds int32, i.e. one that could wrap on valid input."""
    wide = ImuCalibration(
        acc_zero=2**23,
        gyro_zero=2**23,
        acc_counts_per_mps2=8e5,
        gyro_counts_per_radps=1e7,
        adc_max=2**24 - 1,
    )
    with pytest.raises(ValueError, match="exceeds int32"):
        FixedPointKalmanFilter(calibration=wide)


# --------------------------------------------------------------------------- batching


@pytest.mark.parametrize("gain", GAINS)
@pytest.mark.parametrize("checked", [False, True])
def test_batched_equals_n_scalar_filters_bit_for_bit(gain: str, checked: bool) -> None:
    """If this fails robots in one batch influence each other or the batched arithmetic
    differs from the scalar one (e.g. a matmul with a different summation order)."""
    rng = np.random.default_rng(7)
    n, steps = 8, 400
    acc = rng.integers(0, 1024, size=(steps, n, 3))
    gyro = rng.integers(0, 1024, size=(steps, n, 3))
    init = rng.uniform(-1.5, 1.5, size=(n, 2))
    batch = FixedPointKalmanFilter(n, gain=gain, checked=checked)  # type: ignore[arg-type]
    batch.reset(init)
    scalars = [FixedPointKalmanFilter(1, gain=gain) for _ in range(n)]  # type: ignore[arg-type]
    for i, s in enumerate(scalars):
        s.reset(init[i])
    for k in range(steps):
        out = batch.update(acc[k], gyro[k])
        for i, s in enumerate(scalars):
            o = s.update(acc[k, i : i + 1], gyro[k, i : i + 1])
            assert np.array_equal(o.angle[0], out.angle[i])
            assert np.array_equal(o.rate[0], out.rate[i])
    state = batch.raw_state
    assert state.angle.dtype == np.int32 and state.rate.dtype == np.int32


def test_any_integer_input_dtype_gives_identical_results() -> None:
    """If this fails unsigned inputs (e.g. uint16 from a driver) wrap on zero subtraction."""
    rng = np.random.default_rng(1)
    acc = rng.integers(0, 1024, size=(50, 2, 3))
    gyro = rng.integers(0, 1024, size=(50, 2, 3))
    results = []
    for dtype in (np.int32, np.int64, np.uint16, np.int16):
        f = FixedPointKalmanFilter(2)
        for a, w in zip(acc.astype(dtype), gyro.astype(dtype), strict=True):
            f.update(a, w)
        results.append(f.raw_state)
    for r in results[1:]:
        np.testing.assert_array_equal(r.angle, results[0].angle)
        np.testing.assert_array_equal(r.rate, results[0].rate)
    # Two-axis boards (x, y only) give the same result as three-axis ones.
    f3, f2 = FixedPointKalmanFilter(2), FixedPointKalmanFilter(2)
    for a, w in zip(acc, gyro, strict=True):
        o3, o2 = f3.update(a, w), f2.update(a[:, :2], w[:, :2])
    np.testing.assert_array_equal(o3.angle, o2.angle)


# --------------------------------------------------------------------------- validation


GOOD = np.full((2, 3), 512)


@pytest.mark.parametrize(
    ("acc", "gyro", "match"),
    [
        (
            np.full((2, 3), 1024),
            GOOD,
            r"acc_counts values must be in the declared ADC range "
            r"\[0, 1023\], got min 1024 and max 1024",
        ),
        (GOOD, np.full((2, 3), -1), r"gyro_counts values .*\[0, 1023\], got min -1"),
        (GOOD.astype(float), GOOD, "acc_counts must have an integer dtype.*float64"),
        (GOOD, GOOD.astype(bool), "gyro_counts must have an integer dtype"),
        (np.full((3, 3), 512), GOOD, r"acc_counts must have shape \(2, 3\).*got shape \(3, 3\)"),
        (GOOD, np.full((2, 4), 512), r"gyro_counts must have shape"),
        (np.full((3,), 512), GOOD, r"acc_counts must have shape"),
        (GOOD, np.full((2, 3), 2**40, dtype=np.int64), r"gyro_counts values"),
    ],
)
def test_bad_counts_raise_value_error_naming_argument_and_range(
    acc: np.ndarray, gyro: np.ndarray, match: str
) -> None:
    """If this fails bad sensor data would be filtered (or wrapped) instead of refused,
    and the overflow proof, which assumes the declared ADC range, would not apply."""
    f = FixedPointKalmanFilter(2)
    before = f.raw_state
    with pytest.raises(ValueError, match=match):
        f.update(acc, gyro)
    np.testing.assert_array_equal(f.raw_state.angle, before.angle)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"gain": "float"}, "gain='float' is not one of the allowed values"),
        # The old name: no alias (unreleased), and the message lists what is allowed.
        ({"gain": "q15"}, r"gain='q15' is not one of the allowed values \('paper', 'integer'\)"),
        ({"dt": 0.003}, "dt=0.003: 1/dt must be an integer"),
        ({"dt": -0.01}, r"dt=-0.01 is outside the allowed range"),
        ({"batch_size": 0}, r"batch_size=0 is outside the allowed range \[1, inf\)"),
        ({"batch_size": 2.0}, "batch_size"),
        ({"Q": -np.eye(2)}, "Q must be symmetric positive semidefinite"),
        ({"R": np.eye(3)}, r"R must have shape \(2, 2\)"),
        ({"calibration": "adxl"}, "calibration must be an ImuCalibration"),
        ({"gain_frac_bits": 12}, "gain_frac_bits applies only to gain='integer'"),
        ({"gain": "integer", "gain_frac_bits": 40}, r"gain_frac_bits=40 is outside"),
    ],
)
def test_bad_constructor_arguments_raise(kwargs: dict, match: str) -> None:
    """If this fails a misconfigured filter is built silently (e.g. δt whose 1/δt is not an
    integer would make the predict step's division by f_dt wrong)."""
    with pytest.raises(ValueError, match=match):
        FixedPointKalmanFilter(**kwargs)


@pytest.mark.parametrize(
    ("angle", "match"),
    [
        (2.0, r"initial_angle values must be finite and in \[-pi/2, pi/2\]"),
        (float("nan"), "initial_angle"),
        (np.zeros(3), r"initial_angle must broadcast to shape \(2, 2\)"),
    ],
)
def test_bad_initial_angle_raises(angle: object, match: str) -> None:
    """If this fails reset accepts an initial state outside what the overflow proof covers."""
    with pytest.raises(ValueError, match=match):
        FixedPointKalmanFilter(2).reset(angle)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"acc_zero": 2000}, r"acc_zero=2000 is outside the ADC range \[0, 1023\]"),
        ({"gyro_zero": (512, 512)}, "gyro_zero"),
        ({"adc_max": 0}, "adc_max=0 is outside the allowed range"),
        ({"acc_counts_per_mps2": -1.0}, r"acc_counts_per_mps2=-1.0 is outside .*\(0, inf\)"),
        ({"g": float("nan")}, "g=nan"),
    ],
)
def test_bad_calibration_raises(kwargs: dict, match: str) -> None:
    """If this fails the filter's single source of sensor truth accepts nonsense."""
    with pytest.raises(ValueError, match=match):
        ImuCalibration(**kwargs)


def test_calibration_defaults_model_the_named_parts() -> None:
    """If this fails the nominal sensitivities drifted from the ADXL330 / ADXRS300 figures
    (≈ 93 counts per g, ≈ 1.55 counts per °/s at 10 bits, 3.3 V) the docs claim."""
    assert CAL.acc_zero == (512, 512, 512) and CAL.gyro_zero == (512, 512, 512)
    assert 92 < CAL.acc_counts_per_mps2 * CAL.g < 94
    assert 1.53 < CAL.gyro_counts_per_radps * math.pi / 180 < 1.57
    assert ImuCalibration(acc_zero=511.6).acc_zero == (512, 512, 512)
    f = FixedPointKalmanFilter()
    sf = f.scale_factors
    assert sf["f_dt"] == 100 and sf["S"] == pytest.approx(CAL.f_omega * 100 * 2**4)
    assert FixedPointKalmanFilter(state_shift=0).state_scale == pytest.approx(CAL.f_omega * 100)


@settings(max_examples=25, deadline=None)
@given(
    gain=st.sampled_from(GAIN_FORMS),
    seed=st.integers(0, 2**32 - 1),
    spread=st.sampled_from([8, 64, 512]),
)
def test_update_one_is_bit_identical_to_update(gain: str, seed: int, spread: int) -> None:
    """If this fails the env's scalar fast path (Python ints) computes a different filter
    than the batched numpy one: the benchmark would not run the filter it documents."""
    rng = np.random.default_rng(seed)
    a = FixedPointKalmanFilter(1, gain=gain)  # type: ignore[arg-type]
    b = FixedPointKalmanFilter(1, gain=gain)  # type: ignore[arg-type]
    acc = np.clip(512 + rng.integers(-spread, spread + 1, (300, 3)), 0, 1023)
    gyro = np.clip(512 + rng.integers(-spread, spread + 1, (300, 3)), 0, 1023)
    for i in range(300):
        out = a.update(acc[i][None], gyro[i][None])
        angle, rate = b.update_one(acc[i].tolist(), gyro[i].tolist())
        assert np.array_equal(a.raw_state.angle, b.raw_state.angle)
        assert np.array_equal(a.raw_state.rate, b.raw_state.rate)
        assert angle == tuple(out.angle[0]) and rate == tuple(out.rate[0])


def test_update_one_rejects_out_of_range_counts() -> None:
    """The fast path keeps the overflow proof's precondition: counts inside the ADC range."""
    f = FixedPointKalmanFilter(1)
    with pytest.raises(ValueError, match="acc_counts"):
        f.update_one([512, 1024, 512], [512, 512, 512])
    with pytest.raises(ValueError, match="gyro_counts"):
        f.update_one([512, 512, 512], [512, -1])
    with pytest.raises(ValueError, match="batch_size=1"):
        FixedPointKalmanFilter(2).update_one([512, 512], [512, 512])


def test_update_rows_equals_independent_one_robot_filters() -> None:
    """A vector env steps a subset of its robots' filters each step (the rest are resetting);
    each row must evolve exactly like a one-robot filter fed the same counts, or the vector
    env's robots would see other attitude estimates than the single env's."""
    from pushbench.envs.sensing.imu import ImuParams

    cal = ImuParams().nominal_calibration()
    n = 5
    batch = FixedPointKalmanFilter(n, calibration=cal, dt=0.01)
    singles = [FixedPointKalmanFilter(1, calibration=cal, dt=0.01) for _ in range(n)]
    rng = np.random.default_rng(3)
    for t in range(300):
        rows = np.flatnonzero(rng.random(n) < 0.7)
        acc = rng.integers(200, 800, (rows.size, 3))
        gyro = rng.integers(300, 700, (rows.size, 3))
        out = batch.update_rows(rows, acc, gyro)
        for k, i in enumerate(rows):
            angle, rate = singles[i].update_one(acc[k].tolist(), gyro[k].tolist())
            assert out.angle[k].tolist() == list(angle) and out.rate[k].tolist() == list(rate)
        if t % 97 == 50:  # restart one robot, as an autoreset does
            singles[1].reset()
            batch.reset_rows([1], singles[1].raw_state)
        state = batch.raw_state
        for i in range(n):
            assert np.array_equal(state.angle[i], singles[i].raw_state.angle[0]), (t, i)
    with pytest.raises(ValueError, match="rows"):
        batch.update_rows([0, 0], np.full((2, 3), 512), np.full((2, 3), 512))
    with pytest.raises(ValueError, match="rows"):
        batch.reset_rows([n])
