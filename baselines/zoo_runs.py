"""Training runs that survive interruption and a learning curve worth reading.

Two callbacks and a mixin for the zoo's :class:`ExperimentManager`, used by
``python -m pushbench.baselines.zoo_train`` (and ``pushbench train``):

* :class:`RunCheckpoint` (``--checkpoint-freq N``): every N env steps the run's latest state
  replaces ``<run>/checkpoint/``: ``model.zip``, ``<env>/vecnormalize.pkl`` (the zoo's layout,
  so ``-i`` would find it too) and ``state.json`` (steps done, wall time over every segment
  of the run, the command). It is small (a PPO 64x64 policy: about 150 kB), so an unfinished
  run's checkpoint can be committed and continued on another machine.
* :class:`FixedEpisodeEval` (``--fixed-eval-freq N``): every N env steps the deterministic
  policy runs the same training-split episodes (the first ``--fixed-eval-episodes`` of
  ``train-push-v0`` of the env's motion, or with ``--fixed-eval-pushes boundary`` as many
  fixed draws of the boundary pushes: the same pushes, seeds and robot each time, through
  the run's own wrappers and its VecNormalize statistics of that moment), so the curve's
  changes are the policy's, not the draw of 5 random episodes. One line per evaluation goes
  to ``<run>/fixed_evaluations.jsonl`` (survival, mean return, each episode, the evaluation's
  own wall time and the training's, so its share of the run is on record).
* ``--resume RUN``: the run continues from ``RUN/checkpoint/`` into the same folder, with
  the same arguments (``RUN/<env>/args.yml``) and ``reset_num_timesteps=False``: its step
  count, wall time, Monitor files (appended) and fixed-evaluation curve carry on. The
  rollout in progress when the checkpoint was written and the envs' states are not saved, so
  a resumed run is the same run, not the same bits as one that was never stopped.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

CHECKPOINT_DIR = "checkpoint"
STATE_FILE = "state.json"
MODEL_FILE = "model.zip"
FIXED_EVAL_FILE = "fixed_evaluations.jsonl"
FIXED_EVAL_SUITE = "train-push-v0"
# Wrappers that change which episode a reset is (its seed, its command, its pushes): the
# fixed evaluation leaves them out, so that its episodes are the ones it names.
EPISODE_WRAPPERS = ("pushbench.baselines.zoo.TrainingSeeds", "pushbench.baselines.zoo.TrainingMix")


def read_state(run: str | os.PathLike[str]) -> dict[str, Any]:
    """``RUN/checkpoint/state.json``; ValueError naming the run when it has none."""
    path = Path(run) / CHECKPOINT_DIR / STATE_FILE
    if not path.is_file():
        raise ValueError(f"--resume {os.fspath(run)!r}: no {CHECKPOINT_DIR}/{STATE_FILE} there")
    return json.loads(path.read_text(encoding="utf-8"))


class RunCheckpoint(BaseCallback):
    """Write the run's latest state to ``<run>/checkpoint/`` every ``every`` env steps and
    at the end (atomically: a kill mid-write leaves the previous checkpoint whole)."""

    def __init__(
        self,
        run_dir: str | os.PathLike[str],
        env_name: str,
        every: int,
        target_timesteps: int,
        command: str,
        previous: dict[str, Any] | None = None,
    ) -> None:
        super().__init__()
        if every < 1:
            raise ValueError(f"--checkpoint-freq must be >= 1, got {every}")
        self.run_dir = Path(run_dir)
        self.env_name = env_name
        self.every = every
        self.target_timesteps = target_timesteps
        self.command = command
        self.previous = previous or {}
        self._start = time.perf_counter()
        self._last = 0

    def wall_time_s(self) -> float:
        """Wall time of the whole run: earlier segments plus this one."""
        return float(self.previous.get("wall_time_s", 0.0)) + time.perf_counter() - self._start

    def _on_training_start(self) -> None:
        self._last = self.num_timesteps

    def _on_step(self) -> bool:
        if self.num_timesteps - self._last >= self.every:
            self.save()
        return True

    def _on_training_end(self) -> None:
        self.save()

    def save(self) -> None:
        self._last = self.num_timesteps
        tmp = self.run_dir / f".{CHECKPOINT_DIR}.tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        (tmp / self.env_name).mkdir(parents=True)
        self.model.save(tmp / MODEL_FILE)
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            vec_normalize.save(os.fspath(tmp / self.env_name / "vecnormalize.pkl"))
        segments = [*self.previous.get("segments", []), self.command]
        state = {
            "timesteps_done": int(self.num_timesteps),
            "target_timesteps": int(self.target_timesteps),
            "finished": bool(self.num_timesteps >= self.target_timesteps),
            "wall_time_s": round(self.wall_time_s(), 1),
            "segments": segments,
        }
        (tmp / STATE_FILE).write_text(json.dumps(state, indent=1) + "\n", encoding="utf-8")
        final = self.run_dir / CHECKPOINT_DIR
        old = self.run_dir / f".{CHECKPOINT_DIR}.old"
        shutil.rmtree(old, ignore_errors=True)
        if final.exists():
            final.rename(old)
        tmp.rename(final)
        shutil.rmtree(old, ignore_errors=True)


FIXED_EVAL_SETS = ("train-push", "boundary")
BOUNDARY_EVAL_SEED = 3_500_000  # fixed "boundary" episodes: seeds from here (training range)


def fixed_episode_specs(
    env_id: str, n: int, env_kwargs: dict[str, Any], pushes: str = "train-push"
) -> list[Any]:
    """The fixed evaluation episodes: ``"train-push"``, the first ``n`` episodes of
    :data:`FIXED_EVAL_SUITE` of ``env_id``'s motion; ``"boundary"``, ``n`` schedules of
    :data:`~pushbench.envs.disturbances.events.BOUNDARY_PUSHES` drawn once from the seeds
    :data:`BOUNDARY_EVAL_SEED` + i (10 s each, the env's own command)."""
    from pushbench.baselines.evaluation.protocol import EpisodeSpec
    from pushbench.envs.registration import ENV_SPECS
    from pushbench.envs.suites import load_suite

    if n < 1:
        raise ValueError(f"--fixed-eval-episodes must be >= 1, got {n}")
    if pushes not in FIXED_EVAL_SETS:
        raise ValueError(f"--fixed-eval-pushes must be one of {FIXED_EVAL_SETS}, got {pushes!r}")
    spec_kwargs = ENV_SPECS[env_id][0]
    motion = spec_kwargs["motion"]
    # The episode fixes its own pushes and command; the run's other env kwargs apply.
    env_kwargs = {
        k: v
        for k, v in env_kwargs.items()
        if k not in ("disturbances", "command", "kick_leg", "motion", "max_episode_steps")
    }
    if pushes == "boundary":
        from pushbench.envs.disturbances.events import BOUNDARY_PUSHES, event_to_dict
        from pushbench.envs.disturbances.manager import draw_schedule

        out = []
        for i in range(n):
            seed = BOUNDARY_EVAL_SEED + i
            events = draw_schedule(
                BOUNDARY_PUSHES, 10.0, np.random.default_rng(seed), walking=motion == "walk"
            )
            out.append(
                EpisodeSpec(
                    motion=motion,
                    command=tuple(spec_kwargs.get("command", (0.0, 0.0, 0.0))),
                    kick_leg=spec_kwargs.get("kick_leg"),
                    seed=seed,
                    events=tuple(event_to_dict(e) for e in events),
                    duration_s=10.0,
                    policy="no-reflex",
                    env_kwargs=dict(env_kwargs),
                )
            )
        return out
    suite = load_suite(FIXED_EVAL_SUITE)
    picked = [i for i, ep in enumerate(suite.episodes) if ep.motion == motion][:n]
    if len(picked) < n:
        raise ValueError(
            f"--fixed-eval-episodes: {FIXED_EVAL_SUITE} has {len(picked)} {motion} episodes, "
            f"asked for {n}"
        )
    return [EpisodeSpec.from_suite(suite, i, "no-reflex", env_kwargs=env_kwargs) for i in picked]


def eval_wrapper(env_wrapper: Any) -> Callable[[gym.Env], gym.Env] | None:
    """The run's ``env_wrapper`` chain without :data:`EPISODE_WRAPPERS` (a fixed episode
    keeps its own seed, command and pushes), as the zoo builds it. The zoo is not imported
    (its import patches gymnasium's TimeLimit for the whole process)."""
    from pushbench.baselines.zoo_wrappers import apply_env_wrappers

    entries = env_wrapper if isinstance(env_wrapper, list) else [env_wrapper]
    kept = [
        e
        for e in entries
        if e is not None and (e if isinstance(e, str) else next(iter(e))) not in EPISODE_WRAPPERS
    ]
    if not kept:
        return None
    return lambda env: apply_env_wrappers(env, kept)


class FixedEpisodeEval(BaseCallback):
    """Every ``every`` env steps, the deterministic policy on the same fixed episodes."""

    def __init__(
        self,
        specs: Sequence[Any],
        wrap: Callable[[gym.Env], gym.Env] | None,
        every: int,
        run_dir: str | os.PathLike[str],
        clock: Callable[[], float],
    ) -> None:
        super().__init__()
        if every < 1:
            raise ValueError(f"--fixed-eval-freq must be >= 1, got {every}")
        self.specs = list(specs)
        self.wrap = wrap
        self.every = every
        self.path = Path(run_dir) / FIXED_EVAL_FILE
        self.clock = clock  # the run's wall time so far (all segments)
        self._next = every
        self._eval_wall_s = 0.0

    def _on_training_start(self) -> None:
        done = (
            [json.loads(x) for x in self.path.read_text().splitlines()]
            if self.path.is_file()
            else []
        )
        self._eval_wall_s = sum(r["eval_wall_s"] for r in done)
        last = max((r["timesteps"] for r in done), default=0)
        self._next = (max(last, self.num_timesteps) // self.every + 1) * self.every
        if not done and self.num_timesteps == 0:
            self.evaluate()  # the curve starts at the untrained policy

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self.evaluate()
            self._next = (self.num_timesteps // self.every + 1) * self.every
        return True

    def run_episode(self, spec: Any) -> dict[str, Any]:
        from pushbench.baselines.evaluation.protocol import make_env

        env = make_env(spec)
        if self.wrap is not None:
            env = self.wrap(env)
        normalizer = self.model.get_vec_normalize_env()
        obs, _ = env.reset(seed=spec.seed)
        total, steps, terminated, truncated = 0.0, 0, False, False
        while not (terminated or truncated):
            x = obs[None] if normalizer is None else normalizer.normalize_obs(obs[None])
            action, _ = self.model.predict(x, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action[0])
            total += float(reward)
            steps += 1
        env.close()
        return {"return": round(total, 4), "steps": steps, "survived": not terminated}

    def evaluate(self) -> None:
        t0 = time.perf_counter()
        episodes = [self.run_episode(s) for s in self.specs]
        took = time.perf_counter() - t0
        self._eval_wall_s += took
        wall = self.clock()
        rec = {
            "timesteps": int(self.num_timesteps),
            "survival": float(np.mean([e["survived"] for e in episodes])),
            "mean_return": round(float(np.mean([e["return"] for e in episodes])), 4),
            "episodes": episodes,
            "eval_wall_s": round(took, 2),
            "run_wall_s": round(wall, 1),
            "eval_share": round(self._eval_wall_s / max(wall, 1e-9), 4),
        }
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(json.dumps(rec) + "\n")
        print(
            f"fixed eval @ {rec['timesteps']}: survival {rec['survival']:.3f}, "
            f"return {rec['mean_return']:.1f} ({took:.1f} s, {rec['eval_share']:.1%} of the run)",
            flush=True,
        )


def read_fixed_evaluations(run: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The fixed-evaluation curve of a run, in order (empty when it has none)."""
    path = Path(run) / FIXED_EVAL_FILE
    if not path.is_file():
        return []
    return [json.loads(x) for x in path.read_text(encoding="utf-8").splitlines() if x.strip()]


class RunOptions:
    """pushbench's own training flags, taken off the zoo's command line."""

    FLAGS = (
        "--checkpoint-freq",
        "--fixed-eval-freq",
        "--fixed-eval-episodes",
        "--fixed-eval-pushes",
        "--resume",
    )
    TEXT_FLAGS = ("--resume", "--fixed-eval-pushes")

    def __init__(self) -> None:
        self.checkpoint_freq = 0
        self.fixed_eval_freq = 0
        self.fixed_eval_episodes = 16
        self.fixed_eval_pushes = "train-push"
        self.resume: str | None = None

    @classmethod
    def take(cls, argv: Sequence[str]) -> tuple[list[str], RunOptions]:
        """(``argv`` without pushbench's flags, the flags)."""
        opts, out, args = cls(), [], list(argv)
        i = 0
        while i < len(args):
            flag = args[i]
            if flag in cls.FLAGS:
                if i + 1 >= len(args):
                    raise ValueError(f"{flag} needs a value")
                value = args[i + 1]
                if flag in cls.TEXT_FLAGS:
                    setattr(opts, flag[2:].replace("-", "_"), value)
                else:
                    try:
                        number = int(value)
                    except ValueError:
                        raise ValueError(f"{flag} must be an integer, got {value!r}") from None
                    if number < 1:
                        raise ValueError(f"{flag} must be >= 1, got {value!r}")
                    setattr(opts, flag[2:].replace("-", "_"), number)
                i += 2
                continue
            out.append(flag)
            i += 1
        return out, opts


def resume_argv(run: str | os.PathLike[str]) -> list[str]:
    """The command line that started ``run`` (``<run>/command.txt``) pointing at its
    checkpoint: ``-i RUN/checkpoint/model.zip``."""
    run = Path(run)
    read_state(run)
    cmd_file = run / "command.txt"
    if not cmd_file.is_file():
        raise ValueError(f"--resume {os.fspath(run)!r}: no command.txt (the run's command line)")
    argv = json.loads(cmd_file.read_text(encoding="utf-8"))
    return [*argv, "-i", os.fspath(run / CHECKPOINT_DIR / MODEL_FILE)]


def with_run_options(base: type, opts: RunOptions, argv: Sequence[str]) -> type:
    """``base`` (an ExperimentManager class) with pushbench's checkpoints, fixed evaluation
    and resume."""

    class RunManager(base):  # type: ignore[misc, valid-type]
        def __init__(self, args: Any, *pos: Any, **kwargs: Any) -> None:
            super().__init__(args, *pos, **kwargs)
            self._state: dict[str, Any] | None = None
            if opts.resume is not None:
                self._state = read_state(opts.resume)
                self.save_path = os.fspath(Path(opts.resume))
                self.params_path = f"{self.save_path}/{self.env_name}"
            self._checkpoint: RunCheckpoint | None = None

        def create_log_folder(self) -> None:
            super().create_log_folder()
            cmd = Path(self.save_path) / "command.txt"
            if opts.resume is None:
                cmd.write_text(json.dumps(list(argv)) + "\n", encoding="utf-8")

        def create_callbacks(self) -> None:
            super().create_callbacks()
            command = " ".join(["python -m pushbench.baselines.zoo_train", *argv])
            start = time.perf_counter()
            previous = self._state or {}
            checkpoint = RunCheckpoint(
                self.save_path,
                self.env_name,
                opts.checkpoint_freq or 10**12,
                self.n_timesteps,
                command,
                previous,
            )
            if opts.checkpoint_freq or opts.resume:
                self._checkpoint = checkpoint
                self.callbacks.append(checkpoint)
            if opts.fixed_eval_freq:
                specs = fixed_episode_specs(
                    self.env_name.gym_id,
                    opts.fixed_eval_episodes,
                    self.env_kwargs,
                    opts.fixed_eval_pushes,
                )
                wrap = eval_wrapper(self._hyperparams_env_wrapper)
                clock = (
                    checkpoint.wall_time_s
                    if self._checkpoint
                    else (lambda: time.perf_counter() - start)
                )
                self.callbacks.append(
                    FixedEpisodeEval(specs, wrap, opts.fixed_eval_freq, self.save_path, clock)
                )

        def _preprocess_hyperparams(self, hyperparams: dict[str, Any]) -> Any:
            self._hyperparams_env_wrapper = hyperparams.get("env_wrapper")
            out = super()._preprocess_hyperparams(hyperparams)
            if opts.resume is not None:  # append to the run's Monitor files
                self.monitor_kwargs = {**self.monitor_kwargs, "override_existing": False}
            return out

        def learn(self, model: Any) -> None:
            try:
                self._learn(model)
            finally:
                if self._checkpoint is not None:
                    self._checkpoint.save()

        def _learn(self, model: Any) -> None:
            if self._state is None:
                return super().learn(model)
            remaining = int(self._state["target_timesteps"]) - int(model.num_timesteps)
            if remaining <= 0:
                print(f"--resume: the run is finished ({model.num_timesteps} steps)", flush=True)
                return None
            kwargs: dict[str, Any] = {"callback": self.callbacks, "reset_num_timesteps": False}
            try:
                model.learn(remaining, **kwargs)
            except KeyboardInterrupt:
                pass
            finally:
                model.env.close()
            return None

    return RunManager


__all__ = [
    "CHECKPOINT_DIR",
    "FIXED_EVAL_FILE",
    "FixedEpisodeEval",
    "RunCheckpoint",
    "RunOptions",
    "read_fixed_evaluations",
    "read_state",
    "resume_argv",
    "with_run_options",
]
