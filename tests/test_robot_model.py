"""The kid-size humanoid's MJCF against the numbers the benchmark asks of it.

Each test's docstring says what would be wrong with the robot (or the spec) if it failed: the
reflex, the IK and the benchmark's numbers are only comparable to the paper's when the model
has a kid-size robot's height, mass, servos and timing.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pushbench.envs.motion_config import CONTROL_DT
from pushbench.envs.robot_spec import LEG_JOINT_ROLES, SIDES, LegSpec, RobotSpec, actuator_for_joint
from pushbench.envs.robots import kidsize
from pushbench.envs.robots.kidsize import SPEC

HEIGHT_RANGE = (0.50, 0.60)  # m, top of the head above the floor
MASS_RANGE = (3.0, 4.5)  # kg
RX28_FORCE = (2.5, 3.7)  # N*m, RX-28 class (12 V .. 16 V)
RX64_FORCE = 6.4  # N*m, RX-64 class stall torque
RX64_TOL = 0.3  # N*m, "about 6.4"
HIGH_LOAD_ROLES = ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
TIMESTEP = 0.002  # s
PAPER_CONTROL_PERIOD = 0.010  # s, the paper's delta t
MIN_FOOT_FRICTION = 0.7
SOLE_TOL = 1e-3  # m


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    """The compiled scene, checked against the spec (every name the spec uses exists)."""
    return SPEC.load_model()


def _home_data(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(SPEC.home_key).id)
    mujoco.mj_forward(model, data)
    return data


def _geom_top(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> float:
    """World z of the highest point of a sphere, box, capsule or cylinder geom."""
    z = float(data.geom_xpos[geom][2])
    size = model.geom_size[geom]
    rz = data.geom_xmat[geom].reshape(3, 3)[2]  # world z of each geom axis
    kind = model.geom_type[geom]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return z + float(size[0])
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return z + float(np.abs(rz) @ size)
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return z + float(size[0] + abs(rz[2]) * size[1])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return z + float(abs(rz[2]) * size[1] + np.hypot(rz[0], rz[1]) * size[0])
    raise AssertionError(f"head geom type {kind} not handled by the test")


def _standing_height(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    floor_z = float(data.geom_xpos[model.geom("floor").id][2])
    return _geom_top(model, data, model.geom("head").id) - floor_z


def _robot_hinges(model: mujoco.MjModel) -> list[int]:
    return [j for j in range(model.njnt) if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]


def _chain_joints(model: mujoco.MjModel, body: int, stop: int) -> list[int]:
    """Joints on the kinematic path from ``body`` up to (not including) ``stop``, root first."""
    out: list[int] = []
    while body != stop:
        assert body != 0, f"body chain does not reach body {stop}"
        adr, num = model.body_jntadr[body], model.body_jntnum[body]
        out = list(range(adr, adr + num)) + out
        body = model.body_parentid[body]
    return out


def _subtree_joints(model: mujoco.MjModel, root: int) -> list[int]:
    bodies = {root}
    for b in range(root + 1, model.nbody):
        if model.body_parentid[b] in bodies:
            bodies.add(b)
    return [j for j in range(model.njnt) if model.jnt_bodyid[j] in bodies]


# --- size and mass -----------------------------------------------------------------------


def test_standing_height_at_home(model: mujoco.MjModel) -> None:
    """Standing height 0.50-0.60 m: otherwise the robot is not kid-size, and the push
    impulses, the IMU's lever arm and the fall threshold that come from the paper's robot
    would not transfer."""
    height = _standing_height(model, _home_data(model))
    assert HEIGHT_RANGE[0] <= height <= HEIGHT_RANGE[1], f"standing height {height:.4f} m"


def test_stands_for_two_seconds_with_home_ctrl(model: mujoco.MjModel) -> None:
    """Holding ctrl = home for 2 s keeps the robot upright on both feet at full height.

    A failure means the home posture is not statically stable (CoM outside the support
    polygon), the servos are too weak for the robot's weight, or the physics step diverges,
    so every episode would start from a falling robot.
    """
    data = _home_data(model)
    start_z = float(data.qpos[2])
    trunk = model.body(SPEC.trunk_body).id
    for _ in range(round(2.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)), "simulation diverged"
    up = data.xmat[trunk].reshape(3, 3)[:, 2]
    tilt = np.degrees(np.arccos(np.clip(up[2], -1.0, 1.0)))
    assert tilt < 5.0, f"trunk tilted {tilt:.2f} deg after 2 s"
    assert abs(float(data.qpos[2]) - start_z) < 0.01, "trunk sank or rose more than 1 cm"
    height = _standing_height(model, data)
    assert HEIGHT_RANGE[0] <= height <= HEIGHT_RANGE[1], f"height {height:.4f} m after 2 s"
    floor = model.geom("floor").id
    feet = {model.geom(SPEC.legs[s].foot_geom).id for s in SIDES}
    touching = set()
    for c in data.contact[: data.ncon]:
        pair = {int(c.geom1), int(c.geom2)}
        if floor in pair:
            other = (pair - {floor}).pop()
            assert other in feet, f"geom {model.geom(other).name!r} touches the floor"
            touching.add(other)
    assert touching == feet, "both feet should be on the floor after 2 s"


def test_total_mass(model: mujoco.MjModel) -> None:
    """Total mass 3.0-4.5 kg: a heavier or lighter robot changes how far a given push
    impulse moves it, so the benchmark's push strengths would mean something else."""
    mass = float(model.body_subtreemass[model.body(SPEC.trunk_body).id])
    assert MASS_RANGE[0] <= mass <= MASS_RANGE[1], f"total mass {mass:.3f} kg"


# --- joints and actuators ----------------------------------------------------------------


def test_joint_structure(model: mujoco.MjModel) -> None:
    """Exactly 6 hinges per leg in the IK's order and axes, 3 per arm, 2 in the head, every
    one actuated. A failure means the spec and the MJCF disagree, or the leg is not the
    yaw-roll-pitch / knee / pitch-roll chain the analytic IK solves."""
    hinges = _robot_hinges(model)
    assert len(hinges) >= 20
    assert all(model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in hinges)
    assert sorted(model.joint(j).name for j in hinges) == sorted(SPEC.all_joints())
    trunk = model.body(SPEC.trunk_body).id
    axes = dict(zip(LEG_JOINT_ROLES, ("z", "x", "y", "y", "y", "x"), strict=True))
    unit = {"x": [1.0, 0, 0], "y": [0, 1.0, 0], "z": [0, 0, 1.0]}
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for side in SIDES:
        leg = SPEC.legs[side]
        foot_body = model.site_bodyid[model.site(leg.sole_site).id]
        chain = _chain_joints(model, foot_body, trunk)
        assert [model.joint(j).name for j in chain] == list(leg.joints), f"{side} leg chain"
        for role, j in zip(LEG_JOINT_ROLES, chain, strict=True):
            assert np.allclose(data.xaxis[j], unit[axes[role]], atol=1e-9), (
                f"{model.joint(j).name} should turn about the trunk's {axes[role]} axis"
            )
        arm = SPEC.arm_joints[side]
        assert len(arm) == 3
        arm_root = model.jnt_bodyid[model.joint(arm[0]).id]
        assert [model.joint(j).name for j in _subtree_joints(model, arm_root)] == list(arm)
    assert len(SPEC.head_joints) == 2
    head_root = model.jnt_bodyid[model.joint(SPEC.head_joints[0]).id]
    head = [model.joint(j).name for j in _subtree_joints(model, head_root)]
    assert head == list(SPEC.head_joints)
    assert model.nu == len(hinges)
    for j in hinges:
        assert actuator_for_joint(model, model.joint(j).name) >= 0, model.joint(j).name


def test_actuators_are_force_limited_position_servos(model: mujoco.MjModel) -> None:
    """Every actuator is a position servo (ctrl = target angle) with an RX-28 (2.5-3.7 N*m)
    or RX-64 (about 6.4 N*m) torque limit, RX-64 on the high-load leg joints. Otherwise the
    controllers' commands mean something else, or the robot has torque a real kid-size
    robot lacks and recovers from pushes it could not."""
    high_load = {f"{side}_{role}" for side in SIDES for role in HIGH_LOAD_ROLES}
    for a in range(model.nu):
        name = model.actuator(a).name
        assert model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT, name
        assert model.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_NONE, name
        assert model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED, name
        assert model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE, name
        kp = model.actuator_gainprm[a, 0]
        assert kp > 0, name
        assert model.actuator_biasprm[a, 0] == 0, name
        assert model.actuator_biasprm[a, 1] == pytest.approx(-kp), f"{name}: bias is not -kp*q"
        assert model.actuator_biasprm[a, 2] <= 0, f"{name}: negative kv would push, not damp"
        assert model.actuator_forcelimited[a], f"{name} has no force limit"
        lo, hi = model.actuator_forcerange[a]
        assert lo == pytest.approx(-hi), f"{name}: asymmetric force range"
        joint = model.joint(model.actuator_trnid[a, 0]).name
        rx64 = abs(hi - RX64_FORCE) <= RX64_TOL
        rx28 = RX28_FORCE[0] - 1e-9 <= hi <= RX28_FORCE[1] + 1e-9
        assert rx64 or rx28, f"{name}: force limit {hi} N*m is neither RX-28 nor RX-64 class"
        if joint in high_load:
            assert rx64, f"{name} drives high-load joint {joint} but is not RX-64 class ({hi})"


def test_joint_passive_properties(model: mujoco.MjModel) -> None:
    """Every joint has damping, armature (reflected rotor inertia), friction loss and a
    range: without them the servo model is unrealistically crisp, stiff servos become
    unstable at 2 ms, and limbs can swing through themselves."""
    for j in _robot_hinges(model):
        name = model.joint(j).name
        dof = model.jnt_dofadr[j]
        assert model.dof_damping[dof] > 0, f"{name} damping"
        assert model.dof_armature[dof] > 0, f"{name} armature"
        assert model.dof_frictionloss[dof] > 0, f"{name} frictionloss"
        assert model.jnt_limited[j], f"{name} has no range"
        lo, hi = model.jnt_range[j]
        assert lo < hi, f"{name} range {lo}..{hi}"


def test_imu_sensors(model: mujoco.MjModel) -> None:
    """The IMU site carries an accelerometer and a gyro: the paper's detector reads exactly
    these two, so without them there is nothing to classify."""
    site = model.site(SPEC.imu_site).id
    assert model.site_bodyid[site] == model.body(SPEC.trunk_body).id, "IMU not on the trunk"
    acc, gyro = model.sensor(SPEC.accelerometer), model.sensor(SPEC.gyro)
    assert acc.type[0] == mujoco.mjtSensor.mjSENS_ACCELEROMETER
    assert gyro.type[0] == mujoco.mjtSensor.mjSENS_GYRO
    for s in (acc, gyro):
        assert s.objtype[0] == mujoco.mjtObj.mjOBJ_SITE and s.objid[0] == site
        assert s.dim[0] == 3


# --- home keyframe -----------------------------------------------------------------------


def test_home_soles_on_floor(model: mujoco.MjModel) -> None:
    """At the home keyframe both soles touch the floor (|z| < 1 mm): otherwise every
    episode starts with a drop or with the feet pushed into the ground, an impulse the
    detector would see as a disturbance."""
    data = _home_data(model)
    floor_z = float(data.geom_xpos[model.geom("floor").id][2])
    for side in SIDES:
        z = float(data.site(SPEC.legs[side].sole_site).xpos[2]) - floor_z
        assert abs(z) < SOLE_TOL, f"{side} sole at z = {z * 1000:.3f} mm"


def test_home_ctrl_matches_home_qpos(model: mujoco.MjModel) -> None:
    """The home ctrl equals the home joint angle of each actuator's joint (and lies inside
    the ranges): otherwise the servos pull the robot away from its initial posture at the
    first step."""
    key = model.key(SPEC.home_key)
    for a in range(model.nu):
        j = model.actuator_trnid[a, 0]
        q = key.qpos[model.jnt_qposadr[j]]
        assert key.ctrl[a] == pytest.approx(q, abs=1e-12), model.actuator(a).name
        lo, hi = model.jnt_range[j]
        assert lo <= q <= hi, f"{model.joint(j).name} home angle {q} outside range"


# --- timing and contact ------------------------------------------------------------------


def test_timestep_and_control_period(model: mujoco.MjModel) -> None:
    """The physics step is 2 ms and the code's control period (``CONTROL_DT``) is the
    paper's 10 ms, exactly 5 physics steps: otherwise the detector samples the IMU at another
    rate than the paper's, or a control period ends between two physics steps."""
    assert model.opt.timestep == pytest.approx(TIMESTEP, abs=1e-12)
    assert pytest.approx(PAPER_CONTROL_PERIOD, abs=1e-12) == CONTROL_DT
    steps = CONTROL_DT / model.opt.timestep
    assert steps == pytest.approx(5.0, abs=1e-9)
    assert round(steps) == 5


def test_foot_friction(model: mujoco.MjModel) -> None:
    """Foot geoms have sliding friction >= 0.7: with less, the lunge step of the reflex
    slips and the benchmark measures slipping instead of balance."""
    for side in SIDES:
        mu = model.geom_friction[model.geom(SPEC.legs[side].foot_geom).id][0]
        assert mu >= MIN_FOOT_FRICTION, f"{side} foot friction {mu}"


# --- spec validation ---------------------------------------------------------------------


def test_spec_missing_joint_is_named() -> None:
    """A spec naming a joint the MJCF lacks fails on load with that joint's name, instead
    of surfacing later as a KeyError deep inside the motion engine."""
    joints = tuple("left_knee_pitch" if j == "left_knee" else j for j in kidsize.LEFT_LEG)
    legs = {**SPEC.legs, "left": dataclasses.replace(SPEC.legs["left"], joints=joints)}
    spec = dataclasses.replace(SPEC, legs=legs)
    with pytest.raises(ValueError, match="'left_knee_pitch'"):
        spec.load_model()


def test_spec_wrong_sides_are_named() -> None:
    """Legs keyed by anything but left/right are rejected, naming the bad key: the IK and
    the reflex look legs up by side."""
    legs = {"left": SPEC.legs["left"], "middle": SPEC.legs["right"]}
    with pytest.raises(ValueError, match="middle"):
        dataclasses.replace(SPEC, legs=legs)


def test_spec_bad_scene_path_is_named(tmp_path: Path) -> None:
    """A scene path that is not a file is rejected at construction with the path in the
    message, not later with MuJoCo's generic load error."""
    bad = tmp_path / "nowhere" / "scene.xml"
    with pytest.raises(ValueError, match=re.escape(str(bad))):
        dataclasses.replace(SPEC, scene_xml=bad)


def test_leg_spec_needs_six_joints() -> None:
    """A leg with five joints is rejected, naming the count and the joints: the analytic
    IK needs exactly the six-joint chain."""
    five = kidsize.LEFT_LEG[:5]
    with pytest.raises(ValueError, match=r"has 5 names .*left_ankle_pitch"):
        LegSpec(joints=five, sole_site="left_sole", foot_geom="left_foot")


def test_spec_unknown_posture_joint_is_named() -> None:
    """A nominal posture for a joint the spec does not list is rejected by name: the motion
    engine would silently ignore it otherwise."""
    posture = {**SPEC.nominal_posture, "tail_wag": 0.1}
    with pytest.raises(ValueError, match="tail_wag"):
        dataclasses.replace(SPEC, nominal_posture=posture)


def test_spec_is_valid_and_typed() -> None:
    """The shipped spec is a RobotSpec whose scene compiles (a guard for the tests above,
    which derive their broken specs from it)."""
    assert isinstance(SPEC, RobotSpec)
    assert SPEC.scene_xml.is_file()
    SPEC.validate_against(mujoco.MjModel.from_xml_path(str(SPEC.scene_xml)))
