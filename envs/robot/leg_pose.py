"""A foot target as the leg IK's input, seen from the trunk pitched by the gait's lean."""

from __future__ import annotations

from pushbench.envs.robot.foot_target import FootTarget
from pushbench.envs.robot.leg_ik import LegGeometry, Mat3, euler_zyx


def leg_pose(
    geom: LegGeometry, f: FootTarget, cl: float, sl: float
) -> tuple[tuple[float, float, float], Mat3]:
    """A foot target as the IK's input: the sole in the hip frame and the foot rotation,
    both seen from the trunk pitched by the lean (``cl``, ``sl``: its cos and sin)."""
    hx, hy, hz = geom.hip_tuple
    # Ry(lean)^T applied to the sole position and to the foot rotation.
    sole = (cl * f.x - sl * f.z - hx, f.y - hy, sl * f.x + cl * f.z - hz)
    if f.yaw == 0.0 and f.pitch == 0.0 and f.roll == 0.0:  # the common case
        return sole, ((cl, 0.0, -sl), (0.0, 1.0, 0.0), (sl, 0.0, cl))
    r0, r1, r2 = euler_zyx(f.yaw, f.pitch, f.roll)
    return sole, (
        (cl * r0[0] - sl * r2[0], cl * r0[1] - sl * r2[1], cl * r0[2] - sl * r2[2]),
        r1,
        (sl * r0[0] + cl * r2[0], sl * r0[1] + cl * r2[1], sl * r0[2] + cl * r2[2]),
    )
