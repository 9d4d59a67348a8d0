"""The Gymnasium ids of pushbench and their specs: data, importing nothing of pushbench.

:mod:`pushbench.envs.registration` registers them (and re-exports these names, their public
home); :mod:`pushbench.envs.vector_env` reads the time limits, without importing the
registration (which imports it, for the ``-v0`` vector entry points).
"""

from __future__ import annotations

ENV_IDS: dict[str, str] = {
    "stand": "pushbench/Stand-v1",
    "walk": "pushbench/Walk-v1",
    "kick": "pushbench/Kick-v1",
}
"""The current Gymnasium id of each motion: the one place the ids are spelled."""
LEGACY_ENV_IDS: dict[str, str] = {
    "pushbench/Stand-v0": ENV_IDS["stand"],
    "pushbench/Walk-v0": ENV_IDS["walk"],
    "pushbench/Kick-v0": ENV_IDS["kick"],
}
"""Each unstable 0.x id and the frozen id that is the same env today."""
_MOTION_SPECS: dict[str, tuple[dict, int]] = {
    "stand": ({"motion": "stand"}, 1000),
    "walk": ({"motion": "walk", "command": (0.1, 0.0, 0.0)}, 1000),
    "kick": ({"motion": "kick", "kick_leg": "left"}, 600),
}
_V1_SPECS = {ENV_IDS[motion]: spec for motion, spec in _MOTION_SPECS.items()}
ENV_SPECS: dict[str, tuple[dict, int]] = {
    **_V1_SPECS,
    **{old: _V1_SPECS[new] for old, new in LEGACY_ENV_IDS.items()},
}
"""Every registered id -> (kwargs, max_episode_steps at the 10 ms control period)."""
