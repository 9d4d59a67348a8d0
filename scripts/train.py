"""``pushbench train``: a shortcut to rl-baselines3-zoo's trainer with pushbench's files.

``pushbench train --algo ALGO --env ENV --seed N [--timesteps N] [--log-dir logs] [ZOO ...]``
runs, and prints first::

    python -m rl_zoo3.train --algo ALGO --env ENV --gym-packages pushbench \\
        --conf-file <packaged hyperparams/ALGO.yml> --seed N --num-threads 1 -f logs \\
        --env-kwargs <the file's env_kwargs> ...

(the file's ``env_kwargs`` repeated: rl_zoo3 2.9 gives its evaluation env the file's kwargs
only when the command line names them, :func:`pushbench.baselines.zoo.env_kwargs_args`).

``--vec-env native`` runs the same through
``python -m pushbench.baselines.zoo_train ... --vec-env native``: the zoo's training and
evaluation envs are pushbench's native vector env (N robots in one process, each bit-identical
to ``gym.make``; ``TrainingSeeds`` as a seed map; one ``0.monitor.csv`` from VecMonitor; see
:mod:`pushbench.baselines.zoo_native`). It is valid for ``sac`` and ``td3`` (and ``ppo``
with a file whose only wrapper is ``TrainingSeeds``); ``ppo.yml``'s ``TrainingMix`` and
``residual-reflex`` and ``capture-step``'s ``ResidualReflexWrapper`` wrap each single env,
which the native env cannot run (``--vec-env native`` with them is refused). The default is
``--vec-env dummy`` (the zoo's ``DummyVecEnv`` of ``gym.make`` envs), which at the packaged
files' 1-2 envs is the faster (``pushbench bench-train``: the native env 0.70 x its env
steps/s with ``ppo.yml``, 0.98 x at 16 envs); ``subproc`` stays selectable.

``pushbench train --resume RUN`` continues a run that has a ``checkpoint/`` (the zoo
arguments ``--checkpoint-freq N --fixed-eval-freq N --fixed-eval-episodes K
--fixed-eval-pushes boundary`` after ``--`` train through
``python -m pushbench.baselines.zoo_train``; :mod:`pushbench.baselines.zoo_runs`).

``ALGO`` is ``ppo``, ``sac``, ``td3``, ``residual-reflex`` (PPO on the residual reflex,
``hyperparams/ppo_residual_reflex.yml``), ``capture-step`` (PPO on the capture-step action,
``hyperparams/ppo_capture_step.yml``) or ``ppo-joint`` (PPO on 20 joint offsets,
``action_mode="joint_residual"``, ``hyperparams/ppo_joint.yml``); arguments after ``--`` go
to the zoo unchanged (``-- --vec-env subproc --eval-freq 20000 --n-eval-envs 2``).
Everything else (run folders ``LOG/ALGO/<env>_<n>/``, EvalCallback, VecNormalize,
checkpoints, Optuna with ``-optimize``) is the zoo's; see :mod:`pushbench.baselines.zoo`.
``--num-threads 1`` (and ``OMP_NUM_THREADS=1``): on a small CPU machine torch's own threads
fight the envs for the cores and training slows down several times.
Evaluate a run with ``pushbench evaluate --policy ppo:LOG/ppo/pushbench-Walk-v1_1/best_model.zip``
(``residual-reflex:...`` for the residual reflex; the run's VecNormalize statistics load).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from pushbench.envs.registration import ENV_IDS, ENV_SPECS
from pushbench.scripts.cli_support import ArgumentParser

ALGOS = ("ppo", "sac", "td3", "residual-reflex", "capture-step", "ppo-joint")
STARTS = ("zero", "reference")


def _parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="pushbench train", description=__doc__)
    p.add_argument("--algo", default=None, help=f"one of {', '.join(ALGOS)} (required)")
    p.add_argument("--env", default=ENV_IDS["walk"], help=f"one of {', '.join(ENV_SPECS)}")
    p.add_argument("--seed", type=int, default=0, help="the zoo's --seed (default 0)")
    p.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the file")
    p.add_argument("--log-dir", default="logs", help="the zoo's -f (runs: LOG_DIR/ALGO/ENV_N)")
    p.add_argument("--conf-file", default=None, help="default: the packaged file of --algo")
    p.add_argument(
        "--vec-env",
        default=None,
        help="dummy (the zoo's DummyVecEnv, the default), native (pushbench's vector env) "
        "or subproc",
    )
    p.add_argument(
        "--start",
        choices=STARTS,
        default="zero",
        help="zero: PPO's own initial policy; reference (--algo ppo): the paper reflex cloned "
        "by pushbench clone-reference into LOG_DIR/starts/<env>_s<seed>/ (reused when there), "
        "trained from with the zoo's -i",
    )
    p.add_argument("--dry-run", action="store_true", help="print the zoo command, run nothing")
    p.add_argument(
        "--resume",
        default=None,
        metavar="RUN",
        help="continue RUN (a run folder with checkpoint/) into itself; nothing else is needed",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra: list[str] = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed why
        return int(exc.code or 0)

    def fail(msg: str) -> int:
        parser.print_usage(sys.stderr)
        print(f"pushbench train: {msg}", file=sys.stderr)
        return 2

    if args.resume is not None:
        return _resume(args, fail)
    if args.algo not in ALGOS:
        return fail(f"--algo must be one of {ALGOS}, got {args.algo!r}")
    if args.env not in ENV_SPECS:
        return fail(f"--env must be one of {sorted(ENV_SPECS)}, got {args.env!r}")
    if args.timesteps is not None and args.timesteps < 1:
        return fail(f"--timesteps must be >= 1, got {args.timesteps}")
    if not 0 <= args.seed < 2**32:
        return fail(f"--seed must be in [0, 2**32), got {args.seed}")
    if args.conf_file is not None and not os.path.isfile(args.conf_file):
        return fail(f"--conf-file {args.conf_file!r} does not exist")
    # Look the zoo up without importing it: its import patches gymnasium's TimeLimit for the
    # whole process (every env's info then carries "TimeLimit.truncated").
    if importlib.util.find_spec("rl_zoo3") is None:
        from pushbench.baselines.extras import install_hint

        return fail(f"training runs rl-baselines3-zoo: {install_hint('rl')}")
    from pushbench.baselines.zoo import conf_file, format_command
    from pushbench.baselines.zoo_cli import vec_env_choice, zoo_argv

    if args.vec_env is not None and "--vec-env" in extra:
        return fail("give --vec-env once: before '--' or among the zoo's arguments")
    if args.start == "reference":
        if args.algo not in ("ppo", "ppo-joint"):
            return fail(
                f"--start reference clones a PPO policy: --algo ppo or ppo-joint, got {args.algo!r}"
            )
        if "-i" in extra or "--trained-agent" in extra:
            return fail("--start reference trains from its own start: drop the zoo's -i")
        try:
            extra = [*extra, "-i", str(_reference_start(args))]
        except ValueError as exc:
            return fail(str(exc))
    try:
        if "--vec-env" not in extra:
            note = vec_env_choice(args, str(args.conf_file or conf_file(args.algo)))[1]
            if note is not None:
                print(f"pushbench train: {note}", file=sys.stderr, flush=True)
        cmd = zoo_argv(args, extra)
    except ValueError as exc:
        return fail(str(exc))

    print(format_command(cmd), flush=True)
    if args.dry_run:
        return 0
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
    try:
        return subprocess.call(cmd, env=env)
    except KeyboardInterrupt:  # the zoo saves the model so far on Ctrl-C itself
        return 130


def _reference_start(args: argparse.Namespace) -> Path:
    """The cloned reference of ``args``' env and seed (made now unless already there)."""
    from pushbench.baselines.reference_cloning import clone_reference, summary_line
    from pushbench.baselines.zoo import conf_file

    out = Path(args.log_dir) / "starts" / f"{args.env.replace('/', '-')}_s{args.seed}"
    if (out / "start.json").is_file() and (out / "start.zip").is_file():
        print(f"pushbench train: training from {out / 'start.zip'} (made before)", flush=True)
        return out / "start.zip"
    conf = Path(args.conf_file or conf_file(args.algo))
    if args.dry_run:
        print(f"pushbench train: would clone the reference into {out}", flush=True)
        return out / "start.zip"
    record = clone_reference(args.env, conf, args.seed, 100_000, 20, out)
    print(f"pushbench train: {summary_line(record)}", flush=True)
    return out / "start.zip"


def _resume(args: argparse.Namespace, fail: Any) -> int:
    if importlib.util.find_spec("rl_zoo3") is None:
        from pushbench.baselines.extras import install_hint

        return fail(f"training runs rl-baselines3-zoo: {install_hint('rl')}")
    from pushbench.baselines.zoo import format_command
    from pushbench.baselines.zoo_runs import read_state

    try:
        state = read_state(args.resume)
    except ValueError as exc:
        return fail(str(exc))
    cmd = [sys.executable, "-m", "pushbench.baselines.zoo_train", "--resume", args.resume]
    print(
        f"{format_command(cmd)}  # {state['timesteps_done']} of {state['target_timesteps']} steps",
        flush=True,
    )
    if args.dry_run:
        return 0
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
    return subprocess.call(cmd, env=env)


if __name__ == "__main__":
    sys.exit(main())
