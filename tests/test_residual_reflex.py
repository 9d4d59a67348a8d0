"""The learnable step actions (baselines/residual_reflex.py) against the policies they are
defined relative to: the residual's 0 must *be* the paper reflex, the capture mode's "no
step" must *be* no reflex, bit for bit; and the training distribution and step cost of the
env that trains them."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from pushbench.baselines.policy_api import NoReflexPolicy, PolicyContext
from pushbench.baselines.reflex import ReflexPolicy
from pushbench.baselines.residual_reflex import (
    FEATURES,
    ReflexResidual,
    ResidualReflexParams,
    ResidualReflexWrapper,
)
from pushbench.envs.disturbances.events import TRAIN_PUSHES, Push
from pushbench.envs.disturbances.manager import draw_schedule
from pushbench.envs.suites import load_suite

PUSH = [Push(force=14.0, duration=0.1, direction_deg=0.0, start_time=1.5)]
STEPS = 400


def _policy_run(policy_cls, motion: str = "walk") -> list[tuple[np.ndarray, float]]:
    env = gym.make(f"pushbench/{motion.capitalize()}-v1", disturbances=PUSH)
    obs, _ = env.reset(seed=5)
    policy = policy_cls(PolicyContext.from_env(env))
    out = []
    for i in range(STEPS):
        action, _ = policy.predict(obs, episode_start=i == 0)
        obs, r, term, _, _ = env.step(action)
        out.append((obs.copy(), r))
        if term:
            break
    return out


def _wrapped_run(action, motion: str = "walk", **kw) -> tuple[list, dict]:
    env = ResidualReflexWrapper(
        gym.make(f"pushbench/{motion.capitalize()}-v1", disturbances=PUSH), **kw
    )
    obs, _ = env.reset(seed=5)
    assert obs.shape == env.observation_space.shape
    out, info = [], {}
    for _ in range(STEPS):
        obs, r, term, _, info = env.step(np.asarray(action, dtype=np.float32))
        out.append((obs[: -len(FEATURES)].copy(), r))
        if term:
            break
    return out, info


def _same(a: list, b: list) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(x[0], y[0]) and x[1] == y[1] for x, y in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("motion", ["walk", "stand"])
def test_residual_zero_is_the_paper_reflex_bit_for_bit(motion: str) -> None:
    """Else the residual agent would not start at the reference, and its result would
    mix what it learnt with a changed baseline."""
    ref = _policy_run(ReflexPolicy, motion)
    res, info = _wrapped_run([0.0, 0.0, 0.0], motion)
    assert _same(ref, res)
    assert info["requested_steps"] == info["reference_steps"] > 0  # the push made it step


def test_capture_mode_without_a_step_is_no_reflex_bit_for_bit() -> None:
    """Doing nothing in capture mode is the undisturbed gait: the no-reflex episode."""
    ref = _policy_run(NoReflexPolicy)
    res, info = _wrapped_run([-1.0, 0.3, -0.2], mode="capture")
    assert _same(ref, res) and info["requested_steps"] == 0


def test_capture_point_mode_at_zero_is_the_reflex_capture_criterion() -> None:
    """In capture_point mode with a = 0 a step is requested exactly when the reflex's own
    capture-point criterion holds (out of its band, or still out while stepping), whatever
    the classifier says: else the capture-step agent would not start where its docstring and
    YAML say, a capture-point threshold reflex."""
    env = gym.make("pushbench/Walk-v1", disturbances=PUSH)
    core = ReflexResidual(PolicyContext.from_env(env), ResidualReflexParams(mode="capture_point"))
    obs, _ = env.reset(seed=5)
    core.reset()
    lunge = PolicyContext.from_env(env).slices()["lunge_active"]
    requested = 0
    for _ in range(STEPS):
        core.features(obs)
        r = core.reflex
        lunging = float(obs[lunge][0]) > 0.5
        expect = r.capture_offset > r.capture_threshold or (
            lunging and r.capture_offset >= r.params.continue_offset
        )
        action = core.env_action([0.0, 0.0, 0.0])
        assert bool(action[0] > 0) == expect
        requested += expect
        obs, _, term, _, _ = env.step(action)
        if term:
            break
    assert requested > 0  # the push made it step


def test_timing_moves_the_first_step_the_right_way() -> None:
    """a0 > 0 lowers the reference's thresholds (an earlier first step), a0 < 0 raises
    them (a later or no step), relative to the reference's own first step."""

    def first_step(a0: float) -> float:
        env = ResidualReflexWrapper(gym.make("pushbench/Walk-v1", disturbances=PUSH))
        env.reset(seed=5)
        for i in range(STEPS):
            _, _, term, _, info = env.step(np.array([a0, 0.0, 0.0], dtype=np.float32))
            if info["requested_steps"]:
                return i
            if term:
                break
        return math.inf

    ref, early, late = first_step(0.0), first_step(1.0), first_step(-1.0)
    assert early < ref < late


def test_earlier_only_keeps_every_reference_step() -> None:
    """With ``earlier_only`` a negative timing action is the reference bit for bit (the
    reference's step cannot be delayed or removed), a positive one still steps earlier: the
    floor the residual reflex's next design needs, and no more."""
    ref, _ = _wrapped_run([0.0, 0.0, 0.0])
    floored, info = _wrapped_run([-1.0, 0.0, 0.0], earlier_only=True)
    assert _same(ref, floored) and info["requested_steps"] == info["reference_steps"] > 0
    late, _ = _wrapped_run([-1.0, 0.0, 0.0])
    assert not _same(ref, late)  # without the floor the same action changes the episode
    early, _ = _wrapped_run([1.0, 0.0, 0.0], earlier_only=True)
    assert _same(early, _wrapped_run([1.0, 0.0, 0.0])[0])
    with pytest.raises(ValueError, match="earlier_only bounds the residual mode"):
        ResidualReflexParams(mode="capture_point", earlier_only=True)
    with pytest.raises(ValueError, match="earlier_only must be True or False, got 1"):
        ResidualReflexParams(earlier_only=1)  # type: ignore[arg-type]


def test_placement_correction_is_added_to_the_reference_step() -> None:
    """The requested offset is the reference's capture-point step + a·placement_range."""
    env = gym.make("pushbench/Walk-v1", disturbances=PUSH)
    ctx = PolicyContext.from_env(env)
    core = ReflexResidual(ctx, ResidualReflexParams(placement_range=0.02))
    obs, _ = env.reset(seed=5)
    core.reset()
    for _ in range(STEPS):
        f = core.features(obs)
        action = core.env_action([1.0, 0.5, -1.0])  # step now, 1 cm forward, 2 cm right
        if action[0] > 0:
            m = ctx.max_step_offset
            assert action[1] == pytest.approx(np.clip(f[1] + 0.01 / m, -1, 1), abs=1e-6)
            assert action[2] == pytest.approx(np.clip(f[2] - 0.02 / m, -1, 1), abs=1e-6)
            return
        obs, *_ = env.step(action)
    pytest.fail("a0 = 1 never stepped")


def test_bad_settings_and_actions_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"ResidualReflexParams\.mode"):
        ResidualReflexParams(mode="joint")
    with pytest.raises(ValueError, match=r"ResidualReflexParams\.placement_range"):
        ResidualReflexParams(placement_range=-0.1)
    env = gym.make("pushbench/Walk-v1", action_mode="joint_residual")
    with pytest.raises(ValueError, match="action_mode='step'"):
        ReflexResidual(PolicyContext.from_env(env))
    core = ReflexResidual(PolicyContext.from_env(gym.make("pushbench/Walk-v1")))
    with pytest.raises(ValueError, match="features"):
        core.env_action([0.0, 0.0, 0.0])
    core.features(gym.make("pushbench/Walk-v1").reset(seed=0)[0])
    with pytest.raises(ValueError, match="3 finite numbers"):
        core.env_action([0.0, math.nan, 0.0])


# ----------------------------------------------------------------------------- training env
def test_train_pushes_are_train_push_v0s_family() -> None:
    """The env's default schedule against the published training suite (drawn by
    scripts/make_suites.py with its own generator): same event counts, first-push times,
    gaps and impulse distribution (two-sample KS tests), within the same bounds."""
    from scipy import stats

    suite = load_suite("train-push-v0")
    s_imp, s_first, s_gap, s_n = [], [], [], []
    for ep in suite.episodes:
        d = ep.to_dict()["disturbances"]
        starts = [e["start_time"] for e in d]
        s_n.append(len(d))
        s_first.append(starts[0])
        s_gap += list(np.diff(starts))
        s_imp += [e["force"] * e["duration"] for e in d]
    d_imp, d_first, d_gap, d_n = [], [], [], []
    rng = np.random.default_rng(0)
    for _ in range(600):
        events = draw_schedule(TRAIN_PUSHES, 10.0, rng)
        starts = [e.start_time for e in events]
        d_n.append(len(events))
        d_first.append(starts[0])
        d_gap += list(np.diff(starts))
        d_imp += [e.force * e.duration for e in events]
    assert set(d_n) == set(s_n) == {1, 2, 3}
    for ours, theirs in ((d_imp, s_imp), (d_first, s_first), (d_gap, s_gap)):
        assert min(theirs) >= min(ours) - 0.05 * abs(min(ours))
        assert stats.ks_2samp(ours, theirs).pvalue > 1e-3
    # The suite stops pushing 1 s before its end; the env's horizon does not: its counts
    # may only have more late events, never fewer.
    assert np.mean(d_n) >= np.mean(s_n) - 0.1


def test_phase_pushes_only_while_walking() -> None:
    rng = np.random.default_rng(1)
    walk = [e for _ in range(200) for e in draw_schedule(TRAIN_PUSHES, 10.0, rng)]
    share = np.mean([e.start_phase is not None for e in walk])
    assert 0.4 < share < 0.6  # phase_probability 0.5
    rng = np.random.default_rng(1)
    stand = [e for _ in range(200) for e in draw_schedule(TRAIN_PUSHES, 10.0, rng, walking=False)]
    assert all(e.start_phase is None for e in stand)
    assert [e.start_time for e in stand] == [e.start_time for e in walk]  # same draws


def test_step_cost_charges_only_unprovoked_requests() -> None:
    """reward_step is -step_cost per period of a request before the first disturbance and
    0 after it; the reward is still the sum of the info terms."""
    env = gym.make("pushbench/Stand-v1", disturbances=PUSH, step_cost=0.25)
    env.reset(seed=3)
    seen_before = seen_after = False
    for _ in range(250):
        _, reward, term, _, info = env.step(np.array([1.0, 0.0, 0.0], dtype=np.float32))
        terms = [info[k] for k in info if k.startswith("reward_")]
        assert reward == pytest.approx(sum(terms))
        if info["disturbances"]:
            assert info["reward_step"] == 0.0
            seen_after = True
        else:
            assert info["reward_step"] == -0.25
            seen_before = True
        if term:
            break
    assert seen_before and seen_after
    _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
    assert info["reward_step"] == 0.0


def test_is_success_is_survival_so_far() -> None:
    env = gym.make(
        "pushbench/Stand-v1",
        disturbances=[Push(force=200.0, duration=0.1, direction_deg=0.0, start_time=0.2)],
    )
    env.reset(seed=0)
    for _ in range(300):
        _, _, term, _, info = env.step(np.zeros(3, dtype=np.float32))
        assert info["is_success"] == (not info["fallen"])
        if term:
            break
    assert term and info["is_success"] is False
