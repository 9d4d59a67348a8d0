"""The reference policy's reflex: it steps on an alarm, in both action modes, the same way."""

from __future__ import annotations

import dataclasses
import math
import re

import gymnasium as gym
import numpy as np
import pytest

import pushbench  # noqa: F401  (registers the ids)
from pushbench.baselines.policies import make_policy
from pushbench.baselines.policy_api import DetectorOutput, PolicyContext
from pushbench.baselines.reflex import ReflexParams, ReflexPolicy
from pushbench.envs.disturbances.events import Push
from pushbench.envs.robot.motion_config import CaptureStepConfig

PUSH = Push(force=14.5, duration=0.1, direction_deg=180.0, start_time=1.0)
# The IMU part of the observation alone: without the walking command the speed term of the
# walking capture trigger has nothing to read, so these contexts stand (motion="stand").
IMU_LAYOUT = {"roll": 1, "pitch": 1, "roll_rate": 1, "pitch_rate": 1, "lunge_active": 1}


class RateDetector:
    """Alarms on the filtered rate alone: a detector under the test's control."""

    def __init__(self, threshold: float = 1.0) -> None:
        self.threshold = threshold

    def reset(self) -> None:
        pass

    def update(self, roll: float, pitch: float, roll_rate: float, pitch_rate: float):
        score = math.hypot(roll_rate, pitch_rate) / self.threshold
        return DetectorOutput(score > 1.0, score, math.degrees(math.atan2(-roll_rate, pitch_rate)))


def _rollout(env: gym.Env, policy: ReflexPolicy, steps: int) -> list[dict]:
    obs, _ = env.reset(seed=4)
    out = []
    for _ in range(steps):
        action, _ = policy.predict(obs)
        obs, _, terminated, _, info = env.step(action)
        u = env.unwrapped
        out.append(
            {
                "action": action,
                "motion": info["motion"],
                "ctrl": u.data.ctrl.copy(),
                "right_sole": u.data.site_xpos[u.model.site("right_sole").id].copy(),
            }
        )
        if terminated:
            break
    return out


def test_capture_point_step_points_where_the_robot_falls() -> None:
    """Nose down and pitching forward → step forward; left side up (falling right) → step
    right; if this fails the reflex steps away from the fall."""
    ctx = PolicyContext(IMU_LAYOUT, "step", (3,), motion="stand")
    reflex = ReflexPolicy(ctx, detector=RateDetector(), params=ReflexParams(step_gain=1.0))
    dx, dy = reflex.step_offset(0.0, 0.1, 0.0, 1.0)
    assert dx > 0.05 and dy == 0.0
    dx, dy = reflex.step_offset(0.1, 0.0, 1.0, 0.0)
    assert dy < -0.05 and dx == 0.0
    # Capture point h·(θ + θ̇/ω0), times the step gain: the numbers, not just the signs.
    h = ReflexParams().pendulum_height
    cp = h * (0.05 + 0.5 / math.sqrt(9.81 / h))
    assert reflex.step_offset(0.0, 0.05, 0.0, 0.5)[0] == pytest.approx(cp)
    tuned = ReflexPolicy(ctx, detector=RateDetector())
    assert tuned.step_offset(0.0, 0.05, 0.0, 0.5)[0] == pytest.approx(
        max(ReflexParams().step_gain * cp, ReflexParams().min_step)
    )


def test_sideways_part_is_kept_when_the_capture_point_is_out_sideways() -> None:
    """The sagittal test is on the capture point's own sideways excursion, not on the
    gain-scaled step: a capture point 8 cm out to the right (past a foot's outer edge) at
    the tuned gain 0.15 makes 1.2 cm of sideways step, below min_lateral, and must still
    be a sideways request (else the executor steps with the unloaded, wrong leg). One
    under min_lateral sideways stays sagittal."""
    ctx = PolicyContext(IMU_LAYOUT, "step", (3,), motion="stand")
    p = ReflexParams()
    reflex = ReflexPolicy(ctx, detector=RateDetector(), params=p)
    h, w0 = p.pendulum_height, math.sqrt(9.81 / p.pendulum_height)
    roll = 0.08 / h  # left side up: the capture point 8 cm to the right
    dx, dy = reflex.step_offset(roll, 0.0, 0.0, 0.0)
    assert abs(p.step_gain * 0.08) < p.min_lateral  # what the old rule zeroed
    assert dy < 0.0 and math.hypot(dx, dy) == pytest.approx(p.min_step)
    small = 0.5 * p.min_lateral / h
    dx, dy = reflex.step_offset(small, 0.05, 0.0, 0.5 * w0)
    assert dy == 0.0 and dx > 0.0


def test_step_mode_lunges_backwards_after_a_backward_push() -> None:
    """A backward push makes the detector fire and the env's lunge executor step: if this
    fails the policy's step request does not reach the executor, or points the wrong way."""
    env = gym.make("pushbench/Stand-v1", disturbances=[PUSH])
    policy = ReflexPolicy(PolicyContext.from_env(env), detector=RateDetector())
    trace = _rollout(env, policy, 160)
    triggers = [t["action"] for t in trace if t["action"][0] > 0]
    assert triggers, "the detector never fired"
    assert triggers[0][1] < 0  # backwards
    assert any(t["motion"] == "lunge" for t in trace)


@pytest.mark.parametrize(("trigger_scale", "steps"), [(0.5, True), (1.0, False)])
def test_reflex_steps_above_its_trigger_scale_not_only_on_alarms(trigger_scale, steps) -> None:
    """``trigger_scale`` < 1 steps before the detector alarms (score in (scale, 1]); at 1 only
    the alarm does. If this fails the tuned trigger of the reflex is not the one it uses."""
    ctx = PolicyContext(IMU_LAYOUT, "step", (3,), motion="stand")
    policy = ReflexPolicy(ctx, RateDetector(1.0), ReflexParams(trigger_scale=trigger_scale))
    obs = np.array([0.0, 0.02, 0.0, 0.7, 0.0], dtype=np.float32)  # score 0.7: no alarm
    action, _ = policy.predict(obs)
    assert not policy.detection.unstable
    assert (action[0] > 0) == steps


def test_no_alarm_no_step() -> None:
    """Undisturbed standing with the paper's classifier: no alarm, no step request."""
    env = gym.make("pushbench/Stand-v1", disturbances="none")
    policy = make_policy("paper-reflex", PolicyContext.from_env(env))
    trace = _rollout(env, policy, 300)
    assert all(t["action"][0] <= 0 for t in trace)
    assert all(t["motion"] == "stand" for t in trace)


def test_detection_only_never_steps() -> None:
    """react=False (the detection track) keeps the detector running and the robot alone."""
    env = gym.make("pushbench/Stand-v1", disturbances=[PUSH])
    policy = ReflexPolicy(PolicyContext.from_env(env), detector=RateDetector(), react=False)
    trace = _rollout(env, policy, 160)
    assert all(not np.any(t["action"]) for t in trace)
    assert policy.detection is not None


def test_joint_residual_mode_reproduces_the_step_mode_lunge() -> None:
    """In joint_residual mode the reflex runs the lunge itself (a lockstep copy of the motion
    engine) and sends the joint offsets; with a residual range wide enough not to clip, the
    robot gets the step-mode lunge's joint targets (to float32 rounding) when the lunge
    starts, and its stepping foot lands where the step-mode one does. If this fails the two
    action modes do not run the same reflex. (Later on the two runs drift apart: float32
    observations and a falling robot amplify 1e-8 differences.)"""
    step_env = gym.make("pushbench/Stand-v1", disturbances=[PUSH])
    res_env = gym.make(
        "pushbench/Stand-v1", disturbances=[PUSH], action_mode="joint_residual", residual_scale=2.0
    )
    step_pol = ReflexPolicy(PolicyContext.from_env(step_env), detector=RateDetector())
    res_pol = ReflexPolicy(PolicyContext.from_env(res_env), detector=RateDetector())
    a = _rollout(step_env, step_pol, 150)
    b = _rollout(res_env, res_pol, 150)
    lunging = [i for i in range(min(len(a), len(b))) if a[i]["motion"] == "lunge"]
    assert len(lunging) > 20, "the step-mode run never lunged"
    assert res_pol._residual.clipped_steps == 0
    start = lunging[0]
    worst = max(float(np.abs(a[i]["ctrl"] - b[i]["ctrl"]).max()) for i in range(start, start + 4))
    assert worst < 1e-3, worst
    # Where the stepping (right) foot is at the end of the swing, in the world.
    assert np.linalg.norm(a[start + 20]["right_sole"] - b[start + 20]["right_sole"]) < 0.015


def test_paper_lunge_runs_the_paper_executor_and_paper_reflex_the_capture_steps() -> None:
    """The literal reading and the capture-step reading side by side: if this fails the two
    policy names run the same executor and the benchmark compares nothing."""
    from pushbench.baselines.evaluation import make_env, push_spec
    from pushbench.baselines.policies import policy_env_kwargs
    from pushbench.baselines.reflex import PAPER_LUNGE_PARAMS

    for name, executor in (("paper-lunge", "lunge"), ("paper-reflex", "capture")):
        spec = push_spec(name, "stand", 0.0, 0, 0.0, 1.0, 0.1, 0.08, 2.0, None, None, False, {})
        env = make_env(spec)
        assert env.unwrapped.step_executor == executor
        policy = make_policy(name, PolicyContext.from_env(env))
        if name == "paper-lunge":
            assert policy.params == PAPER_LUNGE_PARAMS
        env.close()
    with pytest.raises(ValueError, match="step_executor"):
        policy_env_kwargs("paper-lunge", {"step_executor": "capture"})
    env = gym.make("pushbench/Stand-v1", disturbances="none")  # capture steps
    with pytest.raises(ValueError, match="paper-lunge"):
        make_policy("paper-lunge", PolicyContext.from_env(env))


def test_gyro_tilt_follows_the_integrated_rate_and_leaks() -> None:
    """``tilt_source="gyro"``: the tilt is the filtered rate integrated with a leak of
    ``neutral_time_constant``, so a held rate gives rate·τ·(1 − e^(−t/τ)), not the lagging
    filtered angle."""
    ctx = PolicyContext(IMU_LAYOUT, "step", (3,), motion="stand")
    p = ReflexParams(tilt_source="gyro", neutral_time_constant=0.5)
    policy = ReflexPolicy(ctx, RateDetector(100.0), p)
    obs = np.array([0.3, 0.3, 0.0, 0.4, 0.0], dtype=np.float32)  # the angle is ignored
    for _ in range(100):
        policy.predict(obs)
    tau, t = 0.5, 1.0
    expected = 0.4 * tau * (1.0 - math.exp(-t / tau))
    assert policy._gyro_tilt[1] == pytest.approx(expected, rel=0.02)
    assert policy._gyro_tilt[0] == pytest.approx(0.0)


def test_step_action_scales_by_the_envs_reach_and_clips() -> None:
    """The one encoding of a step request every policy uses: if this fails, the reflex, the
    residual reflex and the oracle ask the env for other steps than they computed."""
    ctx = PolicyContext({"roll": 1}, "step", (3,), max_step_offset=0.1)
    assert ctx.step_action(0.05, -0.02).tolist() == pytest.approx([1.0, 0.5, -0.2])
    assert ctx.step_action(0.3, -0.4).tolist() == [1.0, 1.0, -1.0]
    assert ctx.step_action(0.0, 0.0).dtype == np.float32


WALK_LAYOUT = {
    "roll": 1, "pitch": 1, "roll_rate": 1, "pitch_rate": 1, "command": 3, "lunge_active": 1
}  # fmt: skip


def _walking_obs(pitch: float, vx: float, vy: float = 0.0) -> np.ndarray:
    return np.array([0.0, pitch, 0.0, 0.0, vx, vy, 0.0, 0.0], dtype=np.float32)


SPEEDS = [(0.0, 0.0, True), (0.2, 0.0, False), (0.0, -0.2, False), (0.05, 0.0, True)]


@pytest.mark.parametrize(("vx", "vy", "steps"), SPEEDS)
def test_walking_capture_trigger_rides_above_the_gaits_sway_at_its_speed(vx, vy, steps) -> None:
    """While walking the capture trigger is ``walk_capture_trigger +
    capture_trigger_per_speed x hypot(vx, vy)`` of the command in the observation: a 7 cm
    excursion steps walking in place (trigger 5 cm) and at 0.05 m/s (6.5 cm) but not at
    0.2 m/s either way (11 cm).
    If this fails the reflex steps on the fast gait's own sway, or waits as long at every
    speed as at the fastest."""
    ctx = PolicyContext(WALK_LAYOUT, "step", (3,), motion="walk")
    p = ReflexParams(walk_capture_trigger=0.05, capture_trigger_per_speed=0.3)
    policy = ReflexPolicy(ctx, RateDetector(100.0), p)  # the score never triggers
    policy.predict(_walking_obs(0.0, vx, vy))  # the held posture: upright
    action, _ = policy.predict(_walking_obs(0.07 / p.pendulum_height, vx, vy))
    leak = ctx.control_dt / p.neutral_time_constant  # the held posture follows a little
    assert policy.capture_offset == pytest.approx(0.07 * (1.0 - leak))
    assert policy.capture_threshold == pytest.approx(0.05 + 0.3 * math.hypot(vx, vy))
    assert (action[0] > 0) == steps


@pytest.mark.parametrize(("motion", "trigger"), [("stand", 0.06), ("kick", 0.065)])
def test_standing_and_kicking_capture_triggers_ignore_the_speed_term(motion, trigger) -> None:
    """Standing and kicking keep their own triggers, with no speed term (no gait sway: a
    kick's command is zero anyway, but the term must not even be read)."""
    ctx = PolicyContext(WALK_LAYOUT, "step", (3,), motion=motion)
    p = ReflexParams(
        stand_capture_trigger=0.06, capture_trigger=0.065, capture_trigger_per_speed=0.3
    )
    policy = ReflexPolicy(ctx, RateDetector(100.0), p)
    policy.predict(_walking_obs(0.0, 0.2))
    action, _ = policy.predict(_walking_obs(0.07 / p.pendulum_height, 0.2))
    assert policy.capture_threshold == trigger
    assert action[0] > 0


def test_speed_term_needs_the_command_and_a_valid_slope() -> None:
    """A speed term on an observation without the command, or a negative or non-finite
    slope, is refused by name."""
    ctx = PolicyContext(IMU_LAYOUT, "step", (3,))
    with pytest.raises(ValueError, match=r"capture_trigger_per_speed.*'command'"):
        ReflexPolicy(ctx, RateDetector(), ReflexParams(capture_trigger_per_speed=0.3))
    ReflexPolicy(ctx, RateDetector(), ReflexParams(capture_trigger_per_speed=0.0))
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(ValueError, match="capture_trigger_per_speed must be >= 0"):
            ReflexParams(capture_trigger_per_speed=bad)


@pytest.mark.parametrize("cls", [ReflexParams, CaptureStepConfig])
def test_the_parameter_docstrings_say_what_each_field_is_not_its_history(cls: type) -> None:
    """If this fails, a field of ``ReflexParams`` or ``CaptureStepConfig`` is missing from its
    docstring's field list (a user reads the class to learn what a field does and its range),
    or a docstring holds a tuning diary again ("pushbench 0.5", "in 0.7"): that history
    belongs in docs/tuning.md and CHANGELOG.md, where it does not go stale in the code."""
    doc = cls.__doc__ or ""
    for f in dataclasses.fields(cls):
        assert f"* ``{f.name}`` (" in doc, f.name
    assert not re.search(r"pushbench 0\.\d|\b(?:new|chosen|since|was|in) 0\.\d\b", doc)
    assert "docs/tuning.md" in doc
