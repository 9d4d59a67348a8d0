"""The levelling strategy: a recovery step's flying foot kept parallel to the floor.

The trunk tilts as the robot falls; a foot target given in the trunk frame would tilt with
it and land on an edge. The foot is placed in the gravity-levelled frame instead, by the
onboard estimate's tilt away from the held posture, times the configured gains.
"""

from __future__ import annotations

import math

from pushbench.envs.robot.attitude_reference import Attitude
from pushbench.envs.robot.foot_target import FootTarget
from pushbench.envs.robot.leg_ik import euler_zyx
from pushbench.envs.robot.motion_config import CaptureStepConfig


def levelling_tilt(config: CaptureStepConfig, error: Attitude | None) -> Attitude | None:
    """(roll, pitch) to level the flying foot by: the trunk's ``error`` away from its held
    posture times ``level_gain`` and ``level_pitch_gain``; None without an estimate or with
    both gains 0."""
    g_roll, g_pitch = config.level_gain, config.level_pitch_gain
    if error is None or g_roll == g_pitch == 0.0:
        return None
    return g_roll * error[0], g_pitch * error[1]


def untilt(f: FootTarget, roll: float, pitch: float) -> FootTarget:
    """``f`` given in the gravity-levelled frame, expressed in a trunk frame tilted by
    ``Ry(pitch) Rx(roll)`` from it (pitch > 0 nose down, roll > 0 left side up)."""
    r = euler_zyx(0.0, pitch, roll)  # trunk -> level; its transpose maps level -> trunk
    p = (f.x, f.y, f.z)
    x, y, z = (sum(r[i][k] * p[i] for i in range(3)) for k in range(3))
    rf = euler_zyx(f.yaw, f.pitch, f.roll)
    m = [[sum(r[i][j] * rf[i][k] for i in range(3)) for k in range(3)] for j in range(3)]
    return FootTarget(
        x,
        y,
        z,
        yaw=math.atan2(m[1][0], m[0][0]),
        pitch=-math.asin(max(-1.0, min(1.0, m[2][0]))),
        roll=math.atan2(m[2][1], m[2][2]),
    )
