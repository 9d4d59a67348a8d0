"""The analytic leg IK against MuJoCo's kinematics and dm_control's numerical IK.

The motion engine and the lunge reflex command the feet through ``leg_ik``; if its forward
model disagrees with MuJoCo's, every foot placement is off by that much, so the IK is
checked against the simulator itself (not against its own ``leg_fk``) and against an
independent solver.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np
import pytest

from pushbench.envs.robot.leg_ik import (
    IKUnreachableError,
    LegGeometry,
    euler_zyx,
    leg_fk,
    leg_ik,
    rot_z,
    solve_leg_ik,
    solve_leg_ik_rows,
    solve_leg_ik_tuple,
)
from pushbench.envs.robot.spec import SIDES
from pushbench.envs.robots.kidsize import SPEC

FK_TOL = 1e-9
ROUND_TRIP_POS_TOL = 1e-3  # m
ROUND_TRIP_ROT_TOL = np.radians(0.5)
ROUND_TRIP_SAMPLES = 2000  # per leg
KNEE_RANGE = (0.1, 2.2)  # rad: away from the straight-knee singularity and the fold
DM_TARGETS = 60  # per leg
DM_JOINT_TOL = 1e-3  # rad
DM_MIN_SUCCESS = 0.8
# The IK documents that the hip must lie above the foot's sole plane; a refusal is accepted
# for poses within this margin of that plane or behind it.
PLANE_MARGIN = 1e-3  # m

ROBOT_XML = Path(SPEC.scene_xml).with_name("robot.xml")


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return SPEC.load_model()


@pytest.fixture(scope="module")
def geoms(model: mujoco.MjModel) -> dict[str, LegGeometry]:
    return {side: LegGeometry.from_model(model, SPEC, side) for side in SIDES}


class MjLeg:
    """MuJoCo's own kinematics of one leg, expressed in the IK's frames."""

    def __init__(self, model: mujoco.MjModel, side: str, geom: LegGeometry) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.geom = geom
        self.qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in SPEC.leg_joints(side)])
        self.trunk = model.body(SPEC.trunk_body).id
        self.site = model.site(SPEC.legs[side].sole_site).id
        self.foot = model.jnt_bodyid[model.joint(SPEC.leg_joints(side)[-1]).id]
        free = model.body_jntadr[self.trunk]
        self.free_qadr = model.jnt_qposadr[free]

    def pose(
        self,
        q: np.ndarray,
        trunk_pos: np.ndarray | None = None,
        trunk_quat: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sole position in the hip frame and foot rotation relative to the trunk."""
        d = self.data
        d.qpos[:] = self.model.qpos0
        if trunk_pos is not None:
            d.qpos[self.free_qadr : self.free_qadr + 3] = trunk_pos
        if trunk_quat is not None:
            d.qpos[self.free_qadr + 3 : self.free_qadr + 7] = trunk_quat
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, d)
        r_t = d.xmat[self.trunk].reshape(3, 3)
        p_t = d.xpos[self.trunk]
        sole = r_t.T @ (d.site_xpos[self.site] - p_t) - self.geom.hip_point
        rot = r_t.T @ d.xmat[self.foot].reshape(3, 3)
        return sole, rot


def _rot_angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad) of the rotation between two rotation matrices, accurate near zero."""
    return float(2.0 * np.arcsin(min(1.0, np.linalg.norm(a - b) / (2.0 * np.sqrt(2.0)))))


def _sample_q(rng: np.random.Generator, geom: LegGeometry, n: int) -> np.ndarray:
    lo, hi = geom.lower.copy(), geom.upper.copy()
    lo[3], hi[3] = max(lo[3], KNEE_RANGE[0]), min(hi[3], KNEE_RANGE[1])
    return rng.uniform(lo, hi, size=(n, 6))


def _hip_height_over_sole_plane(geom: LegGeometry, sole: np.ndarray, rot: np.ndarray) -> float:
    """Height of the hip point above the foot's sole plane (the IK's ``r[2]``), in m."""
    ankle = sole + rot @ np.array([0.0, 0.0, geom.sole_offset])
    return float((rot.T @ -ankle)[2])


# --- (a) numpy FK equals MuJoCo ----------------------------------------------------------


@pytest.mark.parametrize("side", SIDES)
def test_fk_matches_mujoco(model: mujoco.MjModel, geoms: dict[str, LegGeometry], side: str) -> None:
    """``leg_fk`` equals MuJoCo's kinematics over the whole joint range, with the trunk at
    random poses. A failure means the leg geometry read from the MJCF, the joint order or
    an axis sign differs from the model, and every IK answer is off."""
    rng = np.random.default_rng(1 if side == "left" else 2)
    geom = geoms[side]
    mj = MjLeg(model, side, geom)
    worst_p = worst_r = 0.0
    for q in rng.uniform(geom.lower, geom.upper, size=(500, 6)):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        p_mj, r_mj = mj.pose(q, rng.uniform(-1.0, 1.0, 3), quat)
        p, r = leg_fk(geom, q)
        worst_p = max(worst_p, float(np.abs(p - p_mj).max()))
        worst_r = max(worst_r, float(np.abs(r - r_mj).max()))
    assert worst_p < FK_TOL, f"sole position differs by {worst_p:.3g} m"
    assert worst_r < FK_TOL, f"foot rotation differs by {worst_r:.3g}"


# --- (b) FK o IK round trip in MuJoCo ----------------------------------------------------


@pytest.mark.parametrize("side", SIDES)
def test_ik_round_trip_in_mujoco(
    model: mujoco.MjModel, geoms: dict[str, LegGeometry], side: str
) -> None:
    """Pose a leg in MuJoCo, solve the IK for that pose, re-apply: the sole lands within
    1 mm / 0.5 deg. A pose may only be refused if its hip lies behind the foot's sole plane
    (the IK's documented workspace limit; ``test_ik_solves_every_in_range_configuration``
    asks for more), and such poses must be a small share of the joint-range box. A failure
    means the IK returns angles that put the foot somewhere else than asked."""
    rng = np.random.default_rng(10 if side == "left" else 11)
    geom = geoms[side]
    mj = MjLeg(model, side, geom)
    worst_p = worst_r = worst_q = 0.0
    solved = outside = 0
    for q in _sample_q(rng, geom, ROUND_TRIP_SAMPLES):
        sole, rot = mj.pose(q)
        try:
            q_ik = leg_ik(geom, sole, rot)
        except IKUnreachableError as exc:
            h = _hip_height_over_sole_plane(geom, sole, rot)
            assert h < PLANE_MARGIN, f"in-workspace pose rejected (hip {h:.4f} m up): {exc}"
            assert "not above" in str(exc), f"rejected for the wrong reason: {exc}"
            outside += 1
            continue
        assert np.array_equal(solve_leg_ik(geom, sole, rot), q_ik), "fast path differs"
        sole2, rot2 = mj.pose(q_ik)
        worst_p = max(worst_p, float(np.linalg.norm(sole2 - sole)))
        worst_r = max(worst_r, _rot_angle(rot2, rot))
        worst_q = max(worst_q, float(np.abs(q_ik - q).max()))
        solved += 1
    print(
        f"\n{side}: round trip over {solved} poses: max pos err {worst_p:.3g} m, "
        f"max rot err {np.degrees(worst_r):.3g} deg, max joint diff {worst_q:.3g} rad; "
        f"{outside} of {ROUND_TRIP_SAMPLES} refused (hip behind the sole plane)"
    )
    assert worst_p < ROUND_TRIP_POS_TOL, f"max position error {worst_p:.3g} m"
    assert worst_r < ROUND_TRIP_ROT_TOL, f"max rotation error {np.degrees(worst_r):.3g} deg"
    assert solved >= 0.8 * ROUND_TRIP_SAMPLES, f"only {solved} samples were in the workspace"


@pytest.mark.parametrize("side", SIDES)
def test_ik_solves_every_in_range_configuration(
    model: mujoco.MjModel, geoms: dict[str, LegGeometry], side: str
) -> None:
    """Every joint configuration inside the ranges is, by definition, reachable: the IK must
    solve its pose. A failure means the closed form drops a branch of the workspace (here:
    poses whose hip lies behind the foot's sole plane, where the ankle-roll/pitch split
    needs Kajita's ``sign(r_z)`` and a roll wrapped into [-pi/2, pi/2]), so the motion engine
    or the reflex would be told a pose the leg can take is unreachable."""
    rng = np.random.default_rng(30 if side == "left" else 31)
    geom = geoms[side]
    mj = MjLeg(model, side, geom)
    failed: list[str] = []
    for q in _sample_q(rng, geom, ROUND_TRIP_SAMPLES // 4):
        sole, rot = mj.pose(q)
        try:
            leg_ik(geom, sole, rot)
        except IKUnreachableError as exc:
            failed.append(f"q={np.round(q, 3).tolist()}: {exc}")
    assert not failed, f"{len(failed)} in-range poses rejected, e.g. {failed[0]}"


# --- (c) agreement with dm_control's numerical IK ----------------------------------------


@pytest.fixture(scope="module")
def dm() -> Iterator[tuple[ModuleType, ModuleType]]:
    """dm_control's ``mujoco`` and ``inverse_kinematics``, imported with rendering off.

    dm_control picks an OpenGL backend at import; on a headless machine that probe is slow
    or noisy, and the IK needs no rendering, so ``MUJOCO_GL`` is set to ``disable`` unless
    the caller chose a backend.
    """
    previous = os.environ.get("MUJOCO_GL")
    os.environ.setdefault("MUJOCO_GL", "disable")
    try:
        from dm_control import mujoco as dm_mujoco
        from dm_control.utils import inverse_kinematics
    finally:
        if previous is None:
            os.environ.pop("MUJOCO_GL", None)
    yield dm_mujoco, inverse_kinematics


@pytest.mark.parametrize("side", SIDES)
def test_ik_agrees_with_dm_control(
    model: mujoco.MjModel,
    geoms: dict[str, LegGeometry],
    dm: tuple[ModuleType, ModuleType],
    side: str,
) -> None:
    """dm_control's Jacobian IK, started near the answer, converges to our joint angles.

    This is an independent check of both the closed form and the frames: dm_control knows
    nothing of hip points or trunk-relative rotations, it just moves the six joints until
    the sole site's world pose matches. A failure means our IK solves a different problem
    than the simulated leg poses.
    """
    dm_mujoco, dm_ik = dm
    physics = dm_mujoco.Physics.from_xml_path(str(SPEC.scene_xml))
    rng = np.random.default_rng(20 if side == "left" else 21)
    geom = geoms[side]
    mj = MjLeg(model, side, geom)
    joints = list(SPEC.leg_joints(side))
    site = SPEC.legs[side].sole_site
    trunk_pos = np.array([0.0, 0.0, 0.3005])
    hip_world = trunk_pos + geom.hip_point  # trunk at identity orientation
    qadr = mj.qadr
    worst_q = worst_p = worst_r = 0.0
    successes = tried = 0
    while tried < DM_TARGETS:
        q_true = _sample_q(rng, geom, 1)[0]
        sole, rot = mj.pose(q_true)
        if _hip_height_over_sole_plane(geom, sole, rot) < 0.02:
            continue  # stay well inside the IK's workspace
        tried += 1
        q_ours = leg_ik(geom, sole, rot)
        target_pos = hip_world + sole
        target_quat = np.empty(4)
        mujoco.mju_mat2Quat(target_quat, rot.ravel())
        start = np.clip(q_true + rng.normal(0.0, 0.05, 6), geom.lower, geom.upper)
        physics.data.qpos[:] = physics.model.qpos0
        physics.data.qpos[0:3] = trunk_pos
        physics.data.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
        physics.data.qpos[qadr] = start
        result = dm_ik.qpos_from_site_pose(
            physics,
            site,
            target_pos=target_pos,
            target_quat=target_quat,
            joint_names=joints,
            tol=1e-12,
            max_steps=200,
        )
        if not result.success:
            continue
        successes += 1
        q_dm = np.asarray(result.qpos)[qadr]
        assert np.allclose(result.qpos[0:7], [*trunk_pos, 1, 0, 0, 0]), "trunk moved"
        sole_dm, rot_dm = mj.pose(q_dm)
        worst_q = max(worst_q, float(np.abs(q_dm - q_ours).max()))
        worst_p = max(worst_p, float(np.linalg.norm(sole_dm - sole)))
        worst_r = max(worst_r, _rot_angle(rot_dm, rot))
    print(
        f"\n{side}: dm_control succeeded on {successes}/{tried}; max joint diff "
        f"{worst_q:.3g} rad, its site error {worst_p:.3g} m / {np.degrees(worst_r):.3g} deg"
    )
    assert successes >= DM_MIN_SUCCESS * tried, f"dm_control converged on {successes}/{tried}"
    assert worst_q < DM_JOINT_TOL, f"joint angles differ from dm_control's by {worst_q:.3g}"
    assert worst_p < 1e-6 and worst_r < 1e-6


# --- (d) unreachable and malformed targets -----------------------------------------------


def _home_sole(geom: LegGeometry, knee: float = 0.7) -> np.ndarray:
    p, _ = leg_fk(geom, np.array([0.0, 0.0, -knee / 2, knee, -knee / 2, 0.0]))
    return p


@pytest.mark.parametrize("side", SIDES)
def test_unreachable_targets_raise(geoms: dict[str, LegGeometry], side: str) -> None:
    """Targets the leg cannot reach raise ``IKUnreachableError`` saying why and for which
    leg, so the motion engine can clamp a step instead of commanding garbage angles."""
    geom = geoms[side]
    down = np.array([0.0, 0.0, -1.0])
    too_far = down * (geom.max_reach + geom.sole_offset + 0.01)
    with pytest.raises(IKUnreachableError, match=rf"{side}.*> the leg's reach 0\.24"):
        leg_ik(geom, too_far)
    too_close = down * geom.sole_offset  # ankle at the hip point
    with pytest.raises(IKUnreachableError, match=rf"{side}.*closer than the folded leg"):
        leg_ik(geom, too_close)
    above = np.array([0.0, 0.0, 0.1])
    # Either the workspace check or the joint limits may catch it; either must say so.
    with pytest.raises(IKUnreachableError, match=rf"{side}.*(hip is not above|outside)"):
        leg_ik(geom, above)
    # Reachable in space, but only with 1.0 rad of hip yaw (range +-0.8).
    home = _home_sole(geom)
    with pytest.raises(IKUnreachableError, match=r"joint 0 = 1\.000 rad outside \[-0\.800"):
        leg_ik(geom, home, rot_z(1.0))
    q = leg_ik(geom, home, rot_z(1.0), check_limits=False)
    assert q[0] == pytest.approx(1.0)


@pytest.mark.parametrize("side", SIDES)
def test_clamped_ik_says_when_it_clamped(geoms: dict[str, LegGeometry], side: str) -> None:
    """If this fails, the lunge's clamped IK either reports a clamp it did not make (the
    env's ``ik_clamped_steps`` overcounts) or hides one it made (a clamped step looks like
    the step that was asked for), or a clamped pose is not the reach / range end."""
    geom = geoms[side]
    eye = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    home = tuple(_home_sole(geom).tolist())
    q, clamped = solve_leg_ik_tuple(geom, home, eye, clamp=True)
    assert not clamped
    assert np.array_equal(q, leg_ik(geom, np.array(home)))
    too_far = (0.0, 0.0, -(geom.max_reach + geom.sole_offset + 0.01))
    q, clamped = solve_leg_ik_tuple(geom, too_far, eye, clamp=True)
    assert clamped
    sole, _ = leg_fk(geom, np.array(q))
    ankle_to_hip = np.linalg.norm(sole + np.array([0.0, 0.0, geom.sole_offset]))
    assert ankle_to_hip == pytest.approx(0.999 * (geom.thigh + geom.shin), rel=1e-9)
    yawed = ((np.cos(1.0), -np.sin(1.0), 0.0), (np.sin(1.0), np.cos(1.0), 0.0), (0.0, 0.0, 1.0))
    q, clamped = solve_leg_ik_tuple(geom, home, yawed, clamp=True)
    assert clamped and q[0] == pytest.approx(geom.upper_list[0])
    # Without clamp, nothing is clamped (and an unreachable pose still raises).
    assert solve_leg_ik_tuple(geom, home, eye)[1] is False


@pytest.mark.parametrize(
    ("sole_pos", "foot_rot", "what"),
    [
        (np.zeros(2), None, "sole_pos"),
        (np.array([0.0, np.nan, -0.2]), None, "sole_pos"),
        (np.array([0.0, 0.0, np.inf]), None, "sole_pos"),
        (np.array([0.0, 0.0, -0.2]), np.eye(3) * 1.1, "foot_rot"),
        (np.array([0.0, 0.0, -0.2]), np.eye(3)[:, :2], "foot_rot"),
        (np.array([0.0, 0.0, -0.2]), np.ones((3, 3)), "foot_rot"),
    ],
)
def test_malformed_inputs_raise_value_error(
    geoms: dict[str, LegGeometry],
    sole_pos: np.ndarray,
    foot_rot: np.ndarray | None,
    what: str,
) -> None:
    """Malformed inputs are a caller's bug, reported as a plain ``ValueError`` naming the
    argument, and never as ``IKUnreachableError`` that a reflex would quietly handle."""
    with pytest.raises(ValueError, match=what) as info:
        leg_ik(geoms["left"], sole_pos, foot_rot)
    assert not isinstance(info.value, IKUnreachableError)


# --- (e) LegGeometry.from_model rejects legs the closed form cannot solve ----------------


def _modified_robot(old: str, new: str) -> mujoco.MjModel:
    text = ROBOT_XML.read_text()
    assert text.count(old) == 1, f"test fixture {old!r} not found once in robot.xml"
    return mujoco.MjModel.from_xml_string(text.replace(old, new))


@pytest.mark.parametrize(
    ("old", "new", "joint"),
    [
        (
            '<joint name="left_hip_roll" axis="1 0 0"',
            '<joint name="left_hip_roll" axis="0 1 0"',
            "left_hip_roll",
        ),
        (
            '<joint name="left_knee" axis="0 1 0"',
            '<joint name="left_knee" axis="0 0.995 0.0998"',
            "left_knee",
        ),
        (
            '<joint name="left_ankle_roll" axis="1 0 0"',
            '<joint name="left_ankle_roll" axis="-1 0 0"',
            "left_ankle_roll",
        ),
    ],
    ids=["hip_roll_axis_y", "knee_axis_tilted", "ankle_roll_axis_flipped"],
)
def test_from_model_rejects_wrong_axis(old: str, new: str, joint: str) -> None:
    """A joint turning about the wrong axis (or the right one reversed) is rejected by
    name: the closed form would silently return angles for another leg."""
    model = _modified_robot(old, new)
    with pytest.raises(ValueError, match=rf"'{joint}'"):
        LegGeometry.from_model(model, SPEC, "left")
    LegGeometry.from_model(model, SPEC, "right")  # the untouched leg still loads


@pytest.mark.parametrize(
    ("old", "new", "joint"),
    [
        (
            '<body name="left_shin" pos="0 0 -0.12">',
            '<body name="left_shin" pos="0.02 0 -0.12">',
            "left_knee",
        ),
        (
            '<body name="left_ankle" pos="0 0 -0.12">',
            '<body name="left_ankle" pos="0 0.015 -0.12">',
            "left_ankle_pitch",
        ),
        (
            '<body name="left_thigh" pos="0 0 0">',
            '<body name="left_thigh" pos="0 0 -0.01">',
            "left_hip_pitch",
        ),
        (
            '<body name="left_foot" pos="0 0 0">',
            '<body name="left_foot" pos="0.01 0 0">',
            "left_ankle_roll",
        ),
    ],
    ids=["knee_forward", "ankle_sideways", "hip_pitch_below_hip_point", "ankle_roll_offset"],
)
def test_from_model_rejects_bent_leg(old: str, new: str, joint: str) -> None:
    """A leg that is not straight at zero angles, or whose hip/ankle axes do not meet in
    a point, is rejected with the offending joint's name: the closed form assumes both."""
    model = _modified_robot(old, new)
    with pytest.raises(ValueError, match=rf"'{joint}'"):
        LegGeometry.from_model(model, SPEC, "left")
    LegGeometry.from_model(model, SPEC, "right")


def test_from_model_rejects_rotated_foot_frame() -> None:
    """The foot body's frame must be aligned with the trunk at zero angles (or its rotation
    taken into account): ``foot_rot`` is the foot body's rotation, and ``leg_fk`` assumes it
    is the product of the joint rotations alone. A rotated foot frame whose roll axis still
    points along x passes the axis checks, so unless ``from_model`` rejects it (naming the
    joint or body), ``leg_fk`` disagrees with MuJoCo by that fixed rotation."""
    text = ROBOT_XML.read_text()
    for old, new in (
        (
            '<body name="left_foot" pos="0 0 0">',
            '<body name="left_foot" pos="0 0 0" quat="0.7071068 0 0 0.7071068">',
        ),
        (
            '<joint name="left_ankle_roll" axis="1 0 0"',
            '<joint name="left_ankle_roll" axis="0 -1 0"',
        ),
    ):
        assert text.count(old) == 1
        text = text.replace(old, new)
    model = mujoco.MjModel.from_xml_string(text)
    with pytest.raises(ValueError, match=r"left_(foot|ankle_roll)"):
        LegGeometry.from_model(model, SPEC, "left")


def test_ik_rows_equal_the_scalar_ik_bit_for_bit(geoms: dict[str, LegGeometry]) -> None:
    """The vector env's IK of many legs at once against :func:`solve_leg_ik_tuple`, leg by
    leg: the same angles to the last bit (sign of zero included), the same clamp flags,
    and the refused rows exactly those the scalar IK raises on. If this fails, a robot of
    the native vector env gets other joint targets than the same robot in a single env.
    Targets span reachable, beyond-reach, too-close and out-of-range poses, with and
    without foot rotation and clamping, and non-finite input."""
    rng = np.random.default_rng(1)
    m = 3000
    legs = [geoms[SIDES[i]] for i in rng.integers(0, 2, m)]
    reach = legs[0].max_reach + legs[0].sole_offset
    p = np.column_stack(
        [rng.uniform(-0.12, 0.12, m), rng.uniform(-0.1, 0.1, m), rng.uniform(-1.1 * reach, 0, m)]
    )
    rotated = rng.random((m, 1)) < 0.5
    angles = rng.uniform(-0.9, 0.9, (m, 3)) * rotated
    r = np.array([np.array(euler_zyx(*a)).ravel() for a in angles])
    p[:5] = [np.nan, 0.0, -0.2]  # non-finite rows: refused here, left to the scalar IK
    r[5:10, 3] = np.inf
    clamp = rng.random(m) < 0.5
    q, clamped, failed = solve_leg_ik_rows(
        np.array([g.thigh for g in legs]),
        np.array([g.shin for g in legs]),
        np.array([g.sole_offset for g in legs]),
        np.array([g.lower for g in legs]),
        np.array([g.upper for g in legs]),
        p,
        r,
        clamp,
    )
    counts = {"solved": 0, "clamped": 0, "refused": 0}
    for k in range(10, m):
        rot = tuple(tuple(row) for row in r[k].reshape(3, 3).tolist())
        try:
            want, want_clamped = solve_leg_ik_tuple(
                legs[k], p[k].tolist(), rot, clamp=bool(clamp[k])
            )
        except IKUnreachableError:
            assert failed[k], k
            counts["refused"] += 1
            continue
        assert not failed[k], k
        assert clamped[k] == want_clamped, k
        got = q[k].tolist()
        assert got == list(want), (k, got, want)
        assert [np.signbit(v) for v in got] == [np.signbit(v) for v in want], k
        counts["clamped" if want_clamped else "solved"] += 1
    assert failed[:10].all()
    # Every kind of row must have occurred, or the comparison proves less than it says.
    assert min(counts.values()) > 200, counts
