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

``--batching SIZES`` prints instead the native vector env's per-robot path (each robot
through its own env's code) and its array paths (leg IK, IMU chain and step end batched
over the robots) side by side at each robot count, and which one ``batched=None`` picks.

``--phases SIZES`` prints instead where the native vector env's step time goes at each
robot count (engine and disturbances, physics, batched sensing, the rest), per robot step,
and with two counts or more each part's least-squares split into a cost per step (what
batching over more robots amortises) and a cost per robot (what it does not).

Every ratio is formed within one round and printed as its median [lowest, highest] over
the rounds: on a shared machine the speed drifts by tens of per cent from one round to
the next, so a ratio of two medians from different rounds would carry that drift.

    pushbench bench-env --steps 100 --rounds 3
    pushbench bench-env --phases 8,64 --steps 200
    pushbench bench-env --batching 1,2,4,8,16,32 --rounds 5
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
from pushbench.envs.engine_rows import EngineRows
from pushbench.envs.registration import ENV_IDS
from pushbench.envs.vector_env import (
    BATCHED_IK_MIN_ENVS,
    BATCHED_STEP_MIN_ENVS,
    PushVectorEnv,
    _chunks,
)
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


class Rounds(dict[str, float]):
    """The median over the rounds of each figure (a dict), and each one's range."""

    def __init__(self, runs: list[dict[str, float]]) -> None:
        super().__init__({k: statistics.median(r[k] for r in runs) for k in runs[0]})
        self.span = {k: (min(r[k] for r in runs), max(r[k] for r in runs)) for k in runs[0]}


def median_rounds(rounds: int, measure: Callable[[], dict[str, float]]) -> Rounds:
    """``measure`` run ``rounds`` times. A ratio is formed inside its round (``measure``
    returns it), never from two medians: on a shared machine the speed drifts by tens of
    per cent between rounds, and a ratio of figures from different rounds carries that."""
    return Rounds([measure() for _ in range(rounds)])


def bench_native(n: int, threads_list: list[int], steps: int, rounds: int) -> Rounds:
    """Native vector env rates per thread count, the bare baselines of the same robots, and
    per round: ``ratio_<t>`` (env / bare at t threads) and ``scale_<t>`` (env at t threads /
    env at the first thread count)."""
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
            out[f"ratio_{t}"] = out[f"env_{t}"] / out[f"bare_{t}"]
            if t != threads_list[0]:
                out[f"scale_{t}"] = out[f"env_{t}"] / out[f"env_{threads_list[0]}"]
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


def bench_single(steps: int, rounds: int) -> Rounds:
    """Median ``env`` and ``bare`` steps/s of ``gym.make`` (all its wrappers) and its own
    physics, and their per-round ``ratio``."""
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
        return {"env": full, "bare": bare, "ratio": full / bare}

    r = median_rounds(rounds, measure)
    env.close()
    return r


def bench_gym_vector(mode: str, n: int, steps: int, rounds: int) -> Rounds:
    """Median ``env`` and ``bare`` robot steps/s of Gymnasium's sync or async vector env
    over N envs, and their per-round ``ratio``.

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
        return {"env": full, "bare": bare, "ratio": full / bare}

    r = median_rounds(rounds, measure)
    venv.close()
    twin.close()
    return r


PHASES = ("engine + disturbances", "physics", "sensing", "rest of the step")
PHASE_SLICES = 4  # the sizes take turns in this many slices of the steps (drift hits all)


class _PhaseTimer:
    """The native vector env's step in its own parts, in its order, timed per part."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.venv = PushVectorEnv(n, disturbances="none", batched=True)  # the array path
        self.venv.reset(seed=0)
        self.action = np.zeros((n, *self.venv.single_action_space.shape), dtype=np.float32)
        for _ in range(WARMUP_STEPS):
            self.venv.step(self.action)
        self.seconds = dict.fromkeys(PHASES, 0.0)
        self.steps = 0

    def run(self, steps: int) -> None:
        venv, n = self.venv, self.n
        envs, active = venv.envs, list(range(n))
        rewards, term = np.zeros(n), np.zeros(n, dtype=bool)
        for _ in range(steps):
            values = venv._check_actions(self.action)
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
            for key, dt in zip(PHASES, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
                self.seconds[key] += dt
        self.steps += steps


def phase_costs(sizes: list[int], steps: int) -> dict[int, dict[str, float]]:
    """Seconds per vector-env step of each part of the native vector env's step (one
    thread) at each of ``sizes`` robots; the sizes take turns in slices of the steps."""
    timers = [_PhaseTimer(n) for n in sizes]
    per_slice = max(1, steps // PHASE_SLICES)
    for _ in range(PHASE_SLICES):
        for timer in timers:
            timer.run(per_slice)
    out = {t.n: {k: v / t.steps for k, v in t.seconds.items()} for t in timers}
    for timer in timers:
        timer.venv.close()
    return out


def print_phases(sizes: list[int], steps: int) -> None:
    """Per part: us per robot step at each size and, with two sizes or more, the least
    squares split of the step's cost into a part per step and a part per robot (what
    batching removes and what it cannot)."""
    costs = phase_costs(sizes, steps)
    print(f"native vector env, 1 thread, {steps} steps at each N; us per robot step:\n")
    fit = len(set(sizes)) >= 2
    head = "| part | " + " | ".join(f"N={n}" for n in sizes)
    head += " | us per step (fixed) | us per robot |" if fit else " |"
    print(head)
    print("|---" * (1 + len(sizes) + 2 * fit) + "|")
    totals = dict.fromkeys(sizes, 0.0)
    negative = False
    for key in (*PHASES, "all"):
        if key == "all":
            per_step = [totals[n] for n in sizes]
        else:
            per_step = [costs[n][key] for n in sizes]
            for n, c in zip(sizes, per_step, strict=True):
                totals[n] += c
        cells = [f"{c / n * 1e6:.1f}" for c, n in zip(per_step, sizes, strict=True)]
        if fit:
            slope, intercept = np.polyfit(np.array(sizes, float), np.array(per_step), 1)
            cells += [f"{intercept * 1e6:.0f}", f"{slope * 1e6:.1f}"]
            negative |= key != "physics" and intercept < 0.0
        print(f"| {key} | " + " | ".join(cells) + " |")
    if negative:
        print(
            "\na negative cost per step: the cost per robot is not the same at every N here "
            "(past the caches, at a few hundred robots, every part slows down); fit over "
            "smaller N"
        )
    n = max(sizes)
    c = costs[n]
    print(f"\nat N={n}: physics {c['physics'] / totals[n]:.1%} of the step")


BATCHING = {  # name: (leg IK as arrays, IMU chain and step end as arrays)
    "per robot": (False, False),
    "step end as arrays": (False, True),
    "leg IK as arrays": (True, False),
    "both as arrays": (True, True),
}


def _batching_env(n: int, ik: bool, step: bool) -> PushVectorEnv:
    """A native vector env with the leg IK and the step's end batched or not (the two
    switches that ``batched=None`` sets from ``BATCHED_IK_MIN_ENVS`` and
    ``BATCHED_STEP_MIN_ENVS``)."""
    venv = PushVectorEnv(n, disturbances="none", batched=step)
    if ik and venv._engines is None:
        venv._engines = EngineRows([e.sim.engine for e in venv.envs])
    elif not ik:
        venv._engines = None
    return venv


def _time_steps(venv: PushVectorEnv, action: np.ndarray, steps: int) -> float:
    """us per robot step of ``steps`` vector steps."""
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(action)
    return (time.perf_counter() - t0) / (steps * venv.num_envs) * 1e6


def bench_batching(sizes: list[int], steps: int, rounds: int) -> dict[int, Rounds]:
    """us per robot step of each ``BATCHING`` variant at each N (one thread), the variants
    taking turns within each round; ``max(steps, 2000 // N)`` vector steps per variant and
    round, so that small N are not timed over a few milliseconds."""
    out = {}
    for n in sizes:
        venvs = {k: _batching_env(n, *v) for k, v in BATCHING.items()}
        action = np.zeros((n, *venvs["per robot"].single_action_space.shape), dtype=np.float32)
        for venv in venvs.values():
            venv.reset(seed=0)
            for _ in range(WARMUP_STEPS):
                venv.step(action)
        k_steps = max(steps, 2000 // n)
        out[n] = median_rounds(
            rounds,
            lambda v=venvs, a=action, k=k_steps: {x: _time_steps(e, a, k) for x, e in v.items()},
        )
        for venv in venvs.values():
            venv.close()
    return out


def print_batching(sizes: list[int], steps: int, rounds: int) -> None:
    """The per-robot and array paths side by side at each N: where batching starts to pay."""
    res = bench_batching(sizes, steps, rounds)
    print(f"native vector env, 1 thread, max({steps}, 2000 // N) steps x {rounds} rounds at each N")
    print("us per robot step (median round); * marks what batched=None picks\n")
    print("| N | " + " | ".join(BATCHING) + " |")
    print("|---" * (1 + len(BATCHING)) + "|")
    for n in sizes:
        pick = (n >= BATCHED_IK_MIN_ENVS, n >= BATCHED_STEP_MIN_ENVS)
        cells = [f"{res[n][k]:.1f}" + (" *" if v == pick else "") for k, v in BATCHING.items()]
        print(f"| {n} | " + " | ".join(cells) + " |")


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
        default="",
        metavar="SIZES",
        help="only print where the native vector env's step time goes at these robot counts "
        "(e.g. 8,64: also split into a cost per step and per robot)",
    )
    parser.add_argument(
        "--batching",
        default="",
        metavar="SIZES",
        help="only print the per-robot and array paths of the native vector env side by "
        "side at these robot counts (e.g. 1,2,4,8,16,32: where batching pays)",
    )
    args = parser.parse_args(argv)
    if args.steps < 1 or args.rounds < 1:
        parser.error("--steps and --rounds must be >= 1")
    sizes_of = {}
    for name in ("batching", "phases", "sizes", "threads"):
        text = getattr(args, name)
        try:  # --batching and --phases may be left empty (off), the others not
            sizes_of[name] = _ints(text) if text or name in ("sizes", "threads") else []
        except ValueError as exc:
            parser.error(f"--{name}: {exc}")
    if sizes_of["batching"]:
        print_batching(sizes_of["batching"], args.steps, args.rounds)
        return 0
    if sizes_of["phases"]:
        print_phases(sizes_of["phases"], args.steps)
        return 0
    sizes, threads = sizes_of["sizes"], sizes_of["threads"]
    threads = sorted(set(threads))
    print(f"{ENV_ID}, undisturbed walk, {args.steps} control periods x {args.rounds} rounds")
    print("rates in robot control periods per second (median round); env / bare is formed")
    print("within each round: its median [lowest, highest round]\n")
    print("| env | N | threads | env steps/s | bare mj_step steps/s | env / bare |")
    print("|---|---|---|---|---|---|")
    single = bench_single(args.steps, args.rounds)
    print(f"| single gym.make | 1 | 1 | {single['env']:.0f} | {single['bare']:.0f} | "
          f"{_with_span(single, 'ratio')} |")  # fmt: skip
    native: dict[int, Rounds] = {}
    for n in sizes:
        native[n] = r = bench_native(n, threads, args.steps, args.rounds)
        for t in threads:
            print(f"| native vector | {n} | {t} | {r[f'env_{t}']:.0f} | {r[f'bare_{t}']:.0f} | "
                  f"{_with_span(r, f'ratio_{t}')} |")  # fmt: skip
    for mode, n in (("sync", args.sync_envs), ("async", args.async_envs)):
        if n < 1:
            continue
        g = bench_gym_vector(mode, n, args.steps, args.rounds)
        procs = f"{n} procs" if mode == "async" else "1"
        print(f"| gym {mode} vector | {n} | {procs} | {g['env']:.0f} | {g['bare']:.0f} | "
              f"{_with_span(g, 'ratio')} |")  # fmt: skip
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
    print("\ntargets (measured in this run; each ratio within its rounds):")
    ok = True
    if 64 in native and 1 in threads:
        r = native[64]
        ok &= r["ratio_1"] >= TARGET_VECTOR
        print(f"  native N=64, 1 thread / bare mj_step: {_with_span(r, 'ratio_1')} "
              f"(target >= {TARGET_VECTOR})")  # fmt: skip
        if 2 in threads and threads[0] == 1:
            ok &= r["scale_2"] >= TARGET_THREADS
            print(f"  native N=64, 2 threads / 1 thread: {_with_span(r, 'scale_2')} "
                  f"(target >= {TARGET_THREADS})")  # fmt: skip
    ok &= single["ratio"] >= TARGET_SINGLE
    print(f"  single env / bare mj_step: {_with_span(single, 'ratio')} (target >= {TARGET_SINGLE})")
    print(f"  -> {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


def _with_span(r: Rounds, key: str) -> str:
    lo, hi = r.span[key]
    return f"{r[key]:.2f} [{lo:.2f}, {hi:.2f}]"


if __name__ == "__main__":
    sys.exit(main())
