"""``pushbench train``: train a Stable-Baselines3 agent (PPO, SAC, TD3) on a pushbench env.

Hyperparameters come from ``baselines/hyperparams/<algo>.yml`` (keyed by env id, with a
``default``); the run goes to ``<log-dir>/<algo>/<env>_<n>/`` with its resolved
``config.yml``, logs, EvalCallback's best model, checkpoints and the final ``model.zip``
(see :mod:`pushbench.baselines.training`). Evaluate the result with
``pushbench evaluate --policy ppo:<run>/model.zip --suite walk-push-v0 --out ...``.
"""

from __future__ import annotations

import argparse
import sys

from pushbench.envs.registration import ENV_SPECS
from pushbench.scripts.cli_support import ArgumentParser

ALGOS = ("ppo", "sac", "td3")


def _parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="pushbench train", description=__doc__)
    p.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    p.add_argument("--env", default="pushbench/Walk-v0", help=f"one of {', '.join(ENV_SPECS)}")
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="env kwargs (Python literals or plain strings): action_mode=joint_residual "
        "obs_mode=proprio command=(0.2,0,0) fall_penalty=5",
    )
    p.add_argument(
        "--hyperparams",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="override single hyperparameters of the YAML file: learning_rate=1e-4",
    )
    p.add_argument("--seed", type=int, default=0, help="run seed, 0..999999 (default 0)")
    p.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the file")
    p.add_argument("--n-envs", type=int, default=None, help="default: n_envs of the file")
    p.add_argument("--log-dir", default="logs", help="runs go to LOG_DIR/ALGO/ENV_N (logs)")
    p.add_argument(
        "--eval-freq",
        type=int,
        default=None,
        help="EvalCallback every N total timesteps (0: off; default: the file's)",
    )
    p.add_argument("--eval-episodes", type=int, default=None, help="episodes per evaluation")
    p.add_argument("--save-freq", type=int, default=None, help="checkpoint every N timesteps")
    p.add_argument(
        "--vec-env",
        default="subproc",
        choices=("subproc", "native"),
        help="training envs: SB3's SubprocVecEnv of gym.make envs (default) or pushbench's "
        "native vector env, all robots in this process (same episodes)",
    )
    p.add_argument(
        "--vec-threads", type=int, default=1, help="physics threads of --vec-env native (1)"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed why
        return int(exc.code or 0)

    def fail(msg: str) -> int:
        parser.print_usage(sys.stderr)
        print(f"pushbench train: {msg}", file=sys.stderr)
        return 2

    if args.algo not in ALGOS:
        return fail(f"--algo must be one of {ALGOS}, got {args.algo!r}")
    if args.env not in ENV_SPECS:
        return fail(f"--env must be one of {sorted(ENV_SPECS)}, got {args.env!r}")
    for flag, value, low in (
        ("--timesteps", args.timesteps, 1),
        ("--n-envs", args.n_envs, 1),
        ("--eval-freq", args.eval_freq, 0),
        ("--eval-episodes", args.eval_episodes, 1),
        ("--save-freq", args.save_freq, 0),
        ("--vec-threads", args.vec_threads, 1),
    ):
        if value is not None and value < low:
            return fail(f"{flag} must be >= {low}, got {value}")
    if not 0 <= args.seed <= 999_999:
        return fail(f"--seed must be in [0, 999999], got {args.seed}")
    try:
        from pushbench.baselines.training import parse_key_values, train
    except ImportError as exc:
        from pushbench.baselines.extras import install_hint

        return fail(f"training needs the rl extra ({install_hint('rl')}): {exc}")
    try:
        env_kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
        hyper = parse_key_values(args.hyperparams, "--hyperparams")
        result = train(
            args.algo,
            args.env,
            env_kwargs=env_kwargs,
            seed=args.seed,
            timesteps=args.timesteps,
            n_envs=args.n_envs,
            log_dir=args.log_dir,
            eval_freq=args.eval_freq,
            n_eval_episodes=args.eval_episodes,
            save_freq=args.save_freq,
            progress=not args.no_progress,
            hyperparams=hyper,
            verbose=args.verbose,
            vec_env=args.vec_env,
            vec_threads=args.vec_threads,
        )
    except ValueError as exc:
        return fail(str(exc))
    except KeyboardInterrupt:
        print("pushbench train: interrupted; the model so far was saved", file=sys.stderr)
        return 130
    print(f"run folder: {result.run_dir}")
    print(f"final model: {result.model_path}")
    if result.best_model_path is not None:
        print(f"best model (EvalCallback): {result.best_model_path}")
    if result.vecnormalize_path is not None:
        print(f"VecNormalize statistics: {result.vecnormalize_path}")
    print(f"{result.timesteps} timesteps in {result.wall_time_s:.1f} s")
    algo = args.algo
    print(
        f"evaluate: pushbench evaluate --policy {algo}:{result.model_path} "
        f"--suite walk-push-v0 --out runs/{algo}-walk-push"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
