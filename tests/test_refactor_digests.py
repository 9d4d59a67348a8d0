"""The native vector env gives the same episodes as before the refactors under it.

``VECTOR_DIGESTS`` were computed at commit fd978a4, before the motion engine and
disturbances refactors, with :func:`pushbench.tests.episode_digest.vector_episode_digest`
(three robots of ``gym.make_vec(id, vectorization_mode="vector_entry_point")``, seeded random
actions, the autoreset included). Both of the vector env's paths gave these values there:
the arrays over the robots (``batched=True``) and each robot's own env code (``batched=False``,
the default at three robots). A failure means a refactor changed behaviour: the vector
env's episodes under the frozen ``-v1`` ids (which ``tests/test_env_ids.py`` pins for the
single envs) are no longer what training runs were made with.
"""

from __future__ import annotations

import pytest

import pushbench  # noqa: F401  (registers the ids)
from pushbench.tests.episode_digest import MODES, SEEDS, VECTOR_MODES, vector_episode_digest

VECTOR_DIGESTS: dict[str, str] = {
    "walk/3": "6aef0730dc0dd631",
    "walk/11": "63e8d326795603e3",
    "walk-residual/3": "cfe816e1dc8da024",
    "walk-residual/11": "2914509bc84cb4b1",
    "walk-lunge/3": "87f92712ac15f95d",
    "walk-lunge/11": "2a0f727ba444d68d",
    "stand/3": "00abf5482ab7aed6",
    "stand/11": "d9f7d89f9f505a04",
    "kick/3": "7a4403092ae9fe97",
    "kick/11": "0ee82d277d50765b",
    "teensize-walk/3": "16ae6b0350326fbf",
    "teensize-walk/11": "09696939e1444b1e",
}


def test_every_vector_mode_is_pinned() -> None:
    """Each mode and seed has its pinned value (a mode added without one would go unchecked)."""
    assert set(VECTOR_DIGESTS) == {f"{m}/{s}" for m in VECTOR_MODES for s in SEEDS}


@pytest.mark.parametrize("batched", [False, True], ids=["per-robot", "arrays"])
@pytest.mark.parametrize("mode", VECTOR_MODES)
def test_vector_env_episodes_are_unchanged_by_the_refactors(mode: str, batched: bool) -> None:
    """The vector env's episodes of ``mode`` (HARSH pushes, balls and sensor faults; the
    joint-residual mode with domain randomization; the lunge executor; stand, kick and the
    teen-size robot) on either path are fd978a4's bit for bit. If this failed, a refactor of
    the engine, the disturbances or the vector env changed the dynamics, the sensing, the
    executors, the rewards, the infos or the autoreset."""
    motion, kwargs = MODES[mode]
    for seed in SEEDS:
        got = vector_episode_digest(f"pushbench/{motion}-v1", kwargs, seed, batched=batched)
        assert got == VECTOR_DIGESTS[f"{mode}/{seed}"], f"{mode}/{seed} (batched={batched})"
