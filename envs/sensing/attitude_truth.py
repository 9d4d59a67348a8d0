"""The IMU site's true attitude from MuJoCo's state (the ground truth the filters are held to)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike

__all__ = ["attitude_from_site", "attitude_ground_truth", "euler_rates"]


def attitude_ground_truth(
    model: mujoco.MjModel, data: mujoco.MjData, site_id: int
) -> tuple[float, float, float, float]:
    """True (roll, pitch, roll_rate, pitch_rate) of the IMU site, from MuJoCo's state.

    Angles: ZYX (yaw-pitch-roll, intrinsic) Euler angles of the site frame, R = Rz·Ry·Rx,
    so roll = atan2(R[2,1], R[2,2]) and pitch = -asin(R[2,0]). They are independent of yaw
    and match the accelerometer at rest: f = g·R[2,:] gives f_x = -g sin(pitch),
    f_y = g cos(pitch) sin(roll).

    Rates: the site's angular velocity in its own frame (x → ``roll_rate``, y →
    ``pitch_rate``), i.e. what an ideal gyro reads. The benchmark calls these the rates
    because the paper's filter state ω is the gyro rate and its classifier weighs
    L = α_Φ·Φ + α_ω·ω with that ω; the Euler-angle derivatives differ by O(tilt · other
    rates) (see :func:`euler_rates`) and would make a perfect filter look wrong.
    """
    if not 0 <= site_id < model.nsite:
        raise ValueError(f"site_id={site_id} is outside the allowed range [0, {model.nsite})")
    vel = np.empty(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site_id, vel, 1)
    return attitude_from_site(data.site_xmat[site_id], vel[:3])


def attitude_from_site(
    site_xmat: ArrayLike, gyro_si: ArrayLike
) -> tuple[float, float, float, float]:
    """(roll, pitch, roll_rate, pitch_rate) from the site's row-major ``xmat`` (9,) and its
    site-frame angular velocity: MuJoCo's noise-free ``gyro`` sensor in the env's per-step
    path (no ``mj_objectVelocity`` call), ``mj_objectVelocity`` in
    :func:`attitude_ground_truth`. ``tests/test_env.py`` checks that the two agree."""
    r = site_xmat  # r[6], r[7], r[8] is the third row
    roll = math.atan2(r[7], r[8])
    pitch = -math.asin(min(1.0, max(-1.0, r[6])))  # clamp: rounding can leave |r| > 1
    return roll, pitch, float(gyro_si[0]), float(gyro_si[1])


def euler_rates(roll: float, pitch: float, body_rates: ArrayLike) -> tuple[float, float]:
    """d(roll)/dt and d(pitch)/dt (ZYX) from body rates (ω_x, ω_y, ω_z) in the site frame.

    For comparing with finite differences of the angles; the benchmark's ``roll_rate`` /
    ``pitch_rate`` are the body rates themselves (see :func:`attitude_ground_truth`).
    """
    wx, wy, wz = (float(v) for v in np.asarray(body_rates, dtype=np.float64))
    sr, cr = math.sin(roll), math.cos(roll)
    droll = wx + math.tan(pitch) * (sr * wy + cr * wz)
    dpitch = cr * wy - sr * wz
    return droll, dpitch
