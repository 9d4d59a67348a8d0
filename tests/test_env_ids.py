"""The frozen ids: ``-v1`` is pushbench 0.7's ``-v0`` bit for bit and stays so; ``-v0`` warns.

``V1_DIGESTS`` were computed from pushbench 0.7.0's ``-v0`` ids (commit f2c8927, the last
release before the ids were frozen) with :mod:`pushbench.tests.episode_digest`. If this test
fails, the behaviour under a frozen id changed: register the change as ``-v2`` instead (or,
after a MuJoCo upgrade that moves the physics, say so in CHANGELOG.md).
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest

import pushbench  # noqa: F401  (registers the ids)
from pushbench.envs.registration import (
    ENV_IDS,
    ENV_SPECS,
    LEGACY_ENV_IDS,
    UnstableEnvIdWarning,
)
from pushbench.tests.episode_digest import MODES, SEEDS, episode_digest

V1_DIGESTS: dict[str, str] = {
    "walk/3": "30023d7e280ae1aa",
    "walk/11": "92c497893df560c8",
    "walk-default/3": "af562481a7842d47",
    "walk-default/11": "c609ab5281dec1ab",
    "walk-none/3": "af562481a7842d47",
    "walk-none/11": "d4e683217ae413f5",
    "walk-residual/3": "a7d0b5e0fd3184c0",
    "walk-residual/11": "1876ec9196608f0b",
    "walk-unfiltered/3": "0f582454c6ae372e",
    "walk-unfiltered/11": "f27f60acf0f3ddca",
    "walk-lunge/3": "a2517916d9be28ab",
    "walk-lunge/11": "4f8d26f273d3a772",
    "stand/3": "273264fac39a707e",
    "stand/11": "860de22cc51942b5",
    "kick/3": "4b37667600cd1046",
    "kick/11": "d46573d365d5042e",
    "teensize-walk/3": "9bc7f0170ccebe09",
    "teensize-walk/11": "4d86ee0e8e0c0aa3",
}


@pytest.mark.parametrize("mode", sorted(MODES))
def test_v1_is_frozen_at_pushbench_0_7(mode: str) -> None:
    """Every mode of ``-v1`` still gives pushbench 0.7's episodes; a change here would make
    every published figure and every agent trained on ``-v1`` stale."""
    motion, kwargs = MODES[mode]
    for seed in SEEDS:
        got = episode_digest(f"pushbench/{motion}-v1", kwargs, seed)
        assert got == V1_DIGESTS[f"{mode}/{seed}"], f"{mode}/{seed} changed under -v1"


@pytest.mark.parametrize("legacy_id", sorted(LEGACY_ENV_IDS))
def test_v0_is_v1_and_warns(legacy_id: str) -> None:
    """A ``-v0`` id is its ``-v1`` env (same episode) and warns naming the ``-v1`` id; a silent
    ``-v0`` would let users publish figures under an id whose behaviour changed."""
    new_id = LEGACY_ENV_IDS[legacy_id]
    motion = new_id.split("/")[1].split("-")[0]
    mode = {"Walk": "walk", "Stand": "stand", "Kick": "kick"}[motion]
    kwargs = MODES[mode][1]
    with pytest.warns(UnstableEnvIdWarning, match=new_id):
        old = episode_digest(legacy_id, kwargs, SEEDS[0], steps=200)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableEnvIdWarning)
        new = episode_digest(new_id, kwargs, SEEDS[0], steps=200)
    assert old == new
    assert ENV_SPECS[legacy_id] == ENV_SPECS[new_id]


@pytest.mark.parametrize("legacy_id", sorted(LEGACY_ENV_IDS))
def test_v0_vector_entry_point_warns(legacy_id: str) -> None:
    """The native vector env of a ``-v0`` id warns too (it is the other door to the same env)."""
    with pytest.warns(UnstableEnvIdWarning, match=LEGACY_ENV_IDS[legacy_id]):
        env = gym.make_vec(legacy_id, num_envs=2, vectorization_mode="vector_entry_point")
    env.close()


def test_current_ids_are_v1_and_do_not_warn() -> None:
    """The ids the package hands out (suites, training, evaluation) are the frozen ones."""
    assert sorted(ENV_IDS.values()) == [
        "pushbench/Kick-v1",
        "pushbench/Stand-v1",
        "pushbench/Walk-v1",
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableEnvIdWarning)
        for env_id in ENV_IDS.values():
            gym.make(env_id).close()
