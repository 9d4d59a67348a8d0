"""The zoo's training and evaluation envs as pushbench's native vector env (``--vec-env native``).

rl-baselines3-zoo builds its envs with SB3's ``make_vec_env``: a ``DummyVecEnv``
(``--vec-env dummy``) or ``SubprocVecEnv`` of ``gym.make`` envs, each inside ``Monitor`` and
the YAML's ``env_wrapper``. With ``--vec-env native`` (:mod:`pushbench.baselines.zoo_train`;
``pushbench train --vec-env native``, not the default: at the packaged files' 1-2 envs it is
the slower, see ``pushbench bench-train``) each of those VecEnvs is instead one
:class:`~pushbench.envs.vector_env.PushVectorEnv` of the same kwargs (N robots in one
process, sub-env ``i`` bit-identical to ``gym.make`` reset with ``seed + i``) behind
:class:`~pushbench.baselines.sb3_vec_env.NativeSb3VecEnv`, with

* SB3's ``VecMonitor`` where each env had a ``Monitor``: one ``0.monitor.csv`` in the run
  folder holds the episodes of all N training envs, in the order they ended (the YAML's
  ``info_keywords`` too); its returns are float32 sums, so they may differ from ``Monitor``'s
  float64 sums in the 7th digit (the same for EvalCallback's ``evaluations.npz`` returns);
* ``TrainingSeeds`` as the adapter's ``seed_map``: every seed the zoo resets with, the
  EvalCallback env's too, goes through :func:`~pushbench.baselines.zoo.training_seed`;
* everything after the env as the zoo has it: ``vec_env_wrapper``, VecNormalize and its
  statistics, frame stacking, EvalCallback, checkpoints, run folders.

It is valid for the pushbench ids with an ``env_wrapper`` of ``TrainingSeeds`` alone or none
(``ppo.yml``, ``sac.yml``, ``td3.yml``). ``ResidualReflexWrapper`` (``ppo_residual_reflex.yml``,
``ppo_capture_step.yml``) is a ``gym.Wrapper`` of one env: it appends that env's reflex
features to its observation and maps each action through that env's own reflex state, and the
native env steps its robots without per-env wrappers; those configs keep the ``DummyVecEnv``
path (:func:`native_refusal` says why; nothing emulates the wrapper).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import yaml

from pushbench.baselines.zoo import training_seed, wrapper_entries
from pushbench.envs.registration import ENV_SPECS

if TYPE_CHECKING:  # SB3 is the rl extra: imported when an env is built
    from stable_baselines3.common.vec_env import VecEnv

NATIVE_WRAPPERS = ("TrainingSeeds",)
"""The ``env_wrapper`` entries the native path reproduces (as a seed map)."""
MONITOR_FILE = "0"
"""VecMonitor's file in the run folder (``0.monitor.csv``, where a Monitor wrote env 0's)."""


def native_refusal(env_id: str, env_wrapper: Any) -> str | None:
    """Why ``env_id`` with this ``env_wrapper`` cannot train on the native env, or None."""
    if env_id not in ENV_SPECS:
        return f"the native vector env is pushbench's ({sorted(ENV_SPECS)}), not {env_id!r}"
    others = [name for name, _ in wrapper_entries(env_wrapper) if name not in NATIVE_WRAPPERS]
    if others:
        return (
            f"env_wrapper {others} wraps each single env (gym.Wrapper) and the native vector "
            f"env has no per-env wrappers (only {list(NATIVE_WRAPPERS)} is reproduced, as a "
            "seed map); train this config with --vec-env dummy"
        )
    return None


def conf_native_refusal(conf: str | os.PathLike[str], env_id: str) -> str | None:
    """:func:`native_refusal` for ``env_id``'s entry of the hyperparameter file ``conf``."""
    data = yaml.safe_load(Path(conf).read_text(encoding="utf-8")) or {}
    entry = data.get(env_id)
    if not isinstance(entry, dict):
        return f"{conf} has no entry for {env_id!r}"
    return native_refusal(env_id, entry.get("env_wrapper"))


def seeds_only_conf(conf: str | os.PathLike[str], out: Path) -> Path:
    """``conf`` with every entry's ``env_wrapper`` cut to ``TrainingSeeds`` (written to
    ``out``): a file the native env can run, for comparing its path with the DummyVecEnv's on
    the same PPO (``ppo.yml``'s ``TrainingMix`` wraps each single env)."""
    data = yaml.safe_load(Path(conf).read_text(encoding="utf-8")) or {}
    for entry in data.values():
        if isinstance(entry, dict):
            entry["env_wrapper"] = ["pushbench.baselines.zoo.TrainingSeeds"]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(data), encoding="utf-8")
    return out


def seed_map_of(env_wrapper: Any) -> Callable[[int], int] | None:
    """The seed map reproducing ``env_wrapper``'s TrainingSeeds (None without it)."""
    names = [name for name, _ in wrapper_entries(env_wrapper)]
    return training_seed if "TrainingSeeds" in names else None


def native_vec_env(
    env_fns: Sequence[Callable[[], gym.Env]],
    *,
    env_id: str,
    env_kwargs: dict[str, Any] | None = None,
    monitor_dir: str | None = None,
    monitor_kwargs: dict[str, Any] | None = None,
    seed_map: Callable[[int], int] | None = None,
) -> VecEnv:
    """A ``vec_env_cls`` for SB3's ``make_vec_env``: ``VecMonitor(NativeSb3VecEnv(...))`` of
    ``len(env_fns)`` robots. The ``env_fns`` (``gym.make`` inside Monitor and the wrappers)
    are never called: their env is what each sub-env is, built from ``env_kwargs``."""
    from stable_baselines3.common.vec_env import VecMonitor

    from pushbench.baselines.sb3_vec_env import NativeSb3VecEnv

    if not env_fns:
        raise ValueError("env_fns must hold at least one env (num_envs >= 1)")
    monitor_kwargs = dict(monitor_kwargs or {})
    unknown = sorted(set(monitor_kwargs) - {"info_keywords"})
    if unknown:
        raise ValueError(
            f"monitor_kwargs {unknown} have no VecMonitor equivalent (it takes info_keywords "
            "only); train with --vec-env dummy"
        )
    venv = gym.make_vec(
        env_id,
        num_envs=len(env_fns),
        vectorization_mode="vector_entry_point",
        autoreset_mode="same_step",
        **(env_kwargs or {}),
    )
    filename = None
    if monitor_dir is not None:
        os.makedirs(monitor_dir, exist_ok=True)
        filename = os.path.join(monitor_dir, MONITOR_FILE)
    return VecMonitor(
        NativeSb3VecEnv(venv, seed_map=seed_map),
        filename=filename,
        info_keywords=tuple(monitor_kwargs.get("info_keywords", ())),
    )


__all__ = [
    "NATIVE_WRAPPERS",
    "conf_native_refusal",
    "native_refusal",
    "native_vec_env",
    "seed_map_of",
]
