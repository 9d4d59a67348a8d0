"""The shipped humanoids' MJCF against the numbers the benchmark asks of each.

Each test's docstring says what would be wrong with the robot (or the spec) if it failed: the
reflex, the IK and the benchmark's numbers are only comparable to the paper's when the model
has a kid-size robot's height, mass, servos and timing, and the teen-size robot's only mean
something when it is a teen-size robot (0.9-1.0 m, 7-9 kg) with servos of its size. The
model tests run for every registered robot; the spec-validation tests at the end derive
broken specs from the kid-size one.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pushbench.envs.robot.leg_ik import LegGeometry
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.envs.robot.spec import LEG_JOINT_ROLES, SIDES, LegSpec, RobotSpec, actuator_for_joint
from pushbench.envs.robots import ROBOTS, get_robot, kidsize
from pushbench.envs.robots.kidsize import SPEC


@dataclasses.dataclass(frozen=True)
class Expected:
    """What a robot of its class must measure."""

    height: tuple[float, float]  # m, top of the head above the floor at home
    mass: tuple[float, float]  # kg
    high_load_force: tuple[float, float]  # N*m, servos of the high-load leg joints
    other_force: tuple[float, float]  # N*m, every other servo
    arm_joints: int  # per arm


EXPECTED = {
    # RX-64 class (about 6.4 N*m) on the loaded leg joints, RX-28 (2.5-3.7 N*m) elsewhere.
    "kidsize": Expected((0.50, 0.60), (3.0, 4.5), (6.1, 6.7), (2.5, 3.7), 3),
    # The kid-size servos scaled by mass x leg length (MJCF comment): 25-30 N*m loaded.
    "teensize": Expected((0.90, 1.00), (7.0, 9.0), (25.0, 30.0), (7.5, 16.0), 4),
}
HIGH_LOAD_ROLES = ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
TIMESTEP = 0.002  # s
PAPER_CONTROL_PERIOD = 0.010  # s, the paper's delta t
MIN_FOOT_FRICTION = 0.7
SOLE_TOL = 1e-3  # m


def test_every_registered_robot_has_expectations() -> None:
    """A robot added to the registry without a line in EXPECTED would skip every model
    test here."""
    assert set(EXPECTED) == set(ROBOTS)


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def robot(request: pytest.FixtureRequest) -> str:
    return request.param


@pytest.fixture(scope="module")
def spec(robot: str) -> RobotSpec:
    return get_robot(robot).spec


@pytest.fixture(scope="module")
def expected(robot: str) -> Expected:
    return EXPECTED[robot]


@pytest.fixture(scope="module")
def model(spec: RobotSpec) -> mujoco.MjModel:
    """The compiled scene, checked against the spec (every name the spec uses exists)."""
    return spec.load_model()


def _home_data(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)  # every robot's home key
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


def test_standing_height_at_home(model: mujoco.MjModel, expected: Expected) -> None:
    """Standing height in the robot's class (kid-size 0.50-0.60 m, teen-size 0.90-1.00 m):
    otherwise the push impulses, the IMU's lever arm and the fall threshold scaled for it
    would not transfer."""
    height = _standing_height(model, _home_data(model))
    lo, hi = expected.height
    assert lo <= height <= hi, f"standing height {height:.4f} m"


def test_stands_for_five_seconds_with_home_ctrl(
    model: mujoco.MjModel, spec: RobotSpec, expected: Expected
) -> None:
    """Holding ctrl = home for 5 s keeps the robot upright on both feet at full height.

    A failure means the home posture is not statically stable (CoM outside the support
    polygon), the servos are too weak for the robot's weight, or the physics step diverges,
    so every episode would start from a falling robot.
    """
    data = _home_data(model)
    start_z = float(data.qpos[2])
    trunk = model.body(spec.trunk_body).id
    for _ in range(round(5.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos)), "simulation diverged"
    up = data.xmat[trunk].reshape(3, 3)[:, 2]
    tilt = np.degrees(np.arccos(np.clip(up[2], -1.0, 1.0)))
    assert tilt < 5.0, f"trunk tilted {tilt:.2f} deg after 5 s"
    assert abs(float(data.qpos[2]) - start_z) < 0.01, "trunk sank or rose more than 1 cm"
    height = _standing_height(model, data)
    lo, hi = expected.height
    assert lo <= height <= hi, f"height {height:.4f} m after 5 s"
    floor = model.geom("floor").id
    feet = {model.geom(spec.legs[s].foot_geom).id for s in SIDES}
    touching = set()
    for c in data.contact[: data.ncon]:
        pair = {int(c.geom1), int(c.geom2)}
        if floor in pair:
            other = (pair - {floor}).pop()
            assert other in feet, f"geom {model.geom(other).name!r} touches the floor"
            touching.add(other)
    assert touching == feet, "both feet should be on the floor after 5 s"


def test_total_mass(model: mujoco.MjModel, spec: RobotSpec, expected: Expected) -> None:
    """Total mass in the robot's class (kid-size 3.0-4.5 kg, teen-size 7-9 kg): a heavier
    or lighter robot changes how far a given push impulse moves it, so the push strengths
    of its suites would mean something else."""
    mass = float(model.body_subtreemass[model.body(spec.trunk_body).id])
    lo, hi = expected.mass
    assert lo <= mass <= hi, f"total mass {mass:.3f} kg"


# --- joints and actuators ----------------------------------------------------------------


def test_joint_structure(model: mujoco.MjModel, spec: RobotSpec, expected: Expected) -> None:
    """Exactly 6 hinges per leg in the IK's order and axes, the robot's arm joints (3 per
    arm kid-size, 4 teen-size), 2 in the head, every one actuated. A failure means the spec
    and the MJCF disagree, or the leg is not the yaw-roll-pitch / knee / pitch-roll chain
    the analytic IK solves."""
    hinges = _robot_hinges(model)
    assert len(hinges) >= 20
    assert all(model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE for j in hinges)
    assert sorted(model.joint(j).name for j in hinges) == sorted(spec.all_joints())
    trunk = model.body(spec.trunk_body).id
    axes = dict(zip(LEG_JOINT_ROLES, ("z", "x", "y", "y", "y", "x"), strict=True))
    unit = {"x": [1.0, 0, 0], "y": [0, 1.0, 0], "z": [0, 0, 1.0]}
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for side in SIDES:
        leg = spec.legs[side]
        foot_body = model.site_bodyid[model.site(leg.sole_site).id]
        chain = _chain_joints(model, foot_body, trunk)
        assert [model.joint(j).name for j in chain] == list(leg.joints), f"{side} leg chain"
        for role, j in zip(LEG_JOINT_ROLES, chain, strict=True):
            assert np.allclose(data.xaxis[j], unit[axes[role]], atol=1e-9), (
                f"{model.joint(j).name} should turn about the trunk's {axes[role]} axis"
            )
        arm = spec.arm_joints[side]
        assert len(arm) == expected.arm_joints
        arm_root = model.jnt_bodyid[model.joint(arm[0]).id]
        assert [model.joint(j).name for j in _subtree_joints(model, arm_root)] == list(arm)
    assert len(spec.head_joints) == 2
    head_root = model.jnt_bodyid[model.joint(spec.head_joints[0]).id]
    head = [model.joint(j).name for j in _subtree_joints(model, head_root)]
    assert head == list(spec.head_joints)
    assert model.nu == len(hinges)
    for j in hinges:
        assert actuator_for_joint(model, model.joint(j).name) >= 0, model.joint(j).name


def test_actuators_are_force_limited_position_servos(
    model: mujoco.MjModel, spec: RobotSpec, expected: Expected
) -> None:
    """Every actuator is a position servo (ctrl = target angle) with a torque limit of its
    class: kid-size RX-64 (about 6.4 N*m) on the high-load leg joints and RX-28 (2.5-3.7
    N*m) elsewhere; teen-size those scaled by mass x leg length. Otherwise the controllers'
    commands mean something else, or the robot has torque a real robot of its size lacks
    and recovers from pushes it could not."""
    high_load = {
        spec.legs[side].joints[LEG_JOINT_ROLES.index(r)] for side in SIDES for r in HIGH_LOAD_ROLES
    }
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
        strong = expected.high_load_force[0] - 1e-9 <= hi <= expected.high_load_force[1] + 1e-9
        other = expected.other_force[0] - 1e-9 <= hi <= expected.other_force[1] + 1e-9
        assert strong or other, f"{name}: force limit {hi} N*m is of neither servo class"
        if joint in high_load:
            assert strong, f"{name} drives high-load joint {joint} with a weak servo ({hi})"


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


def test_imu_sensors(model: mujoco.MjModel, spec: RobotSpec) -> None:
    """The IMU site carries an accelerometer and a gyro: the paper's detector reads exactly
    these two, so without them there is nothing to classify."""
    site = model.site(spec.imu_site).id
    assert model.site_bodyid[site] == model.body(spec.trunk_body).id, "IMU not on the trunk"
    acc, gyro = model.sensor(spec.accelerometer), model.sensor(spec.gyro)
    assert acc.type[0] == mujoco.mjtSensor.mjSENS_ACCELEROMETER
    assert gyro.type[0] == mujoco.mjtSensor.mjSENS_GYRO
    for s in (acc, gyro):
        assert s.objtype[0] == mujoco.mjtObj.mjOBJ_SITE and s.objid[0] == site
        assert s.dim[0] == 3


# --- home keyframe -----------------------------------------------------------------------


def test_home_soles_on_floor(model: mujoco.MjModel, spec: RobotSpec) -> None:
    """At the home keyframe both soles touch the floor (|z| < 1 mm): otherwise every
    episode starts with a drop or with the feet pushed into the ground, an impulse the
    detector would see as a disturbance."""
    data = _home_data(model)
    floor_z = float(data.geom_xpos[model.geom("floor").id][2])
    for side in SIDES:
        z = float(data.site(spec.legs[side].sole_site).xpos[2]) - floor_z
        assert abs(z) < SOLE_TOL, f"{side} sole at z = {z * 1000:.3f} mm"


def test_home_ctrl_matches_home_qpos(model: mujoco.MjModel, spec: RobotSpec) -> None:
    """The home ctrl equals the home joint angle of each actuator's joint (and lies inside
    the ranges): otherwise the servos pull the robot away from its initial posture at the
    first step."""
    key = model.key(spec.home_key)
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


def test_foot_friction(model: mujoco.MjModel, spec: RobotSpec) -> None:
    """Foot geoms have sliding friction >= 0.7: with less, the lunge step of the reflex
    slips and the benchmark measures slipping instead of balance."""
    for side in SIDES:
        mu = model.geom_friction[model.geom(spec.legs[side].foot_geom).id][0]
        assert mu >= MIN_FOOT_FRICTION, f"{side} foot friction {mu}"


def _leg_and_foot(robot: str) -> tuple[float, float, float, float]:
    """(thigh + shin, foot length, foot width, standing height) of a registered robot, m."""
    spec = get_robot(robot).spec
    model = spec.load_model()
    geom = LegGeometry.from_model(model, spec, "left")
    foot = model.geom_size[model.geom(spec.legs["left"].foot_geom).id]
    height = _standing_height(model, _home_data(model))
    return geom.thigh + geom.shin, 2 * float(foot[0]), 2 * float(foot[1]), height


def test_teensize_has_its_own_proportions() -> None:
    """The teen-size robot is not the kid-size one scaled up: its legs are longer and its
    feet bigger relative to its height (by at least 10 % of the kid-size ratios). A failure
    means the second robot tests nothing the first one does not."""
    kid, teen = _leg_and_foot("kidsize"), _leg_and_foot("teensize")
    for k, what in ((0, "thigh + shin"), (1, "foot length"), (2, "foot width")):
        ratio = (teen[k] / teen[3]) / (kid[k] / kid[3])
        assert ratio >= 1.1, f"{what} / height: teen-size {ratio:.3f} x the kid-size's"


def test_teensize_servos_scale_with_its_weight_and_legs() -> None:
    """Loaded leg servos, per unit of gravity torque (mass x g x leg length), within 20 % of
    the kid-size robot's: weaker, and the teen-size robot sags and falls where the kid-size
    one stands; much stronger, and it recovers from pushes no servo of its size could."""

    def torque_per_load(robot: str) -> float:
        spec = get_robot(robot).spec
        model = spec.load_model()
        mass = float(model.body_subtreemass[model.body(spec.trunk_body).id])
        knee = actuator_for_joint(model, spec.legs["left"].joints[LEG_JOINT_ROLES.index("knee")])
        return float(model.actuator_forcerange[knee, 1]) / (mass * 9.81 * _leg_and_foot(robot)[0])

    ratio = torque_per_load("teensize") / torque_per_load("kidsize")
    assert 0.8 <= ratio <= 1.2, f"teen-size knee torque per load {ratio:.2f} x the kid-size's"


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
