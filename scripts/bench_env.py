"""Benchmark: env steps per second against bare physics of the same robots, in one run.

Rows: the single env (``gym.make``), Gymnasium's ``SyncVectorEnv`` and ``AsyncVectorEnv``
(against one-thread bare physics of the same robots; the async env's processes run in
parallel, so its ratio may exceed 1 on free cores)
and pushbench's native vector env (``vectorization_mode="vector_entry_point"``) at each
``--sizes`` N with each ``--threads`` count, each against bare physics of the same robots:
``mj_step`` x substeps per robot and control period (one thread, and chunked over the same
threads as the env), and ``mujoco.rollout`` (persistent pool) of the same robots, both per
control period (what an env would need) and in one call for the whole run (its best case).

The bare baselines replay the controls the env produced from the states it started in, so
both integrate the same trajectories (same contacts, same solver work); the difference is
what the env adds around the physics. The robots walk undisturbed (``disturbances="none"``;
no episode ends within ``--steps``). Env and baselines are interleaved in ``--rounds``
rounds so machine noise hits both alike; the median round is printed. Targets: native
vector env at N = 64, one thread, >= 0.85 x bare ``mj_step``; two threads >= 1.6 x one;
single env >= 0.7 x bare. Memory per robot: resident-set growth from the smallest to the
largest native vector env, divided by the robots added.

``--phases N`` prints instead where the native vector env's step time goes at N robots
(engine and disturbances, physics, batched sensing, the rest), per robot step.

    pushbench bench-env --steps 100 --rounds 3
    pushbench bench-env --phases 64 --steps 60
"""

from __future__ import annotations

import gc
import statistics
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
from mujoco import rollout

import pushbench  # noqa: F401  (registers the ids)
from pushbench.envs.registration import ENV_IDS
from pushbench.envs.vector_env import PushVectorEnv, _chunks
from pushbench.envs.vector_rows import InfoRows, finish_rows
from pushbench.scripts.cli_support import ArgumentParser

TARGET_VECTOR = 0.85  # native vector env, N = 64, 1 thread, against bare mj_step
TARGET_THREADS = 1.6  # 2 threads against 1
TARGET_SINGLE = 0.70  # single env against bare mj_step
WARMUP_STEPS = 30  # past the walk's start transition
ENV_ID = ENV_IDS["walk"]
_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION


def rss_bytes() -> int:
    """Resident set size of this process (Linux /proc; 0 where unavailable)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, IndexError, ValueError):
        return 0
    import os

    return pages * os.sysconf("SC_PAGE_SIZE")


class Robots:
    """(model, data) of N robots with saved start states and a recorded control run."""

    def __init__(self, models: list[mujoco.MjModel], datas: list[mujoco.MjData], n_sub: int):
        self.models, self.datas, self.n_sub = models, datas, n_sub
        self.states = [np.empty(mujoco.mj_stateSize(m, _SPEC)) for m in models]
        self.ctrls: np.ndarray | None = None

    def save(self) -> None:
        for m, d, s in zip(self.models, self.datas, self.states, strict=True):
            mujoco.mj_getState(m, d, s, _SPEC)

    def restore(self) -> None:
        for m, d, s in zip(self.models, self.datas, self.states, strict=True):
            mujoco.mj_setState(m, d, s, _SPEC)


def bare_mj_step(robots: Robots, pool: ThreadPoolExecutor | None, threads: int) -> float:
    """Control periods x robots per second: replay ``robots.ctrls`` with mj_step per robot."""
    assert robots.ctrls is not None
    ctrls, models, datas, n_sub = robots.ctrls, robots.models, robots.datas, robots.n_sub
    n = len(datas)
    chunks = _chunks(n, threads)

    def run(step: int, lo: int, hi: int) -> None:
        for i in range(lo, hi):
            datas[i].ctrl[:] = ctrls[step, i]
            mujoco.mj_step(models[i], datas[i], nstep=n_sub)

    robots.restore()
    t0 = time.perf_counter()
    for step in range(len(ctrls)):
        if pool is None or len(chunks) == 1:
            run(step, 0, n)
        else:
            futures = [pool.submit(run, step, lo, hi) for lo, hi in chunks[1:]]
            run(step, *chunks[0])
            for f in futures:
                f.result()
    return len(ctrls) * n / (time.perf_counter() - t0)


def bare_rollout(robots: Robots, threads: int, per_period: bool) -> float:
    """The same replay through ``mujoco.rollout`` (persistent pool): one call per control
    period (states carried over, as an env would), or one call for the whole run."""
    assert robots.ctrls is not None
    models = robots.models
    n, steps = len(models), len(robots.ctrls)
    m0 = models[0]
    datas = [mujoco.MjData(m0) for _ in range(threads)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    robots.restore()
    state0 = np.empty((n, mujoco.mj_stateSize(m0, spec)))
    warm = np.empty((n, m0.nv))
    for i, (m, d) in enumerate(zip(models, robots.datas, strict=True)):
        mujoco.mj_getState(m, d, state0[i], spec)
        warm[i] = d.qacc_warmstart
    ctrl = np.transpose(robots.ctrls, (1, 0, 2))  # (n, steps, nu)
    data_arg = datas if threads > 1 else datas[0]
    kw = {"persistent_pool": threads > 1, "skip_checks": False}
    t0 = time.perf_counter()
    if per_period:
        n_sub = robots.n_sub
        state = np.empty((n, n_sub, state0.shape[1]))
        sens = np.empty((n, n_sub, m0.nsensordata))
        for step in range(steps):
            c = np.repeat(ctrl[:, step : step + 1], n_sub, axis=1)
            rollout.rollout(
                models, data_arg, state0, c, initial_warmstart=warm, state=state,
                sensordata=sens, **kw,
            )  # fmt: skip
            state0 = state[:, -1].copy()
            # (the warmstart is not carried here: a best case for rollout)
    else:
        c = np.repeat(ctrl, robots.n_sub, axis=1)
        rollout.rollout(models, data_arg, state0, c, initial_warmstart=warm, **kw)
    rate = steps * n / (time.perf_counter() - t0)
    if threads > 1:
        rollout.shutdown_persistent_pool()
    return rate


def native_rate(venv: PushVectorEnv, robots: Robots, steps: int) -> float:
    n = venv.num_envs
    action = np.zeros((n, *venv.single_action_space.shape), dtype=np.float32)
    robots.ctrls = np.empty((steps, n, robots.models[0].nu))
    robots.save()
    datas = robots.datas
    t0 = time.perf_counter()
    for step in range(steps):
        _, _, term, trunc, _ = venv.step(action)
        for i in range(n):  # (~1 us a robot, inside the env's time: against the env)
            robots.ctrls[step, i] = datas[i].ctrl
    rate = steps * n / (time.perf_counter() - t0)
    if term.any() or trunc.any():
        raise RuntimeError("an undisturbed benchmark episode ended; the replay is invalid")
    return rate


def median_rounds(rounds: int, measure: Callable[[], dict[str, float]]) -> dict[str, float]:
    runs = [measure() for _ in range(rounds)]
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def bench_native(n: int, threads_list: list[int], steps: int, rounds: int) -> dict[str, float]:
    """Native vector env rates per thread count, and the bare baselines of the same robots."""
    venvs = {
        t: PushVectorEnv(n, num_threads=t, disturbances="none", max_episode_steps=None)
        for t in threads_list
    }
    pools = {t: ThreadPoolExecutor(t - 1) for t in threads_list if t > 1}
    robots_of = {}
    for t, venv in venvs.items():
        venv.reset(seed=0)
        zero = np.zeros((n, *venv.single_action_space.shape), dtype=np.float32)
        for _ in range(WARMUP_STEPS):
            venv.step(zero)
        robots_of[t] = Robots(
            [e.model for e in venv.envs], [e.data for e in venv.envs], venv.envs[0].sim.n_substeps
        )

    def measure() -> dict[str, float]:
        out = {}
        for t, venv in venvs.items():
            robots = robots_of[t]
            out[f"env_{t}"] = native_rate(venv, robots, steps)
            env_end = [np.empty_like(s) for s in robots.states]
            for m, d, s in zip(robots.models, robots.datas, env_end, strict=True):
                mujoco.mj_getState(m, d, s, _SPEC)
            out[f"bare_{t}"] = bare_mj_step(robots, pools.get(t), t)
            if t == threads_list[0]:
                out["rollout_period_1"] = bare_rollout(robots, 1, per_period=True)
                out["rollout_whole_1"] = bare_rollout(robots, 1, per_period=False)
            elif t > 1:
                out[f"rollout_whole_{t}"] = bare_rollout(robots, t, per_period=False)
            for m, d, s in zip(robots.models, robots.datas, env_end, strict=True):
                mujoco.mj_setState(m, d, s, _SPEC)  # the env goes on from where it was
        return out

    result = median_rounds(rounds, measure)
    for venv in venvs.values():
        venv.close()
    for pool in pools.values():
        pool.shutdown()
    return result


def bench_single(steps: int, rounds: int) -> tuple[float, float]:
    """Median (env, bare) steps/s of ``gym.make`` (all its wrappers) and its own physics."""
    env = gym.make(ENV_ID, disturbances="none")
    u = env.unwrapped
    robots = Robots([u.model], [u.data], u.sim.n_substeps)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    env.reset(seed=0)
    for _ in range(WARMUP_STEPS):
        env.step(action)

    def measure() -> dict[str, float]:
        robots.save()
        robots.ctrls = np.empty((steps, 1, u.model.nu))
        t0 = time.perf_counter()
        for step in range(steps):
            env.step(action)
            robots.ctrls[step, 0] = u.data.ctrl
        full = steps / (time.perf_counter() - t0)
        end = np.empty_like(robots.states[0])
        mujoco.mj_getState(u.model, u.data, end, _SPEC)
        bare = bare_mj_step(robots, None, 1)
        mujoco.mj_setState(u.model, u.data, end, _SPEC)
        return {"env": full, "bare": bare}

    r = median_rounds(rounds, measure)
    env.close()
    return r["env"], r["bare"]


def bench_gym_vector(mode: str, n: int, steps: int, rounds: int) -> tuple[float, float]:
    """Median (env, bare) robot steps/s of Gymnasium's sync or async vector env over N envs.

    The bare baseline replays the physics of an in-process twin: a native vector env of the
    same N robots from the same seed, whose sub-envs are bit-identical to the Gymnasium
    env's (so the same trajectories), stepped untimed to record the controls; its replay is
    timed in the same round as the Gymnasium env.
    """
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode=mode, disturbances="none")
    twin = PushVectorEnv(n, disturbances="none")
    envs = twin.envs
    robots = Robots([e.model for e in envs], [e.data for e in envs], envs[0].sim.n_substeps)
    action = np.zeros(venv.action_space.shape, dtype=np.float32)
    for v in (venv, twin):
        v.reset(seed=0)
        for _ in range(WARMUP_STEPS):
            v.step(action)

    def measure() -> dict[str, float]:
        t0 = time.perf_counter()
        for _ in range(steps):
            venv.step(action)
        full = steps * n / (time.perf_counter() - t0)
        native_rate(twin, robots, steps)  # (untimed here: records the controls)
        end = [np.empty_like(s) for s in robots.states]
        for m, d, s in zip(robots.models, robots.datas, end, strict=True):
            mujoco.mj_getState(m, d, s, _SPEC)
        bare = bare_mj_step(robots, None, 1)
        for m, d, s in zip(robots.models, robots.datas, end, strict=True):
            mujoco.mj_setState(m, d, s, _SPEC)
        return {"env": full, "bare": bare}

    r = median_rounds(rounds, measure)
    venv.close()
    twin.close()
    return r["env"], r["bare"]


def phase_shares(n: int, steps: int) -> dict[str, float]:
    """Seconds per robot step of each part of the native vector env's step at N robots,
    one thread (its own parts called in its order; where the time goes)."""
    venv = PushVectorEnv(n, disturbances="none")
    venv.reset(seed=0)
    action = np.zeros((n, *venv.single_action_space.shape), dtype=np.float32)
    for _ in range(WARMUP_STEPS):
        venv.step(action)
    parts = dict.fromkeys(("engine + disturbances", "physics", "sensing", "rest of the step"), 0.0)
    envs, active = venv.envs, list(range(n))
    rewards, term = np.zeros(n), np.zeros(n, dtype=bool)
    for _ in range(steps):
        values = venv._check_actions(action)
        t0 = time.perf_counter()
        venv._begin(active, values)
        t1 = time.perf_counter()
        diverged = venv._physics(active)
        t2 = time.perf_counter()
        sensed = venv._sense(active, diverged)
        t3 = time.perf_counter()
        cols = finish_rows(envs, active, values, diverged, sensed, venv._obs, rewards, term)
        InfoRows(cols, n).columns(np.ones(n, dtype=bool))
        t4 = time.perf_counter()
        for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
            parts[key] += dt
    venv.close()
    return {k: v / (steps * n) for k, v in parts.items()}


def memory_per_robot(sizes: list[int]) -> float | None:
    """Bytes of resident memory per robot added, smallest to largest native vector env."""
    lo, hi = min(sizes), max(sizes)
    if lo == hi:
        return None
    gc.collect()
    small = PushVectorEnv(lo, disturbances="none")
    small.reset(seed=0)
    base = rss_bytes()
    big = PushVectorEnv(hi - lo, disturbances="none")
    big.reset(seed=0)
    grown = rss_bytes() - base
    small.close()
    big.close()
    return grown / (hi - lo) if base else None


def _ints(text: str) -> list[int]:
    try:
        values = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"expected comma-separated integers, got {text!r}") from None
    if not values or min(values) < 1:
        raise ValueError(f"expected integers >= 1, got {text!r}")
    return values


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench bench-env", description=__doc__)
    parser.add_argument("--steps", type=int, default=200, help="control periods per round")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--sizes", default="16,64,256", help="native vector env sizes N")
    parser.add_argument("--threads", default="1,2", help="thread counts of the native env")
    parser.add_argument("--sync-envs", type=int, default=16, help="N of SyncVectorEnv (0: skip)")
    parser.add_argument(
        "--async-envs", type=int, default=2, help="N of AsyncVectorEnv (one process each; 0: skip)"
    )
    parser.add_argument(
        "--phases",
        type=int,
        default=0,
        metavar="N",
        help="only print where the native vector env's step time goes at N robots (0: off)",
    )
    args = parser.parse_args(argv)
    if args.phases > 0:
        shares = phase_shares(args.phases, args.steps)
        total = sum(shares.values())
        print(f"native vector env, N={args.phases}, 1 thread, {args.steps} steps:\n")
        print("| part | us per robot step | share |\n|---|---|---|")
        for key, sec in shares.items():
            print(f"| {key} | {sec * 1e6:.1f} | {sec / total:.1%} |")
        return 0
    if args.steps < 1 or args.rounds < 1:
        parser.error("--steps and --rounds must be >= 1")
    try:
        sizes, threads = _ints(args.sizes), _ints(args.threads)
    except ValueError as exc:
        parser.error(str(exc))
    threads = sorted(set(threads))
    print(f"{ENV_ID}, undisturbed walk, {args.steps} control periods x {args.rounds} rounds")
    print("rates in robot control periods per second (median round)\n")
    print("| env | N | threads | env steps/s | bare mj_step steps/s | env / bare |")
    print("|---|---|---|---|---|---|")
    single, single_bare = bench_single(args.steps, args.rounds)
    print(f"| single gym.make | 1 | 1 | {single:.0f} | {single_bare:.0f} | "
          f"{single / single_bare:.2f} |")  # fmt: skip
    native: dict[int, dict[str, float]] = {}
    for n in sizes:
        native[n] = r = bench_native(n, threads, args.steps, args.rounds)
        for t in threads:
            print(f"| native vector | {n} | {t} | {r[f'env_{t}']:.0f} | {r[f'bare_{t}']:.0f} | "
                  f"{r[f'env_{t}'] / r[f'bare_{t}']:.2f} |")  # fmt: skip
    for mode, n in (("sync", args.sync_envs), ("async", args.async_envs)):
        if n < 1:
            continue
        rate, bare = bench_gym_vector(mode, n, args.steps, args.rounds)
        procs = f"{n} procs" if mode == "async" else "1"
        print(f"| gym {mode} vector | {n} | {procs} | {rate:.0f} | {bare:.0f} | "
              f"{rate / bare:.2f} |")  # fmt: skip
    print("\nbare physics alternatives (same robots, same controls), steps/s:\n")
    print("| N | mj_step 1 thread | rollout per period, 1 thread | rollout whole run, 1 thread "
          + "".join(f"| mj_step {t} threads | rollout whole run, {t} threads " for t in threads
                    if t > 1) + "|")  # fmt: skip
    print("|---" * (4 + 2 * sum(t > 1 for t in threads)) + "|")
    for n in sizes:
        r = native[n]
        cells = [r[f"bare_{threads[0]}"], r["rollout_period_1"], r["rollout_whole_1"]]
        for t in threads:
            if t > 1:
                cells += [r[f"bare_{t}"], r[f"rollout_whole_{t}"]]
        print(f"| {n} | " + " | ".join(f"{c:.0f}" for c in cells) + " |")
    mem = memory_per_robot(sizes)
    if mem is not None:
        print(f"\nmemory per robot (native vector env, RSS growth N={min(sizes)}->{max(sizes)}):"
              f" {mem / 1e6:.2f} MB")  # fmt: skip
    print("\ntargets (measured in this run):")
    ok = True
    if 64 in native and 1 in threads:
        ratio = native[64]["env_1"] / native[64]["bare_1"]
        ok &= ratio >= TARGET_VECTOR
        print(f"  native N=64, 1 thread / bare mj_step: {ratio:.2f} (target >= {TARGET_VECTOR})")
        if 2 in threads:
            scale = native[64]["env_2"] / native[64]["env_1"]
            ok &= scale >= TARGET_THREADS
            print(f"  native N=64, 2 threads / 1 thread: {scale:.2f} (target >= {TARGET_THREADS})")
    ratio = single / single_bare
    ok &= ratio >= TARGET_SINGLE
    print(f"  single env / bare mj_step: {ratio:.2f} (target >= {TARGET_SINGLE})")
    print(f"  -> {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
