"""Stable-Baselines3's ``VecEnv`` interface over pushbench's native vector env.

``NativeSb3VecEnv(PushVectorEnv(...))`` steps N robots in one process and hands SB3 what
its ``DummyVecEnv`` of ``gym.make`` envs would: per-env info dicts (the sub-env's own info
plus ``TimeLimit.truncated``, and at an episode's end ``terminal_observation`` and
``is_success`` = survived, as the env's own info has it), the reset observation in place of
the last one, and seeds ``seed + i`` at the next reset after :meth:`seed` (each through
``seed_map`` when one is given: the zoo's :class:`~pushbench.baselines.zoo.TrainingSeeds` is
:func:`~pushbench.baselines.zoo.training_seed`; ``pushbench train`` trains on it through
:mod:`pushbench.baselines.zoo_native`). Episode statistics come from SB3's ``VecMonitor``
around it, which sums an
episode's return in float32 (SB3's ``Monitor`` of a single env sums float64), so the logged
returns may differ from a SubprocVecEnv run's in the 7th digit; what the algorithm sees
(observations, float32 rewards, dones, terminal observations) is identical.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from pushbench.envs.vector_env import PushVectorEnv


class NativeSb3VecEnv(VecEnv):
    """SB3 ``VecEnv`` over a :class:`PushVectorEnv` built with ``autoreset_mode="same_step"``;
    ``seed_map`` maps each seed of a seeded reset (None: the seeds as they are)."""

    def __init__(self, venv: PushVectorEnv, seed_map: Callable[[int], int] | None = None) -> None:
        if not isinstance(venv, PushVectorEnv):
            raise TypeError(f"venv must be a PushVectorEnv, got {type(venv).__name__}")
        if venv.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                f"venv must be built with autoreset_mode='same_step' (SB3 resets on the "
                f"ending step), got {venv.autoreset_mode.name.lower()}"
            )
        if seed_map is not None and not callable(seed_map):
            raise TypeError(f"seed_map must be callable or None, got {type(seed_map).__name__}")
        self.venv = venv
        self.seed_map = seed_map
        self.spec = getattr(venv, "spec", None)  # VecMonitor's csv header names spec.id
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds: list[int | None] | None = None
        if any(s is not None for s in self._seeds):
            mapped = self.seed_map or (lambda s: s)
            seeds = [None if s is None else mapped(s) for s in self._seeds]
        obs, _ = self.venv.reset(seed=seeds)
        self.reset_infos = [dict(info) for info in self.venv.sub_infos]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise ValueError("step_wait() without step_async(actions)")
        # SB3 wants each env's own info dict: the vector env's stacked one is not built.
        obs, rewards, terminated, truncated, final_obs = self.venv.step_unstacked(self._actions)
        self._actions = None
        dones = terminated | truncated
        infos = [dict(info) for info in self.venv.step_infos]
        for i, info in enumerate(infos):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if dones[i]:
                assert final_obs is not None  # same_step autoreset (checked at __init__)
                info["terminal_observation"] = final_obs[i]
                info["is_success"] = not (info.get("fallen") or info.get("physics_diverged"))
        for i in np.flatnonzero(dones):
            self.reset_infos[i] = dict(self.venv.sub_infos[i])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def _targets(self, indices: int | Iterable[int] | None) -> list[Any]:
        return [self.venv.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: int | Iterable[int] | None = None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._targets(indices)]

    def set_attr(
        self, attr_name: str, value: Any, indices: int | Iterable[int] | None = None
    ) -> None:
        for env in self._targets(indices):
            setattr(env, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: int | Iterable[int] | None = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        return [
            getattr(env, method_name)(*method_args, **method_kwargs)
            for env in self._targets(indices)
        ]

    def env_is_wrapped(
        self, wrapper_class: type, indices: int | Iterable[int] | None = None
    ) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        raise NotImplementedError("the native vector env does not render")
