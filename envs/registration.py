"""Gymnasium ids of pushbench: ``import pushbench`` registers them.

The ``-v1`` ids are frozen under Gymnasium's rule: any change to the dynamics, the defaults,
the observation, the action or the reward registers a new id (``-v2``) and leaves ``-v1`` as
it is. The ``-v0`` ids are the same envs under the names pushbench 0.1–0.7 used; their
behaviour changed across those releases, so making one warns (:class:`UnstableEnvIdWarning`)
and names its ``-v1``.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym

# The ids and their specs live in a leaf module (the vector env reads them too); they are
# re-exported here, their public home.
from pushbench.envs.env_ids import ENV_IDS as ENV_IDS
from pushbench.envs.env_ids import ENV_SPECS as ENV_SPECS
from pushbench.envs.env_ids import LEGACY_ENV_IDS as LEGACY_ENV_IDS

ENTRY_POINT = "pushbench.envs.push_env:PushRecoveryEnv"
# gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point"): N robots, one process.
VECTOR_ENTRY_POINT = "pushbench.envs.vector_env:make_vector_env"


class UnstableEnvIdWarning(UserWarning):
    """A ``-v0`` id was made: its behaviour changed across pushbench 0.1–0.7."""


def _warn_legacy(legacy_id: str) -> None:
    new = LEGACY_ENV_IDS[legacy_id]
    warnings.warn(
        f"{legacy_id} is pushbench's unstable 0.x id (its behaviour changed across 0.1-0.7: "
        f"capture steps, the ankle strategy, the default pushes); today it is the same env "
        f"as {new}, which is frozen: use {new}",
        UnstableEnvIdWarning,
        stacklevel=4,
    )


def _make_legacy(legacy_id: str, kwargs: dict[str, Any]) -> gym.Env:
    from pushbench.envs.push_env import PushRecoveryEnv

    _warn_legacy(legacy_id)
    return PushRecoveryEnv(**kwargs)


def _make_legacy_vector(legacy_id: str, kwargs: dict[str, Any]) -> gym.vector.VectorEnv:
    from pushbench.envs.vector_env import make_vector_env

    _warn_legacy(legacy_id)
    return make_vector_env(**kwargs)


# Entry points of the -v0 ids (Gymnasium names an entry point "module:attribute").
def make_stand_v0(**kwargs: Any) -> gym.Env:
    return _make_legacy("pushbench/Stand-v0", kwargs)


def make_walk_v0(**kwargs: Any) -> gym.Env:
    return _make_legacy("pushbench/Walk-v0", kwargs)


def make_kick_v0(**kwargs: Any) -> gym.Env:
    return _make_legacy("pushbench/Kick-v0", kwargs)


def make_stand_v0_vector(**kwargs: Any) -> gym.vector.VectorEnv:
    return _make_legacy_vector("pushbench/Stand-v0", kwargs)


def make_walk_v0_vector(**kwargs: Any) -> gym.vector.VectorEnv:
    return _make_legacy_vector("pushbench/Walk-v0", kwargs)


def make_kick_v0_vector(**kwargs: Any) -> gym.vector.VectorEnv:
    return _make_legacy_vector("pushbench/Kick-v0", kwargs)


def _entry_points(env_id: str) -> tuple[str, str]:
    if env_id not in LEGACY_ENV_IDS:
        return ENTRY_POINT, VECTOR_ENTRY_POINT
    name = env_id.split("/")[1].replace("-", "_").lower()  # "Walk-v0" -> "walk_v0"
    return f"{__name__}:make_{name}", f"{__name__}:make_{name}_vector"


def register_envs() -> None:
    """Register every id once (re-importing the package must not warn or fail)."""
    for env_id, (kwargs, steps) in ENV_SPECS.items():
        if env_id in gym.registry:
            continue
        entry_point, vector_entry_point = _entry_points(env_id)
        gym.register(
            id=env_id,
            entry_point=entry_point,
            vector_entry_point=vector_entry_point,
            kwargs=kwargs,
            max_episode_steps=steps,
        )
