"""``python -m pushbench.baselines.zoo_train``: ``python -m rl_zoo3.train`` with one more
``--vec-env`` choice, ``native`` (:mod:`pushbench.baselines.zoo_native`).

Every argument is the zoo's; ``--vec-env dummy|subproc`` (or none) runs the zoo unchanged.
With ``--vec-env native`` the zoo's :class:`ExperimentManager` is replaced by
:class:`NativeExperimentManager`, which builds the training and EvalCallback envs as the
native vector env and records ``vec_env: native`` in ``args.yml`` (the zoo's parser sees
``dummy``; ``command.txt`` keeps the command as typed). A config whose ``env_wrapper`` the
native env cannot run stops with a ValueError naming it, before anything trains.

pushbench's own flags (:mod:`pushbench.baselines.zoo_runs`): ``--checkpoint-freq N`` (the
run's latest state in ``<run>/checkpoint/``), ``--fixed-eval-freq N`` and
``--fixed-eval-episodes K`` (the same K training-split episodes every N steps), and
``--resume RUN`` (alone: continue RUN from its checkpoint, into the same folder).
"""

from __future__ import annotations

import sys
from typing import Any

from rl_zoo3.exp_manager import ExperimentManager
from stable_baselines3.common.vec_env import VecEnv

from pushbench.baselines.zoo_native import native_refusal, native_vec_env, seed_map_of

NATIVE = "native"


class NativeExperimentManager(ExperimentManager):
    """The zoo's experiment with its envs made by :func:`~pushbench.baselines.zoo_native.
    native_vec_env` (through the zoo's own ``create_envs``: VecNormalize, frame stacking
    and the rest stay the zoo's)."""

    def __init__(self, args: Any, *pos: Any, **kwargs: Any) -> None:
        super().__init__(args, *pos, **kwargs)
        if args is not None:
            args.vec_env = NATIVE  # args.yml: what trained
        self._seed_map: Any = None

    def _preprocess_hyperparams(self, hyperparams: dict[str, Any]) -> Any:
        wrapper = hyperparams.get("env_wrapper")
        reason = native_refusal(self.env_name.gym_id, wrapper)
        if reason is not None:
            raise ValueError(f"--vec-env native: {reason}")
        self._seed_map = seed_map_of(wrapper)
        return super()._preprocess_hyperparams(hyperparams)

    def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> VecEnv:
        # make_vec_env calls vec_env_class(env_fns, **vec_env_kwargs), then seeds it.
        self.vec_env_class = native_vec_env  # type: ignore[assignment]
        self.vec_env_kwargs = {
            "env_id": self.env_name.gym_id,
            "env_kwargs": self.eval_env_kwargs if eval_env else self.env_kwargs,
            "monitor_dir": None if eval_env or no_log else self.save_path,  # as the zoo's
            "monitor_kwargs": self.monitor_kwargs,
            "seed_map": self._seed_map,
        }
        return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)


def take_native(argv: list[str]) -> tuple[list[str], bool]:
    """``argv`` with ``--vec-env native`` turned into the zoo's ``--vec-env dummy``, and
    whether it was there."""
    out, native = list(argv), False
    for i, arg in enumerate(out):
        if arg == "--vec-env" and i + 1 < len(out) and out[i + 1] == NATIVE:
            out[i + 1], native = "dummy", True
        elif arg == f"--vec-env={NATIVE}":
            out[i], native = "--vec-env=dummy", True
    return out, native


def _stop_on_sigterm() -> None:
    """SIGTERM (a job's time limit, a machine going down) stops training as Ctrl-C does:
    the zoo saves the model and the run's checkpoint is written before the process ends."""
    import signal

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)


def main(argv: list[str] | None = None) -> None:
    import rl_zoo3.train as zoo_train

    from pushbench.baselines.zoo_runs import RunOptions, resume_argv, with_run_options

    given = list(sys.argv[1:] if argv is None else argv)
    try:
        rest, opts = RunOptions.take(given)
        if opts.resume is not None:
            if rest:
                raise ValueError(f"--resume takes the run's own arguments, got more: {rest}")
            rest, opts_again = RunOptions.take(resume_argv(opts.resume))
            opts_again.resume = opts.resume
            opts = opts_again
            given = [*resume_argv(opts.resume), "--resume", opts.resume]
    except ValueError as exc:
        raise SystemExit(f"pushbench.baselines.zoo_train: {exc}") from None
    _stop_on_sigterm()
    args, native = take_native(rest)
    manager = NativeExperimentManager if native else ExperimentManager
    zoo_train.ExperimentManager = with_run_options(manager, opts, given)  # type: ignore[misc]
    sys.argv = [sys.argv[0], *args]
    zoo_train.train()


if __name__ == "__main__":
    main()
