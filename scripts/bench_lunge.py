"""What the lunge executor can do when the trigger is perfect: an oracle benchmark.

Run: ``python -m pushbench.scripts.bench_lunge [--motion walk] [--delay 0.1] [--gain 0.03]
[--impulses 0.75 1 1.25 1.5 2] [--workers 2]``.

The detector is taken out of the loop: the step request is sent ``--delay`` s after the push
starts (the median alarm latency of the paper's classifier after a push is about 0.1 s), in
the push's direction, ``--gain`` m per N·s of the push's impulse long (the impulse is known
to the oracle, capped by the executor's ``max_offset``). One push of 0.1 s, 8 cm above the
trunk origin, at 2.0 s, from 8 directions, seed 0, 5 s episodes. It prints, per impulse, the
episodes survived of the 8 directions without a step and with the oracle step: the headroom
a detector or a learned policy in ``action_mode="step"`` could reach through the executor.
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

DIRECTIONS = tuple(range(0, 360, 45))
PUSH_AT, PUSH_DURATION, PUSH_HEIGHT, EPISODE_S = 2.0, 0.1, 0.08, 5.0


def _episode(job: tuple[str, float, float, float | None, float]) -> bool:
    """One pushed episode, with the oracle step (``gain`` not None) or none; True: survived."""
    import gymnasium as gym

    import pushbench  # noqa: F401  (registers the ids)
    from pushbench.baselines.evaluation import ENV_IDS
    from pushbench.envs.disturbance_events import Push

    motion, direction, impulse, gain, delay = job
    push = Push(
        force=impulse / PUSH_DURATION,
        duration=PUSH_DURATION,
        direction_deg=direction,
        start_time=PUSH_AT,
        height=PUSH_HEIGHT,
    )
    env = gym.make(
        ENV_IDS[motion],
        max_episode_steps=round(EPISODE_S / 0.01),
        disable_env_checker=True,
        disturbances=[push],
    )
    try:
        _, info = env.reset(seed=0)
        reach = env.unwrapped.max_step_offset
        step = np.zeros(3, dtype=np.float32)
        if gain is not None:
            length = min(reach, gain * impulse)
            a = math.radians(direction)
            step[:] = (1.0, length * math.cos(a) / reach, length * math.sin(a) / reach)
        fired = gain is None
        while True:
            act = np.zeros(3, dtype=np.float32)
            if not fired and float(info["time"]) >= PUSH_AT + delay - 1e-9:
                act, fired = step, True
            _, _, terminated, truncated, info = env.step(act)
            if terminated or truncated:
                return not info["fallen"] and not info["physics_diverged"]
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pushbench bench-lunge", description=__doc__)
    parser.add_argument("--motion", default="walk", choices=("stand", "walk", "kick"))
    parser.add_argument("--delay", type=float, default=0.1, help="s after the push starts")
    parser.add_argument("--gain", type=float, default=0.03, help="m of step per N·s")
    parser.add_argument("--impulses", type=float, nargs="+", default=[0.75, 1.0, 1.25, 1.5, 2.0])
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    if not (math.isfinite(args.delay) and args.delay >= 0):
        parser.error(f"--delay must be >= 0 s, got {args.delay}")
    if not (math.isfinite(args.gain) and args.gain > 0):
        parser.error(f"--gain must be > 0 m per N·s, got {args.gain}")
    bad = [i for i in args.impulses if not (math.isfinite(i) and i > 0)]
    if bad:
        parser.error(f"--impulses must be > 0 N·s, got {bad}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    t0 = time.perf_counter()
    jobs = [
        (args.motion, d, i, g, args.delay)
        for g in (None, args.gain)
        for i in args.impulses
        for d in DIRECTIONS
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        ok = list(pool.map(_episode, jobs, chunksize=2))
    n = len(DIRECTIONS)
    half = len(args.impulses) * n
    print(
        f"{args.motion}: push at {PUSH_AT} s for {PUSH_DURATION} s from {n} directions; "
        f"oracle step {args.delay} s after the push starts, {args.gain} m per N·s"
    )
    print("| impulse (N·s) | survived, no step | survived, oracle step |")
    print("|---|---|---|")
    for k, impulse in enumerate(args.impulses):
        plain = ok[k * n : (k + 1) * n]
        oracle = ok[half + k * n : half + (k + 1) * n]
        print(f"| {impulse:g} | {sum(plain)}/{n} | {sum(oracle)}/{n} |")
    print(
        f"total: {sum(ok[:half])} vs {sum(ok[half:])} of {half}; {time.perf_counter() - t0:.0f} s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
