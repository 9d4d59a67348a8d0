"""The capture-step executor: kinematics of the engine's targets, and physics of short
unprovoked requests (a step that is not needed must not topple the robot)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import pushbench  # noqa: F401  (registers the envs)
from pushbench.envs.motion_config import CaptureStepConfig
from pushbench.envs.motion_engine import MotionEngine
from pushbench.envs.robots.kidsize import SPEC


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
    [("max_offset", 0.0), ("sweep", (1.0, 2.0)), ("max_steps", 0), ("cadence", 10.0)],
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
    env = gym.make(f"pushbench/{motion.capitalize()}-v0", disturbances="none")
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

    from pushbench.envs.motion_engine import FootTarget, _untilt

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
