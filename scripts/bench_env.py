"""Benchmark: env steps per second against bare ``mujoco.mj_step`` on the same model, same run.

The ratio is the env's overhead over the physics it runs (target: the env at >= 60 % of the
bare physics throughput). The bare baseline replays the env's own controls from the same
state, so both integrate the same trajectory. Both run on one core, interleaved in rounds so
machine noise hits both alike; the median round is printed. Episodes run without
disturbances and must not end within ``--steps`` (the robot walks undisturbed).

    python -m pushbench.scripts.bench_env --steps 2000 --rounds 5
"""

from __future__ import annotations

import statistics
import sys
import time

import gymnasium as gym
import mujoco
import numpy as np

import pushbench  # noqa: F401  (registers the ids)
from pushbench.scripts.cli_support import ArgumentParser

TARGET_RATIO = 0.60


def measure(env_id: str, steps: int, rounds: int, **kwargs: object) -> tuple[float, float]:
    """Median (bare physics, env) control periods per second over ``rounds``.

    The bare baseline replays the very controls the env produced from the very state it
    started in, so both integrate the same trajectory (same contacts, same solver work);
    the difference is what the env adds around ``mj_step``.
    """
    env = gym.make(env_id, disturbances="none", **kwargs)
    u = env.unwrapped
    model, data, n_sub = u.model, u.data, u.sim.n_substeps
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, spec))
    bare, full = [], []
    for r in range(rounds):
        env.reset(seed=r)
        mujoco.mj_getState(model, data, state, spec)
        ctrls = np.empty((steps, model.nu))
        t0 = time.perf_counter()
        for i in range(steps):
            env.step(action)
            ctrls[i] = data.ctrl  # (costs ~1 us, inside the env's timing: against the env)
        full.append(steps / (time.perf_counter() - t0))
        mujoco.mj_setState(model, data, state, spec)
        t0 = time.perf_counter()
        for i in range(steps):
            data.ctrl[:] = ctrls[i]
            mujoco.mj_step(model, data, nstep=n_sub)
        bare.append(steps / (time.perf_counter() - t0))
    env.close()
    return statistics.median(bare), statistics.median(full)


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench bench-env", description=__doc__)
    parser.add_argument("--steps", type=int, default=2000, help="control periods per round")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)
    if args.steps < 1 or args.rounds < 1:
        parser.error("--steps and --rounds must be >= 1")
    print("| env | kwargs | bare mj_step (periods/s) | env steps/s | env / bare |")
    print("|---|---|---|---|---|")
    ok = True
    for env_id, kwargs in (
        ("pushbench/Walk-v0", {}),
        ("pushbench/Walk-v0", {"obs_mode": "proprio", "action_mode": "joint_residual"}),
        ("pushbench/Stand-v0", {}),
    ):
        bare, full = measure(env_id, args.steps, args.rounds, **kwargs)
        ratio = full / bare
        ok &= ratio >= TARGET_RATIO
        kw = ", ".join(f"{k}={v}" for k, v in kwargs.items()) or "defaults"
        print(f"| {env_id} | {kw} | {bare:.0f} | {full:.0f} | {ratio:.2f} |")
    print(f"\nTarget: env / bare >= {TARGET_RATIO:.2f} -> {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
