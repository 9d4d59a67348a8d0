"""Determinism: all randomness comes from ``reset(seed=...)``, the same seed gives the same
episode bit for bit (two instances, a reused instance, two processes, vector envs).

Trajectories run 1000 control steps with actions from a seeded ``action_space`` and reset
(unseeded, continuing the env's RNG) whenever an episode ends.
"""

from __future__ import annotations

import hashlib
import math
import os
import subprocess
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import pushbench  # noqa: F401  (registers the ids)
from pushbench.envs.disturbances.events import DomainRandomization, RandomPushes

N_STEPS = 1000
Step = tuple[np.ndarray, float, bool, bool, dict[str, Any]]

# (id, kwargs): the default training distribution, one with every random consumer on
# (collisions, sensor faults, domain randomization, latency) and the other modes. (Random
# step-mode actions can crash the lunge's IK on some seeds; test_env.py's
# test_random_actions_never_raise covers that, so the kick here uses joint residuals.)
CONFIGS: dict[str, tuple[str, dict[str, Any]]] = {
    # Default env, but the first random push early: random step requests topple the robot
    # within a second or two, and the comparison must include disturbance records.
    "walk-default-early-push": (
        "pushbench/Walk-v1",
        # Pushes within the first second: random step requests (capture steps every other
        # period) end episodes within 1-2 s, before the default 2-4 s gap would push.
        {"disturbances": RandomPushes(first_after=0.2, interval=(0.2, 0.5))},
    ),
    "stand-everything-random": (
        "pushbench/Stand-v1",
        {
            "disturbances": RandomPushes(
                interval=(0.5, 1.0),
                first_after=0.2,
                collision_probability=0.4,
                sensor_fault_probability=0.4,
            ),
            "domain_randomization": DomainRandomization(),
            "action_mode": "joint_residual",
            "obs_mode": "proprio",
            "imu_filter": "float",
        },
    ),
    "kick-none-filter": (
        "pushbench/Kick-v1",
        {
            "imu_filter": "none",
            "obs_mode": "proprio",
            "action_mode": "joint_residual",
            "disturbances": RandomPushes(first_after=0.2, interval=(0.3, 0.6)),
        },
    ),
}


def rollout(env: gym.Env, seed: int, n_steps: int = N_STEPS) -> list[Step]:
    """Reset with ``seed``, then ``n_steps`` steps of seeded random actions; the reset is
    recorded as a step with reward 0."""
    env.action_space.seed(seed)
    obs, info = env.reset(seed=seed)
    steps: list[Step] = [(obs, 0.0, False, False, info)]
    for _ in range(n_steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        steps.append((obs, float(reward), bool(terminated), bool(truncated), info))
        if terminated or truncated:
            obs, info = env.reset()
            steps.append((obs, 0.0, False, False, info))
    return steps


def trajectory_digest(env_id: str, seed: int, n_steps: int = N_STEPS) -> str:
    """sha256 over every observation's bytes, reward (float64), terminated and truncated.

    Imported by the subprocess in :func:`test_same_seed_across_processes` as well.
    """
    env = gym.make(env_id)
    h = hashlib.sha256()
    for obs, reward, terminated, truncated, info in rollout(env, seed, n_steps):
        h.update(np.ascontiguousarray(obs).tobytes())
        h.update(np.float64(reward).tobytes())
        h.update(bytes((terminated, truncated)))
        h.update(np.float64([info["true_roll"], info["true_pitch"]]).tobytes())
        h.update(repr(info["disturbances"]).encode())
    env.close()
    return h.hexdigest()


def assert_same(a: Any, b: Any, path: str = "") -> None:
    """Recursive exact equality: dicts (same keys), sequences, numpy arrays (dtype and values,
    NaN equal to NaN), floats (bit-equal or both NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), path
        assert a.keys() == b.keys(), (path, sorted(set(a) ^ set(b)))
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list | tuple):
        assert isinstance(b, list | tuple) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, path
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), path
    elif isinstance(a, float):
        assert isinstance(b, float | np.floating), path
        assert a == b or (math.isnan(a) and math.isnan(b)), (path, a, b)
    else:
        assert a == b, (path, a, b)


def assert_same_trajectory(a: list[Step], b: list[Step]) -> None:
    assert len(a) == len(b)
    for t, (sa, sb) in enumerate(zip(a, b, strict=True)):
        assert_same(sa, sb, f"step {t}")


@pytest.mark.parametrize("config", list(CONFIGS))
def test_same_seed_same_episode_in_process(config: str) -> None:
    """Two instances with one seed must produce identical observations, rewards, episode ends
    and infos (ground truth, IMU counts, disturbance records) for 1000 steps, and a reused
    instance re-seeded after another episode must too (no state leaking across resets).
    A failure means a hidden RNG (global numpy, time, hash order) or state surviving reset."""
    env_id, kwargs = CONFIGS[config]
    env_a, env_b = gym.make(env_id, **kwargs), gym.make(env_id, **kwargs)
    first = rollout(env_a, seed=123)
    rollout(env_b, seed=999, n_steps=200)  # dirty env_b first
    second = rollout(env_b, seed=123)
    assert_same_trajectory(first, second)
    assert any(step[4]["disturbances"] for step in first), "no disturbance happened at all"
    env_a.close()
    env_b.close()


def test_different_seeds_differ() -> None:
    """Different seeds must give different episodes (reset noise, push schedule, IMU noise);
    a failure means the seed is ignored somewhere."""
    pushes = RandomPushes(first_after=0.05, interval=(0.1, 0.3))
    env = gym.make("pushbench/Stand-v1", disturbances=pushes)
    a, b = rollout(env, seed=1, n_steps=100), rollout(env, seed=2, n_steps=100)
    assert not np.array_equal(a[0][0], b[0][0]), "reset observations equal"
    n = min(len(a), len(b))
    assert not np.array_equal(np.stack([s[0] for s in a[:n]]), np.stack([s[0] for s in b[:n]]))
    assert [s[4]["imu_counts"]["acc"].tolist() for s in a[:n]] != [
        s[4]["imu_counts"]["acc"].tolist() for s in b[:n]
    ]
    events_a = [d for s in a for d in s[4]["disturbances"]]
    events_b = [d for s in b for d in s[4]["disturbances"]]
    assert events_a and events_b and events_a != events_b
    env.close()
    assert trajectory_digest("pushbench/Stand-v1", 1, 50) != trajectory_digest(
        "pushbench/Stand-v1", 2, 50
    )


def test_same_seed_across_processes() -> None:
    """Two fresh interpreters (different ``PYTHONHASHSEED``) must hash the same trajectory as
    this process; a failure means the episode depends on process state (hash randomisation,
    import order, uninitialised memory, global RNG seeded from the clock)."""
    env_id, seed = "pushbench/Walk-v1", 2024
    code = (
        "from pushbench.tests.test_env_determinism import trajectory_digest; "
        f"print(trajectory_digest({env_id!r}, {seed}))"
    )
    procs = []
    for hashseed in ("1", "4242"):
        env = {**os.environ, "PYTHONHASHSEED": hashseed}
        procs.append(
            subprocess.Popen(
                [sys.executable, "-c", code],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                env=env,
            )
        )
    here = trajectory_digest(env_id, seed)
    digests = []
    for p in procs:
        out, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
        digests.append(out.strip().splitlines()[-1])
    assert digests == [here, here]


def _vec_item(value: Any, i: int) -> Any:
    """Sub-env ``i``'s entry of a vector env's info value (dicts of arrays, nested)."""
    if isinstance(value, dict):
        return {k: _vec_item(v, i) for k, v in value.items() if not k.startswith("_")}
    item = value[i]
    return item.item() if isinstance(item, np.generic) else item


def _assert_info_matches(single: dict[str, Any], vec_info: dict[str, Any], i: int) -> None:
    for key, expected in single.items():
        assert key in vec_info and vec_info[f"_{key}"][i], key
        got = _vec_item(vec_info[key], i)
        if isinstance(expected, dict):
            for k, v in expected.items():
                assert np.array_equal(np.asarray(got[k]), np.asarray(v)), (key, k)
        elif isinstance(expected, bool):
            assert bool(got) == expected, key
        elif expected is None:  # the vector info stores a None beside floats as NaN
            assert got is None or (isinstance(got, float) and math.isnan(got)), key
        else:
            assert_same(expected, got, key)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_env_matches_single_envs(mode: str) -> None:
    """``gym.make_vec`` (sync and async, 2 envs) reset with seeds [s0, s1] must reproduce the
    single envs reset with s0 and s1, step for step (including Gymnasium's next-step
    autoreset after an episode ends); else vectorised training and evaluation differ."""
    env_id, seeds, n_steps = "pushbench/Walk-v1", [11, 12], N_STEPS
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode)
    singles = [gym.make(env_id) for _ in seeds]
    try:
        venv.action_space.seed(5)
        vobs, vinfo = venv.reset(seed=seeds)
        needs_reset = [False, False]
        for i, (env, s) in enumerate(zip(singles, seeds, strict=True)):
            obs, info = env.reset(seed=s)
            assert np.array_equal(vobs[i], obs)
            _assert_info_matches(info, vinfo, i)
        ends = 0
        for t in range(n_steps):
            actions = venv.action_space.sample()
            vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions)
            for i, env in enumerate(singles):
                if needs_reset[i]:  # NEXT_STEP autoreset: this step only resets
                    obs, info = env.reset()
                    reward, terminated, truncated = 0.0, False, False
                else:
                    obs, reward, terminated, truncated, info = env.step(actions[i])
                needs_reset[i] = terminated or truncated
                ends += needs_reset[i]
                assert np.array_equal(vobs[i], obs), (t, i)
                assert vrew[i] == reward and vterm[i] == terminated and vtrunc[i] == truncated
                _assert_info_matches(info, vinfo, i)
        assert ends > 0, "no episode ended: the autoreset path was not exercised"
    finally:
        venv.close()
        for env in singles:
            env.close()
