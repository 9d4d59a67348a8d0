"""The float AHRS peers of the sensor report (the ``ahrs`` package's Mahony, Madgwick and
complementary filters on the integer filters' counts)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pushbench.envs.sensing.ahrs_peers import AHRS_FILTERS, ahrs_angles, quaternion_roll_pitch
from pushbench.envs.sensing.imu_calibration import ImuCalibration

pytest.importorskip("ahrs")


def test_quaternion_angles_are_scipys_euler_angles() -> None:
    """Roll and pitch of a quaternion are scipy's intrinsic ZYX Euler angles: a swapped axis
    or sign would report another attitude than the peers estimated."""
    rng = np.random.default_rng(0)
    rot = Rotation.from_euler("ZYX", rng.uniform([-3, -1.2, -1.2], [3, 1.2, 1.2], (50, 3)))
    xyzw = rot.as_quat()
    wxyz = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)
    zyx = rot.as_euler("ZYX")
    np.testing.assert_allclose(quaternion_roll_pitch(wxyz), zyx[:, [2, 1]], atol=1e-12)


@pytest.mark.parametrize("name", sorted(AHRS_FILTERS))
def test_a_resting_tilted_unit_reads_its_tilt(name: str) -> None:
    """A unit at rest, rolled by +3° and pitched by −2°: every peer converges to the tilt its
    (rounded) counts show, with the board's sign conventions (those the integer filters
    decode)."""
    cal = ImuCalibration()
    roll, pitch = math.radians(3.0), math.radians(-2.0)
    g = cal.g * cal.acc_counts_per_mps2
    f = np.array(
        [-math.sin(pitch), math.sin(roll) * math.cos(pitch), math.cos(roll) * math.cos(pitch)]
    )
    acc = np.rint(np.array(cal.acc_zero) + g * f).astype(np.int32)
    acc = np.tile(acc, (3000, 1))
    gyro = np.tile(np.array(cal.gyro_zero, dtype=np.int32), (3000, 1))
    gyro[::2, 2] += 1  # a one-count yaw dither: ahrs's Madgwick skips samples of zero rate
    gains = {"mahony": {"k_P": 1.0, "k_I": 0.01}, "madgwick": {"gain": 0.1}}.get(name, {})
    angles = ahrs_angles(name, cal, acc, gyro, **gains)
    a = (acc[0] - np.array(cal.acc_zero)).astype(float)  # one count is ~0.6° of tilt
    shown = [math.atan2(a[1], a[2]), math.atan2(-a[0], math.hypot(a[1], a[2]))]
    np.testing.assert_allclose(angles[-1], shown, atol=math.radians(0.05))
    assert abs(shown[0] - roll) < math.radians(0.7) and abs(shown[1] - pitch) < math.radians(0.7)


def test_bad_names_and_gains_are_refused() -> None:
    """One-line errors naming the filter or the gain and what is allowed."""
    cal = ImuCalibration()
    counts = np.full((5, 3), 512, dtype=np.int32)
    with pytest.raises(ValueError, match="name='kalman' is not one of the allowed filters"):
        ahrs_angles("kalman", cal, counts, counts)
    with pytest.raises(ValueError, match=r"gains \['beta'\] do not apply to 'madgwick'"):
        ahrs_angles("madgwick", cal, counts, counts, beta=0.1)
