"""Gymnasium ids of pushbench: ``import pushbench`` registers them."""

from __future__ import annotations

import gymnasium as gym

ENTRY_POINT = "pushbench.envs.push_env:PushRecoveryEnv"
# gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point"): N robots, one process.
VECTOR_ENTRY_POINT = "pushbench.envs.vector_env:make_vector_env"
ENV_IDS: dict[str, str] = {
    "stand": "pushbench/Stand-v0",
    "walk": "pushbench/Walk-v0",
    "kick": "pushbench/Kick-v0",
}
"""The Gymnasium id of each motion: the one place the ids are spelled."""
# id -> (kwargs, max_episode_steps at the 10 ms control period)
ENV_SPECS: dict[str, tuple[dict, int]] = {
    ENV_IDS["stand"]: ({"motion": "stand"}, 1000),
    ENV_IDS["walk"]: ({"motion": "walk", "command": (0.1, 0.0, 0.0)}, 1000),
    ENV_IDS["kick"]: ({"motion": "kick", "kick_leg": "left"}, 600),
}


def register_envs() -> None:
    """Register every id once (re-importing the package must not warn or fail)."""
    for env_id, (kwargs, steps) in ENV_SPECS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=ENTRY_POINT,
            vector_entry_point=VECTOR_ENTRY_POINT,
            kwargs=kwargs,
            max_episode_steps=steps,
        )
