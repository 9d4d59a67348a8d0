"""What pushbench adds to rl-baselines3-zoo, which trains its agents.

Training is the zoo's own (``python -m rl_zoo3.train --algo ppo --env pushbench/Walk-v1
--gym-packages pushbench --conf-file FILE``): YAML hyperparameters keyed by env id, run folders
``LOG/ALGO/<env>_<n>/``, EvalCallback, VecNormalize statistics, seeds, Optuna tuning.
This module holds the pieces the zoo does not have:

* :class:`TrainingSeeds`, an ``env_wrapper`` of every packaged hyperparameter file: it maps
  whatever seed the zoo resets an env with into the training range (``>=``
  :data:`TRAIN_ENV_SEED_BASE`), so no agent ever trains or picks its best model on an
  evaluation-suite seed, whatever ``--seed`` it was given;
* reading a zoo run back for the benchmark's evaluation: the training record
  (:func:`run_record`: ``<run>/<env>/config.yml`` and ``args.yml``) and the VecNormalize
  statistics (:func:`find_vecnormalize`, :func:`load_obs_normalizer`);
* :func:`zoo_command`, the command line ``pushbench train`` runs (``vec_env="native"``:
  on pushbench's native vector env, :mod:`pushbench.baselines.zoo_native`), and
  :func:`zoo_argv`, that command for the parsed arguments of ``pushbench train`` (which
  ``pushbench bench-train`` builds too).

A zoo run folder, as the zoo writes it:

| file | what |
|---|---|
| ``<env>.zip`` | the final model (``pushbench-Walk-v1.zip``) |
| ``best_model.zip`` | EvalCallback's best (mean eval reward) |
| ``evaluations.npz`` | EvalCallback's record (timesteps, results, ep_lengths, successes) |
| ``<n>.monitor.csv`` | per training episode: reward, length, time, ``is_success`` |
| ``<env>/config.yml`` | the hyperparameters used (``env_kwargs``, ``env_wrapper`` ...) |
| ``<env>/args.yml`` | the command line's arguments (seed, algo, env, n_timesteps ...) |
| ``<env>/command.txt`` | the command that trained it |
| ``<env>/vecnormalize.pkl`` | VecNormalize statistics, when ``normalize`` is on |

(A Monitor file per training env; on the native vector env one VecMonitor ``0.monitor.csv``
holds the episodes of all of them.)
"""

from __future__ import annotations

import os
import pickle
import shlex
import sys
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from pushbench.baselines.zoo_wrappers import apply_env_wrappers, wrapper_entries
from pushbench.envs.suites import MAX_SEED, TRAIN_SEED_START

TRAIN_ENV_SEED_BASE = 2_000_000
"""Training env seeds are ``TRAIN_ENV_SEED_BASE + (zoo seed mod TRAIN_SEED_SPAN)``."""
TRAIN_SEED_SPAN = MAX_SEED - TRAIN_ENV_SEED_BASE
HYPERPARAMS_PACKAGE = "pushbench.baselines"
HYPERPARAMS_DIR = "hyperparams"
CONF_FILES: dict[str, str] = {
    "ppo": "ppo.yml",
    "sac": "sac.yml",
    "td3": "td3.yml",
    "residual-reflex": "ppo_residual_reflex.yml",
    "capture-step": "ppo_capture_step.yml",
    "ppo-joint": "ppo_joint.yml",
}
"""Packaged hyperparameter files (zoo format): an algorithm's, the residual reflex's and the
capture-step action's (PPO with :class:`~pushbench.baselines.residual_reflex.
ResidualReflexWrapper` in its ``residual`` and ``capture`` modes), and the joint residual
agent's (PPO on ``action_mode="joint_residual"``)."""
VECNORMALIZE_FILE = "vecnormalize.pkl"


def training_seed(seed: int) -> int:
    """The env seed actually used for a reset the zoo asked to seed with ``seed``."""
    return TRAIN_ENV_SEED_BASE + int(seed) % TRAIN_SEED_SPAN


class TrainingSeeds(gym.Wrapper):
    """Re-seeds every seeded reset into the training range (see the module docstring);
    an unseeded reset continues the env's own stream, as in Gymnasium."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        if seed is not None:
            seed = training_seed(seed)
            assert TRAIN_SEED_START <= seed <= MAX_SEED
        return self.env.reset(seed=seed, options=options)


UNDISTURBED_WALK_COMMANDS: tuple[tuple[float, float, float], ...] = (
    (0.1, 0.0, 0.0),
    (0.2, 0.0, 0.0),
    (-0.1, 0.0, 0.0),
    (0.0, 0.05, 0.0),
    (0.0, -0.05, 0.0),
    (0.0, 0.0, 0.5),
    (0.0, 0.0, -0.5),
)
"""The walking commands of ``walk-undisturbed-v0`` (commands, not its seeds)."""


class TrainingMix(gym.Wrapper):
    """Each episode a walking command from ``commands`` and, with ``undisturbed_probability``,
    no pushes at all (else the env's own ``disturbances``), drawn from the reset's seed: a
    step agent then also learns when not to step, at every speed it will be judged at.
    Standing or kicking (``pushbench/Stand-v1``, ``Kick-v1``: no command to draw) it mixes
    only the unpushed episodes, so one hyperparameter entry trains every motion.

    It asks the env through its reset options (``{"command": ..., "disturbances": "none"}``,
    see ``envs/episode_options.py``), so the env is never reconfigured behind its back and
    every wrapper around it (the zoo's Monitor among them) stays in the chain; options the
    caller passes win over the mix's. Spaces do not change (the command is part of the
    observation, not of its shape)."""

    def __init__(
        self,
        env: gym.Env,
        commands: Sequence[Sequence[float]] = UNDISTURBED_WALK_COMMANDS,
        undisturbed_probability: float = 0.25,
    ) -> None:
        super().__init__(env)
        from pushbench.envs.robot.open_loop_gait import MOTIONS

        motion = getattr(env.unwrapped, "motion", None)
        if motion not in MOTIONS:
            raise ValueError(
                f"TrainingMix needs a pushbench env (motion one of {MOTIONS}), got motion "
                f"{motion!r}"
            )
        self._walking = motion == "walk"
        if not 0.0 <= undisturbed_probability <= 1.0:
            raise ValueError(
                f"undisturbed_probability must be in [0, 1], got {undisturbed_probability!r}"
            )
        self._commands = [tuple(float(v) for v in c) for c in commands]
        if not self._commands or any(len(c) != 3 for c in self._commands):
            raise ValueError(f"commands must be (vx, vy, yaw) triples, got {commands!r}")
        self._p_none = float(undisturbed_probability)
        self._mix_rng = np.random.default_rng(0)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        if seed is not None:
            self._mix_rng = np.random.default_rng(seed)
        mix: dict[str, Any] = {}
        if self._walking:
            mix["command"] = self._commands[int(self._mix_rng.integers(len(self._commands)))]
        pushed = bool(self._mix_rng.random() >= self._p_none)
        if not pushed:
            mix["disturbances"] = "none"
        return self.env.reset(seed=seed, options={**mix, **(options or {})})


def conf_file(name: str) -> Path:
    """The packaged hyperparameter file ``name`` (a key of :data:`CONF_FILES`)."""
    if name not in CONF_FILES:
        raise ValueError(f"hyperparameter set must be one of {sorted(CONF_FILES)}, got {name!r}")
    path = resources.files(HYPERPARAMS_PACKAGE).joinpath(HYPERPARAMS_DIR, CONF_FILES[name])
    return Path(str(path))


class _ZooLoader(yaml.SafeLoader):
    """SafeLoader that also reads the ``OrderedDict`` tag the zoo's ``yaml.dump`` writes
    (config.yml, args.yml) as a plain dict, without running arbitrary constructors."""


def _ordered_dict(loader: Any, node: Any) -> dict[str, Any]:
    (pairs,) = loader.construct_sequence(node, deep=True)
    return {k: v for k, v in pairs}


_ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
                           _ordered_dict)  # fmt: skip


def read_zoo_yaml(path: Path) -> dict[str, Any]:
    """A zoo ``config.yml`` / ``args.yml`` as a dict (ValueError naming the file if bad)."""
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=_ZooLoader)
    except (OSError, yaml.YAMLError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable zoo record: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a zoo record must be a mapping, got {type(data).__name__}")
    return data


def params_dir(model_path: Path) -> Path | None:
    """The zoo's ``<run>/<env>/`` folder beside a model, or None: a run folder holds one
    sub-folder with ``config.yml``."""
    run = model_path.parent
    found = [p for p in sorted(run.iterdir()) if p.is_dir() and (p / "config.yml").is_file()]
    return found[0] if len(found) == 1 else None


def run_record(model_path: Path) -> dict[str, Any] | None:
    """The zoo run's record beside ``model_path``: ``{"env_kwargs", "hyperparams", "args",
    "command", "env_wrapper"}``, or None when the model is not in a zoo run folder."""
    pdir = params_dir(model_path)
    if pdir is None:
        return None
    hyper = read_zoo_yaml(pdir / "config.yml")
    args = read_zoo_yaml(pdir / "args.yml") if (pdir / "args.yml").is_file() else {}
    cmd = pdir / "command.txt"
    kwargs = args.get("env_kwargs") or hyper.get("env_kwargs") or {}
    if isinstance(kwargs, str):  # the zoo keeps the YAML's string form in config.yml
        raise ValueError(f"{pdir / 'config.yml'}: env_kwargs must be a mapping, got {kwargs!r}")
    return {
        "env_kwargs": dict(kwargs),
        "hyperparams": hyper,
        "args": args,
        "command": cmd.read_text(encoding="utf-8").strip() if cmd.is_file() else None,
        "env_wrapper": hyper.get("env_wrapper"),
    }


def wrapper_kwargs(record: dict[str, Any] | None, class_name: str) -> dict[str, Any] | None:
    """The kwargs the record's ``env_wrapper`` list gives ``class_name`` ({} without any),
    or None when the run did not use that wrapper."""
    if record is None:
        return None
    for name, kwargs in wrapper_entries(record.get("env_wrapper")):
        if name == class_name:
            return kwargs
    return None


def find_vecnormalize(model_path: Path) -> Path | None:
    """The VecNormalize statistics a model was trained with: the zoo's
    ``<run>/<env>/vecnormalize.pkl``, else a ``vecnormalize.pkl`` beside the model or
    ``<stem>_vecnormalize.pkl`` (shipped checkpoints); None when it used none."""
    candidates = [model_path.with_name(f"{model_path.stem}_{VECNORMALIZE_FILE}")]
    pdir = params_dir(model_path) if model_path.parent.is_dir() else None
    if pdir is not None:
        candidates.insert(0, pdir / VECNORMALIZE_FILE)
    candidates.append(model_path.with_name(VECNORMALIZE_FILE))
    return next((c for c in candidates if c.is_file()), None)


def load_obs_normalizer(path: Path) -> Any:
    """The VecNormalize object of ``path`` (observation statistics; it is never updated at
    evaluation), or a ValueError naming the file."""
    try:
        with path.open("rb") as f:
            vn = pickle.load(f)
    except Exception as exc:  # pickle raises many types for a bad file
        raise ValueError(
            f"{path}: not VecNormalize statistics: {type(exc).__name__}: {exc}"
        ) from None
    if not hasattr(vn, "normalize_obs"):
        raise ValueError(f"{path}: not VecNormalize statistics (a {type(vn).__name__})")
    vn.training = False
    return vn


def eval_curve(run: Path) -> dict[str, list[float]]:
    """EvalCallback's record of a run (``evaluations.npz``): timesteps, mean return and
    survival (``is_success``) of each evaluation."""
    import numpy as np

    with np.load(run / "evaluations.npz") as z:
        t, res = z["timesteps"], z["results"]
        succ = z["successes"] if "successes" in z.files else np.empty((0,))
    out = {
        "timesteps": [int(v) for v in t],
        "mean_return": [round(float(v), 2) for v in res.reshape(len(t), -1).mean(axis=1)],
    }
    if succ.size and len(succ) == len(t):
        out["survival"] = [round(float(v), 3) for v in succ.reshape(len(t), -1).mean(axis=1)]
    return out


def _shipped_curve(run: Path) -> dict[str, Any] | None:
    """The run's fixed evaluation (the same episodes each time) if it has one, else the
    EvalCallback's record, else None."""
    from pushbench.baselines.zoo_runs import read_fixed_evaluations

    fixed = read_fixed_evaluations(run)
    if fixed:
        return {
            "kind": "fixed episodes",
            "timesteps": [r["timesteps"] for r in fixed],
            "mean_return": [r["mean_return"] for r in fixed],
            "survival": [r["survival"] for r in fixed],
            "eval_share": fixed[-1]["eval_share"],
        }
    return eval_curve(run) if (run / "evaluations.npz").is_file() else None


def _run_state(run: Path) -> dict[str, Any]:
    """``timesteps_done``, the run's wall time and its segments from its checkpoint record."""
    from pushbench.baselines.zoo_runs import CHECKPOINT_DIR, read_state

    if not (run / CHECKPOINT_DIR).is_dir():
        return {}
    state = read_state(run)
    return {
        "timesteps_done": state["timesteps_done"],
        "wall_time_s": state["wall_time_s"],
        "segments": state["segments"],
    }


def ship(
    model_path: Path, dest: Path, policy: str, wall_time_s: float | None = None, **extra: Any
) -> Path:
    """Copy a zoo run's model to ``dest`` (``.zip``) with its VecNormalize statistics
    (``<stem>_vecnormalize.pkl``) and its training record (``.json``: the command, seed,
    steps, wall time, env kwargs, wrapper settings and the evaluation curve)."""
    import json
    import shutil

    rec = run_record(model_path)
    if rec is None:
        raise ValueError(f"{model_path} is not in an rl-baselines3-zoo run folder")
    dest = dest.with_suffix(".zip")
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(model_path, dest)
    vn = find_vecnormalize(model_path)
    if vn is not None:
        shutil.copyfile(vn, dest.with_name(f"{dest.stem}_{VECNORMALIZE_FILE}"))
    args = rec["args"]
    meta: dict[str, Any] = {
        "policy": policy,
        "algo": args.get("algo"),
        "env_id": args.get("env"),
        "env_kwargs": rec["env_kwargs"],
        "training_command": rec["command"],
        "seed": args.get("seed"),
        "timesteps": args.get("n_timesteps"),
        "wall_time_s": wall_time_s,
        "which": model_path.name,
        "vecnormalize": vn is not None,
        "hyperparams": {k: v for k, v in rec["hyperparams"].items() if k != "env_wrapper"},
        "env_wrapper": rec["env_wrapper"],
        "eval_curve": _shipped_curve(model_path.parent),
        **_run_state(model_path.parent),
        **extra,
    }
    rr = wrapper_kwargs(rec, "ResidualReflexWrapper")
    if rr is not None:
        meta["residual_reflex"] = rr
    dest.with_suffix(".json").write_text(json.dumps(meta, indent=1, default=str) + "\n")
    return dest


VEC_ENVS = ("native", "dummy", "subproc")
"""``--vec-env`` choices: pushbench's native vector env (:mod:`pushbench.baselines.zoo_native`)
and the zoo's own two."""


def zoo_command(
    algo: str,
    env_id: str,
    conf: str | os.PathLike[str],
    seed: int,
    extra: Sequence[str] = (),
    python: str | None = None,
    vec_env: str = "dummy",
) -> list[str]:
    """``python -m rl_zoo3.train ...`` for ``pushbench train`` (the zoo does the rest);
    ``vec_env="native"`` or pushbench's run options in ``extra`` (``--checkpoint-freq``,
    ``--fixed-eval-*``): ``python -m pushbench.baselines.zoo_train ...``, the zoo's trainer
    with them."""
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {vec_env!r}")
    from pushbench.baselines.zoo_runs import RunOptions

    ours = vec_env == "native" or any(arg in RunOptions.FLAGS for arg in extra)
    module = "pushbench.baselines.zoo_train" if ours else "rl_zoo3.train"
    tail = [] if vec_env == "dummy" else ["--vec-env", vec_env]  # dummy: the zoo's default
    return [
        python or sys.executable,
        "-m",
        module,
        "--algo",
        algo,
        "--env",
        env_id,
        "--gym-packages",
        "pushbench",
        "--conf-file",
        os.fspath(conf),
        "--seed",
        str(seed),
        *extra,
        *tail,
    ]


def env_kwargs_args(conf: str | os.PathLike[str], env_id: str) -> list[str]:
    """``--env-kwargs k:v ...`` repeating the file's ``env_kwargs`` of ``env_id`` on the
    zoo's command line. rl_zoo3 2.9 gives its EvalCallback env the file's env_kwargs only
    when the command line has ``--env-kwargs`` (else the env's defaults: for ``sac.yml`` an
    env of another observation shape, and no ``step_cost`` in the evaluation rewards)."""
    data = yaml.safe_load(Path(conf).read_text(encoding="utf-8")) or {}
    kwargs = (data.get(env_id) or {}).get("env_kwargs") or {}
    if not isinstance(kwargs, dict):
        raise ValueError(f"{conf}: {env_id}.env_kwargs must be a mapping, got {kwargs!r}")
    if not kwargs:
        return []
    return ["--env-kwargs", *(f"{k}:{v!r}" for k, v in kwargs.items())]


def format_command(argv: Sequence[str]) -> str:
    return shlex.join(argv)


__all__ = [
    "CONF_FILES",
    "TRAIN_ENV_SEED_BASE",
    "VEC_ENVS",
    "TrainingSeeds",
    "apply_env_wrappers",
    "conf_file",
    "env_kwargs_args",
    "find_vecnormalize",
    "load_obs_normalizer",
    "read_zoo_yaml",
    "run_record",
    "ship",
    "training_seed",
    "wrapper_entries",
    "wrapper_kwargs",
    "zoo_command",
]
