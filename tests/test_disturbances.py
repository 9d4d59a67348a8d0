"""Tests for envs/disturbances/manager.py: pushes, the collision ball, sensor faults, schedules.

The robot is stepped directly (``MjData`` + ``MotionEngine``) on the model with the ball, as
the env will. Momentum is measured as the robot subtree's mass × centre-of-mass velocity.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pushbench.envs.disturbances.events import Collision, Push, RandomPushes, SensorFault
from pushbench.envs.disturbances.manager import (
    FAULT_DURATION_RANGE,
    FAULT_MAGNITUDE_RANGES,
    PARK_POS,
    PROJECTILE_BODY,
    DisturbanceManager,
    add_projectile,
    draw_schedule,
    load_model_with_projectile,
)
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robots.kidsize import SPEC
from pushbench.envs.sensing.imu import ImuModel, ImuParams

DT = 0.01
N_SUB = 5


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model_with_projectile(SPEC)


@pytest.fixture
def rig(model: mujoco.MjModel) -> Iterator[tuple[mujoco.MjModel, mujoco.MjData, MotionEngine]]:
    """Model at home with the servos holding the home posture; options restored afterwards."""
    gravity = model.opt.gravity.copy()
    integrator = model.opt.integrator
    data = mujoco.MjData(model)
    engine = MotionEngine(model, SPEC)
    mujoco.mj_resetDataKeyframe(model, data, model.key(SPEC.home_key).id)
    data.ctrl[:] = engine.home_ctrl
    mujoco.mj_forward(model, data)
    yield model, data, engine
    model.opt.gravity[:] = gravity
    model.opt.integrator = integrator


def _in_air(model: mujoco.MjModel, data: mujoco.MjData, yaw_deg: float = 0.0) -> None:
    """Gravity off, robot 0.5 m up (no contact), turned by ``yaw_deg``."""
    model.opt.gravity[:] = 0.0
    data.qpos[2] += 0.5
    half = math.radians(yaw_deg) / 2
    data.qpos[3:7] = [math.cos(half), 0.0, 0.0, math.sin(half)]
    mujoco.mj_forward(model, data)


def _momentum(model: mujoco.MjModel, data: mujoco.MjData, body: str = "trunk") -> np.ndarray:
    """Linear momentum of a body's subtree (kg m/s, world)."""
    b = model.body(body).id
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    return data.subtree_linvel[b] * model.body_subtreemass[b]


def _run_until_done(manager: DisturbanceManager, model: mujoco.MjModel, data: mujoco.MjData):
    for _ in range(200):
        manager.apply(data.time, None)
        mujoco.mj_step(model, data, nstep=N_SUB)
        if not manager.active and manager.events_so_far():
            return
    raise AssertionError("the disturbance never finished")


def _heading_vec(deg: float) -> np.ndarray:
    return np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg)), 0.0])


def _angle_deg(v: np.ndarray) -> float:
    return math.degrees(math.atan2(v[1], v[0]))


# --------------------------------------------------------------------------- projectile
def test_projectile_model_keeps_home_and_the_robot_motion(model: mujoco.MjModel) -> None:
    """Else adding the ball would break the home keyframe or change undisturbed episodes."""
    plain = SPEC.load_model()
    assert model.nq == plain.nq + 7 and model.nv == plain.nv + 6
    key = model.key(SPEC.home_key).id
    np.testing.assert_array_equal(model.key_qpos[key, : plain.nq], plain.key_qpos[0])
    np.testing.assert_array_equal(model.key_qpos[key, plain.nq :], [*PARK_POS, 1, 0, 0, 0])
    assert model.stat.extent == plain.stat.extent  # the viewer's scale is unchanged
    runs = []
    for m in (model, plain):
        d = mujoco.MjData(m)
        engine = MotionEngine(m, SPEC)
        mujoco.mj_resetDataKeyframe(m, d, m.key(SPEC.home_key).id)
        engine.reset("walk", command=(0.1, 0.0, 0.0))
        for _ in range(60):
            d.ctrl[:] = engine.step()
            mujoco.mj_step(m, d, nstep=N_SUB)
        runs.append(d.qpos.copy())
    np.testing.assert_allclose(runs[0][: plain.nq], runs[1], atol=1e-9)
    np.testing.assert_array_equal(runs[0][plain.nq :], [*PARK_POS, 1, 0, 0, 0])  # stays parked


def test_add_projectile_refuses_bad_input() -> None:
    """Else a second ball or an impossible radius would compile into a broken scene."""
    spec = mujoco.MjSpec.from_file(str(SPEC.scene_xml))
    with pytest.raises(ValueError, match="radius"):
        add_projectile(spec, radius=0.0)
    add_projectile(spec)
    with pytest.raises(ValueError, match=PROJECTILE_BODY):
        add_projectile(spec)


# --------------------------------------------------------------------------- pushes
@pytest.mark.parametrize(
    ("start", "duration", "yaw"),
    [(0.02, 0.1, 0.0), (0.0233, 0.0537, 40.0), (0.0071, 0.0031, -120.0)],
)
def test_push_changes_momentum_by_its_impulse(rig, start, duration, yaw) -> None:
    """Else the reported impulse (what the benchmark bisects on) is not what the robot got.

    RK4 here, because the env's semi-implicit integrator (implicitfast) itself does not
    conserve momentum exactly while the robot rotates (measured: 2e-4 relative for 1 N·s,
    see the next test); with RK4 the manager's delivery is seen to ~1e-9.
    Durations not a multiple of the control period and starts inside a period included.
    """
    model, data, _ = rig
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    _in_air(model, data, yaw)
    push = Push(force=20.0, duration=duration, direction_deg=30.0, start_time=start)
    manager = DisturbanceManager(model, data, SPEC)
    manager.reset([push])
    p0 = _momentum(model, data)
    _run_until_done(manager, model, data)
    dp = _momentum(model, data) - p0
    expected = push.impulse * _heading_vec(yaw + 30.0)
    assert np.linalg.norm(dp - expected) <= 1e-6 * push.impulse
    assert abs((_angle_deg(dp) - (yaw + 30.0) + 180) % 360 - 180) < 0.1
    (rec,) = manager.events_so_far()
    assert rec["start_time"] == pytest.approx(start)
    assert rec["end_time"] == pytest.approx(start + duration)
    assert rec["impulse"] == pytest.approx(push.impulse)


def test_push_momentum_with_the_env_integrator(rig) -> None:
    """Else the env's own integrator would misreport pushes beyond its known O(h) drift."""
    model, data, _ = rig
    _in_air(model, data)
    push = Push(force=20.0, duration=0.0537, direction_deg=30.0, start_time=0.0233)
    manager = DisturbanceManager(model, data, SPEC)
    manager.reset([push])
    p0 = _momentum(model, data)
    _run_until_done(manager, model, data)
    dp = _momentum(model, data) - p0
    assert np.linalg.norm(dp - push.impulse * _heading_vec(30.0)) <= 1e-3 * push.impulse


@settings(max_examples=30, deadline=None)
@given(
    start=st.floats(0.0, 0.05),
    duration=st.floats(1e-3, 0.2),
    force=st.floats(1.0, 100.0),
)
def test_forces_sum_to_the_impulse(model: mujoco.MjModel, start, duration, force) -> None:
    """Else the per-period force fractions would not add up to F·T (bookkeeping only)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    manager = DisturbanceManager(model, data, SPEC)
    manager.reset([Push(force=force, duration=duration, direction_deg=0.0, start_time=start)])
    trunk = model.body("trunk").id
    total, t, periods = 0.0, 0.0, 0
    for _ in range(40):
        manager.apply(t, None)
        fx = data.xfrc_applied[trunk, 0]
        total += fx * N_SUB * model.opt.timestep
        periods += fx != 0.0
        assert fx <= force * (1 + 1e-9)  # never more than the push's force
        for _ in range(N_SUB):
            t += model.opt.timestep  # as data.time advances
    assert total == pytest.approx(force * duration, rel=1e-12)
    assert periods <= math.ceil(duration / DT) + 1  # smeared by at most one period
    assert not data.xfrc_applied[trunk].any()  # cleared after the push


def test_push_on_the_ground_closes_the_momentum_balance(rig) -> None:
    """Else the push force, gravity and ground reaction would not explain the motion.

    Standing on the floor the feet's friction takes part of the push: measured, the trunk's
    momentum changes by 0.75-0.93 of the impulse (0.9 N·s in 30 ms: 0.91). The balance
    Δp = J + Σ h (ground reaction + m g) closes to ~6e-5 of J (integrator drift).
    """
    model, data, _ = rig
    mujoco.mj_step(model, data, nstep=100)  # settle on the floor
    t0 = data.time
    push = Push(force=30.0, duration=0.03, direction_deg=0.0, start_time=t0 + 0.0033)
    manager = DisturbanceManager(model, data, SPEC)
    manager.reset([push])
    mass = model.body_subtreemass[model.body("trunk").id]
    p0 = _momentum(model, data)
    ground = np.zeros(3)
    while True:
        manager.apply(data.time, None)
        for _ in range(N_SUB):
            mujoco.mj_step(model, data)
            # Rows 0:3 of the free joint: the world-frame total of the external constraint
            # (contact) forces; joint limits and self-contacts do not reach them.
            ground += data.qfrc_constraint[0:3] * model.opt.timestep
        if not manager.active:
            break
    dp = _momentum(model, data) - p0
    gravity = mass * model.opt.gravity * (data.time - t0)
    impulse = push.impulse * _heading_vec(0.0)
    assert np.linalg.norm(dp - impulse - ground - gravity) < 1e-3 * push.impulse
    assert 0.6 * push.impulse < dp[0] < 1.0 * push.impulse


def test_push_above_the_com_changes_angular_momentum_by_r_cross_j(rig) -> None:
    """Else the point of application (height) would be ignored or misplaced."""
    model, data, _ = rig
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    _in_air(model, data)
    trunk = model.body("trunk").id
    results = {}
    for height in (0.2, -0.05):
        mujoco.mj_resetDataKeyframe(model, data, 0)
        _in_air(model, data)
        push = Push(force=5.0, duration=0.02, direction_deg=90.0, start_time=0.0, height=height)
        manager = DisturbanceManager(model, data, SPEC)
        manager.reset([push])
        mujoco.mj_forward(model, data)
        mujoco.mj_subtreeVel(model, data)
        L0 = data.subtree_angmom[trunk].copy()
        point = data.xpos[trunk] + data.xmat[trunk].reshape(3, 3)[:, 2] * height
        r = point - data.subtree_com[trunk]
        _run_until_done(manager, model, data)
        mujoco.mj_forward(model, data)
        mujoco.mj_subtreeVel(model, data)
        dL = data.subtree_angmom[trunk] - L0
        expected = np.cross(r, push.impulse * _heading_vec(90.0))
        assert np.linalg.norm(dL - expected) < 0.02 * np.linalg.norm(expected)
        results[height] = dL[0]
    assert results[0.2] < 0 < results[-0.05]  # above the CoM tips one way, below the other


def test_push_starts_at_the_gait_phase(rig) -> None:
    """Else phase-timed pushes (mid-swing, at touchdown) would land at random gait times."""
    model, data, engine = rig
    engine.reset("walk", command=(0.1, 0.0, 0.0))
    push = Push(force=10.0, duration=0.05, direction_deg=90.0, start_time=0.8, start_phase=0.3)
    manager = DisturbanceManager(model, data, SPEC)
    manager.reset([push])
    phases = []
    for _ in range(300):
        t = data.time
        manager.apply(t, engine.phase)
        phases.append((t, engine.phase))
        data.ctrl[:] = engine.step()
        mujoco.mj_step(model, data, nstep=N_SUB)
        if manager.events_so_far():
            break
    (rec,) = manager.events_so_far()
    assert rec["start_time"] >= 0.8
    # Between the phase samples around the start, the phase passes 0.3.
    (t_a, p_a), (t_b, p_b) = phases[-1], (data.time, engine.phase)
    assert t_a <= rec["start_time"] < t_b + 1e-12
    assert (0.3 - p_a) % 1.0 <= (p_b - p_a) % 1.0
    # A standing robot's phase never moves: the push waits.
    manager.reset([push])
    for k in range(200):
        manager.apply(k * DT, 0.0)
    assert manager.events_so_far() == [] and not manager.active


# --------------------------------------------------------------------------- collisions
@pytest.mark.parametrize("direction", [0.0, 90.0, 180.0])
def test_ball_pushes_the_robot_and_momentum_is_conserved(rig, direction) -> None:
    """Else the collision would push the wrong way, or momentum would leak at the contact.

    RK4, as for pushes: with implicitfast the robot + ball total drifts by up to 6e-4 of the
    ball's momentum after a side hit (the robot spins), which is the integrator, not contact.
    """
    model, data, _ = rig
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    _in_air(model, data)
    ball = model.body(PROJECTILE_BODY).id
    hit = Collision(mass=0.5, speed=4.0, direction_deg=direction, start_time=0.1037)
    manager = DisturbanceManager(model, data, SPEC)
    manager.reset([hit])
    p_robot0 = _momentum(model, data)
    before_park = None
    for _ in range(100):
        if manager.events_so_far():  # ball in flight: remember the state before apply
            before_park = (_momentum(model, data), _momentum(model, data, PROJECTILE_BODY))
        manager.apply(data.time, None)
        if manager.events_so_far() and not manager.active:
            break
        mujoco.mj_step(model, data, nstep=N_SUB)
    (rec,) = manager.events_so_far()
    assert rec["hit"] and rec["end_time"] is not None
    assert rec["momentum"] == pytest.approx(2.0)
    p_robot, p_ball = before_park
    # Robot + ball: the momentum the ball carried in (its launch momentum: gravity is off).
    total = p_robot - p_robot0 + p_ball
    error = np.linalg.norm(total - hit.momentum * _heading_vec(direction))
    print(f"collision {direction} deg: momentum error {error / hit.momentum:.2e} relative")
    assert error < 1e-5 * hit.momentum  # measured 1e-6 (stiff contact under RK4)
    dp = p_robot - p_robot0
    assert np.dot(dp, _heading_vec(direction)) > 0.5 * hit.momentum
    assert abs((_angle_deg(dp) - direction + 180) % 360 - 180) < 6.0
    assert rec["transferred_impulse"] == pytest.approx(np.dot(dp, _heading_vec(direction)), 1e-3)
    # Parked again, gravity compensated, out of the way.
    np.testing.assert_array_equal(data.qpos[-7:], [*PARK_POS, 1, 0, 0, 0])
    assert model.body_gravcomp[ball] == 1.0


def test_ball_hits_a_standing_robot_under_gravity(rig) -> None:
    """Else the ballistic aim would drop the ball below the trunk before it arrives."""
    model, data, _ = rig
    manager = DisturbanceManager(model, data, SPEC)
    manager.reset([Collision(mass=0.3, speed=2.5, direction_deg=180.0, start_time=0.05)])
    p0 = _momentum(model, data)
    _run_until_done(manager, model, data)
    (rec,) = manager.events_so_far()
    assert rec["hit"] and rec["transferred_impulse"] > 0.3
    assert (_momentum(model, data) - p0)[0] < 0  # pushed backwards


def test_ball_that_misses_is_reported_and_parked(rig) -> None:
    """Else a missed throw would hang in the scene and keep the event 'active' forever."""
    model, data, _ = rig
    _in_air(model, data)
    manager = DisturbanceManager(model, data, SPEC)
    manager.reset([Collision(mass=0.3, speed=3.0, direction_deg=0.0, start_time=0.0)])
    manager.apply(data.time, None)
    data.qpos[1] += 2.0  # the robot is elsewhere when the ball arrives
    mujoco.mj_forward(model, data)
    _run_until_done(manager, model, data)
    (rec,) = manager.events_so_far()
    assert not rec["hit"] and rec["transferred_impulse"] == 0.0
    assert rec["end_time"] == pytest.approx(0.0 + 0.35 / 3.0 + 0.5, abs=DT)


def test_collision_needs_the_projectile_model() -> None:
    """Else a collision event on the plain model would silently do nothing."""
    plain = SPEC.load_model()
    manager = DisturbanceManager(plain, mujoco.MjData(plain), SPEC)
    with pytest.raises(ValueError, match="load_model_with_projectile"):
        manager.reset([Collision(mass=0.3, speed=3.0, direction_deg=0.0)])
    manager.reset([Push(force=5.0, duration=0.1, direction_deg=0.0)])  # pushes work on it


# --------------------------------------------------------------------------- sensor faults
_FAULT_MODEL = SPEC.load_model()  # faults need no physics: the plain model will do


def _fault_run(events: list, seed: int = 3, n: int = 40, params: ImuParams | None = None):
    """IMU counts (acc, gyro, dropped) per period for constant inputs, under ``events``."""
    m = _FAULT_MODEL
    d = mujoco.MjData(m)
    imu = ImuModel(params or ImuParams.ideal(), np.random.default_rng(seed))
    manager = DisturbanceManager(m, d, SPEC, imu=imu)
    manager.reset(events)
    acc, gyro = np.array([0.3, -0.2, 9.81]), np.array([0.1, -0.05, 0.02])
    out = []
    for k in range(n):
        manager.apply(k * DT, None)
        s = imu.sample(acc, gyro)
        out.append(np.concatenate([s.acc_counts, s.gyro_counts, [s.dropped]]))
    return np.array(out), manager


@pytest.mark.parametrize(
    ("kind", "magnitude", "channels", "shift"),
    [("acc_offset", 1.5, [0, 1], 1.5 * ImuParams().acc_counts_per_mps2),
     ("gyro_drift", 0.2, [3, 4], 0.2 * ImuParams().gyro_counts_per_radps)],
)  # fmt: skip
def test_offset_faults_shift_the_counts_for_their_duration(kind, magnitude, channels, shift):
    """Else a fault would hit the wrong axes, by the wrong amount, or not stop."""
    healthy, _ = _fault_run([])
    fault = SensorFault(kind=kind, magnitude=magnitude, start_time=0.1, duration=0.05)
    faulty, manager = _fault_run([fault])
    diff = faulty - healthy
    on = np.flatnonzero(diff.any(axis=1))
    np.testing.assert_array_equal(on, np.arange(10, 15))  # 5 samples = 0.05 s
    for c in range(6):
        expected = round(shift) if c in channels else 0
        assert np.all(np.abs(diff[10:15, c] - expected) <= 1)
    (rec,) = manager.events_so_far()
    assert rec["kind"] == kind and rec["magnitude"] == magnitude
    assert rec["start_time"] == pytest.approx(0.1) and rec["end_time"] == pytest.approx(0.15)


def test_noise_and_dropout_faults_keep_the_random_stream() -> None:
    """Else a fault would shift the noise of every later sample (no common random numbers)."""
    params = ImuParams(gyro_bias_random_walk=0.01)
    events = [
        SensorFault(kind="noise", magnitude=4.0, start_time=0.1, duration=0.1),
        SensorFault(kind="dropout", magnitude=1.0, start_time=0.25, duration=0.05),
    ]
    healthy, _ = _fault_run([], params=params, n=60)
    faulty, manager = _fault_run(events, params=params, n=60)
    again, _ = _fault_run(events, params=params, n=60)
    np.testing.assert_array_equal(faulty, again)  # deterministic with faults
    np.testing.assert_array_equal(faulty[:10], healthy[:10])
    np.testing.assert_array_equal(faulty[30:], healthy[30:])  # same stream after the faults
    noisy = faulty[10:20, :6] - healthy[10:20, :6]
    assert np.abs(noisy).max() >= 1  # 4x the noise changes counts
    assert faulty[25:30, 6].all() and not healthy[25:30, 6].any()  # dropped
    np.testing.assert_array_equal(faulty[25:30, :6], np.repeat(faulty[24:25, :6], 5, axis=0))
    assert [r["kind"] for r in manager.events_so_far()] == ["noise", "dropout"]


def test_imu_fault_hooks_validate_and_reset() -> None:
    """Else bad magnitudes would reach the sampler, or a fault would leak into a new episode."""
    imu = ImuModel(ImuParams.ideal(), np.random.default_rng(0))
    for kind, bad in (("noise", 0.5), ("dropout", 1.5), ("acc_offset", math.nan)):
        with pytest.raises(ValueError, match=kind):
            imu.set_fault(kind, bad)
    with pytest.raises(ValueError, match="bias"):
        imu.set_fault("bias", 1.0)
    imu.set_fault("acc_offset", 2.0)
    assert imu.faults == {"acc_offset": 2.0}
    imu.reset()
    assert imu.faults == {}


def test_faulty_sample_sequence_matches_samples() -> None:
    """Else offline (batched) and online sampling would disagree under faults."""
    params = ImuParams(drop_probability=0.1)
    acc = np.random.default_rng(1).normal(0, 3, (50, 3))
    gyro = np.random.default_rng(2).normal(0, 1, (50, 3))
    a, b = ImuModel(params, np.random.default_rng(5)), ImuModel(params, np.random.default_rng(5))
    for imu in (a, b):
        imu.set_fault("acc_offset", -1.0)
        imu.set_fault("gyro_drift", 0.1)
        imu.set_fault("noise", 3.0)
        imu.set_fault("dropout", 0.2)
    seq = a.sample_sequence(acc, gyro)
    singles = [b.sample(x, g) for x, g in zip(acc, gyro, strict=True)]
    np.testing.assert_array_equal(seq.acc_counts, [s.acc_counts for s in singles])
    np.testing.assert_array_equal(seq.gyro_counts, [s.gyro_counts for s in singles])
    np.testing.assert_array_equal(seq.dropped, [s.dropped for s in singles])


def test_fault_needs_an_imu() -> None:
    """Else a sensor-fault suite run without an IMU would silently measure nothing."""
    manager = DisturbanceManager(_FAULT_MODEL, mujoco.MjData(_FAULT_MODEL), SPEC)
    with pytest.raises(ValueError, match="imu"):
        manager.reset([SensorFault(kind="noise", magnitude=2.0)])


# --------------------------------------------------------------------------- records
def test_events_so_far_is_json_ready_and_complete(rig) -> None:
    """Else info["disturbances"] could not be logged, or would miss what happened."""
    model, data, _ = rig
    imu = ImuModel(ImuParams.ideal(), np.random.default_rng(0))
    manager = DisturbanceManager(model, data, SPEC, imu=imu)
    manager.reset(
        [
            Push(force=10.0, duration=0.05, direction_deg=45.0, start_time=0.02),
            Collision(mass=0.2, speed=3.0, direction_deg=0.0, start_time=0.1),
            SensorFault(kind="gyro_drift", magnitude=0.05, start_time=0.05),
        ]
    )
    assert manager.events_so_far() == [] and not manager.active
    seen_active = False
    for _ in range(40):
        manager.apply(data.time, None)
        seen_active |= manager.active
        mujoco.mj_step(model, data, nstep=N_SUB)
    assert seen_active and manager.active  # the fault has no end
    recs = json.loads(json.dumps(manager.events_so_far()))
    assert [r["type"] for r in recs] == ["push", "sensor_fault", "collision"]
    push, fault, ball = recs
    assert push["impulse"] == pytest.approx(0.5) and push["direction_deg"] == 45.0
    assert push["end_time"] == pytest.approx(0.07)
    assert fault["kind"] == "gyro_drift" and fault["end_time"] is None
    assert ball["momentum"] == pytest.approx(0.6) and ball["start_time"] == 0.1
    assert ball["hit"] and ball["end_time"] is not None
    recs[0]["impulse"] = -1.0  # a copy: the manager's record is untouched
    assert manager.events_so_far()[0]["impulse"] == pytest.approx(0.5)


def test_manager_refuses_bad_input(model: mujoco.MjModel) -> None:
    """Else a mistyped schedule or control period would run a different experiment."""
    data = mujoco.MjData(model)
    with pytest.raises(ValueError, match="control_dt"):
        DisturbanceManager(model, data, SPEC, control_dt=0.0115)
    manager = DisturbanceManager(model, data, SPEC)
    with pytest.raises(ValueError, match=r"events\[0\]"):
        manager.reset([{"type": "push"}])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="phase"):
        manager.apply(0.0, 1.5)


# --------------------------------------------------------------------------- schedules
def test_draw_schedule_is_deterministic_and_in_range() -> None:
    """Else training distributions would not be reproducible from the seed, or leave range."""
    cfg = RandomPushes(collision_probability=0.3, sensor_fault_probability=1.0)
    a = draw_schedule(cfg, 30.0, np.random.default_rng(7))
    b = draw_schedule(cfg, 30.0, np.random.default_rng(7))
    c = draw_schedule(cfg, 30.0, np.random.default_rng(8))
    assert a == b and a != c
    moving = [e for e in a if not isinstance(e, SensorFault)]
    times = [e.start_time for e in moving]
    assert times[0] >= cfg.first_after + cfg.interval[0]
    gaps = np.diff([cfg.first_after, *times])
    assert np.all((gaps >= cfg.interval[0]) & (gaps <= cfg.interval[1]))
    assert all(t < 30.0 for t in times)
    assert {type(e) for e in moving} == {Push, Collision}
    for e in moving:
        assert cfg.direction_deg[0] <= e.direction_deg <= cfg.direction_deg[1]
        assert cfg.height[0] <= e.height <= cfg.height[1]
        if isinstance(e, Push):
            assert cfg.force[0] <= e.force <= cfg.force[1]
            assert cfg.duration[0] <= e.duration <= cfg.duration[1]
        else:
            assert cfg.collision_mass[0] <= e.mass <= cfg.collision_mass[1]
            assert cfg.collision_speed[0] <= e.speed <= cfg.collision_speed[1]
    (fault,) = [e for e in a if isinstance(e, SensorFault)]
    lo, hi = FAULT_MAGNITUDE_RANGES[fault.kind]
    assert lo <= abs(fault.magnitude) <= hi
    assert FAULT_DURATION_RANGE[0] <= fault.duration <= FAULT_DURATION_RANGE[1]


def test_draw_schedule_shares_draws_across_configs() -> None:
    """Else switching collisions on would move every push (no paired comparisons)."""
    pushes = draw_schedule(RandomPushes(), 60.0, np.random.default_rng(3))
    mixed = draw_schedule(RandomPushes(collision_probability=0.5), 60.0, np.random.default_rng(3))
    assert [e.start_time for e in pushes] == [e.start_time for e in mixed]
    assert all(isinstance(e, Push) for e in pushes)
    kept = [(p, m) for p, m in zip(pushes, mixed, strict=True) if isinstance(m, Push)]
    assert kept and all(p == m for p, m in kept)


def test_draw_schedule_refuses_bad_input() -> None:
    """Else a zero horizon or a foreign RNG would give an unreproducible or empty episode."""
    with pytest.raises(ValueError, match="horizon_s"):
        draw_schedule(RandomPushes(), 0.0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        draw_schedule(RandomPushes(), 10.0, 0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="force"):
        draw_schedule(RandomPushes(force=(0.0, 0.0)), 10.0, np.random.default_rng(0))
    assert draw_schedule(RandomPushes(first_after=20.0), 10.0, np.random.default_rng(0)) == []


@settings(max_examples=60, deadline=None)
@given(
    gap=st.floats(0.05, 3.0),
    spread=st.floats(0.0, 3.0),
    first_after=st.floats(0.0, 5.0),
    horizon=st.floats(0.1, 60.0),
    seed=st.integers(0, 2**16),
)
def test_random_event_bound_bounds_the_drawn_schedule(
    gap: float, spread: float, first_after: float, horizon: float, seed: int
) -> None:
    """random_event_bound must never be below what draw_schedule draws (else the horizon
    limit that keeps reset fast would not hold), and a horizon past the limit is refused by
    name before anything is drawn."""
    from pushbench.envs.disturbances.manager import (
        MAX_RANDOM_EVENTS,
        check_random_horizon,
        random_event_bound,
    )

    config = RandomPushes(interval=(gap, gap + spread), first_after=first_after)
    events = draw_schedule(config, horizon, np.random.default_rng(seed))
    pushes = [e for e in events if not isinstance(e, SensorFault)]
    assert len(pushes) <= random_event_bound(config, horizon)
    too_long = first_after + (MAX_RANDOM_EVENTS + 1) * gap
    with pytest.raises(ValueError, match="episode_horizon_s"):
        check_random_horizon(config, too_long)


def test_a_ball_the_physics_cannot_resolve_is_refused() -> None:
    """A ball that travels more than its radius in one physics step passes through the robot
    without a contact (a 2 kg ball at 60 m/s left the trunk at 0.04 m/s) and the episode would
    read as survived: refuse it when made, naming the limit, and in the env against the
    model's own timestep."""
    from pushbench.envs.disturbances.events import PHYSICS_TIMESTEP, Collision, RandomPushes

    limit = 0.05 / PHYSICS_TIMESTEP
    Collision(mass=0.4, speed=limit, direction_deg=0.0)  # at the limit: fine
    with pytest.raises(ValueError, match=r"Collision.speed must be <= .* = 25 m/s"):
        Collision(mass=2.0, speed=60.0, direction_deg=0.0)
    with pytest.raises(ValueError, match=r"Collision\.speed"):
        Collision(mass=1e6, speed=1000.0, direction_deg=0.0)
    Collision(mass=0.4, speed=50.0, direction_deg=0.0, radius=0.1)  # a larger ball may be faster
    with pytest.raises(ValueError, match="collision_speed"):
        RandomPushes(collision_probability=1.0, collision_speed=(2.0, 40.0))
    # In the env: a model with a coarser timestep than the shipped scenes' refuses more.
    import gymnasium as gym

    env = gym.make(
        "pushbench/Stand-v1", disturbances=[Collision(mass=0.4, speed=20.0, direction_deg=0.0)]
    )
    env.unwrapped.model.opt.timestep = 0.005  # 20 m/s x 5 ms = 0.1 m > 0.05 m
    with pytest.raises(ValueError, match=r"events\[0\] Collision.speed must be <= .* = 10 m/s"):
        env.reset(seed=0)
    env.close()
