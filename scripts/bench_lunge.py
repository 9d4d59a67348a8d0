"""What the step executor can do when the trigger is perfect: an oracle benchmark.

Run: ``python -m pushbench.scripts.bench_lunge [--motion walk] [--executor capture|lunge]
[--delay 0.1] [--gain 0.03] [--impulses 0.75 1 1.25 1.5 2] [--workers 2]``.

The detector is taken out of the loop: the step request is sent ``--delay`` s after the push
starts (the median alarm latency of the paper's classifier after a push is about 0.1 s), in
the push's direction, ``--gain`` m per N·s of the push's impulse long (the impulse is known
to the oracle, capped by the executor's ``max_offset``), once (the capture-step executor then
recovers for its ``release_time``; the lunge runs its course). One push of 0.1 s, 8 cm above the
trunk origin, at 2.0 s, from 8 directions, seed 0, 5 s episodes. It prints, per impulse, the
episodes survived of the 8 directions without a step and with the oracle step, then the same
per direction over the impulses: the headroom a detector or a learned policy in
``action_mode="step"`` could reach through the executor, and where it is.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from pushbench.scripts.cli_support import ArgumentParser

DIRECTIONS = tuple(range(0, 360, 45))
PUSH_AT, PUSH_DURATION, PUSH_HEIGHT, EPISODE_S = 2.0, 0.1, 0.08, 5.0


class _OracleStep:
    """Sends one step request at a fixed time, whatever it observes (the oracle trigger)."""

    def __init__(self, action: np.ndarray, at_s: float, dt: float) -> None:
        self.action, self.at_s, self.dt, self.steps = action, at_s, dt, 0

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | bool | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        t = self.steps * self.dt  # the observation's time (reset at 0)
        self.steps += 1
        fire = self.at_s - 1e-9 <= t < self.at_s + self.dt - 1e-9
        return (self.action if fire else np.zeros_like(self.action)), state


def _episode(job: tuple[str, float, float, float | None, float, str]) -> bool:
    """One pushed episode, with the oracle step (``gain`` not None) or none; True: survived."""
    from pushbench.baselines.evaluation import push_spec, simulate
    from pushbench.baselines.policy_api import PolicyContext

    motion, direction, impulse, gain, delay, executor = job
    spec = push_spec(
        "no-reflex", motion, direction, 0, impulse, PUSH_AT, PUSH_DURATION, PUSH_HEIGHT,
        EPISODE_S, None, None, False, {"step_executor": executor},
    )  # fmt: skip
    if gain is None:
        return bool(simulate(spec)["survived"])

    def oracle(context: PolicyContext) -> _OracleStep:
        reach = context.max_step_offset
        length = min(reach, gain * impulse)
        a = math.radians(direction)
        step = context.step_action(length * math.cos(a), length * math.sin(a))
        return _OracleStep(step, PUSH_AT + delay, context.control_dt)

    return bool(simulate(spec, oracle)["survived"])


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench bench-lunge", description=__doc__)
    parser.add_argument("--motion", default="walk", choices=("stand", "walk", "kick"))
    parser.add_argument("--executor", default="capture", choices=("capture", "lunge"))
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
        (args.motion, d, i, g, args.delay, args.executor)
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
        f"oracle step {args.delay} s after the push starts, {args.gain} m per N·s, "
        f"executor {args.executor!r}"
    )
    print("| impulse (N·s) | survived, no step | survived, oracle step |")
    print("|---|---|---|")
    for k, impulse in enumerate(args.impulses):
        plain = ok[k * n : (k + 1) * n]
        oracle = ok[half + k * n : half + (k + 1) * n]
        print(f"| {impulse:g} | {sum(plain)}/{n} | {sum(oracle)}/{n} |")
    # Per direction, over the impulses: where the oracle step helps and where it cannot.
    m = len(args.impulses)
    print("| direction (deg) | survived, no step | survived, oracle step |")
    print("|---|---|---|")
    for j, direction in enumerate(DIRECTIONS):
        plain = sum(ok[k * n + j] for k in range(m))
        oracle = sum(ok[half + k * n + j] for k in range(m))
        print(f"| {direction} | {plain}/{m} | {oracle}/{m} |")
    print(
        f"total: {sum(ok[:half])} vs {sum(ok[half:])} of {half}; {time.perf_counter() - t0:.0f} s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
