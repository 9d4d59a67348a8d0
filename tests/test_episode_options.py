"""``reset(options={"command": ..., "disturbances": ...})``: one episode at another walking
command or schedule, bit for bit the episode of an env made with them, and the env's own again
at the next plain reset. If these fail, a training mix (TrainingMix) would train on episodes
that no env made with those arguments produces, or leak one episode's setting into the next."""

from __future__ import annotations

import hashlib
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from pushbench.envs.disturbances.events import Push, RandomPushes
from pushbench.envs.vector_env import PushVectorEnv

WALK = "pushbench/Walk-v1"
PUSH = Push(force=40.0, duration=0.1, direction_deg=90.0, start_time=0.8)


def _run(env: gym.Env, seed: int, options: dict[str, Any] | None = None, steps: int = 250) -> str:
    """Digest of every obs, reward, flag and info value of one seeded episode."""
    env.action_space.seed(seed)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed, options=options)
    h.update(obs.tobytes() + repr(sorted(info.items(), key=str)).encode())
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        h.update(obs.tobytes() + np.float64(reward).tobytes() + bytes([terminated, truncated]))
        h.update(repr(sorted(info.items(), key=str)).encode())
        if terminated or truncated:
            break
    return h.hexdigest()[:16]


@pytest.mark.parametrize(
    ("options", "made_with"),
    [
        ({"command": (0.0, 0.0, 0.5)}, {"command": (0.0, 0.0, 0.5)}),
        ({"disturbances": "none"}, {"disturbances": "none"}),
        ({"disturbances": [PUSH]}, {"disturbances": [PUSH]}),
        (
            {"command": [-0.1, 0.0, 0.0], "disturbances": "boundary"},
            {"command": (-0.1, 0.0, 0.0), "disturbances": "boundary"},
        ),
    ],
)
def test_an_option_gives_the_episode_of_an_env_made_with_it(
    options: dict[str, Any], made_with: dict[str, Any]
) -> None:
    env = gym.make(WALK)
    assert _run(env, 5, options) == _run(gym.make(WALK, **made_with), 5)
    assert env.unwrapped.command == tuple(float(v) for v in made_with.get("command", (0.1, 0, 0)))
    # The option held for one episode: a plain reset is the env's own episode again.
    assert _run(env, 6) == _run(gym.make(WALK), 6)
    assert env.unwrapped.command == (0.1, 0.0, 0.0)


def test_the_native_vector_env_passes_options_to_its_robots() -> None:
    """The vector env's reset options reach each robot's reset (beside its reset_mask)."""
    venv = PushVectorEnv(2, motion="walk", disturbances="none")
    venv.reset(seed=[1, 2], options={"command": (0.2, 0.0, 0.0)})
    assert [e.command for e in venv.envs] == [(0.2, 0.0, 0.0)] * 2
    for _ in range(200):  # the engine ramps its command up at accel_limit (0.4 m/s^2)
        obs, *_ = venv.step(np.zeros((2, 3), np.float32))
    # obs: roll, pitch, their rates, gait phase (2), then the command the engine follows
    np.testing.assert_allclose(obs[:, 6], 0.2, atol=1e-6)
    mask = np.array([True, False])
    venv.reset(seed=[3, None], options={"reset_mask": mask})
    assert [e.command for e in venv.envs] == [(0.1, 0.0, 0.0), (0.2, 0.0, 0.0)]


@pytest.mark.parametrize(
    ("make", "options", "error", "message"),
    [
        (WALK, {"pushes": "none"}, ValueError, r"options: unknown key\(s\) \['pushes'\]"),
        (WALK, ["command"], TypeError, "options must be a dict"),
        (WALK, {"command": (0.1, 0.0)}, ValueError, r"options\['command'\] must be \(vx"),
        (WALK, {"command": (9.0, 0.0, 0.0)}, ValueError, r"options\['command'\] \(9.0"),
        ("pushbench/Stand-v1", {"command": (0.1, 0.0, 0.0)}, ValueError, "motion is 'stand'"),
        (WALK, {"disturbances": "windy"}, ValueError, r"options\['disturbances'\] must be"),
        (WALK, {"disturbances": [{"kind": "push"}]}, ValueError, r"options\['disturbances'\]\[0\]"),
        (  # 1000 events of 0.05 s cover 50 s, not this env's 100 s horizon
            (WALK, {"episode_horizon_s": 100.0, "disturbances": "none"}),
            {"disturbances": RandomPushes(interval=(0.05, 0.1), first_after=0.0)},
            ValueError,
            r"options\['disturbances'\]: .*episode_horizon_s",
        ),
    ],
)
def test_bad_options_are_refused_before_the_episode_changes(
    make: str | tuple[str, dict[str, Any]], options: Any, error: type[Exception], message: str
) -> None:
    env_id, kwargs = make if isinstance(make, tuple) else (make, {})
    env = gym.make(env_id, **kwargs)
    before = _run(env, 4, steps=20)
    with pytest.raises(error, match=message):
        env.reset(seed=4, options=options)
    assert _run(env, 4, steps=20) == before  # nothing of the refused options stuck
