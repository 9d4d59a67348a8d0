"""Analytic inverse kinematics of a 6-DOF humanoid leg (hip yaw-roll-pitch, knee, ankle pitch-roll).

The hip's three axes intersect at the *hip point* and the ankle's two axes at the *ankle point*,
which is what makes the closed form possible (Kajita et al., "Introduction to Humanoid
Robotics", §2.5): the knee angle follows from the hip-ankle distance, the ankle angles from the
direction of the hip seen from the foot, and the hip angles from the remaining rotation.

Frames: the *hip frame* has its origin at the hip point and the trunk's axes (x forward,
y left, z up). A foot pose is the sole site's position in the hip frame and the foot's rotation
relative to the trunk. The leg's geometry is read from the MJCF, never typed in, so the IK
follows the model (and another robot) automatically.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.robot.spec import RobotSpec

_AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}
_EXPECTED_AXES = ("z", "x", "y", "y", "y", "x")
_TOL = 1e-9
_REACH_CLAMP = 0.999  # a clamped leg stops just short of straight (a singular knee)
Mat3 = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


class IKUnreachableError(ValueError):
    """The requested foot pose is outside the leg's workspace or its joint ranges."""


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


@dataclass(frozen=True)
class LegGeometry:
    """Lengths and offsets of one leg, in the trunk frame at zero joint angles."""

    side: str
    hip_point: np.ndarray  # (3,) hip point in the trunk frame
    thigh: float  # hip point -> knee axis (m)
    shin: float  # knee axis -> ankle point (m)
    sole_offset: float  # ankle point -> sole site, straight down (m)
    lower: np.ndarray  # (6,) joint range lower bounds (rad)
    upper: np.ndarray  # (6,) joint range upper bounds (rad)

    @functools.cached_property
    def hip_tuple(self) -> tuple[float, float, float]:
        """The hip point as Python floats, for the per-step path."""
        return tuple(self.hip_point.tolist())  # type: ignore[return-value]

    @functools.cached_property
    def lower_list(self) -> list[float]:
        return self.lower.tolist()

    @functools.cached_property
    def upper_list(self) -> list[float]:
        return self.upper.tolist()

    @property
    def max_reach(self) -> float:
        """Largest hip-to-ankle distance (straight knee)."""
        return self.thigh + self.shin

    @classmethod
    def from_model(cls, model: mujoco.MjModel, spec: RobotSpec, side: str) -> LegGeometry:
        """Read the leg from the compiled model; raise ``ValueError`` if it is not IK-shaped."""
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)  # qpos0: trunk at its body pos, every joint at zero
        trunk = model.body(spec.trunk_body).id
        r_trunk = data.xmat[trunk].reshape(3, 3)
        p_trunk = data.xpos[trunk]
        names = spec.leg_joints(side)
        ids = [model.joint(n).id for n in names]
        anchors = [r_trunk.T @ (data.xanchor[j] - p_trunk) for j in ids]
        axes = [r_trunk.T @ data.xaxis[j] for j in ids]
        for name, axis, want in zip(names, axes, _EXPECTED_AXES, strict=True):
            if not np.allclose(axis, _AXES[want], atol=1e-6):
                raise ValueError(
                    f"leg joint {name!r} has axis {np.round(axis, 4).tolist()} at zero angles; "
                    f"the analytic IK needs the trunk's {want} axis for this joint"
                )
        hip, knee, ankle = anchors[0], anchors[3], anchors[4]
        for k, label in ((1, "hip roll"), (2, "hip pitch")):
            if not np.allclose(anchors[k], hip, atol=1e-6):
                raise ValueError(f"{names[k]!r} ({label}) axis does not pass through the hip point")
        if not np.allclose(anchors[5], ankle, atol=1e-6):
            raise ValueError(f"{names[5]!r} axis does not pass through the ankle point")
        sole = r_trunk.T @ (data.site_xpos[model.site(spec.legs[side].sole_site).id] - p_trunk)
        sole_name = spec.legs[side].sole_site
        for a, b, what in (
            (hip, knee, f"knee joint {names[3]!r}"),
            (knee, ankle, f"ankle joint {names[4]!r}"),
            (ankle, sole, f"sole site {sole_name!r}"),
        ):
            if not np.allclose((b - a)[:2], 0.0, atol=1e-6) or b[2] >= a[2]:
                raise ValueError(
                    f"the {what} is not straight below the joint above it at zero angles "
                    f"(offset {np.round(b - a, 4).tolist()}); the analytic IK needs a straight leg"
                )
        # leg_fk returns the frame of the ankle-roll body; it must be the trunk's at zero angles.
        foot_body = model.jnt_bodyid[ids[5]]
        r_foot0 = r_trunk.T @ data.xmat[foot_body].reshape(3, 3)
        if not np.allclose(r_foot0, np.eye(3), atol=1e-6):
            raise ValueError(
                f"foot body {model.body(foot_body).name!r} (carrying {names[5]!r}) is rotated "
                "relative to the trunk at zero angles; the IK needs the foot frame aligned"
            )
        lower = np.array([model.jnt_range[j, 0] for j in ids])
        upper = np.array([model.jnt_range[j, 1] for j in ids])
        return cls(
            side=side,
            hip_point=hip.copy(),
            thigh=float(hip[2] - knee[2]),
            shin=float(knee[2] - ankle[2]),
            sole_offset=float(ankle[2] - sole[2]),
            lower=lower,
            upper=upper,
        )


def leg_fk(geom: LegGeometry, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sole position (hip frame) and foot rotation (trunk frame) for joint angles ``q`` (6,)."""
    r = rot_z(q[0]) @ rot_x(q[1]) @ rot_y(q[2])
    p = r @ np.array([0.0, 0.0, -geom.thigh])
    r = r @ rot_y(q[3])
    p = p + r @ np.array([0.0, 0.0, -geom.shin])
    r = r @ rot_y(q[4]) @ rot_x(q[5])
    p = p + r @ np.array([0.0, 0.0, -geom.sole_offset])
    return p, r


def leg_ik(
    geom: LegGeometry,
    sole_pos: np.ndarray,
    foot_rot: np.ndarray | None = None,
    *,
    check_limits: bool = True,
) -> np.ndarray:
    """Joint angles (6,) that put the sole at ``sole_pos`` (hip frame) with rotation ``foot_rot``.

    ``foot_rot`` defaults to the identity (foot parallel to the trunk). The knee always bends
    forward (positive angle). Raises :class:`IKUnreachableError` when the ankle is beyond the
    leg's reach, too close to the hip, or (``check_limits``) a joint would leave its range;
    the message says which and by how much.
    """
    p = np.asarray(sole_pos, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"sole_pos must be a finite 3-vector, got {sole_pos!r}")
    r_foot = np.eye(3) if foot_rot is None else np.asarray(foot_rot, dtype=float)
    if r_foot.shape != (3, 3) or not np.allclose(r_foot.T @ r_foot, np.eye(3), atol=1e-6):
        raise ValueError(f"foot_rot must be a 3x3 rotation matrix, got {foot_rot!r}")
    return solve_leg_ik(geom, p, r_foot, check_limits=check_limits)


def euler_zyx(yaw: float, pitch: float, roll: float) -> Mat3:
    """Rz(yaw) Ry(pitch) Rx(roll) as nested tuples."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def solve_leg_ik(
    geom: LegGeometry,
    p: np.ndarray | tuple[float, float, float],
    r_foot: np.ndarray | Mat3,
    *,
    check_limits: bool = True,
) -> np.ndarray:
    """:func:`leg_ik` without the input validation, for callers that build valid inputs.

    ``p`` and ``r_foot`` may be numpy arrays or nested tuples; the workspace and joint-limit
    checks stay: an unreachable pose still raises.
    """
    if isinstance(p, np.ndarray):
        p = p.tolist()
    if isinstance(r_foot, np.ndarray):
        r_foot = r_foot.tolist()
    return np.array(solve_leg_ik_tuple(geom, p, r_foot, check_limits=check_limits)[0])


def solve_leg_ik_tuple(
    geom: LegGeometry,
    p: Sequence[float],
    r_foot: Mat3,
    *,
    check_limits: bool = True,
    clamp: bool = False,
) -> tuple[tuple[float, ...], bool]:
    """The IK on Python floats: ``(q, clamped)``, the joint angles as a tuple and whether
    they had to be clamped. The motion engine's every-10-ms path, where numpy's per-call
    overhead on 3-vectors would cost more than the arithmetic.

    ``clamp=True`` is for reactive motions that must not stop mid-step (the lunge): a target
    beyond the reach is pulled in along the hip-ankle line to the reach, and angles beyond
    the joint ranges are set to the range ends, instead of raising; ``clamped`` tells the
    caller it happened, so it is counted, never silent (always False without ``clamp``).
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r_foot
    a, b, h = geom.thigh, geom.shin, geom.sole_offset
    # Ankle point, then the vector from the ankle to the hip in the foot frame (Kajita's r).
    ax, ay, az = p[0] + r02 * h, p[1] + r12 * h, p[2] + r22 * h
    rx = -(r00 * ax + r10 * ay + r20 * az)
    ry = -(r01 * ax + r11 * ay + r21 * az)
    rz = -(r02 * ax + r12 * ay + r22 * az)
    dist = math.sqrt(rx * rx + ry * ry + rz * rz)
    clamped = False
    if clamp and dist > (a + b) * _REACH_CLAMP:
        k = (a + b) * _REACH_CLAMP / dist
        rx, ry, rz, dist, clamped = rx * k, ry * k, rz * k, (a + b) * _REACH_CLAMP, True
    if clamp and dist < abs(a - b) + 2e-4:
        k = (abs(a - b) + 2e-4) / max(dist, 1e-9)
        rx, ry, rz, dist, clamped = rx * k, ry * k, rz * k, abs(a - b) + 2e-4, True
    if dist > a + b + _TOL:
        raise IKUnreachableError(
            f"{geom.side} foot target {np.round(p, 4).tolist()} needs hip-ankle distance "
            f"{dist:.4f} m > the leg's reach {a + b:.4f} m"
        )
    if dist < abs(a - b) + 1e-4:
        raise IKUnreachableError(
            f"{geom.side} foot target {np.round(p, 4).tolist()} puts the ankle {dist:.4f} m from "
            "the hip: closer than the folded leg allows"
        )
    cos_knee = min(1.0, max(-1.0, (dist * dist - a * a - b * b) / (2 * a * b)))
    q_knee = math.acos(cos_knee)
    # Angle between the ankle->hip line and the shin, from the triangle hip-knee-ankle.
    alpha = math.asin(min(1.0, a * math.sin(q_knee) / dist))
    # Ankle roll in [-pi/2, pi/2]; when the hip is behind the sole plane (rz < 0) the leg
    # plane is flipped, so the pitch sees the sign of rz (Kajita et al., eq. 2.70).
    q_ankle_roll = math.atan2(ry, rz)
    if q_ankle_roll > math.pi / 2:
        q_ankle_roll -= math.pi
    elif q_ankle_roll < -math.pi / 2:
        q_ankle_roll += math.pi
    q_ankle_pitch = -math.atan2(rx, math.copysign(math.hypot(ry, rz), rz)) - alpha
    # What remains of the foot rotation belongs to the hip: R_hip = R_foot Rx(-roll) Ry(-pitch')
    # with pitch' = knee + ankle pitch; only five entries of it are needed.
    cr, sr = math.cos(q_ankle_roll), math.sin(q_ankle_roll)
    b_ = -(q_knee + q_ankle_pitch)
    cb, sb = math.cos(b_), math.sin(b_)
    m = []
    for ri0, ri1, ri2 in ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22)):
        m1 = ri1 * cr - ri2 * sr  # (R Rx(-roll))[i, 1]
        m2 = ri1 * sr + ri2 * cr  # (R Rx(-roll))[i, 2]
        m.append((ri0 * cb - m2 * sb, m1, ri0 * sb + m2 * cb))
    q_yaw = math.atan2(-m[0][1], m[1][1])
    q_roll = math.atan2(m[2][1], -m[0][1] * math.sin(q_yaw) + m[1][1] * math.cos(q_yaw))
    q_pitch = math.atan2(-m[2][0], m[2][2])
    q = (q_yaw, q_roll, q_pitch, q_knee, q_ankle_pitch, q_ankle_roll)
    if check_limits:
        lower, upper = geom.lower_list, geom.upper_list
        bad = [i for i in range(6) if q[i] < lower[i] - 1e-9 or q[i] > upper[i] + 1e-9]
        if bad and clamp:
            q = tuple(min(upper[i], max(lower[i], q[i])) for i in range(6))
            clamped = True
        elif bad:
            msg = "; ".join(
                f"joint {i} = {q[i]:.3f} rad outside [{lower[i]:.3f}, {upper[i]:.3f}]" for i in bad
            )
            raise IKUnreachableError(
                f"{geom.side} foot target {np.round(p, 4).tolist()} needs {msg}"
            )
    return q, clamped


def solve_leg_ik_rows(
    a: np.ndarray,
    b: np.ndarray,
    h: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    p: np.ndarray,
    r: np.ndarray,
    clamp: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`solve_leg_ik_tuple` (``check_limits=True``) for M legs at once, bit for bit.

    Row ``k`` is one leg: ``a``, ``b``, ``h`` (M,) its thigh, shin and sole offset, ``lower``
    and ``upper`` (M, 6) its joint ranges, ``p`` (M, 3) the sole target, ``r`` (M, 9) the
    row-major foot rotation, ``clamp`` (M,) bool. Returns ``(q, clamped, failed)``: the
    angles (M, 6), whether each leg was clamped, and the legs the scalar IK would refuse
    (raise) or that got non-finite input; ``q`` of those rows is meaningless, and the caller
    runs :func:`solve_leg_ik_tuple` on them (which raises, with its message).

    The same IEEE operations in the same order as the scalar IK: + - * / and sqrt as numpy
    arrays (exact in both), min/max/abs/copysign as the same selections, and every
    transcendental through ``math`` per element, so each row equals the scalar IK's result
    exactly (a test checks it, clamped and refused rows included).
    """
    finite = np.isfinite(p).all(axis=1) & np.isfinite(r).all(axis=1)
    if not finite.all():  # keep NaN/inf out of math.*; those rows go to the scalar IK
        p, r = p.copy(), r.copy()
        p[~finite] = (0.0, 0.0, -1.0)
        r[~finite] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    rx, ry, rz, dist = _ankle_to_hip_rows(h, p, r)
    rx, ry, rz, dist, clamped = _clamp_reach_rows(a, b, rx, ry, rz, dist, clamp)
    failed = ~finite | (dist > a + b + _TOL) | (dist < np.abs(a - b) + 1e-4)
    # min(1.0, max(-1.0, x)) as Python evaluates it: max returns x only if x > -1.0.
    x = (dist * dist - a * a - b * b) / (2 * a * b)
    x = np.where(x > -1.0, x, -1.0)
    cos_knee = np.where(x < 1.0, x, 1.0)
    dist = np.where(failed, 1.0, dist)  # (a refused row may have a zero distance)
    q_knee, q_ankle_pitch, roll, cr, sr, cb, sb = _knee_ankle_rows(cos_knee, dist, a, rx, ry, rz)
    q_yaw, q_roll, q_pitch = _hip_rows(r, cr, sr, cb, sb)
    q = np.stack([q_yaw, q_roll, q_pitch, q_knee, q_ankle_pitch, roll], axis=1)
    bad = ((q < lower - 1e-9) | (q > upper + 1e-9)).any(axis=1)
    fix = bad & clamp
    if fix.any():  # min(upper, max(lower, q)) as Python evaluates it
        lo_q = np.where(q > lower, q, lower)
        q = np.where(fix[:, None], np.where(lo_q < upper, lo_q, upper), q)
        clamped |= fix
    failed |= bad & ~clamp
    return q, clamped & ~failed, failed


def _ankle_to_hip_rows(
    h: np.ndarray, p: np.ndarray, r: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The vector from the ankle to the hip in the foot frame (Kajita's r), per row, and
    its length (:func:`solve_leg_ik_tuple`'s first lines)."""
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = (r[:, j] for j in range(9))
    ax, ay, az = px + r02 * h, py + r12 * h, pz + r22 * h
    rx = -(r00 * ax + r10 * ay + r20 * az)
    ry = -(r01 * ax + r11 * ay + r21 * az)
    rz = -(r02 * ax + r12 * ay + r22 * az)
    dist = np.sqrt(rx * rx + ry * ry + rz * rz)
    return rx, ry, rz, dist


def _clamp_reach_rows(
    a: np.ndarray,
    b: np.ndarray,
    rx: np.ndarray,
    ry: np.ndarray,
    rz: np.ndarray,
    dist: np.ndarray,
    clamp: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rows with ``clamp`` pulled in to the reach, or out to the folded leg, along the
    hip-ankle line: ``(rx, ry, rz, dist, clamped)``."""
    clamped = np.zeros(len(a), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = (a + b) * _REACH_CLAMP
        far = clamp & (dist > reach)
        if far.any():
            k = reach / dist
            rx, ry, rz = (np.where(far, v * k, v) for v in (rx, ry, rz))
            dist = np.where(far, reach, dist)
            clamped |= far
        fold = np.abs(a - b) + 2e-4
        near = clamp & (dist < fold)
        if near.any():
            k = fold / np.maximum(dist, 1e-9)
            rx, ry, rz = (np.where(near, v * k, v) for v in (rx, ry, rz))
            dist = np.where(near, fold, dist)
            clamped |= near
    return rx, ry, rz, dist, clamped


def _knee_ankle_rows(
    cos_knee: np.ndarray,
    dist: np.ndarray,
    a: np.ndarray,
    rx: np.ndarray,
    ry: np.ndarray,
    rz: np.ndarray,
) -> np.ndarray:
    """The knee, ankle pitch and ankle roll per row, with the cosines and sines of the roll
    and of ``-(knee + ankle pitch)`` the hip's rotation needs: a (7, M) array.

    The transcendentals through ``math``, element by element (libm's results, bit for bit
    the scalar IK's; numpy's vectorised ones may differ in the last ulp), here and in
    :func:`_hip_rows`, around the matrix products that need their results."""
    asin, atan2, cos, sin, hypot, copysign = (
        math.asin, math.atan2, math.cos, math.sin, math.hypot, math.copysign
    )  # fmt: skip
    acos, pi, half = math.acos, math.pi, math.pi / 2
    angles = []
    for ck, d, al, xl, yl, zl in zip(
        cos_knee.tolist(),
        dist.tolist(),
        a.tolist(),
        rx.tolist(),
        ry.tolist(),
        rz.tolist(),
        strict=True,
    ):
        knee = acos(ck)
        s = al * sin(knee) / d
        alpha = asin(s if s < 1.0 else 1.0)
        roll = atan2(yl, zl)
        if roll > half:
            roll -= pi
        elif roll < -half:
            roll += pi
        pitch = -atan2(xl, copysign(hypot(yl, zl), zl)) - alpha
        b_ = -(knee + pitch)
        angles.append((knee, pitch, roll, cos(roll), sin(roll), cos(b_), sin(b_)))
    return np.array(angles).T


def _hip_rows(
    r: np.ndarray, cr: np.ndarray, sr: np.ndarray, cb: np.ndarray, sb: np.ndarray
) -> np.ndarray:
    """The hip's yaw, roll and pitch per row (a (3, M) array), from what remains of the foot
    rotation ``r`` (M, 9): ``R_foot Rx(-roll) Ry(-pitch')``."""
    r01, r02, r11, r12, r20, r21, r22 = (r[:, j] for j in (1, 2, 4, 5, 6, 7, 8))
    atan2, cos, sin = math.atan2, math.cos, math.sin
    m01 = r01 * cr - r02 * sr  # (R_foot Rx(-roll) Ry(-pitch'))[i, j]: the hip's rotation
    m11 = r11 * cr - r12 * sr
    m21 = r21 * cr - r22 * sr
    m2_2 = r21 * sr + r22 * cr  # (R Rx(-roll))[2, 2]
    m20 = r20 * cb - m2_2 * sb
    m22 = r20 * sb + m2_2 * cb
    hip = []
    for n01, v11, v21, n20, v22 in zip(
        (-m01).tolist(), m11.tolist(), m21.tolist(), (-m20).tolist(), m22.tolist(), strict=True
    ):
        yaw = atan2(n01, v11)
        hip.append((yaw, atan2(v21, n01 * sin(yaw) + v11 * cos(yaw)), atan2(n20, v22)))
    return np.array(hip).T
