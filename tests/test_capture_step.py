"""The capture-step executor: kinematics of the engine's targets, and physics of short
unprovoked requests (a step that is not needed must not topple the robot)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pushbench  # noqa: F401  (registers the envs)
from pushbench.envs.robot.motion_config import CaptureStepConfig, WalkConfig
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robots.kidsize import SPEC

SPEC_WALK_LIFT = WalkConfig().foot_lift  # m, the swing's apex above the floor


@pytest.fixture(scope="module")
def model():
    return SPEC.load_model()


def _feet(engine: MotionEngine) -> dict:
    return {side: (f.x, f.y, f.z) for side, f in engine._last_feet.items()}


@pytest.mark.parametrize(("dy", "leg"), [(0.05, "left"), (-0.05, "right"), (0.0, "right")])
def test_request_from_standing_swings_the_leg_on_its_side_at_once(model, dy, leg) -> None:
    """No weight shift first: the very next periods lift the leg on the request's side (the
    right one for a sagittal step, the paper's Fig. 5) and leave the other on the floor."""
    engine = MotionEngine(model, SPEC)
    engine.reset("stand")
    for _ in range(20):
        engine.step()
    ground = _feet(engine)
    engine.request_step(0.03, dy)
    assert engine.stepping and engine.recovering
    heights = []
    for _ in range(6):
        engine.request_step(0.03, dy)
        engine.step()
        heights.append({s: _feet(engine)[s][2] - ground[s][2] for s in ("left", "right")})
    other = "left" if leg == "right" else "right"
    assert max(h[leg] for h in heights) > 0.01  # lifted within 60 ms
    assert max(abs(h[other]) for h in heights) < 1e-9  # the stance foot stays down


def test_feet_never_cross_sideways(model) -> None:
    """Requests far to the right while walking: the swinging left foot is cut at min_width
    from the right one instead of stepping across it (legs would collide)."""
    cfg = CaptureStepConfig()
    engine = MotionEngine(model, SPEC, capture=cfg)
    engine.reset("walk", command=(0.1, 0.0, 0.0))
    gaps = []
    for k in range(300):
        if 100 <= k < 200:
            engine.request_step(0.0, -cfg.max_offset)
        engine.step()
        f = engine._last_feet
        gaps.append(f["left"].y - f["right"].y)
    assert min(gaps) >= cfg.min_width - 1e-9
    # ... and the requests did move the feet: the right foot stepped out further right.
    assert min(gaps[100:200]) < min(gaps[:100]) or max(gaps[100:200]) > max(gaps[:100])


def test_recovery_ends_after_release_time_and_a_standing_robot_stands_again(model) -> None:
    cfg = CaptureStepConfig(release_time=0.2, settle_time=0.3)
    engine = MotionEngine(model, SPEC, capture=cfg)
    engine.reset("stand")
    engine.step()
    stand = _feet(engine)
    for _ in range(10):
        engine.request_step(0.04, 0.0)
        engine.step()
    released_at = None
    for k in range(300):
        engine.step()
        if released_at is None and not engine.recovering:
            released_at = k
    assert released_at is not None and released_at * engine.dt <= cfg.release_time + 0.011
    assert engine.motion == "stand" and not engine.stepping
    for side in ("left", "right"):
        assert _feet(engine)[side] == pytest.approx(stand[side], abs=1e-9)


def test_without_requests_the_walk_is_the_open_loop_gait(model) -> None:
    """The capture-step executor changes nothing until it is asked: undisturbed walking is
    bit for bit the gait of an engine with the paper's lunge executor."""
    a = MotionEngine(model, SPEC, step_executor="capture")
    b = MotionEngine(model, SPEC, step_executor="lunge")
    for e in (a, b):
        e.reset("walk", command=(0.15, 0.03, 0.2))
    for _ in range(400):
        np.testing.assert_array_equal(a.step(), b.step())


def test_refractory_time_blocks_a_new_recovery(model) -> None:
    cfg = CaptureStepConfig(release_time=0.1, refractory_time=0.5)
    engine = MotionEngine(model, SPEC, capture=cfg)
    engine.reset("walk", command=(0.1, 0.0, 0.0))
    engine.request_step(0.03, 0.0)
    while engine.recovering:
        engine.step()
    engine.request_step(0.03, 0.0)
    assert not engine.recovering  # inside the refractory period: ignored
    for _ in range(round(cfg.refractory_time / engine.dt) + 1):
        engine.step()
    engine.request_step(0.03, 0.0)
    assert engine.recovering


@pytest.mark.parametrize("bad", [(math.nan, 0.0), (0.0, math.inf)])
def test_request_must_be_finite(model, bad) -> None:
    engine = MotionEngine(model, SPEC)
    with pytest.raises(ValueError, match="finite"):
        engine.request_step(*bad)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("max_offset", 0.0),
        ("sweep", (1.0, 2.0)),
        ("max_steps", 0),
        ("cadence", 10.0),
        ("walk_steer_steps", -1),
        ("walk_steer_steps", 1.5),
        ("walk_hip_gain", -0.1),
        ("walk_hip_gain", 3.0),
        ("max_walk_hip_lean", 1.0),
        ("level_gain", -0.1),
        ("level_pitch_gain", -0.1),
        ("level_pitch_gain", 2.0),
        ("ankle_gain", -0.5),
        ("ankle_gain", 3.0),
    ],
)
def test_config_rejects_bad_fields(field, value) -> None:
    with pytest.raises(ValueError, match=field):
        CaptureStepConfig(**{field: value})


def test_engine_rejects_unknown_executor(model) -> None:
    with pytest.raises(ValueError, match="step_executor"):
        MotionEngine(model, SPEC, step_executor="hop")


@pytest.mark.parametrize("motion", ["stand", "walk"])
@pytest.mark.parametrize(("dx", "dy"), [(0.03, 0.0), (-0.03, 0.0), (0.0, 0.03), (0.0, -0.03)])
def test_physics_unprovoked_capture_steps_do_not_topple_the_robot(motion, dx, dy) -> None:
    """A 3 cm request held for 0.1 s with nothing pushing: the robot steps and carries on
    (a false alarm must cost a step, not a fall)."""
    env = gym.make(f"pushbench/{motion.capitalize()}-v1", disturbances="none")
    env.reset(seed=0)
    m = env.unwrapped.max_step_offset
    info = {}
    for k in range(300):
        a = np.zeros(3, np.float32)
        if 100 <= k < 110:
            a[:] = (1.0, dx / m, dy / m)
        _, _, terminated, _, info = env.step(a)
        assert not terminated, f"fell at {info['time']:.2f} s"
    assert info["motion"] == motion  # back to the motion it was doing
    env.close()


def test_untilt_expresses_a_level_frame_pose_in_the_tilted_trunk_frame() -> None:
    """Against scipy's rotations: the trunk tilted by Ry(pitch)·Rx(roll) maps the returned
    pose back onto the level-frame one (position and orientation). A foot right below the
    hip at L, trunk pitched nose down by θ, sits L·sin θ forward in the trunk frame: without
    it, a pitched trunk would put the swing foot that much behind where it is aimed."""
    from scipy.spatial.transform import Rotation

    from pushbench.envs.robot.motion_engine import FootTarget, _untilt

    L, theta = 0.25, 0.2
    f = _untilt(FootTarget(0.0, 0.0, -L), 0.0, theta)
    assert (f.x, f.y, f.z) == pytest.approx((L * math.sin(theta), 0.0, -L * math.cos(theta)))
    rng = np.random.default_rng(3)
    for _ in range(50):
        roll, pitch = rng.uniform(-0.4, 0.4, 2)
        level = FootTarget(*rng.uniform(-0.3, 0.3, 3), *rng.uniform(-0.3, 0.3, 3))
        trunk = _untilt(level, roll, pitch)
        tilt = Rotation.from_euler("ZYX", [0.0, pitch, roll])
        back = tilt.apply([trunk.x, trunk.y, trunk.z])
        assert back == pytest.approx([level.x, level.y, level.z], abs=1e-12)
        r_trunk = Rotation.from_euler("ZYX", [trunk.yaw, trunk.pitch, trunk.roll])
        r_level = Rotation.from_euler("ZYX", [level.yaw, level.pitch, level.roll])
        assert (tilt * r_trunk).as_matrix() == pytest.approx(r_level.as_matrix(), abs=1e-12)


@pytest.mark.parametrize(
    ("dx", "dy", "roll", "leg"),
    [
        (0.03, 0.0, +0.01, "left"),  # forward, rolling right: the right foot is loaded
        (0.03, 0.0, -0.01, "right"),  # forward, rolling left
        (-0.03, 0.02, 0.0, "right"),  # backward-left, mostly backward: the unloaded leg
        (-0.01, 0.03, 0.0, "left"),  # backward-left, mostly sideways: out on the falling side
        (0.03, 0.02, 0.0, "left"),  # forward-left: out on the falling side, after a push-off
        (0.01, -0.04, 0.0, "right"),  # to the right: out with the falling-side leg
        (0.0, 0.04, 0.0, "left"),
        (0.03, 0.0, 0.0, "right"),  # no lateral sign at all: the paper's Fig. 5
    ],
)
def test_first_step_from_standing_goes_out_on_the_falling_side_unless_sagittal_or_backward(
    model, dx, dy, roll, leg
) -> None:
    """A request with a sideways part steps out with the leg on the falling side (the other
    could reach the capture point only by crossing over), unless it is mostly backward;
    sagittal requests step with the unloaded leg (the fall's side from the trunk's roll
    against its held posture). The chosen leg lifts, the other stays down."""
    engine = MotionEngine(model, SPEC)
    engine.reset("stand")
    for _ in range(20):
        engine.step((0.0, 0.0))
    attitude = (roll, 0.02)
    engine.request_step(dx, dy, attitude=attitude)
    assert engine.first_step_leg(dx, dy) == leg
    ground = _feet(engine)
    for _ in range(6):
        engine.request_step(dx, dy, attitude=attitude)
        engine.step(attitude)
    other = "left" if leg == "right" else "right"
    assert _feet(engine)[leg][2] - ground[leg][2] > 0.01
    assert abs(_feet(engine)[other][2] - ground[other][2]) < 1e-9


def _first_swing_heights(model, dx: float, dy: float, cfg: CaptureStepConfig) -> list[float]:
    """The stepping foot's target height above its standing height, period by period, over
    the first recovery swing from standing (a request each period)."""
    engine = MotionEngine(model, SPEC, capture=cfg)
    engine.reset("stand")
    for _ in range(20):
        engine.step((0.0, 0.0))
    leg = engine.first_step_leg(dx, dy)
    ground = _feet(engine)[leg][2]
    heights = []
    for _ in range(12):
        engine.request_step(dx, dy, attitude=(0.0, 0.0))
        engine.step((0.0, 0.0))
        heights.append(_feet(engine)[leg][2] - ground)
    return heights


def test_loaded_leg_pushes_off_before_it_lifts(model) -> None:
    """The falling-side (loaded) leg's first swing starts with its foot target below the
    floor (the leg extends and unloads the foot), then lifts to the swing's height; the
    unloaded leg of a sagittal request lifts at once, and push_off_depth 0 turns it off."""
    cfg = CaptureStepConfig()
    loaded = _first_swing_heights(model, 0.0, 0.05, cfg)
    # Sine bump of depth d over the first half of the swing, on top of the (1 - cos) lift:
    # its lowest point is well below the floor, its first period already below it.
    assert loaded[0] < 0.0
    assert min(loaded) < -0.5 * cfg.push_off_depth
    assert max(loaded) > 0.9 * SPEC_WALK_LIFT
    unloaded = _first_swing_heights(model, 0.03, 0.0, cfg)
    assert min(unloaded) >= -1e-12 and max(unloaded) > 0.9 * SPEC_WALK_LIFT
    off = _first_swing_heights(model, 0.0, 0.05, CaptureStepConfig(push_off_depth=0.0))
    assert min(off) >= -1e-12


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("push_off_depth", -0.01),
        ("push_off_depth", 0.2),
        ("push_off_fraction", 0.0),
        ("push_off_fraction", 1.0),
        ("attitude_lead_s", -0.01),
        ("attitude_lead_s", 0.5),
        ("attitude_lead_s", math.nan),
    ],
)
def test_config_rejects_bad_push_off_and_lead(field, value) -> None:
    with pytest.raises(ValueError, match=field):
        CaptureStepConfig(**{field: value})


def test_first_step_during_a_kick_is_the_kicking_leg(model) -> None:
    engine = MotionEngine(model, SPEC)
    engine.reset("kick", kick_leg="left")
    engine.step()
    assert engine.first_step_leg(0.03, -0.04) == "left"


@pytest.mark.parametrize("ratio", [0.0, -1.0, math.nan, math.inf])
def test_config_rejects_bad_unloaded_leg_ratio(ratio) -> None:
    with pytest.raises(ValueError, match="unloaded_leg_ratio"):
        CaptureStepConfig(unloaded_leg_ratio=ratio)


@pytest.mark.parametrize("direction", [45.0, 315.0])
def test_physics_mirrored_forward_diagonal_pushes_from_standing_are_both_caught(direction) -> None:
    """Pushed forward and to one side (1.8 N·s over 0.1 s, above the 1.45–1.98 N·s the robot
    survives without stepping), the standing robot's weight goes onto the foot on that side.
    Both mirror images are caught (pushbench 0.2 stepped with the right leg for every
    sagittal request, and fell at 315°; 0.3 with the unloaded leg; from 0.4 the loaded leg
    steps out after its push-off)."""
    from pushbench.baselines.evaluation import push_spec, simulate

    spec = push_spec(
        "paper-reflex", "stand", direction, 4242, 1.8, 2.6, 0.1, 0.08, 4.6, None, None, False, {}
    )
    assert simulate(spec)["survived"]


@pytest.mark.parametrize("direction", [90.0, 270.0])
def test_physics_sideways_push_from_standing_is_caught_by_the_push_off_step(direction) -> None:
    """A 2.0 N·s sideways push from standing (0.1 s): without a reflex the robot falls, and
    so it does when the loaded leg just lifts (push_off_depth 0: the trunk rolls onto that
    foot, which stays down); with the push-off the foot steps out and the robot stands. The
    ankle strategy is off in both (``ankle_gain`` 0; with it, it catches this push even
    without the push-off), and the defaults catch it too."""
    import dataclasses

    from pushbench.baselines.evaluation import push_spec, simulate
    from pushbench.envs.robots import get_robot

    def survived(policy: str, **kw) -> bool:
        spec = push_spec(
            policy, "stand", direction, 4242, 2.0, 2.6, 0.1, 0.08, 4.6, None, None, False, kw
        )
        return bool(simulate(spec)["survived"])

    no_ankle = dataclasses.replace(get_robot("kidsize").capture, ankle_gain=0.0)
    off = dataclasses.replace(no_ankle, push_off_depth=0.0)
    assert not survived("no-reflex")
    assert not survived("paper-reflex", capture_config=off)
    assert survived("paper-reflex", capture_config=no_ankle)
    assert survived("paper-reflex")


def _turned_request(
    model, motion: str, steer_steps: int, turn_after: int
) -> tuple[tuple[float, float], int]:
    """A recovery requested forward, then ``turn_after`` periods on to the left: the
    recovery's offset one period after the turn, and how many of its steps had landed."""
    engine = MotionEngine(model, SPEC, capture=CaptureStepConfig(walk_steer_steps=steer_steps))
    engine.reset(motion, command=(0.1, 0.0, 0.0) if motion == "walk" else (0.0, 0.0, 0.0))
    for _ in range(100):
        engine.step()
    for _ in range(turn_after):
        engine.request_step(0.05, 0.0)
        engine.step()
    landed = engine._recovery.landed
    engine.request_step(0.0, 0.05)
    engine.step()
    return engine._recovery.offset, landed


def test_walking_recovery_follows_the_request_in_direction_for_walk_steer_steps(model) -> None:
    """Walking with walk_steer_steps > 0, a request turned 90 degrees before the first
    recovery step lands re-aims the recovery to the new direction; with 0 (or from standing,
    whatever the setting) only the length along the first request's direction is taken,
    which for a perpendicular request is none. If this failed, the step would keep the
    direction of the first noisy estimate (or, from standing, the steps' own sideways tilt
    would steer the recovery)."""
    (ox, oy), landed = _turned_request(model, "walk", 8, 1)
    assert landed == 0 and ox == pytest.approx(0.0) and oy == pytest.approx(0.05)
    (ox, oy), _ = _turned_request(model, "walk", 0, 1)
    assert ox == pytest.approx(0.0) and oy == pytest.approx(0.0)
    (ox, oy), _ = _turned_request(model, "stand", 8, 1)
    assert ox == pytest.approx(0.0) and oy == pytest.approx(0.0)


def test_walking_recovery_direction_is_fixed_once_walk_steer_steps_have_landed(model) -> None:
    """With walk_steer_steps=1 the turn is followed before the first recovery step lands
    and ignored after it (one gait cycle of requests lands two swing steps)."""
    period = round(1.0 / (WalkConfig().step_frequency * 0.01))
    (ox, oy), landed = _turned_request(model, "walk", 1, period)
    assert landed >= 1 and ox == pytest.approx(0.0) and oy == pytest.approx(0.0)
    (ox, oy), landed = _turned_request(model, "walk", 4, period)
    assert 1 <= landed < 4 and oy == pytest.approx(0.05)


def _recovery_lean(model, motion: str, pitch: float, gain: float = 0.25) -> tuple[float, float]:
    """The trunk lean of a recovery requested with the trunk pitched ``pitch`` rad from the
    posture held before, against the same period without the request (same engine state)."""
    import copy

    cap = CaptureStepConfig(walk_hip_gain=gain, max_walk_hip_lean=0.1)
    engine = MotionEngine(model, SPEC, capture=cap)
    engine.reset(motion, command=(0.1, 0.0, 0.0) if motion == "walk" else (0.0, 0.0, 0.0))
    for _ in range(100):
        engine.step((0.0, 0.02))
    plain = copy.deepcopy(engine)
    # A zero-length request: a recovery without the sweep's velocity burst (whose forward
    # part would lean the gait forward on its own).
    engine.request_step(0.0, 0.0, attitude=(0.0, 0.02 + pitch))
    engine.advance((0.0, 0.02 + pitch))
    plain.advance((0.0, 0.02 + pitch))
    return engine._last_lean, plain._last_lean


def test_walking_recovery_bends_at_the_hips_against_the_trunk_pitch(model) -> None:
    """Pitched back 0.2 rad from its held posture in a walking recovery, the trunk leans
    forward by walk_hip_gain x 0.2 rad (the hip strategy), capped at max_walk_hip_lean; from
    standing, or with the gain 0, the lean is the motion's own. If this failed, the hip
    strategy would push the wrong way, or run in recoveries the search did not keep it for."""
    lean, plain = _recovery_lean(model, "walk", -0.2)
    assert lean - plain == pytest.approx(0.25 * 0.2)
    lean, plain = _recovery_lean(model, "walk", +0.2)
    assert lean - plain == pytest.approx(-0.25 * 0.2)
    lean, plain = _recovery_lean(model, "walk", -0.2, gain=1.0)
    assert lean - plain == pytest.approx(0.1)  # capped
    lean, plain = _recovery_lean(model, "walk", -0.2, gain=0.0)
    assert lean == pytest.approx(plain)
    lean, _ = _recovery_lean(model, "stand", -0.2)
    assert lean == pytest.approx(0.0)  # stepping from standing: no lean


def _swing_foot_levelled(model, roll: float, pitch: float, **gains: float):
    """The left (swinging) foot's target a few periods into a standing recovery requested
    with the trunk tilted (roll, pitch) rad from its held posture, with the capture config's
    levelling ``gains``, and the same engine's target with no levelling at all."""
    import copy

    engine = MotionEngine(model, SPEC, capture=CaptureStepConfig(**gains))
    engine.reset("stand")
    for _ in range(50):
        engine.step((0.0, 0.02))
    flat = copy.deepcopy(engine)
    flat.capture_config = CaptureStepConfig(level_gain=0.0, level_pitch_gain=0.0)
    tilted = (roll, 0.02 + pitch)
    for e in (engine, flat):
        for _ in range(6):
            e.request_step(0.0, 0.04, attitude=tilted)
            e.advance(tilted)
    assert flat._last_feet["left"].z > flat._last_feet["right"].z + 0.005  # in the air
    return engine._last_feet["left"], flat._last_feet["left"]


def test_swing_foot_is_levelled_by_its_own_gain_per_axis(model) -> None:
    """The swing foot's target is the unlevelled one rotated by level_gain x the roll and
    level_pitch_gain x the pitch away from the held posture (:func:`_untilt`, tested against
    scipy above), each axis by its own gain only: if this failed, the pitch's levelling
    (whose default is not the roll's) would tilt the sideways steps, or the other way."""
    from pushbench.envs.robot.motion_engine import _untilt

    for roll, pitch, gains, expected in [
        (0.0, -0.2, {"level_gain": 0.5, "level_pitch_gain": 0.65}, (0.0, -0.13)),
        (0.15, 0.0, {"level_gain": 0.5, "level_pitch_gain": 0.65}, (0.075, 0.0)),
        (0.15, -0.2, {"level_gain": 0.0, "level_pitch_gain": 0.8}, (0.0, -0.16)),
        (0.15, -0.2, {"level_gain": 0.4, "level_pitch_gain": 0.0}, (0.06, 0.0)),
    ]:
        foot, flat = _swing_foot_levelled(model, roll, pitch, **gains)
        want = _untilt(flat, *expected)
        got = (foot.x, foot.y, foot.z, foot.pitch, foot.roll)
        assert got == pytest.approx((want.x, want.y, want.z, want.pitch, want.roll), abs=1e-12)


def _recovery_feet(model, motion: str, pitch: float, gain: float, request: bool = True):
    """Both feet's targets in a recovery requested (``request``) with the trunk pitched
    ``pitch`` rad from its held posture, at ankle_gain ``gain``: from the third period on,
    at the first with one foot 5 mm or more above the other (the ankle gain moves no foot's
    height, so runs that differ only in it stop at the same period)."""
    engine = MotionEngine(model, SPEC, capture=CaptureStepConfig(ankle_gain=gain))
    engine.reset(motion, command=(0.1, 0.0, 0.0) if motion == "walk" else (0.0, 0.0, 0.0))
    for _ in range(100):
        engine.step((0.0, 0.02))
    tilted = (0.0, 0.02 + pitch)
    for k in range(40):
        if request:
            engine.request_step(0.0, 0.0, attitude=tilted)
        engine.advance(tilted)
        z = [f.z for f in engine._last_feet.values()]
        if k >= 2 and max(z) - min(z) >= 0.005:
            break
    return engine._last_feet


@pytest.mark.parametrize("motion", ["stand", "walk"])
def test_ankle_strategy_turns_the_feet_on_the_floor_against_the_trunk_pitch(model, motion) -> None:
    """In a recovery with the trunk pitched 0.2 rad back, each foot on the floor is pitched
    by ankle_gain x (-0.2) rad more than at gain 0 (raising its toes, which turns the leg
    and the body on it forward about the ankle), and nothing else of either foot changes;
    without a recovery the gain does nothing. If this failed the ankles would push the body
    the wrong way, move a swinging foot, or act on undisturbed motion."""
    for pitch in (-0.2, 0.15):
        with_ankle = _recovery_feet(model, motion, pitch, gain=0.5)
        without = _recovery_feet(model, motion, pitch, gain=0.0)
        floor = min(f.z for f in without.values())
        swinging = [s for s in with_ankle if with_ankle[s].z > floor + 0.004]
        assert len(swinging) == 1  # one foot in the air, one on the floor
        for side, f in with_ankle.items():
            g = without[side]
            turned = 0.0 if side in swinging else 0.5 * pitch
            assert f.pitch == pytest.approx(g.pitch + turned, abs=1e-12)
            assert (f.x, f.y, f.z, f.yaw, f.roll) == (g.x, g.y, g.z, g.yaw, g.roll)
    calm = _recovery_feet(model, motion, -0.2, gain=0.5, request=False)
    plain = _recovery_feet(model, motion, -0.2, gain=0.0, request=False)
    assert calm == plain


def _swing_ends(
    engine: MotionEngine, periods: int, request: tuple[float, float] | None, max_offset: float
) -> list[tuple[str, dict]]:
    """Step ``engine`` for ``periods`` periods through a :class:`StepController` of
    ``max_offset``, asking (``request``: the step action's (x, y), None: no request) every
    period; each swing's last period in the air: (its side, both feet's targets), in order."""
    from pushbench.envs.robot.step_controller import StepController

    steps = StepController(engine, max_offset)
    cfg = engine.walk_config
    ends, prev = [], None
    for _ in range(periods):
        if request is not None:
            steps.request(*steps.decode((1.0, *request)), attitude=None)
        steps.ctrl(None)
        swinging = {
            side: (engine.phase - (0.0 if side == "left" else 0.5)) % 1.0 < cfg.swing_fraction
            for side in ("left", "right")
        }
        if engine.motion == "stand" and not engine.stepping:
            swinging = dict.fromkeys(swinging, False)
        if prev is not None:
            ends += [(s, prev[1]) for s in swinging if prev[0][s] and not swinging[s]]
        prev = (swinging, _feet(engine))
    return ends


@pytest.mark.parametrize("sweep", [(1.0, 1.0), (0.0, 0.0), (0.5, 0.25)])
@pytest.mark.parametrize(
    ("action", "leg", "lands"),
    [
        ((0.4, 0.0), "right", (0.04, 0.0)),  # forward: the unloaded (right) leg
        ((-0.4, 0.0), "right", (-0.04, 0.0)),
        ((0.0, 0.4), "left", (0.0, 0.04)),  # sideways: out on the falling side
        ((0.3, -0.3), "right", (0.03, -0.03)),
        ((-0.1, 0.5), "left", (-0.01, 0.05)),  # backward-left, mostly sideways
        ((0.8, 0.0), "right", (0.08, 0.0)),  # max_offset 0.1 m: 0.08 m is within it
    ],
)
def test_step_from_standing_lands_where_the_step_action_asks(
    model, action, leg, lands, sweep
) -> None:
    """From standing, the step action (trigger, x, y) held at max_step_offset 0.1 m puts the
    stepping foot down (x, y) x 0.1 m from where it stood, in the heading frame, to 1e-12 m:
    the swing foot's target at the last period of its swing, a millimetre above the floor,
    whatever part ``sweep`` of it the stance foot sweeps under the trunk meanwhile (the
    default all of it; it stays on the floor, and stays put at sweep 0). If this failed, a
    step would land short of or past the capture point a policy asks for (a halved step
    length fails it), or to the wrong side."""
    engine = MotionEngine(model, SPEC, capture=CaptureStepConfig(sweep=sweep))
    engine.reset("stand")
    for _ in range(20):
        engine.step()
    stand = _feet(engine)
    ends = _swing_ends(engine, 40, action, max_offset=0.1)
    side, feet = ends[0]
    assert side == leg
    foot = feet[leg]
    assert (foot[0] - stand[leg][0], foot[1] - stand[leg][1]) == pytest.approx(lands, abs=1e-12)
    assert 0.0 < foot[2] - stand[leg][2] < 0.002  # about to touch down
    other = "left" if leg == "right" else "right"
    assert feet[other][2] == stand[other][2]  # on the floor
    swept = (feet[other][0] - stand[other][0], feet[other][1] - stand[other][1])
    if sweep == (0.0, 0.0):
        assert swept == pytest.approx((0.0, 0.0), abs=1e-12)
    else:  # the stance foot went back, against the step
        assert swept[0] * lands[0] + swept[1] * lands[1] < 0.0


@pytest.mark.parametrize(("request_xy", "lands"), [((0.2, 0.0), (0.1, 0.0)), ((0.15, -0.15), None)])
def test_step_longer_than_max_offset_lands_at_max_offset_along_its_direction(
    model, request_xy, lands
) -> None:
    """A request beyond ``CaptureStepConfig.max_offset`` (0.1 m) lands max_offset m along its
    own direction, not at the request and not in another direction. If this failed, an
    over-long step would overstretch the leg (or a capped one would turn)."""
    engine = MotionEngine(model, SPEC)
    cap = engine.capture_config.max_offset
    engine.reset("stand")
    for _ in range(20):
        engine.step()
    stand = _feet(engine)
    side, feet = _swing_ends(engine, 40, request_xy, max_offset=1.0)[0]
    foot = feet[side]
    norm = math.hypot(*request_xy)
    want = lands or (request_xy[0] * cap / norm, request_xy[1] * cap / norm)
    got = (foot[0] - stand[side][0], foot[1] - stand[side][1])
    assert got == pytest.approx(want, abs=1e-12)


def test_walking_recovery_steps_land_the_request_ahead_of_the_gait(model) -> None:
    """Walking at 0.1 m/s, a forward request of 0.04 m puts each recovery step down 0.04 m
    ahead of where the open-loop gait (the same engine without requests) puts that step, at
    the same period (``cadence`` 1: the timing is the gait's); "the footfalls land (dx, dy)
    from where the gait would put them" (:class:`CaptureStepConfig`). If this failed, a
    walking recovery would step short of or past the capture point, or off its timing."""
    plain, asked = MotionEngine(model, SPEC), MotionEngine(model, SPEC)
    for e in (plain, asked):
        e.reset("walk", command=(0.1, 0.0, 0.0))
        for _ in range(100):
            e.step()
    assert asked.capture_config.cadence == 1.0
    gait = _swing_ends(plain, 45, None, max_offset=0.1)
    steps = _swing_ends(asked, 45, (0.4, 0.0), max_offset=0.1)
    assert [s for s, _ in steps] == [s for s, _ in gait] and len(steps) >= 2
    for (side, feet), (_, free) in zip(steps, gait, strict=True):
        offset = (feet[side][0] - free[side][0], feet[side][1] - free[side][1])
        assert offset == pytest.approx((0.04, 0.0), abs=1e-12), side
