"""Benchmark: ``pushbench train``'s PPO throughput on the zoo's DummyVecEnv and on the native
vector env, the same hyperparameters, in one run.

Each run is ``pushbench train``'s zoo command (the packaged file of ``--algo``, its
``n_envs``, ``--seed``, ``-n TIMESTEPS``) in a fresh process, once with ``--vec-env dummy``
and once with ``--vec-env native``; EvalCallback is off (``--eval-freq -1``: training alone
is timed). The rate is env steps per second of ``model.learn`` (the zoo's
``ExperimentManager.learn``): rollouts and updates, not imports or env construction. One
torch thread (the zoo's ``--num-threads 1``) and ``OMP_NUM_THREADS=1``, so each run uses
one core. Both runs start from the same seed, so they also end with the same weights
(printed: a mismatch means the native env is not the single envs it stands for).

    pushbench bench-train --timesteps 16384
    pushbench bench-train --timesteps 32768 --n-envs 16   # the same file at another n_envs
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from pushbench.scripts.cli_support import ArgumentParser

KINDS = ("dummy", "native")
_MARK = "BENCH_TRAIN "


def _parser() -> ArgumentParser:
    p = ArgumentParser(prog="pushbench bench-train", description=__doc__)
    p.add_argument("--algo", default="ppo", help="ppo, sac or td3")
    p.add_argument("--env", default="pushbench/Walk-v0", help="a pushbench env id")
    p.add_argument("--timesteps", type=int, default=16384, help="env steps per run")
    p.add_argument("--seed", type=int, default=0, help="the zoo's --seed")
    p.add_argument("--n-envs", type=int, default=None, help="both runs' n_envs (None: the file's)")
    p.add_argument("--out", default=None, help="also write the figures as JSON here")
    return p


def zoo_args(args: Any, kind: str, logs: str) -> list[str]:
    """The zoo's arguments of ``pushbench train --vec-env KIND`` (after ``python -m ...``)."""
    import argparse

    from pushbench.scripts.train import zoo_argv

    ns = argparse.Namespace(algo=args.algo, env=args.env, seed=args.seed, log_dir=logs,
                            timesteps=args.timesteps, conf_file=None, vec_env=kind)  # fmt: skip
    extra = ["--eval-freq", "-1", "--device", "cpu"]
    if args.n_envs is not None:
        extra += ["--hyperparams", f"n_envs:{args.n_envs}"]
    return zoo_argv(ns, extra)[3:]


def _child(kind: str, argv: list[str]) -> None:  # `--child KIND -- ZOO ARGS` (internal)
    """Run the zoo in this process with ``ExperimentManager.learn`` timed."""
    from rl_zoo3.exp_manager import ExperimentManager

    from pushbench.baselines import zoo_train

    real = ExperimentManager.learn

    def timed(self: Any, model: Any) -> None:
        start = model.num_timesteps
        t0 = time.perf_counter()
        real(self, model)
        seconds = time.perf_counter() - t0
        steps = model.num_timesteps - start
        print(_MARK + json.dumps({"kind": kind, "seconds": seconds, "steps": steps}), flush=True)

    ExperimentManager.learn = timed  # type: ignore[method-assign]
    zoo_train.main(argv)  # its --vec-env native, or the zoo's own run


def _run(kind: str, args: Any, logs: Path) -> dict[str, Any]:
    argv = zoo_args(args, kind, str(logs / kind))
    cmd = [sys.executable, "-m", "pushbench.scripts.bench_train", "--child", kind, "--", *argv]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith(_MARK)]
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"{kind} run failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    rec = json.loads(lines[-1][len(_MARK) :])
    rec["rate"] = rec["steps"] / rec["seconds"]
    return rec


def _same_weights(logs: Path, algo: str, env: str) -> bool:
    import numpy as np
    from stable_baselines3 import PPO, SAC, TD3

    cls = {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]
    name = env.replace("/", "-")
    got = []
    for kind in KINDS:
        (model,) = (logs / kind / algo).glob(f"{name}_*/{name}.zip")
        got.append(cls.load(model, device="cpu").policy.state_dict())
    a, b = got
    return a.keys() == b.keys() and all(np.array_equal(a[k].numpy(), b[k].numpy()) for k in a)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--child"]:
        sep = argv.index("--")
        _child(argv[1], argv[sep + 1 :])
        return 0
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    if args.algo not in ("ppo", "sac", "td3"):
        parser.print_usage(sys.stderr)
        print(f"pushbench bench-train: --algo must be ppo, sac or td3, got {args.algo!r}",
              file=sys.stderr)  # fmt: skip
        return 2
    if args.n_envs is not None and args.n_envs < 1:
        parser.print_usage(sys.stderr)
        print(f"pushbench bench-train: --n-envs must be >= 1, got {args.n_envs}", file=sys.stderr)
        return 2
    if args.timesteps < 1:
        parser.print_usage(sys.stderr)
        print(f"pushbench bench-train: --timesteps must be >= 1, got {args.timesteps}",
              file=sys.stderr)  # fmt: skip
        return 2
    with tempfile.TemporaryDirectory(prefix="bench-train-") as tmp:
        logs = Path(tmp)
        recs = {kind: _run(kind, args, logs) for kind in KINDS}
        same = _same_weights(logs, args.algo, args.env)
    d, n = recs["dummy"], recs["native"]
    envs = f"n_envs {args.n_envs}" if args.n_envs else "the file's n_envs"
    print(
        f"{args.algo} {args.env} (packaged hyperparameters, {envs}), {d['steps']} env steps "
        f"per run, seed {args.seed}, 1 torch thread, OMP_NUM_THREADS=1, EvalCallback off"
    )
    for kind in KINDS:
        r = recs[kind]
        print(f"  {kind:7s} {r['rate']:8.1f} env steps/s  ({r['seconds']:.2f} s learn)")
    print(f"  native / dummy: {n['rate'] / d['rate']:.2f} x; same final weights: {same}")
    if args.out:
        out = {"algo": args.algo, "env": args.env, "seed": args.seed, "n_envs": args.n_envs,
               "runs": recs,
               "ratio": n["rate"] / d["rate"], "same_weights": same}  # fmt: skip
        Path(args.out).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
