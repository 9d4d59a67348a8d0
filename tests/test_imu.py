"""Tests for the IMU model (envs/sensing/imu.py) against MuJoCo's own sensors and state.

The robot model is not used here: a free-floating box carries the IMU so that the tests pin
the conventions (signs, frames, rounding) independently of whichever humanoid is plugged in.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from pushbench.envs.sensing.imu import (
    ImuModel,
    ImuParams,
    ImuRows,
    ImuSample,
    MujocoImuReader,
    attitude_ground_truth,
    euler_rates,
    sample_units,
)
from pushbench.envs.sensing.imu_calibration import ImuCalibration

G = 9.81

# gravcomp="1" cancels gravity on the box, so after mj_forward it is *at rest* (qacc = 0)
# and the accelerometer reads the specific force of a body held still: g along world +z.
# The second site is rotated against the body to prove that everything uses the site frame.
BOX_XML = """
<mujoco model="imu_box">
  <option gravity="0 0 -9.81" timestep="0.001"/>
  <worldbody>
    <body name="box" pos="0 0 1" gravcomp="1">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.06 0.03" mass="1" contype="0" conaffinity="0"/>
      <site name="imu" pos="0 0 0"/>
      <site name="imu_rot" pos="0 0 0" euler="20 -35 50"/>
    </body>
  </worldbody>
  <sensor>
    <accelerometer name="imu_acc" site="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="rot_acc" site="imu_rot"/>
    <gyro name="rot_gyro" site="imu_rot"/>
  </sensor>
</mujoco>
"""


@pytest.fixture(scope="module")
def box() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(BOX_XML)
    return model, mujoco.MjData(model)


def _pose(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    quat_wxyz: np.ndarray,
    omega_body: np.ndarray | None = None,
) -> None:
    mujoco.mj_resetData(model, data)
    data.qpos[3:7] = quat_wxyz
    if omega_body is not None:
        data.qvel[3:6] = omega_body  # free-joint angular velocity is in the body frame
    mujoco.mj_forward(model, data)


def _quat_zyx(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """Independent reference: scipy's intrinsic ZYX ("ZYX" upper-case in scipy)."""
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat(scalar_first=True)


def _model(params: ImuParams, seed: int = 0) -> ImuModel:
    return ImuModel(params, np.random.default_rng(seed))


TILTS = [  # (roll, pitch, yaw) in rad
    (0.0, 0.0, 0.0),
    (0.3, 0.0, 0.0),
    (-0.35, 0.0, 0.0),
    (0.0, 0.25, 0.0),
    (0.0, -0.4, 0.0),
    (0.2, -0.3, 1.1),
    (-0.5, 0.6, -2.0),
]


@pytest.mark.parametrize(("roll", "pitch", "yaw"), TILTS)
def test_counts_match_mujoco_sensor_and_sign_convention(box, roll, pitch, yaw) -> None:
    """Noise-free counts = round(zero + sensitivity·MuJoCo sensor), with f_y = g sinφ.

    If this fails, either the count formula (zero, sensitivity, rounding) is off, or the
    agreed sign convention (roll → f_y = +g sin φ, pitch → f_x = −g sin θ) does not hold
    for MuJoCo's accelerometer, and the filter's arcsin(a/g) would get the wrong sign.
    """
    model, data = box
    _pose(model, data, _quat_zyx(yaw, pitch, roll))
    reader = MujocoImuReader(model, accelerometer="imu_acc", gyro="imu_gyro", site="imu")
    acc, gyro = reader.read(data)

    expected = G * np.array(
        [-math.sin(pitch), math.cos(pitch) * math.sin(roll), math.cos(pitch) * math.cos(roll)]
    )
    np.testing.assert_allclose(acc, expected, atol=1e-9)
    np.testing.assert_allclose(gyro, 0.0, atol=1e-12)

    params = ImuParams.ideal()
    s = _model(params).sample(acc, gyro)
    assert s.acc_counts.dtype == np.int32 and s.acc_counts.shape == (3,)
    assert s.gyro_counts.dtype == np.int32 and s.gyro_counts.shape == (3,)
    np.testing.assert_array_equal(
        s.acc_counts, np.rint(params.acc_zero_counts + params.acc_counts_per_mps2 * acc)
    )
    np.testing.assert_array_equal(s.gyro_counts, [512, 512, 512])
    assert not s.dropped and not s.saturated


def test_pure_roll_and_pitch_relations(box) -> None:
    """Pure roll moves only f_y (= +g sin φ); pure pitch only f_x (= −g sin θ).

    A failure means the accelerometer axes are swapped or mirrored relative to the
    attitude convention the filter and the ground truth use.
    """
    model, data = box
    reader = MujocoImuReader(model, accelerometer="imu_acc", gyro="imu_gyro")
    for angle in (-0.3, 0.1, 0.3):
        _pose(model, data, _quat_zyx(0.0, 0.0, angle))
        acc, _ = reader.read(data)
        assert acc[1] == pytest.approx(G * math.sin(angle), abs=1e-9)
        assert acc[0] == pytest.approx(0.0, abs=1e-9)
        _pose(model, data, _quat_zyx(0.0, angle, 0.0))
        acc, _ = reader.read(data)
        assert acc[0] == pytest.approx(-G * math.sin(angle), abs=1e-9)
        assert acc[1] == pytest.approx(0.0, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    roll=st.floats(-1.4, 1.4),
    pitch=st.floats(-1.4, 1.4),
    yaw=st.floats(-math.pi, math.pi),
)
def test_ground_truth_angles_match_the_quaternion(roll, pitch, yaw) -> None:
    """Ground-truth roll/pitch equal the ZYX angles the quaternion was built from.

    Two independent references (MuJoCo's mju_euler2Quat and scipy) must agree with each
    other and with attitude_ground_truth; a failure means the documented convention is not
    the one implemented (or yaw leaks into roll/pitch).
    """
    model = mujoco.MjModel.from_xml_string(BOX_XML)
    data = mujoco.MjData(model)
    q_mj = np.zeros(4)
    mujoco.mju_euler2Quat(q_mj, np.array([yaw, pitch, roll]), "zyx")  # lower-case: intrinsic
    q_sp = _quat_zyx(yaw, pitch, roll)
    assert min(np.abs(q_mj - q_sp).max(), np.abs(q_mj + q_sp).max()) < 1e-12
    _pose(model, data, q_mj)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "imu")
    r, p, wr, wp = attitude_ground_truth(model, data, site)
    assert r == pytest.approx(roll, abs=1e-9)
    assert p == pytest.approx(pitch, abs=1e-9)
    assert wr == pytest.approx(0.0, abs=1e-12) and wp == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("site_name", ["imu", "imu_rot"])
def test_ground_truth_rates_equal_mujoco_gyro(box, site_name) -> None:
    """roll_rate/pitch_rate are the site-frame body rates, i.e. MuJoCo's gyro reading.

    The rotated site makes sure the site frame (not the body frame) is used; a failure means
    a perfect filter tracking the gyro would disagree with the ground truth it is scored on.
    """
    model, data = box
    omega = np.array([0.7, -1.3, 0.4])
    _pose(model, data, _quat_zyx(0.4, -0.2, 0.15), omega)
    prefix = "imu" if site_name == "imu" else "rot"
    reader = MujocoImuReader(model, accelerometer=f"{prefix}_acc", gyro=f"{prefix}_gyro")
    assert reader.site_name == site_name
    _, gyro = reader.read(data)
    _, _, wr, wp = attitude_ground_truth(model, data, reader.site_id)
    assert wr == pytest.approx(gyro[0], abs=1e-12)
    assert wp == pytest.approx(gyro[1], abs=1e-12)
    if site_name == "imu":  # aligned with the body: the gyro reads the body rates
        np.testing.assert_allclose(gyro, omega, atol=1e-12)


def test_euler_rates_match_finite_differences(box) -> None:
    """euler_rates() is the derivative of the ground-truth angles under body rates ω.

    A failure means the documented relation between the benchmark's rates (body rates)
    and the Euler-angle derivatives is wrong.
    """
    model, data = box
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "imu")
    q0 = _quat_zyx(0.3, 0.35, -0.25)
    omega = np.array([0.5, -0.8, 1.1])
    h = 1e-6
    angles = []
    for sign in (-1.0, 1.0):
        q = q0.copy()
        mujoco.mju_quatIntegrate(q, omega, sign * h)  # body-frame ω, as the gyro measures
        _pose(model, data, q)
        angles.append(attitude_ground_truth(model, data, site)[:2])
    _pose(model, data, q0)
    roll, pitch, _, _ = attitude_ground_truth(model, data, site)
    d_roll, d_pitch = euler_rates(roll, pitch, omega)
    assert (angles[1][0] - angles[0][0]) / (2 * h) == pytest.approx(d_roll, abs=1e-6)
    assert (angles[1][1] - angles[0][1]) / (2 * h) == pytest.approx(d_pitch, abs=1e-6)
    assert abs(d_roll - omega[0]) > 0.1  # the two notions of rate really differ here


def test_saturation_rails_never_wraps() -> None:
    """Beyond the ADC range counts stick at adc_max / 0 and saturated=True.

    A failure means an overflow would wrap (e.g. 1100 → 76) or pass silently, which the
    fixed-point filter could not detect.
    """
    params = ImuParams.ideal()
    imu = _model(params)
    top = params.adc_max
    for acc, gyro, acc_exp, gyro_exp in [
        ([100.0, -100.0, 0.0], [0.0, 0.0, 0.0], [top, 0, 512], [512, 512, 512]),
        ([0.0, 0.0, 0.0], [10.0, -10.0, 0.0], [512, 512, 512], [top, 0, 512]),
        ([1e12, -1e12, np.inf], [-np.inf, 1e300, 0.0], [top, 0, top], [0, top, 512]),
        ([np.inf, 0.0, 0.0], [0.0, 0.0, 0.0], [top, 512, 512], [512, 512, 512]),
        ([0.0, 0.0, 0.0], [0.0, 0.0, -np.inf], [512, 512, 512], [512, 512, 0]),
    ]:
        s = imu.sample(acc, gyro)
        np.testing.assert_array_equal(s.acc_counts, acc_exp)
        np.testing.assert_array_equal(s.gyro_counts, gyro_exp)
        assert s.saturated
    # Just inside the range: exact counts, no flag.
    s = imu.sample([(top - 512) / params.acc_counts_per_mps2, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert s.acc_counts[0] == top and not s.saturated
    # The sensor's own analog clip (ADXL330 ±3.6 g) saturates before the ADC does.
    clipped = ImuParams.ideal(acc_full_scale_mps2=3.6 * G)
    s = _model(clipped).sample([50.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert s.saturated
    assert s.acc_counts[0] == round(512 + clipped.acc_counts_per_mps2 * 3.6 * G) < top


def test_nan_input_is_rejected() -> None:
    """NaN from diverged physics raises instead of becoming an arbitrary integer count."""
    imu = _model(ImuParams.ideal())
    with pytest.raises(ValueError, match="NaN"):
        imu.sample([0.0, np.nan, 9.81], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        imu.sample([0.0, 9.81], [0.0, 0.0, 0.0])
    # The env's float path (sample_values) refuses the same inputs.
    with pytest.raises(ValueError, match="NaN"):
        imu.sample_values([0.0, np.nan, 9.81, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="6 readings"):
        imu.sample_values([0.0, 9.81, 0.0, 0.0, 0.0])


def test_sample_values_is_sample_on_floats() -> None:
    """Two units from one seed, one fed arrays through ``sample`` and one floats through
    ``sample_values`` (the env's path): if the draws, counts or held samples differ, the
    env's IMU would no longer be the board the IMU tests check."""
    a, b = _model(ImuParams()), _model(ImuParams())
    rng = np.random.default_rng(4)
    for _ in range(300):
        acc, gyro = rng.normal(0, 30, 3), rng.normal(0, 5, 3)
        sa = a.sample(acc, gyro)
        sb = b.sample_values(acc.tolist() + gyro.tolist())
        assert np.array_equal(sa.acc_counts, sb.acc_counts)
        assert np.array_equal(sa.gyro_counts, sb.gyro_counts)
        assert (sa.dropped, sa.saturated) == (sb.dropped, sb.saturated)


def test_gyro_bias_random_walk_grows_as_sqrt_time() -> None:
    """Across units, std(gyro bias after T s) ≈ σ·√T, and the initial spread is as set.

    A failure means the drift is scaled per sample instead of per √s (so changing dt
    would change the physics) or the initial bias realisation is wrong.
    """
    sigma, b0, t_end, units = 0.002, 0.01, 4.0, 1500
    params = ImuParams.ideal(gyro_bias_random_walk=sigma, gyro_bias_std_radps=b0)
    n = round(t_end / params.dt)
    zeros = np.zeros((n, 3))
    start, end = np.empty((units, 3)), np.empty((units, 3))
    for k in range(units):
        imu = _model(params, seed=k)
        start[k] = imu.gyro_bias_radps
        seq = imu.sample_sequence(zeros, zeros)
        end[k] = imu.gyro_bias_radps
        # With noise off the counts are exactly the bias, digitised.
        expected = np.rint(params.gyro_zero_counts + params.gyro_counts_per_radps * end[k])
        np.testing.assert_array_equal(seq.gyro_counts[-1], expected)
    walk = end - start
    tol = 4.0 / math.sqrt(2 * units * 3)  # 4σ of a std estimate from 3·units samples
    assert walk.std() == pytest.approx(sigma * math.sqrt(t_end), rel=tol)
    assert start.std() == pytest.approx(b0, rel=tol)
    assert abs(walk.mean()) < 4 * sigma * math.sqrt(t_end / (3 * units))


def test_white_noise_std_matches() -> None:
    """Per-sample noise std (SI) times sensitivity is the count std, plus quantisation.

    A failure means the noise field is not the per-sample std in physical units it is
    documented to be. Sheppard's correction adds the 1/12 count² of rounding.
    """
    acc_std, gyro_std, n = 0.8, 0.1, 40_000
    params = ImuParams.ideal(acc_noise_std_mps2=acc_std, gyro_noise_std_radps=gyro_std)
    acc_in = np.tile([0.0, 0.0, G], (n, 1))
    seq = _model(params, seed=3).sample_sequence(acc_in, np.zeros((n, 3)))
    for counts, std, sens in [
        (seq.acc_counts, acc_std, params.acc_counts_per_mps2),
        (seq.gyro_counts, gyro_std, params.gyro_counts_per_radps),
    ]:
        expected = math.sqrt((std * sens) ** 2 + 1.0 / 12.0)
        np.testing.assert_allclose(counts.std(axis=0), expected, rtol=0.03)
    mean_z = params.acc_zero_counts + params.acc_counts_per_mps2 * G
    assert seq.acc_counts[:, 2].mean() == pytest.approx(mean_z, abs=0.1)


def _run(imu: ImuModel, n: int = 400) -> np.ndarray:
    t = np.arange(n) * 0.01
    acc = np.stack([np.sin(t), np.cos(3 * t), G + 0.1 * t], axis=1)
    gyro = np.stack([0.5 * np.sin(2 * t), -0.3 * t, np.cos(t)], axis=1)
    out = [imu.sample(a, w) for a, w in zip(acc, gyro, strict=True)]
    return np.array([[*s.acc_counts, *s.gyro_counts, s.dropped, s.saturated] for s in out])


def test_determinism_same_seed_same_counts() -> None:
    """Same seed → identical counts bit for bit; different seed → different.

    A failure means some draw bypasses the Generator passed in (global state, time), which
    breaks the benchmark's reproducible episodes.
    """
    params = ImuParams(drop_probability=0.1)
    a = _run(_model(params, seed=42))
    b = _run(_model(params, seed=42))
    c = _run(_model(params, seed=43))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    # reset() with a fresh generator of the same seed replays the episode.
    imu = _model(params, seed=7)
    first = _run(imu)
    imu.reset(np.random.default_rng(7))
    np.testing.assert_array_equal(_run(imu), first)


def test_sample_sequence_equals_repeated_sample() -> None:
    """The batched path gives the same counts, flags and final state as the per-step path.

    A failure means offline studies (Fig. 2 reproductions, Monte Carlo) would not describe
    what the env actually feeds the filter.
    """
    params = ImuParams(drop_probability=0.3, acc_bias_random_walk=0.01)
    n = 300
    rng = np.random.default_rng(0)
    acc = rng.normal(0.0, 20.0, (n, 3))  # some samples saturate
    gyro = rng.normal(0.0, 4.0, (n, 3))
    for split in (0, 1, 137):  # a split tests carrying the held sample across calls
        one, batched = _model(params, seed=5), _model(params, seed=5)
        steps = [one.sample(a, w) for a, w in zip(acc, gyro, strict=True)]
        parts = [batched.sample_sequence(acc[:split], gyro[:split])]
        parts.append(batched.sample_sequence(acc[split:], gyro[split:]))
        np.testing.assert_array_equal(
            np.vstack([p.acc_counts for p in parts]), [s.acc_counts for s in steps]
        )
        np.testing.assert_array_equal(
            np.vstack([p.gyro_counts for p in parts]), [s.gyro_counts for s in steps]
        )
        np.testing.assert_array_equal(
            np.concatenate([p.dropped for p in parts]), [s.dropped for s in steps]
        )
        np.testing.assert_array_equal(
            np.concatenate([p.saturated for p in parts]), [s.saturated for s in steps]
        )
        np.testing.assert_array_equal(one.gyro_bias_radps, batched.gyro_bias_radps)
        a, b = one.sample(acc[0], gyro[0]), batched.sample(acc[0], gyro[0])
        np.testing.assert_array_equal(a.acc_counts, b.acc_counts)
        assert (a.dropped, a.saturated) == (b.dropped, b.saturated)
    assert any(s.saturated for s in steps) and not all(s.saturated for s in steps)


def test_dropped_samples_at_configured_rate() -> None:
    """Drops happen with the configured probability and repeat the last delivered counts.

    A failure means sensor-fault suites would inject a different fault rate than they
    declare, or a drop would deliver fresh (or garbage) data.
    """
    p, n = 0.2, 20_000
    imu = _model(ImuParams(drop_probability=p), seed=11)
    t = np.arange(n) * 0.01
    acc = np.stack([np.sin(t), np.cos(t), np.full(n, G)], axis=1)
    steps = [imu.sample(a, np.zeros(3)) for a in acc]
    dropped = np.array([s.dropped for s in steps])
    assert not dropped[0]  # nothing to repeat yet
    assert dropped.mean() == pytest.approx(p, abs=4 * math.sqrt(p * (1 - p) / n))
    for k in np.flatnonzero(dropped)[:200]:
        np.testing.assert_array_equal(steps[k].acc_counts, steps[k - 1].acc_counts)
        np.testing.assert_array_equal(steps[k].gyro_counts, steps[k - 1].gyro_counts)
    never = _run(_model(ImuParams(drop_probability=0.0)), n=200)
    assert not never[:, 6].any()
    always = _run(_model(ImuParams(drop_probability=1.0)), n=50)
    assert not always[0, 6] and always[1:, 6].all()
    assert (always[1:, :6] == always[0, :6]).all()


def test_returned_arrays_do_not_alias_the_held_sample() -> None:
    """Modifying a returned sample must not change what a later drop repeats."""
    imu = _model(ImuParams.ideal(drop_probability=1.0))
    first = imu.sample([0.0, 0.0, G], [0.0, 0.0, 0.0])
    saved = first.acc_counts.copy()
    first.acc_counts[:] = 0
    second = imu.sample([5.0, 5.0, 5.0], [1.0, 1.0, 1.0])
    assert isinstance(second, ImuSample) and second.dropped
    np.testing.assert_array_equal(second.acc_counts, saved)


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("acc_noise_std_mps2", -0.1),
        ("gyro_noise_std_radps", float("nan")),
        ("gyro_bias_random_walk", -1e-3),
        ("acc_scale_error_std", float("inf")),
        ("drop_probability", 1.5),
        ("drop_probability", -0.01),
        ("acc_counts_per_mps2", 0.0),
        ("gyro_counts_per_radps", -88.9),
        ("dt", 0.0),
        ("adc_bits", 0),
        ("acc_zero_counts", 2000.0),
        ("acc_scale_error", (0.0, 0.0, -1.0)),
        ("gyro_bias_radps", (0.0, 0.0)),
        ("gyro_full_scale_radps", 0.0),
    ],
)
def test_bad_params_raise_naming_the_field(name, value) -> None:
    """Invalid parameters raise ValueError naming the field, the value and the range.

    A failure means a misconfigured sensor-fault suite would run silently (negative
    noise, impossible probabilities, a sign-flipped sensor).
    """
    with pytest.raises(ValueError, match="allowed range") as err:
        ImuParams(**{name: value})
    assert f"ImuParams.{name}=" in str(err.value)
    assert repr(value) in str(err.value)


def test_defaults_are_valid_and_nominal() -> None:
    """Default params construct and carry the agreed nominal numbers (10-bit, 9.49, 88.9).

    A failure means the model and the filter's nominal calibration have drifted apart.
    """
    p = ImuParams()
    assert p.adc_max == 1023
    assert p.acc_counts_per_mps2 == pytest.approx(9.49, abs=0.005)
    assert p.gyro_counts_per_radps == pytest.approx(88.9, abs=0.05)
    assert p.acc_zero_counts == p.gyro_zero_counts == 512
    assert dataclasses.replace(p, drop_probability=0.5).drop_probability == 0.5
    assert ImuParams(acc_offset_error_mps2=[0.5, 0, 0]).acc_offset_error_mps2 == (0.5, 0.0, 0.0)


def test_fixed_offset_error_shifts_counts() -> None:
    """A fixed accelerometer zero-offset error (Fig. 3 fault) shifts counts by sens·error."""
    params = ImuParams.ideal(acc_offset_error_mps2=(1.0, -0.5, 0.0))
    s = _model(params).sample([0.0, 0.0, G], [0.0, 0.0, 0.0])
    sens = params.acc_counts_per_mps2
    np.testing.assert_array_equal(s.acc_counts, np.rint(512 + sens * np.array([1.0, -0.5, G])))


def test_reader_rejects_unknown_or_wrong_sensors(box) -> None:
    """Bad names give a ValueError listing what exists, instead of reading wrong memory.

    A failure means a renamed sensor in the humanoid MJCF would surface as silent garbage.
    """
    model, _ = box
    with pytest.raises(ValueError, match="imu_acc") as err:
        MujocoImuReader(model, accelerometer="nope", gyro="imu_gyro")
    assert "'rot_acc'" in str(err.value)
    with pytest.raises(ValueError, match="expected"):
        MujocoImuReader(model, accelerometer="imu_gyro", gyro="imu_gyro")
    with pytest.raises(ValueError, match="available sites"):
        MujocoImuReader(model, accelerometer="imu_acc", gyro="imu_gyro", site="nope")
    with pytest.raises(ValueError, match="must both sit on site"):
        MujocoImuReader(model, accelerometer="imu_acc", gyro="rot_gyro")


def test_reader_returns_copies(box) -> None:
    """read() returns copies: the next mj_step must not change a stored reading."""
    model, data = box
    _pose(model, data, _quat_zyx(0.0, 0.2, 0.1), np.array([0.3, 0.0, 0.0]))
    reader = MujocoImuReader(model, accelerometer="imu_acc", gyro="imu_gyro")
    acc, gyro = reader.read(data)
    before = acc.copy(), gyro.copy()
    mujoco.mj_step(model, data)
    np.testing.assert_array_equal(acc, before[0])
    np.testing.assert_array_equal(gyro, before[1])


def test_nominal_calibration_agrees_with_filter() -> None:
    """ImuParams' nominal numbers equal the filters' ImuCalibration defaults exactly.

    A failure means the filter decodes counts with a different zero or sensitivity than the
    sensor model encodes them with: a built-in miscalibration nobody asked for.
    """
    cal = ImuParams().nominal_calibration()
    assert isinstance(cal, ImuCalibration)
    assert cal == ImuCalibration()
    # A noise-free reading decoded with the nominal calibration gives back the input.
    imu = _model(ImuParams.ideal())
    s = imu.sample([0.0, 0.0, cal.g], [0.3, -0.2, 0.0])
    decoded = (s.gyro_counts[:2] - np.array(cal.gyro_zero[:2])) / cal.gyro_counts_per_radps
    np.testing.assert_allclose(decoded, [0.3, -0.2], atol=0.5 / cal.gyro_counts_per_radps)
    assert s.acc_counts[2] == round(cal.acc_zero[2] + cal.acc_counts_per_mps2 * cal.g)


def test_faults_share_the_healthy_noise_stream() -> None:
    """A faulty and a healthy unit from the same seed see the same noise (common numbers).

    A failure means enabling a fault reshuffles every later draw, so fault-vs-healthy
    comparisons in the sensor-fault suites would mix the fault's effect with fresh noise.
    """
    healthy = ImuParams()
    faulty = dataclasses.replace(healthy, gyro_bias_radps=(0.2, 0.0, 0.0), drop_probability=0.3)
    a, b = _run(_model(healthy, seed=9)), _run(_model(faulty, seed=9))
    kept = b[:, 6] == 0
    np.testing.assert_array_equal(a[kept, :3], b[kept, :3])  # accelerometer untouched
    np.testing.assert_array_equal(a[kept, 4:6], b[kept, 4:6])  # gyro y, z untouched
    assert (b[kept, 3] > a[kept, 3]).mean() > 0.9  # gyro x shifted by ≈ 18 counts


def test_period_mean_is_the_mean_of_the_instantaneous_accelerometer(box) -> None:
    """If this fails the board's period-mean accelerometer is not the average of MuJoCo's
    instantaneous accelerometer over the sample period (velocity change over the window,
    gravity, rotation into the site frame): a spinning box pushed by a constant world force,
    compared over the second 10 ms window with the mean of the ten 1 ms sensor readings."""
    model, data = box
    _pose(model, data, _quat_zyx(0.4, 0.2, -0.3), omega_body=np.array([0.6, -0.4, 0.8]))
    body = model.body("box").id
    reader = MujocoImuReader(model, accelerometer="imu_acc", gyro="imu_gyro", site="imu")
    reader.start_period(data)
    data.xfrc_applied[body, :3] = [3.0, -2.0, 5.0]  # N on a 1 kg box: 3, -2, 5 m/s²
    period = 10 * model.opt.timestep
    site = model.site("imu").id
    mujoco.mj_step(model, data, nstep=10)
    reader.read_period_mean(data, period)  # first window (from the reset state) discarded
    # After mj_step the sensors, like the window's ends, describe the start of the last
    # substep: this window runs from the start of step 10 to the start of step 20, and its
    # accelerations are the readings after steps 10, 11, ..., 19 (Euler: Δv = h Σ a).
    R0 = data.site_xmat[site].reshape(3, 3).copy()
    world = [R0 @ reader.read(data)[0]]  # each reading rotated by its own orientation
    for _ in range(10):
        mujoco.mj_step(model, data)
        world.append(data.site_xmat[site].reshape(3, 3) @ reader.read(data)[0])
    acc, gyro = reader.read_period_mean(data, period)
    M = 0.5 * (R0 + data.site_xmat[site].reshape(3, 3))
    np.testing.assert_allclose(M @ acc, np.mean(world[:10], axis=0), atol=1e-3)
    # ... which is F/m + g ẑ (gravcomp holds the box up against gravity).
    np.testing.assert_allclose(M @ acc, [3.0, -2.0, 5.0 + G], atol=1e-3)
    np.testing.assert_array_equal(gyro, reader.read(data)[1])


def test_period_mean_needs_a_started_window_and_a_positive_period(box) -> None:
    model, data = box
    _pose(model, data, _quat_zyx(0.0, 0.0, 0.0))
    reader = MujocoImuReader(model, accelerometer="imu_acc", gyro="imu_gyro")
    with pytest.raises(ValueError, match="start_period"):
        reader.read_period_mean(data, 0.01)
    reader.start_period(data)
    with pytest.raises(ValueError, match="period=0"):
        reader.read_period_mean(data, 0)
    with pytest.raises(ValueError, match="acc_period_mean"):
        ImuParams(acc_period_mean=1)  # type: ignore[arg-type]


def test_sample_units_equals_each_units_own_sample() -> None:
    """The vector env digitises all robots' readings at once; each unit's counts, flags,
    drops, bias walk and held sample must be exactly what its own ``sample`` gives, through
    faults, dropouts, saturation (huge and infinite inputs) and the analog clip, or a robot
    in the vector env would feel another sensor than in the single env."""
    params = [
        ImuParams(),
        ImuParams(drop_probability=0.3),
        ImuParams.ideal(acc_full_scale_mps2=3.6 * G),
    ]
    n = 6
    batch = [ImuModel(params[k % 3], np.random.default_rng(k)) for k in range(n)]
    alone = [ImuModel(params[k % 3], np.random.default_rng(k)) for k in range(n)]
    rng = np.random.default_rng(9)
    for t in range(400):
        if t == 100:
            for units in (batch, alone):
                units[0].set_fault("acc_offset", 2.0)
                units[1].set_fault("dropout", 0.5)
                units[3].set_fault("noise", 3.0)
                units[4].set_fault("gyro_drift", 0.2)
        if t == 250:
            for units in (batch, alone):
                units[1].clear_fault("dropout")
        acc = rng.normal(0.0, 8.0, (n, 3)) + [0.0, 0.0, G]
        gyro = rng.normal(0.0, 2.0, (n, 3))
        if t % 50 == 7:  # saturation, including values that cannot be rounded
            acc[2] = [1e12, -np.inf, 0.0]
            gyro[5] = [np.inf, 1e300, -20.0]
        got = sample_units(batch, acc, gyro)
        for k in range(n):
            ref = alone[k].sample(acc[k], gyro[k])
            assert np.array_equal(got[k].acc_counts, ref.acc_counts), (t, k)
            assert np.array_equal(got[k].gyro_counts, ref.gyro_counts), (t, k)
            assert got[k].acc_counts.dtype == ref.acc_counts.dtype == np.int32
            assert (got[k].dropped, got[k].saturated) == (ref.dropped, ref.saturated), (t, k)
            assert np.array_equal(batch[k].gyro_bias_radps, alone[k].gyro_bias_radps)
    assert any(u.faults for u in batch)
    with pytest.raises(ValueError, match="NaN"):
        sample_units(batch[:1], np.array([[np.nan, 0.0, 0.0]]), np.zeros((1, 3)))


def test_imu_rows_keep_up_with_resets_faults_and_row_subsets() -> None:
    """``ImuRows`` (the vector env's boards, sampled every period) keeps the units' numbers
    as arrays between calls; if it missed a unit's reset or fault, or mixed up rows when
    only some robots are sampled (the others resetting), that robot's sensor would differ
    from its single env's. Each sample and the returned counts (the held ones when a
    sample is dropped) must equal the unit's own ``sample``."""
    params = [ImuParams(drop_probability=0.2), ImuParams()]
    n = 5
    batch = [ImuModel(params[k % 2], np.random.default_rng(k)) for k in range(n)]
    alone = [ImuModel(params[k % 2], np.random.default_rng(k)) for k in range(n)]
    rows_of = ImuRows(batch)
    rng = np.random.default_rng(4)
    dropped = 0
    for t in range(300):
        if t == 60:
            for units in (batch, alone):
                units[2].set_fault("acc_offset", 1.5)
                units[0].set_fault("noise", 2.0)
        if t == 150:
            for units, seed in ((batch, 77), (alone, 77)):
                units[2].reset(np.random.default_rng(seed))  # a new episode: healthy again
        rows = [k for k in range(n) if rng.random() < 0.8] or [0]
        acc = rng.normal(0.0, 5.0, (len(rows), 3)) + [0.0, 0.0, G]
        gyro = rng.normal(0.0, 1.0, (len(rows), 3))
        got, counts = rows_of.sample(rows, acc, gyro)
        assert counts.dtype == np.int32 and counts.shape == (len(rows), 6)
        for j, k in enumerate(rows):
            ref = alone[k].sample(acc[j], gyro[j])
            assert np.array_equal(got[j].acc_counts, ref.acc_counts), (t, k)
            assert np.array_equal(got[j].gyro_counts, ref.gyro_counts), (t, k)
            assert (got[j].dropped, got[j].saturated) == (ref.dropped, ref.saturated), (t, k)
            assert counts[j].tolist() == [*ref.acc_counts.tolist(), *ref.gyro_counts.tolist()]
            dropped += ref.dropped
    assert dropped > 20 and not batch[2].faults and batch[0].faults
