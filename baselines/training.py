"""Train Stable-Baselines3 agents on pushbench envs, in the manner of rl-baselines3-zoo.

Hyperparameters live in ``baselines/hyperparams/<algo>.yml``, keyed by env id, with a
``default`` entry that every env inherits key by key (an env's entry overrides single keys,
so a file stays short). Keys the runner reads itself (everything else goes to the
algorithm's constructor, and an unknown one is an error naming it):

| key | meaning |
|---|---|
| ``policy`` | SB3 policy class name (``MlpPolicy``) |
| ``n_timesteps`` | training budget when ``--timesteps`` is not given |
| ``n_envs`` | parallel envs (``SubprocVecEnv`` when > 1, ``DummyVecEnv`` for 1; or all in |
| | one process: ``train(vec_env="native")``, ``pushbench train --vec-env native``) |
| ``normalize`` | ``false``, ``true`` or VecNormalize kwargs (``{norm_reward: false}``) |
| ``env_kwargs`` | env kwargs (the command line's ``--env-kwargs`` override them) |
| ``eval_freq`` / ``n_eval_episodes`` | EvalCallback period (total timesteps) and size |
| ``save_freq`` | CheckpointCallback period (total timesteps) |
| ``noise_type`` / ``noise_std`` | action noise for SAC/TD3 (``normal`` or ``ornstein-uhlenbeck``) |

``learning_rate`` may be ``lin_<value>`` (linear decay to 0, as in the zoo) and
``policy_kwargs`` a mapping (``activation_fn`` by name: ``tanh``, ``relu``, ``elu``).

A run goes to ``<log_dir>/<algo>/<env id with "/" as "-">_<n>/`` (``n`` the next free
integer) and holds:

| file | what |
|---|---|
| ``config.yml`` | resolved hyperparameters, env kwargs, seeds, versions, command line; |
| | after training also wall time and timesteps |
| ``model.zip`` | the final model |
| ``best_model.zip`` | EvalCallback's best (mean eval reward) |
| ``evaluations.npz`` | EvalCallback's record (timesteps, results, ep_lengths, successes) |
| ``checkpoints/rl_model_<steps>_steps.zip`` | CheckpointCallback (+ VecNormalize ``.pkl``) |
| ``vecnormalize.pkl`` | VecNormalize statistics, when ``normalize`` is on |
| ``monitor/<rank>.monitor.csv`` | per training episode: reward, length, time, ``is_success`` |
| ``progress.csv`` | SB3's logger (CSV, always) |
| ``events.out.tfevents.*`` | SB3's logger (TensorBoard, when ``tensorboard`` is installed) |

Seeds. Every seed used here is a training seed (``>= TRAIN_SEED_START``, see
:mod:`pushbench.envs.suites`), so no agent ever trains or selects its best model on an
evaluation-suite episode. Training env ``i`` starts from ``TRAIN_ENV_SEED_BASE + 1000 *
seed + i`` and keeps its own RNG stream across resets. The evaluation env is the training
env itself (same kwargs, so ``disturbances="random"``: pushes drawn from the training
distribution, :class:`~pushbench.envs.disturbance_events.RandomPushes`) re-seeded with
``EVAL_ENV_SEED`` before *every* evaluation, so each point of the learning curve scores the
same episodes and the curve measures the agent, not the luck of the draw.

``is_success`` in the monitor files and ``evaluations.npz`` means *survived the episode*
(no fall, no physics divergence), so the learning curve can show a survival rate.
"""

from __future__ import annotations

import ast
import contextlib
import functools
import importlib.util
import inspect
import json
import math
import os
import platform
import re
import shlex
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from pushbench.baselines.extras import install_hint
from pushbench.envs.registration import ENV_SPECS
from pushbench.envs.suites import MAX_SEED, TRAIN_SEED_START

ALGOS: tuple[str, ...] = ("ppo", "sac", "td3")
OFF_POLICY: frozenset[str] = frozenset({"sac", "td3"})
HYPERPARAMS_PACKAGE = "pushbench.baselines"
HYPERPARAMS_DIR = "hyperparams"
TRAIN_ENV_SEED_BASE = 2_000_000
"""Training env ``i`` of run seed ``s`` starts from ``TRAIN_ENV_SEED_BASE + 1000*s + i``."""
EVAL_ENV_SEED = 1_500_000
"""The EvalCallback env is re-seeded with this before every evaluation (fixed episodes)."""
MAX_RUN_SEED = 999_999
MAX_N_ENVS = 1000
RUNNER_KEYS: frozenset[str] = frozenset(
    {
        "policy",
        "n_timesteps",
        "n_envs",
        "normalize",
        "env_kwargs",
        "eval_freq",
        "n_eval_episodes",
        "save_freq",
        "noise_type",
        "noise_std",
    }
)
DEFAULTS: dict[str, Any] = {
    "policy": "MlpPolicy",
    "n_timesteps": 100_000,
    "n_envs": 1,
    "normalize": False,
    "env_kwargs": {},
    "eval_freq": 20_000,
    "n_eval_episodes": 5,
    "save_freq": 50_000,
}
"""What a key means when neither ``default`` nor the env's entry sets it."""
NOISE_TYPES: tuple[str, ...] = ("normal", "ornstein-uhlenbeck")
ACTIVATIONS: tuple[str, ...] = ("tanh", "relu", "elu", "leaky_relu", "silu", "gelu")
MODEL_FILE = "model.zip"
BEST_MODEL_FILE = "best_model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
CONFIG_FILE = "config.yml"
EVALUATIONS_FILE = "evaluations.npz"
MONITOR_DIR = "monitor"
CHECKPOINT_DIR = "checkpoints"
_RUN_DIR = re.compile(r"^(?P<env>.+)_(?P<n>[0-9]+)$")


# ----------------------------------------------------------------------------- config
def _yaml() -> Any:
    try:
        import yaml
    except ImportError:
        raise ValueError(
            f"training reads YAML hyperparameter files and needs PyYAML: {install_hint('rl')}"
        ) from None
    return yaml


def hyperparams_file(algo: str) -> Any:
    """The packaged ``hyperparams/<algo>.yml`` (a Traversable: it works from a wheel)."""
    check_algo(algo)
    return resources.files(HYPERPARAMS_PACKAGE).joinpath(HYPERPARAMS_DIR, f"{algo}.yml")


def check_algo(algo: str) -> None:
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")


def check_env_id(env_id: str) -> None:
    if env_id not in ENV_SPECS:
        raise ValueError(f"env must be one of {sorted(ENV_SPECS)}, got {env_id!r}")


def load_hyperparams(
    algo: str, env_id: str, path: str | os.PathLike[str] | None = None
) -> dict[str, Any]:
    """``default`` merged with the ``env_id`` entry of the algo's file (or ``path``).

    ``env_kwargs`` merge one level deeper (an env entry adds kwargs to the default's).
    """
    check_algo(algo)
    source = hyperparams_file(algo) if path is None else Path(path)
    label = str(path) if path is not None else f"hyperparams/{algo}.yml"
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"hyperparameter file {label!r} does not exist") from None
    yaml = _yaml()
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"{label}: not valid YAML: {exc}") from None
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise ValueError(f"{label}: must map env ids (and 'default') to mappings of keys")
    out: dict[str, Any] = {**DEFAULTS, "env_kwargs": {}}
    for key in ("default", env_id):
        entry = dict(data.get(key) or {})
        kwargs = entry.pop("env_kwargs", None) or {}
        if not isinstance(kwargs, dict):
            raise ValueError(f"{label}: {key}.env_kwargs must be a mapping, got {kwargs!r}")
        out.update(entry)
        out["env_kwargs"] = {**out["env_kwargs"], **kwargs}
    return out


def parse_value(text: str) -> Any:
    """A command-line value: a Python literal (number, tuple, list, bool, None) or a string.

    ``action_mode=joint_residual`` is the string, ``command=(0.2,0,0)`` the tuple,
    ``fall_penalty=5`` the int: what a user types means what it looks like.
    """
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        return text


def format_value(value: Any) -> str:
    """The inverse of :func:`parse_value`: a string that parses back to ``value``."""
    if isinstance(value, str) and parse_value(value) == value:
        return value
    if isinstance(value, list):
        value = tuple(value)  # config lists came from tuples; the env takes either
    return repr(value)


def parse_key_values(items: Sequence[str], what: str = "--env-kwargs") -> dict[str, Any]:
    """``["key=value", ...]`` -> dict, or a ValueError naming the bad item."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise ValueError(f"{what}: expected key=value with a Python name as key, got {item!r}")
        if key in out:
            raise ValueError(f"{what}: {key!r} given twice ({item!r})")
        out[key] = parse_value(value.strip())
    return out


def _jsonable(value: Any, where: str) -> Any:
    """Tuples as lists, numpy scalars as Python: what config.yml and the runner record."""
    try:
        return json.loads(json.dumps(value, default=_np_default))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where} must be plain data (numbers, strings, lists): {exc}") from None


def _np_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{obj!r} is not JSON data")


def run_dir_name(env_id: str) -> str:
    return env_id.replace("/", "-")


def next_run_dir(log_dir: str | os.PathLike[str], algo: str, env_id: str) -> Path:
    """Create and return ``log_dir/algo/<env>_<n>`` with the next free ``n`` (from 1).

    ``mkdir`` without ``exist_ok`` makes two concurrent runs take different numbers.
    """
    parent = Path(log_dir) / algo
    parent.mkdir(parents=True, exist_ok=True)
    stem = run_dir_name(env_id)
    taken = [
        int(m["n"])
        for p in parent.iterdir()
        if (m := _RUN_DIR.match(p.name)) is not None and m["env"] == stem
    ]
    n = max(taken, default=0) + 1
    while True:
        path = parent / f"{stem}_{n}"
        try:
            path.mkdir()
        except FileExistsError:
            n += 1
            continue
        return path


def versions() -> dict[str, str]:
    """Versions that decide whether a run can be reproduced."""
    import mujoco

    import pushbench

    out = {"python": platform.python_version(), "pushbench": pushbench.__version__}
    out["numpy"] = np.__version__
    out["gymnasium"] = gym.__version__
    out["mujoco"] = str(mujoco.__version__)
    for name in ("stable_baselines3", "torch"):
        try:
            out[name] = str(__import__(name).__version__)
        except ImportError:  # pragma: no cover - training needs both
            out[name] = "missing"
    return out


def tensorboard_available() -> bool:
    return importlib.util.find_spec("tensorboard") is not None


def _rich_available() -> bool:
    return importlib.util.find_spec("rich") is not None and importlib.util.find_spec("tqdm")


# ----------------------------------------------------------------------------- envs
class SurvivalInfo(gym.Wrapper):
    """Puts ``info["is_success"] = survived`` on the last step of an episode.

    SB3's Monitor and EvalCallback already record ``is_success``; giving it the meaning
    "no fall" turns their success rate into the benchmark's survival rate for free.
    """

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            info["is_success"] = not (info.get("fallen") or info.get("physics_diverged"))
        return obs, reward, terminated, truncated, info


def make_train_env(env_id: str, **env_kwargs: Any) -> gym.Env:
    """One training env (top level, so SubprocVecEnv workers can unpickle it by name)."""
    import pushbench  # noqa: F401  (registers the ids in a fresh worker process)

    return SurvivalInfo(gym.make(env_id, **env_kwargs))


def check_env_kwargs(env_id: str, env_kwargs: Mapping[str, Any]) -> None:
    """Build the env once so a bad kwarg fails before a run folder exists."""
    try:
        env = make_train_env(env_id, **env_kwargs)
    except TypeError as exc:
        raise ValueError(f"--env-kwargs {dict(env_kwargs)!r} for {env_id}: {exc}") from None
    env.close()


VEC_ENVS: tuple[str, ...] = ("subproc", "native")
"""``subproc``: SB3's SubprocVecEnv of ``gym.make`` envs (DummyVecEnv for one);
``native``: pushbench's native vector env in this process (same episodes, bit for bit)."""


def _vec_env(
    env_id: str,
    env_kwargs: Mapping[str, Any],
    n_envs: int,
    seed: int,
    monitor_dir: Path | None,
    kind: str = "subproc",
    threads: int = 1,
) -> Any:
    if kind == "native":
        return _native_vec_env(env_id, env_kwargs, n_envs, seed, monitor_dir, threads)
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    return make_vec_env(
        functools.partial(make_train_env, env_id),
        n_envs=n_envs,
        seed=seed,
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
        env_kwargs=dict(env_kwargs),
        vec_env_cls=SubprocVecEnv if n_envs > 1 else DummyVecEnv,
        monitor_kwargs={"info_keywords": ("is_success",)},
    )


def _native_vec_env(
    env_id: str,
    env_kwargs: Mapping[str, Any],
    n_envs: int,
    seed: int,
    monitor_dir: Path | None,
    threads: int,
) -> Any:
    """The N robots in this process behind SB3's VecEnv interface, monitored as one file
    (``monitor/native.monitor.csv``), seeded ``seed + i`` as ``make_vec_env`` seeds."""
    from stable_baselines3.common.vec_env import VecMonitor

    from pushbench.baselines.sb3_vec_env import NativeSb3VecEnv

    venv = gym.make_vec(
        env_id,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        num_threads=threads,
        autoreset_mode="same_step",
        **dict(env_kwargs),
    )
    env = NativeSb3VecEnv(venv)
    env.seed(seed)
    filename = None
    if monitor_dir is not None:
        monitor_dir.mkdir(parents=True, exist_ok=True)
        filename = str(monitor_dir / "native")
    return VecMonitor(env, filename=filename, info_keywords=("is_success",))


# ----------------------------------------------------------------------------- algorithm
def _positive_int(name: str, value: Any, low: int = 1, high: int | None = None) -> int:
    ok = isinstance(value, int) and not isinstance(value, bool) and value >= low
    ok = ok and (high is None or value <= high)
    if not ok:
        rng = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(f"{name} must be an int {rng}, got {value!r}")
    return int(value)


def linear_schedule(initial: float) -> Callable[[float], float]:
    """The zoo's ``lin_<x>``: ``progress_remaining`` (1 -> 0) times the initial value."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def _learning_rate(value: Any) -> Any:
    if isinstance(value, str):
        m = re.fullmatch(r"lin_([0-9.eE+-]+)", value)
        if m is None:
            raise ValueError(f"learning_rate must be a number or 'lin_<number>', got {value!r}")
        return linear_schedule(float(m[1]))
    if not (isinstance(value, int | float) and not isinstance(value, bool) and value > 0):
        raise ValueError(f"learning_rate must be a number > 0, got {value!r}")
    return float(value)


def _policy_kwargs(value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ValueError(f"policy_kwargs must be a mapping, got {value!r}")
    out = dict(value)
    if "activation_fn" in out:
        import torch.nn as nn

        names = {
            "tanh": nn.Tanh,
            "relu": nn.ReLU,
            "elu": nn.ELU,
            "leaky_relu": nn.LeakyReLU,
            "silu": nn.SiLU,
            "gelu": nn.GELU,
        }
        name = out["activation_fn"]
        if name not in names:
            raise ValueError(
                f"policy_kwargs.activation_fn must be one of {ACTIVATIONS}, got {name!r}"
            )
        out["activation_fn"] = names[name]
    return out


def algorithm_kwargs(algo: str, hyper: Mapping[str, Any], n_actions: int) -> dict[str, Any]:
    """The constructor kwargs of the SB3 class: hyperparameters minus the runner's keys.

    Unknown keys fail here, naming the key and the algorithm, rather than deep in SB3.
    """
    import stable_baselines3

    cls = getattr(stable_baselines3, algo.upper())
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    out: dict[str, Any] = {}
    for key, value in hyper.items():
        if key in RUNNER_KEYS:
            continue
        if key not in allowed:
            raise ValueError(
                f"hyperparameter {key!r} is not an argument of {algo.upper()} "
                f"(runner keys: {sorted(RUNNER_KEYS)})"
            )
        if key == "learning_rate":
            value = _learning_rate(value)
        elif key == "policy_kwargs":
            value = _policy_kwargs(value)
        elif key == "train_freq" and isinstance(value, list):
            value = tuple(value)
        out[key] = value
    noise = hyper.get("noise_type")
    if noise is not None:
        if algo not in OFF_POLICY:
            raise ValueError(f"noise_type is for off-policy algorithms {sorted(OFF_POLICY)}")
        std = hyper.get("noise_std", 0.1)
        if not (isinstance(std, int | float) and std >= 0 and math.isfinite(std)):
            raise ValueError(f"noise_std must be a finite number >= 0, got {std!r}")
        from stable_baselines3.common.noise import (
            NormalActionNoise,
            OrnsteinUhlenbeckActionNoise,
        )

        mean, sigma = np.zeros(n_actions), float(std) * np.ones(n_actions)
        if noise == "normal":
            out["action_noise"] = NormalActionNoise(mean, sigma)
        elif noise == "ornstein-uhlenbeck":
            out["action_noise"] = OrnsteinUhlenbeckActionNoise(mean, sigma)
        else:
            raise ValueError(f"noise_type must be one of {NOISE_TYPES}, got {noise!r}")
    return out


def _normalize_kwargs(value: Any) -> dict[str, Any] | None:
    """``normalize`` as VecNormalize kwargs, or None when off."""
    if value is False or value is None:
        return None
    if value is True:
        return {}
    if isinstance(value, dict):
        allowed = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
        bad = sorted(set(value) - allowed)
        if bad:
            raise ValueError(
                f"normalize: unknown VecNormalize keys {bad}; allowed {sorted(allowed)}"
            )
        return dict(value)
    raise ValueError(f"normalize must be true, false or VecNormalize kwargs, got {value!r}")


# ----------------------------------------------------------------------------- callbacks
def _callbacks() -> tuple[type, type]:
    """Callback classes built on SB3's (imported lazily: SB3 is the ``rl`` extra)."""
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    class SeededEvalCallback(EvalCallback):
        """EvalCallback that re-seeds its env before every evaluation (fixed episodes)."""

        def __init__(self, *args: Any, eval_seed: int, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.eval_seed = eval_seed

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(self.eval_seed)
            return super()._on_step()

    class TqdmProgress(BaseCallback):
        """A plain-tqdm progress bar: SB3's own needs ``rich`` as well."""

        def _on_training_start(self) -> None:
            from tqdm import tqdm

            total = self.locals["total_timesteps"] - self.model.num_timesteps
            self.pbar = tqdm(total=total, unit="step", desc="training")

        def _on_step(self) -> bool:
            self.pbar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.pbar.close()

    return SeededEvalCallback, TqdmProgress


# ----------------------------------------------------------------------------- training
@dataclass(frozen=True)
class TrainResult:
    """Where a run's files are, and what it cost."""

    run_dir: Path
    model_path: Path
    best_model_path: Path | None
    vecnormalize_path: Path | None
    config: Mapping[str, Any] = field(repr=False)
    wall_time_s: float = 0.0
    timesteps: int = 0


def equivalent_command(
    algo: str,
    env_id: str,
    env_kwargs: Mapping[str, Any],
    seed: int,
    timesteps: int,
    n_envs: int,
    log_dir: str,
    eval_freq: int,
    hyper_overrides: Mapping[str, Any],
    vec_env: str = "subproc",
    vec_threads: int = 1,
) -> str:
    """The ``pushbench train`` line that repeats this run (recorded in config.yml)."""
    parts = ["pushbench", "train", "--algo", algo, "--env", env_id]
    if env_kwargs:
        parts += ["--env-kwargs", *(f"{k}={format_value(v)}" for k, v in env_kwargs.items())]
    if hyper_overrides:
        parts += ["--hyperparams", *(f"{k}={format_value(v)}" for k, v in hyper_overrides.items())]
    parts += ["--seed", str(seed), "--timesteps", str(timesteps), "--n-envs", str(n_envs)]
    parts += ["--log-dir", log_dir, "--eval-freq", str(eval_freq)]
    if vec_env != "subproc":
        parts += ["--vec-env", vec_env, "--vec-threads", str(vec_threads)]
    return shlex.join(parts)


def _write_config(path: Path, config: Mapping[str, Any]) -> None:
    yaml = _yaml()
    tmp = path.with_suffix(".tmp")
    tmp.write_text(
        "# pushbench training run: resolved configuration (written by pushbench train)\n"
        + yaml.safe_dump(dict(config), sort_keys=False),
        encoding="utf-8",
    )
    os.replace(tmp, path)


def train(
    algo: str,
    env_id: str = "pushbench/Walk-v0",
    env_kwargs: Mapping[str, Any] | None = None,
    seed: int = 0,
    timesteps: int | None = None,
    n_envs: int | None = None,
    log_dir: str | os.PathLike[str] = "logs",
    eval_freq: int | None = None,
    n_eval_episodes: int | None = None,
    save_freq: int | None = None,
    progress: bool = True,
    hyperparams: Mapping[str, Any] | None = None,
    hyperparams_path: str | os.PathLike[str] | None = None,
    verbose: int = 0,
    vec_env: str = "subproc",
    vec_threads: int = 1,
) -> TrainResult:
    """Train ``algo`` on ``env_id`` into a fresh run folder; see the module docstring.

    Arguments left ``None`` come from the hyperparameter file; ``hyperparams`` overrides
    single keys of it (tests use this for a tiny replay buffer). ``eval_freq=0`` turns the
    EvalCallback off (then there is no ``best_model.zip``). ``vec_env`` picks the training
    envs' vectorization (:data:`VEC_ENVS`); ``vec_threads`` the physics threads of the native
    one.
    """
    check_algo(algo)
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {vec_env!r}")
    vec_threads = _positive_int("vec_threads", vec_threads, 1, 256)
    check_env_id(env_id)
    hyper = load_hyperparams(algo, env_id, hyperparams_path)
    overrides = dict(hyperparams or {})
    hyper.update({k: v for k, v in overrides.items() if k != "env_kwargs"})
    kwargs = {**hyper["env_kwargs"], **overrides.get("env_kwargs", {}), **dict(env_kwargs or {})}
    kwargs = _jsonable(kwargs, "env_kwargs")
    seed = _positive_int("seed", seed, 0, MAX_RUN_SEED)
    timesteps = _positive_int("timesteps", hyper["n_timesteps"] if timesteps is None else timesteps)
    n_envs = _positive_int("n_envs", hyper["n_envs"] if n_envs is None else n_envs, 1, MAX_N_ENVS)
    eval_freq = _positive_int(
        "eval_freq", hyper["eval_freq"] if eval_freq is None else eval_freq, 0
    )
    n_eval = _positive_int(
        "n_eval_episodes", hyper["n_eval_episodes"] if n_eval_episodes is None else n_eval_episodes
    )
    save_freq = _positive_int(
        "save_freq", hyper["save_freq"] if save_freq is None else save_freq, 0
    )
    norm = _normalize_kwargs(hyper["normalize"])
    hyper.update(
        n_timesteps=timesteps,
        n_envs=n_envs,
        eval_freq=eval_freq,
        n_eval_episodes=n_eval,
        save_freq=save_freq,
    )
    check_env_kwargs(env_id, kwargs)
    probe = make_train_env(env_id, **kwargs)
    n_actions = int(np.prod(probe.action_space.shape))
    probe.close()
    algo_kwargs = algorithm_kwargs(algo, hyper, n_actions)  # validate before any folder

    import stable_baselines3
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecNormalize

    run_dir = next_run_dir(log_dir, algo, env_id)
    formats = ["csv"] + (["tensorboard"] if tensorboard_available() else [])
    if verbose:
        formats.append("stdout")
    train_seed = TRAIN_ENV_SEED_BASE + 1000 * seed
    assert train_seed + n_envs <= MAX_SEED and train_seed >= TRAIN_SEED_START
    config: dict[str, Any] = {
        "algo": algo,
        "env_id": env_id,
        "env_kwargs": kwargs,
        "seed": seed,
        "n_timesteps": timesteps,
        "n_envs": n_envs,
        "vec_env": (
            f"native ({vec_threads} physics threads)"
            if vec_env == "native"
            else ("SubprocVecEnv" if n_envs > 1 else "DummyVecEnv")
        ),
        "normalize": hyper["normalize"],
        "hyperparams": _jsonable(
            {k: v for k, v in hyper.items() if k not in ("env_kwargs",)}, "hyperparams"
        ),
        "hyperparams_file": str(hyperparams_path or f"baselines/hyperparams/{algo}.yml"),
        "hyperparams_overrides": _jsonable(overrides, "hyperparams"),
        "seeds": {
            "model": seed,
            "train_envs": f"{train_seed}..{train_seed + n_envs - 1} (env i: {train_seed} + i)",
            "eval_env": EVAL_ENV_SEED,
        },
        "eval": {
            "freq": eval_freq,
            "n_episodes": n_eval,
            "env": "the training env (same kwargs; disturbances drawn from the training "
            "distribution), re-seeded before every evaluation",
        },
        "save_freq": save_freq,
        "logger": formats,
        "command": equivalent_command(
            algo,
            env_id,
            _jsonable(dict(env_kwargs or {}), "env_kwargs"),
            seed,
            timesteps,
            n_envs,
            os.fspath(log_dir),
            eval_freq,
            overrides,
            vec_env,
            vec_threads,
        ),
        "versions": versions(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    _write_config(run_dir / CONFIG_FILE, config)

    env = _vec_env(env_id, kwargs, n_envs, train_seed, run_dir / MONITOR_DIR, vec_env, vec_threads)
    eval_env = None
    try:
        if norm is not None:
            env = VecNormalize(env, **norm)
        cls = getattr(stable_baselines3, algo.upper())
        model = cls(hyper["policy"], env, seed=seed, verbose=verbose, device="cpu", **algo_kwargs)
        env.seed(train_seed)  # the model's set_random_seed re-seeded the envs with `seed`
        model.set_logger(configure(str(run_dir), formats))
        SeededEvalCallback, TqdmProgress = _callbacks()
        callbacks: list[Any] = []
        if eval_freq > 0:
            eval_env = _vec_env(env_id, kwargs, 1, EVAL_ENV_SEED, None)
            if norm is not None:
                eval_env = VecNormalize(eval_env, training=False, norm_reward=False, **{
                    k: v for k, v in norm.items() if k not in ("norm_reward",)
                })  # fmt: skip
            callbacks.append(
                SeededEvalCallback(
                    eval_env,
                    eval_seed=EVAL_ENV_SEED,
                    n_eval_episodes=n_eval,
                    eval_freq=max(eval_freq // n_envs, 1),
                    log_path=str(run_dir),
                    best_model_save_path=str(run_dir),
                    deterministic=True,
                    verbose=verbose,
                )
            )
        if save_freq > 0:
            callbacks.append(
                CheckpointCallback(
                    save_freq=max(save_freq // n_envs, 1),
                    save_path=str(run_dir / CHECKPOINT_DIR),
                    name_prefix="rl_model",
                    save_vecnormalize=norm is not None,
                )
            )
        use_sb3_bar = progress and bool(_rich_available())
        if progress and not use_sb3_bar:
            callbacks.append(TqdmProgress())
        t0 = time.perf_counter()
        interrupted = False
        with warnings.catch_warnings():
            # SubprocVecEnv for training, DummyVecEnv for the one eval env: intended.
            warnings.filterwarnings("ignore", message="Training and eval env are not of the same")
            try:
                model.learn(
                    total_timesteps=timesteps,
                    callback=CallbackList(callbacks),
                    progress_bar=use_sb3_bar,
                )
            except KeyboardInterrupt:  # keep what was learnt, like the zoo
                interrupted = True
        wall = time.perf_counter() - t0
        model_path = run_dir / MODEL_FILE
        model.save(model_path)
        vn_path = None
        if norm is not None:
            vn_path = run_dir / VECNORMALIZE_FILE
            env.save(str(vn_path))
        best = run_dir / BEST_MODEL_FILE
        config.update(
            {
                "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                "interrupted": interrupted,
                "timesteps_done": int(model.num_timesteps),
                "train_time_s": round(wall, 3),
            }
        )
        _write_config(run_dir / CONFIG_FILE, config)
        if interrupted:
            raise KeyboardInterrupt
        return TrainResult(
            run_dir=run_dir,
            model_path=model_path,
            best_model_path=best if best.exists() else None,
            vecnormalize_path=vn_path,
            config=config,
            wall_time_s=wall,
            timesteps=int(model.num_timesteps),
        )
    finally:
        for e in (env, eval_env):
            if e is not None:
                with contextlib.suppress(Exception):
                    e.close()


__all__ = [
    "ALGOS",
    "EVAL_ENV_SEED",
    "TRAIN_ENV_SEED_BASE",
    "SurvivalInfo",
    "TrainResult",
    "load_hyperparams",
    "make_train_env",
    "next_run_dir",
    "parse_key_values",
    "parse_value",
    "train",
]
