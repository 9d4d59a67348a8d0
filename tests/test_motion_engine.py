"""Motion engine: command validation, trajectory shape (through our FK), and short physics runs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pushbench.envs.engine_rows import EngineRows
from pushbench.envs.robot.leg_ik import IKUnreachableError, leg_fk, rot_y
from pushbench.envs.robot.motion_config import CONTROL_DT, KickConfig, WalkConfig
from pushbench.envs.robot.motion_engine import FootTarget, MotionEngine
from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robot.spec import SIDES
from pushbench.envs.robots.kidsize import ROBOT, SPEC


@pytest.fixture(scope="module")
def model():
    return SPEC.load_model()


@pytest.fixture
def engine(model):
    return MotionEngine(model, SPEC)


def _sole(engine: MotionEngine, ctrl: np.ndarray, side: str) -> np.ndarray:
    """Sole position in the hip frame implied by the engine's joint targets (our FK)."""
    return leg_fk(engine.legs[side], ctrl[engine._leg_act[side]])[0]


def test_unknown_motion_is_rejected(engine):
    """A typo in a motion name must fail loudly, naming the value and the choices."""
    with pytest.raises(ValueError, match=r"'run'.*|.*stand.*walk.*kick"):
        engine.reset("run")


def test_command_beyond_limits_is_rejected(engine):
    """Commands outside the declared limits would make the IK fail mid-walk or the robot fall."""
    with pytest.raises(ValueError, match=r"vx=0\.5.*\[-0\.15, 0\.2\]"):
        engine.start_walking((0.5, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"yaw_rate=-2\.0"):
        engine.set_command(0.0, 0.0, -2.0)
    # Each axis may reach its limit alone, not all together (fast walking plus turning is
    # where the open-loop gait stops being stable).
    engine.set_command(0.2, 0.0, 0.0)
    engine.set_command(0.0, 0.08, 0.0)
    with pytest.raises(ValueError, match="combined_limit"):
        engine.set_command(0.2, 0.08, 0.0)


def test_bad_configs_are_rejected():
    """Config values that cannot produce a gait are caught at construction, by field name."""
    with pytest.raises(ValueError, match="swing_fraction"):
        WalkConfig(swing_fraction=0.7)
    with pytest.raises(ValueError, match="vx_range"):
        WalkConfig(vx_range=(0.1, 0.3))
    with pytest.raises(ValueError, match="step_frequency"):
        WalkConfig(step_frequency=0.0)
    with pytest.raises(ValueError, match=r"keyframes\[0\]"):
        KickConfig(keyframes=((0.0, 0, 0, 0, 0, 0),))


def test_bad_kick_requests_are_rejected(engine):
    """A kick needs a real leg and a standing robot."""
    with pytest.raises(ValueError, match="'middle'"):
        engine.start_kick("middle")
    engine.start_walking((0.1, 0.0, 0.0))
    with pytest.raises(ValueError, match="from standing"):
        engine.start_kick("left")


def test_walk_foot_trajectories(engine):
    """Through our FK of the targets: the swing foot lifts by foot_lift only in its swing
    window, the stance foot slides back at exactly the commanded speed, and the phase advances
    at step_frequency. A failure means the gait the IK realises is not the one configured."""
    cfg = engine.walk_config
    vx = 0.1
    engine.reset("walk", command=(vx, 0.0, 0.0))
    for _ in range(400):  # past the start ramp and the command ramp
        engine.step()
    assert engine.gait_amplitude == 1.0
    assert np.allclose(engine.command, (vx, 0.0, 0.0))
    max_lift = {s: -np.inf for s in SIDES}
    for _ in range(round(cfg.period / CONTROL_DT)):
        phase_before = engine.phase
        ctrl = engine.step()
        assert 0.0 <= engine.phase < 1.0
        dphase = (engine.phase - phase_before) % 1.0
        assert dphase == pytest.approx(cfg.step_frequency * CONTROL_DT)
        for side in SIDES:
            leg_phase = (engine.phase - (0.0 if side == "left" else 0.5)) % 1.0
            # Heights are measured along the walking frame's vertical (undo the trunk lean).
            lean = cfg.trunk_lean + cfg.lean_per_vx * vx
            p = rot_y(lean) @ (_sole(engine, ctrl, side) + engine.legs[side].hip_point)
            if leg_phase < cfg.swing_fraction:
                max_lift[side] = max(max_lift[side], p[2])
            else:
                assert p[2] == pytest.approx(engine.legs[side].hip_point[2] - cfg.leg_height)
    for side in SIDES:
        lift = max_lift[side] - (engine.legs[side].hip_point[2] - cfg.leg_height)
        assert lift == pytest.approx(cfg.foot_lift, abs=0.002)


def test_stance_foot_moves_at_commanded_velocity(engine):
    """The stance foot's backward speed in the walking frame is what carries the robot."""
    cfg = engine.walk_config
    engine.reset("walk", command=(0.15, 0.0, 0.0))
    for _ in range(400):
        engine.step()
    lean = cfg.trunk_lean + cfg.lean_per_vx * 0.15
    while not cfg.swing_fraction + 0.01 < engine.phase < 0.9:
        engine.step()  # wait until the left foot is well inside its stance
    xs = []
    while engine.phase < 0.98:
        ctrl = engine.step()
        p = rot_y(lean) @ (_sole(engine, ctrl, "left") + engine.legs["left"].hip_point)
        xs.append(p[0])
    speeds = -np.diff(xs) / CONTROL_DT
    assert len(speeds) >= 5
    np.testing.assert_allclose(speeds, 0.15, rtol=1e-6)


def _target_history(engine: MotionEngine, command, schedule=None, steps=900) -> np.ndarray:
    engine.reset("walk", command=command)
    out = [engine.step()]
    for i in range(steps):
        if schedule and i in schedule:
            if schedule[i] is None:
                engine.stop_walking()
            else:
                engine.set_command(*schedule[i])
        out.append(engine.step())
    return np.array(out)


def test_targets_never_jump(engine):
    """Command steps, the start and the stop must not make any joint target jump, nor its
    velocity (either would kick the robot over): the per-step change and its second difference
    stay within those of the steady gait at the most demanding command."""
    steady = _target_history(engine, (0.2, 0.04, 0.4))[200:]
    schedule = {150: (-0.15, 0.04, 0.0), 300: (0.0, -0.04, 0.4), 450: None}
    moving = _target_history(engine, (0.2, 0.0, 0.0), schedule)
    assert engine.motion == "stand"  # the stop finished within 4.5 s
    for order in (1, 2):
        bound = np.abs(np.diff(steady, order, axis=0)).max()
        worst = np.abs(np.diff(moving, order, axis=0)).max()
        assert worst <= 1.05 * bound, f"difference of order {order}: {worst} > {bound}"


def test_stop_returns_to_the_stand_posture(engine):
    """After a stop the engine stands on the same targets it started from."""
    engine.reset("stand")
    stand = engine.step()
    engine.start_walking((0.1, 0.0, 0.3))
    for _ in range(300):
        engine.step()
    engine.stop_walking()
    for _ in range(400):
        ctrl = engine.step()
    assert engine.motion == "stand" and engine.phase == 0.0
    np.testing.assert_allclose(ctrl, stand, atol=1e-9)


@pytest.mark.parametrize(
    ("motion", "command", "seconds"),
    [("stand", (0.0, 0.0, 0.0), 5.0), ("walk", (0.1, 0.0, 0.0), 12.0)],
)
def test_physics_motion_stays_up(motion, command, seconds):
    """Short physics run with reset noise: the open-loop motion keeps the robot up, and a walk
    moves at the commanded speed within 30 % (the full 10-seed, 60 s table is
    ``pushbench bench-motion``)."""
    sim = HumanoidSim(ROBOT)
    sim.reset(np.random.default_rng(3), motion=motion, command=command)
    vx = []
    for i in range(round(seconds / sim.control_dt)):
        sim.step()
        assert sim.fall_cause() is None, f"fell at {sim.time:.2f} s: {sim.fall_cause()}"
        if i * sim.control_dt > 4.0:
            vx.append(sim.trunk_heading_velocity()[0])
    if command[0]:
        assert np.mean(vx) == pytest.approx(command[0], rel=0.3)


@pytest.mark.parametrize("leg", ["left", "right"])
def test_physics_kick_completes(leg):
    """The scripted kick finishes and the robot is still up and standing afterwards."""
    sim = HumanoidSim(ROBOT)
    sim.reset(np.random.default_rng(5), motion="kick", kick_leg=leg)
    kick_time = sim.engine.kick_config.duration
    for _ in range(round((kick_time + 1.0) / sim.control_dt)):
        sim.step()
        assert sim.fall_cause() is None
    assert sim.engine.kick_done and sim.engine.motion == "stand"


def test_reset_noise_is_seeded():
    """Same seed, same initial state bit for bit; another seed, another state."""
    a, b = HumanoidSim(ROBOT), HumanoidSim(ROBOT)
    a.reset(np.random.default_rng(11))
    b.reset(np.random.default_rng(11))
    assert np.array_equal(a.data.qpos, b.data.qpos) and np.array_equal(a.data.qvel, b.data.qvel)
    b.reset(np.random.default_rng(12))
    assert not np.array_equal(a.data.qpos, b.data.qpos)


def test_walk_config_is_data():
    """Configs are frozen dataclasses, so a variant is a replace(), never a mutation."""
    cfg = WalkConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.step_frequency = 3.0  # type: ignore[misc]
    assert dataclasses.replace(cfg, step_frequency=1.5).period == pytest.approx(1 / 1.5)


def test_stand_targets_equal_the_home_keyframe(engine, model):
    """The engine's stand posture is the home keyframe, so a reset does not jerk the servos."""
    engine.reset("stand")
    np.testing.assert_allclose(engine.step(), model.key_ctrl[model.key("home").id], atol=1e-5)


def test_lunge_requests_are_validated(engine):
    """A lunge names a real leg and a finite offset; a request during a lunge is ignored."""
    engine.reset("stand")
    with pytest.raises(ValueError, match="'middle'"):
        engine.start_lunge("middle", 0.0, 0.05)
    with pytest.raises(ValueError, match="finite"):
        engine.start_lunge("left", float("nan"), 0.0)
    assert engine.start_lunge("left", 0.0, 0.05) == (0.0, 0.05)
    assert engine.motion == "lunge" and not engine.can_lunge
    assert engine.start_lunge("right", 0.0, -0.05) is None


def test_lunge_offset_is_capped(engine):
    """Offsets beyond max_offset are scaled down along the same direction, never ignored."""
    engine.reset("stand")
    cap = engine.lunge_config.max_offset
    dx, dy = engine.start_lunge("right", -0.3, -0.4)
    assert np.hypot(dx, dy) <= cap + 1e-12
    assert np.arctan2(dy, dx) == pytest.approx(np.arctan2(-0.4, -0.3))


def test_lunge_places_the_foot_and_stands_again(engine):
    """Through our FK: from standing, the stepping foot lands at the requested offset
    (relative to where it was after the weight shift), the lunge lasts its configured
    duration, and the engine stands again, after a refractory period."""
    cfg = engine.lunge_config
    engine.reset("stand")
    for _ in range(20):
        engine.step()
    assert engine.start_lunge("right", -0.05, -0.03) == (-0.05, -0.03)
    shifted = engine._lunge.shifted["right"]
    for _ in range(round((cfg.shift_time + cfg.swing_time) / CONTROL_DT)):
        ctrl = engine.step()
    lean = engine._lunge.lean
    p = rot_y(lean) @ (_sole(engine, ctrl, "right") + engine.legs["right"].hip_point)
    np.testing.assert_allclose(p[:2], [shifted.x - 0.05, shifted.y - 0.03], atol=1e-9)
    steps = 0
    while engine.motion == "lunge":
        engine.step()
        steps += 1
    elapsed = steps + round((cfg.shift_time + cfg.swing_time) / CONTROL_DT)
    assert elapsed * CONTROL_DT == pytest.approx(cfg.duration, abs=1.5 * CONTROL_DT)
    assert engine.motion == "stand" and not engine.can_lunge
    for _ in range(round(cfg.refractory_time / CONTROL_DT) + 1):
        engine.step()
    assert engine.can_lunge


def test_walking_lunge_is_a_gait_velocity_burst_then_the_walk_goes_on(model):
    """While walking the lunge is built into the gait: for ``walk_window`` the feet move as
    if the command were (dx, dy) / t_half faster (t_half = half a stance phase), so a stance
    foot slides back under the trunk by exactly that much per step against a twin engine that
    never lunged; then the walk resumes at its own command and gait phase. If this fails the
    walking lunge stops the gait (the old lift-move-place lunge did) or leaks into the
    command."""
    cmd = (0.1, 0.0, 0.0)
    a, b = MotionEngine(model, SPEC), MotionEngine(model, SPEC)
    for e in (a, b):
        e.reset("walk", command=cmd)
        for _ in range(150):
            e.step()
    cfg, walk = b.lunge_config, b.walk_config
    t_half = 0.5 * (1.0 - walk.swing_fraction) * walk.period
    dx, dy = 0.04, -0.02
    assert b.start_lunge(b.choose_lunge_leg(dy), dx, dy) == (dx, dy)
    assert b.motion == "lunge"
    window = round(cfg.walk_window / CONTROL_DT)
    burst = np.array([dx, dy]) / t_half * CONTROL_DT  # extra stance slide per step
    checked = 0
    for _ in range(window):
        before = {side: np.subtract(b._offsets[side][:2], a._offsets[side][:2]) for side in SIDES}
        prev_phase = a.phase
        a.step()
        b.step()
        assert b.phase == a.phase
        for side in SIDES:
            shift = 0.0 if side == "left" else 0.5
            was, now = ((ph - shift) % 1.0 for ph in (prev_phase, a.phase))
            if walk.swing_fraction <= was < now:  # in stance before and after this step
                d = np.subtract(b._offsets[side][:2], a._offsets[side][:2])
                np.testing.assert_allclose(d - before[side], -burst, atol=1e-12)
                checked += 1
    assert checked > window // 2  # a stance foot was compared on most steps
    assert b.motion == "walk" and not b.can_lunge
    np.testing.assert_allclose(b._target_command, cmd)
    np.testing.assert_allclose(b.command, a.command)
    for _ in range(round(cfg.refractory_time / CONTROL_DT) + 1):
        b.step()
    assert b.can_lunge


@pytest.mark.parametrize(("offset"), [(0.03, 0.0), (-0.03, 0.0), (0.02, 0.02), (0.0, 0.03)])
def test_physics_walking_lunge_undisturbed_keeps_walking(offset):
    """An undisturbed walking lunge of the size the tuned reflex asks for (3 cm) is a stable
    motion: the robot stays up and walks on. (Unprovoked bursts of 5 cm and more can topple
    it: they are meant for a robot already falling that way.)"""
    sim = HumanoidSim(ROBOT)
    sim.reset(np.random.default_rng(1), motion="walk", command=(0.1, 0.0, 0.0))
    for _ in range(150):
        sim.step()
    eng = sim.engine
    assert eng.start_lunge(eng.choose_lunge_leg(offset[1]), *offset) is not None
    for _ in range(300):
        sim.step()
        assert sim.fall_cause() is None
    assert eng.motion == "walk"


@pytest.mark.parametrize(("leg", "offset"), [("right", (-0.06, -0.02)), ("left", (0.0, 0.08))])
def test_physics_lunge_while_standing_stays_up(leg, offset):
    """An undisturbed lunge from standing is a stable motion on its own (shift, step, hold,
    step back, settle): the robot is up and standing afterwards."""
    sim = HumanoidSim(ROBOT)
    sim.reset(np.random.default_rng(1), motion="stand")
    for _ in range(50):
        sim.step()
    assert sim.engine.start_lunge(leg, *offset) is not None
    for _ in range(round((sim.engine.lunge_config.duration + 0.5) / sim.control_dt)):
        sim.step()
        assert sim.fall_cause() is None
    assert sim.engine.motion == "stand"


def test_engine_rows_equal_each_engines_own_step(model):
    """The native vector env's engines at once (``EngineRows``: each engine's own
    ``advance``, then the IK of all) against each engine's own ``step``: the same actuator
    targets bit for bit, the same clamp counts and the same engine state,
    through walking (with a turn: yawed feet), capture-step recoveries with a tilted
    attitude (rotated swing feet, clamped IK) and standing; a pose the IK refuses raises
    as the engine's own step does. If this fails, a vector env's robot gets other joint
    targets than the same robot stepped alone."""
    setups = [("walk", (0.1, 0.0, 0.0)), ("walk", (0.05, 0.02, 0.3)), ("stand", (0, 0, 0))]
    engines = [MotionEngine(model, SPEC) for _ in range(6)]
    twins = [MotionEngine(model, SPEC) for _ in range(6)]
    for k, (a, b) in enumerate(zip(engines, twins, strict=True)):
        motion, command = setups[k % 3]
        a.reset(motion, command=command)
        b.reset(motion, command=command)
    rows = EngineRows(engines)
    rotated = clamped = 0
    for t in range(300):
        attitude = (0.08 * np.sin(0.05 * t), -0.05 * np.cos(0.03 * t))
        for k, (a, b) in enumerate(zip(engines, twins, strict=True)):
            if k >= 3 and 50 <= t < 120:  # a recovery: dx, dy along the step request
                for e in (a, b):
                    e.request_step(0.3 * (k - 4), 0.1, attitude=attitude)
        targets = [e.advance(attitude) for e in engines]
        rotated += sum(
            f.yaw != 0.0 or f.pitch != 0.0 or f.roll != 0.0
            for feet, _, _ in targets
            for f in feet.values()
        )
        got = rows.ctrl(range(len(engines)), targets)
        for k, (a, b) in enumerate(zip(engines, twins, strict=True)):
            want = b.step(attitude)
            assert got[k].tobytes() == want.tobytes(), (t, k)
            assert a.ik_clamped_steps == b.ik_clamped_steps, (t, k)
        clamped = sum(e.ik_clamped_steps for e in engines)
    assert rotated > 100 and clamped > 0, (rotated, clamped)
    for a, b in zip(engines, twins, strict=True):  # the IK of all leaves the state alone
        for name in ("time", "phase", "command", "_amplitude", "_offsets", "_lift_offsets"):
            assert getattr(a, name) == getattr(b, name), name
        assert a._swing_target == b._swing_target and a._last_lean == b._last_lean
        assert a._last_feet == b._last_feet
    # A subset of rows, and a pose no leg reaches: the engine's own error.
    feet = {side: FootTarget(0.0, 0.0, -1.0) for side in SIDES}
    with pytest.raises(IKUnreachableError, match="reach"):
        rows.ctrl([2, 4], [engines[2].advance(None), (feet, 0.0, False)])
