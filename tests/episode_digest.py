"""Digests of whole episodes over every mode of the env: what "bit for bit the same" is checked
against when an id is frozen or the code under it is refactored.

Each digest covers every observation, reward, flag and ``info`` value of a seeded run of
random actions (resets included), so any change to the dynamics, the sensor chain, the
executors, the disturbances or the rewards changes it.
"""

from __future__ import annotations

import hashlib
from typing import Any

import gymnasium as gym
import numpy as np

from pushbench.envs.disturbances.events import RandomPushes
from pushbench.envs.domain_randomization import DomainRandomization

# Pushes, balls and sensor faults every second or so: every disturbance path runs.
HARSH = {
    "interval": (0.4, 0.9),
    "first_after": 0.2,
    "force": (5.0, 70.0),
    "collision_probability": 0.3,
    "sensor_fault_probability": 0.3,
}
MODES: dict[str, tuple[str, dict[str, Any]]] = {
    "walk": ("Walk", {"disturbances": RandomPushes(**HARSH)}),
    "walk-default": ("Walk", {}),
    "walk-none": ("Walk", {"disturbances": "none"}),
    "walk-residual": (
        "Walk",
        {
            "action_mode": "joint_residual",
            "obs_mode": "proprio",
            "imu_filter": "float",
            "disturbances": RandomPushes(**HARSH),
            "domain_randomization": DomainRandomization(),
        },
    ),
    "walk-unfiltered": ("Walk", {"imu_filter": "none", "disturbances": RandomPushes(**HARSH)}),
    "walk-lunge": ("Walk", {"step_executor": "lunge", "disturbances": RandomPushes(**HARSH)}),
    "stand": ("Stand", {"obs_mode": "proprio", "disturbances": RandomPushes(**HARSH)}),
    "kick": ("Kick", {"disturbances": RandomPushes(**HARSH)}),
    "teensize-walk": ("Walk", {"robot": "teensize", "disturbances": RandomPushes(**HARSH)}),
}
SEEDS = (3, 11)
STEPS = 700


def _update(h: Any, x: Any) -> None:
    if isinstance(x, dict):
        for k in sorted(x):
            h.update(str(k).encode())
            _update(h, x[k])
    elif isinstance(x, np.ndarray) and x.dtype == object:
        # (an object array's bytes are pointers: hash its elements; the vector env's infos)
        h.update(str(x.shape).encode())
        _update(h, x.tolist())
    elif isinstance(x, np.ndarray):
        h.update(str(x.dtype).encode())
        h.update(np.ascontiguousarray(x).tobytes())
    elif isinstance(x, list | tuple):
        for v in x:
            _update(h, v)
    elif isinstance(x, float):
        h.update(np.float64(x).tobytes())
    else:
        h.update(repr(x).encode())


def episode_digest(env_id: str, kwargs: dict[str, Any], seed: int, steps: int = STEPS) -> str:
    """sha256 (16 hex digits) of ``steps`` random-action steps of ``env_id`` from ``seed``."""
    env = gym.make(env_id, max_episode_steps=300, **kwargs)
    env.action_space.seed(seed)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    _update(h, obs)
    _update(h, info)
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        _update(h, obs)
        _update(h, float(reward))
        _update(h, (terminated, truncated))
        _update(h, info)
        if terminated or truncated:
            obs, info = env.reset()
            _update(h, obs)
            _update(h, info)
    env.close()
    return h.hexdigest()[:16]


# The native vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``):
# these modes of MODES, three robots, episodes cut at VECTOR_EPISODE_STEPS so that every
# robot is reset by the autoreset (falls end some earlier).
VECTOR_MODES = ("walk", "walk-residual", "walk-lunge", "stand", "kick", "teensize-walk")
VECTOR_NUM_ENVS = 3
VECTOR_STEPS = 300
VECTOR_EPISODE_STEPS = 120


def vector_episode_digest(
    env_id: str,
    kwargs: dict[str, Any],
    seed: int,
    steps: int = VECTOR_STEPS,
    batched: bool | None = None,
) -> str:
    """sha256 (16 hex digits) of ``steps`` random-action steps of the native vector env of
    ``env_id`` (``VECTOR_NUM_ENVS`` robots, autoreset at the next step) from ``seed``: every
    observation, reward, flag and info array (the autoreset rows' included). ``batched`` is
    the vector env's own argument (None: its default at that many robots)."""
    extra = {} if batched is None else {"batched": batched}
    env = gym.make_vec(
        env_id,
        num_envs=VECTOR_NUM_ENVS,
        vectorization_mode="vector_entry_point",
        max_episode_steps=VECTOR_EPISODE_STEPS,
        **extra,
        **kwargs,
    )
    env.action_space.seed(seed)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    _update(h, obs)
    _update(h, info)
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        _update(h, obs)
        _update(h, reward)
        _update(h, (terminated, truncated))
        _update(h, info)
    env.close()
    return h.hexdigest()[:16]


def vector_digests(version: str, batched: bool | None = None) -> dict[str, str]:
    """Every mode of VECTOR_MODES and seed of ``pushbench/<Motion>-<version>``'s vector env."""
    return {
        f"{mode}/{seed}": vector_episode_digest(
            f"pushbench/{MODES[mode][0]}-{version}", MODES[mode][1], seed, batched=batched
        )
        for mode in VECTOR_MODES
        for seed in SEEDS
    }


def digests(version: str) -> dict[str, str]:
    """Every mode and seed of ``pushbench/<Motion>-<version>``: ``{"walk/3": digest, ...}``."""
    return {
        f"{mode}/{seed}": episode_digest(f"pushbench/{motion}-{version}", kwargs, seed)
        for mode, (motion, kwargs) in MODES.items()
        for seed in SEEDS
    }


if __name__ == "__main__":
    import json
    import sys

    args = sys.argv[1:]
    if args and args[0] == "--vector":
        version = args[1] if len(args) > 1 else "v1"
        out = {f"{b}": vector_digests(version, batched=b) for b in (False, True)}
        print(json.dumps(out, indent=1))
    else:
        print(json.dumps(digests(args[0] if args else "v1"), indent=1))
