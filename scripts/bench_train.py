"""Benchmark: ``pushbench train``'s PPO throughput on the zoo's DummyVecEnv and on the native
vector env, the same hyperparameters, in one run.

Each run is ``pushbench train``'s zoo command (the packaged file of ``--algo``, its
``n_envs``, ``--seed``, ``-n TIMESTEPS``) in a fresh process, once with ``--vec-env dummy``
and once with ``--vec-env native``; EvalCallback is off (``--eval-freq -1``: training alone
is timed). The rate is env steps per second of ``model.learn`` (the zoo's
``ExperimentManager.learn``): rollouts and updates, not imports or env construction; the
rollouts alone (``collect_rollouts``: env steps and the policy's forward passes) and the
updates' seconds are printed beside it. ``--rounds R`` alternates R dummy/native pairs and
prints the median run of each (the lower middle one for even R) and the median of the pairs'
ratios. One torch thread (the zoo's ``--num-threads 1``) and ``OMP_NUM_THREADS=1``, so each
run uses one core. Both runs start from the same seed, so they also end with the same weights
(printed: a mismatch means the native env is not the single envs it stands for).

``--vec-only`` times the two VecEnvs alone instead, without the zoo or learning: SB3's
``DummyVecEnv`` of ``gym.make`` envs against ``VecMonitor(NativeSb3VecEnv)`` at each
``--sizes`` N, the file's env kwargs, the same uniform random actions, ``--steps`` vector steps
per run, ``--rounds`` alternated pairs (medians): where the native env starts to pay.

    pushbench bench-train --timesteps 16384
    OMP_NUM_THREADS=1 pushbench bench-train --vec-only --sizes 1 2 8 32 --steps 300 --rounds 3
    pushbench bench-train --timesteps 32768 --n-envs 16   # the same file at another n_envs
"""

from __future__ import annotations

import json
import os
import statistics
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
    p.add_argument("--env", default="pushbench/Walk-v1", help="a pushbench env id")
    p.add_argument("--timesteps", type=int, default=16384, help="env steps per run")
    p.add_argument("--seed", type=int, default=0, help="the zoo's --seed")
    p.add_argument("--n-envs", type=int, default=None, help="both runs' n_envs (None: the file's)")
    p.add_argument("--rounds", type=int, default=1, help="dummy/native pairs, alternated")
    p.add_argument("--vec-only", action="store_true", help="time the VecEnvs alone")
    p.add_argument("--sizes", type=int, nargs="+", default=[1, 2, 8, 32], help="--vec-only N")
    p.add_argument("--steps", type=int, default=300, help="--vec-only vector steps per run")
    p.add_argument("--out", default=None, help="also write the figures as JSON here")
    return p


def zoo_args(args: Any, kind: str, logs: str) -> list[str]:
    """The zoo's arguments of ``pushbench train --vec-env KIND`` (after ``python -m ...``)."""
    import argparse

    from pushbench.baselines.zoo import conf_file
    from pushbench.baselines.zoo_cli import zoo_argv
    from pushbench.baselines.zoo_native import conf_native_refusal, seeds_only_conf

    conf = conf_file(args.algo)
    if conf_native_refusal(conf, args.env) is not None:  # both paths on the same file
        conf = seeds_only_conf(conf, Path(logs).parent / f"{args.algo}_seeds_only.yml")
    ns = argparse.Namespace(algo=args.algo, env=args.env, seed=args.seed, log_dir=logs,
                            timesteps=args.timesteps, conf_file=str(conf),
                            vec_env=kind)  # fmt: skip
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
        spent = {"collect": 0.0, "train": 0.0}  # rollouts (env + policy) and updates apart
        for part, name in (("collect", "collect_rollouts"), ("train", "train")):
            setattr(model, name, _clock(getattr(model, name), spent, part))
        start = model.num_timesteps
        t0 = time.perf_counter()
        real(self, model)
        seconds = time.perf_counter() - t0
        rec = {"kind": kind, "seconds": seconds, "steps": model.num_timesteps - start}
        rec.update({f"{k}_s": v for k, v in spent.items()})
        print(_MARK + json.dumps(rec), flush=True)

    ExperimentManager.learn = timed  # type: ignore[method-assign]
    zoo_train.main(argv)  # its --vec-env native, or the zoo's own run


def _clock(method: Any, spent: dict[str, float], part: str) -> Any:
    def clocked(*a: Any, **k: Any) -> Any:
        t = time.perf_counter()
        try:
            return method(*a, **k)
        finally:
            spent[part] += time.perf_counter() - t

    return clocked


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
    if argv[:1] == ["--child"]:  # internal: one timed run (see _run)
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
    if args.rounds < 1:
        parser.print_usage(sys.stderr)
        print(f"pushbench bench-train: --rounds must be >= 1, got {args.rounds}", file=sys.stderr)
        return 2
    if args.timesteps < 1:
        parser.print_usage(sys.stderr)
        print(f"pushbench bench-train: --timesteps must be >= 1, got {args.timesteps}",
              file=sys.stderr)  # fmt: skip
        return 2
    if args.vec_only:
        if args.steps < 1 or min(args.sizes) < 1:
            parser.print_usage(sys.stderr)
            print(f"pushbench bench-train: --steps and --sizes must be >= 1, got {args.steps}, "
                  f"{args.sizes}", file=sys.stderr)  # fmt: skip
            return 2
        _vec_only(args)
        return 0
    rounds: list[dict[str, Any]] = []
    same = True
    with tempfile.TemporaryDirectory(prefix="bench-train-") as tmp:
        for k in range(args.rounds):  # dummy, native, dummy, ...: load drift hits both
            logs = Path(tmp) / f"round{k}"
            rounds.append({kind: _run(kind, args, logs) for kind in KINDS})
            same = same and _same_weights(logs, args.algo, args.env)
    envs = f"n_envs {args.n_envs}" if args.n_envs else "the file's n_envs"
    print(
        f"{args.algo} {args.env} (packaged hyperparameters, {envs}), "
        f"{rounds[0]['dummy']['steps']} env steps per run, seed {args.seed}, 1 torch thread, "
        f"OMP_NUM_THREADS=1, EvalCallback off, {args.rounds} round(s), medians"
    )
    recs = {kind: _median([r[kind] for r in rounds]) for kind in KINDS}
    for kind in KINDS:
        r = recs[kind]
        parts = ""
        if r.get("collect_s"):
            parts = (f"; rollouts {r['steps'] / r['collect_s']:.0f} steps/s, "
                     f"updates {r['train_s']:.2f} s")  # fmt: skip
        print(f"  {kind:7s} {r['rate']:8.1f} env steps/s ({r['seconds']:.2f} s learn{parts})")
    ratio = statistics.median(r["native"]["rate"] / r["dummy"]["rate"] for r in rounds)
    print(f"  native / dummy: {ratio:.2f} x; same final weights: {same}")
    if args.out:
        out = {"algo": args.algo, "env": args.env, "seed": args.seed, "n_envs": args.n_envs,
               "rounds": rounds, "ratio": ratio, "same_weights": same}  # fmt: skip
        Path(args.out).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    return 0 if same else 1


def _vec_rates(kind: str, env_id: str, kwargs: dict[str, Any], n: int, steps: int) -> float:
    """Robot steps per second of ``steps`` vector steps of random actions."""
    import gymnasium as gym
    import numpy as np
    from stable_baselines3.common.vec_env import DummyVecEnv

    from pushbench.baselines.zoo_native import native_vec_env

    if kind == "native":
        venv = native_vec_env([gym.Env] * n, env_id=env_id, env_kwargs=kwargs)
    else:
        venv = DummyVecEnv([lambda: gym.make(env_id, **kwargs) for _ in range(n)])
    venv.seed(0)
    venv.reset()
    shape = (steps, n, *venv.action_space.shape)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, shape).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    rate = n * steps / (time.perf_counter() - t0)
    venv.close()
    return rate


def _vec_only(args: Any) -> None:
    import yaml

    import pushbench  # noqa: F401  (registers the ids)
    from pushbench.baselines.zoo import conf_file

    entry = yaml.safe_load(conf_file(args.algo).read_text(encoding="utf-8"))[args.env]
    kwargs = dict(entry.get("env_kwargs") or {})
    print(f"{args.env} {kwargs}, {args.steps} vector steps of random actions per run, "
          f"{args.rounds} alternated round(s), medians, native physics on 1 thread")  # fmt: skip
    rows = {}
    for n in args.sizes:
        got: dict[str, list[float]] = {kind: [] for kind in KINDS}
        for _ in range(args.rounds):
            for kind in KINDS:
                got[kind].append(_vec_rates(kind, args.env, kwargs, n, args.steps))
        d, v = statistics.median(got["dummy"]), statistics.median(got["native"])
        ratio = statistics.median(b / a for a, b in zip(got["dummy"], got["native"], strict=True))
        rows[n] = {"dummy": got["dummy"], "native": got["native"], "ratio": ratio}
        print(
            f"  N={n:3d}  dummy {d:7.0f}  native {v:7.0f} robot steps/s  native/dummy {ratio:.2f} x"
        )
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")


def _median(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The run of median rate (all its figures from that one run)."""
    return sorted(runs, key=lambda r: r["rate"])[(len(runs) - 1) // 2]


if __name__ == "__main__":
    sys.exit(main())
