"""Per-update cost of the attitude filters, scalar (N=1) and batched (N=64, 1024).

Run: ``python -m pushbench.scripts.bench_filters [--repeats R]``. Prints µs per ``update``
call and per robot, and the per-robot cost ratio batched/scalar (how much batching saves
when one process steps many simulated robots); and the scalar Python-int path
``update_one`` that the env uses for its single robot.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from pushbench.envs.sensing.fixed_point_filter import FixedPointKalmanFilter
from pushbench.envs.sensing.reference_filters import FloatKalmanFilter
from pushbench.scripts.cli_support import ArgumentParser

BATCHES = (1, 64, 1024)
FILTERS: dict[str, Callable[[int], object]] = {
    "fixed_point/paper": lambda n: FixedPointKalmanFilter(n, gain="paper"),
    "fixed_point/integer": lambda n: FixedPointKalmanFilter(n, gain="integer"),
    "fixed_point/paper checked": lambda n: FixedPointKalmanFilter(n, checked=True),
    "float64": lambda n: FloatKalmanFilter(n),
}


def _best_time(update: Callable[..., object], samples: list[tuple], repeats: int) -> float:
    """Best-of-``repeats`` mean seconds per ``update(*sample)`` after one warm-up pass."""
    for sample in samples:
        update(*sample)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for sample in samples:
            update(*sample)
        best = min(best, (time.perf_counter() - t0) / len(samples))
    return best


def time_update(make: Callable[[int], object], n: int, repeats: int, steps: int = 64) -> float:
    """Seconds per batched ``update`` over ``steps`` pre-generated (N, 3) samples."""
    rng = np.random.default_rng(0)
    acc = rng.integers(0, 1024, size=(steps, n, 3), dtype=np.int32)
    gyro = rng.integers(0, 1024, size=(steps, n, 3), dtype=np.int32)
    filt = make(n)
    return _best_time(filt.update, list(zip(acc, gyro, strict=True)), repeats)  # type: ignore[attr-defined]


def time_update_one(gain: str, repeats: int, steps: int = 64) -> float:
    """Seconds per :meth:`FixedPointKalmanFilter.update_one` (the env's N=1 path, Python
    ints), same protocol as :func:`time_update`."""
    rng = np.random.default_rng(0)
    acc = rng.integers(0, 1024, size=(steps, 3)).tolist()
    gyro = rng.integers(0, 1024, size=(steps, 3)).tolist()
    update = FixedPointKalmanFilter(1, gain=gain).update_one  # type: ignore[arg-type]
    return _best_time(update, list(zip(acc, gyro, strict=True)), repeats)


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = ArgumentParser(prog="pushbench bench-filters", description=__doc__)
    parser.add_argument("--repeats", type=int, default=20, help="best of R timing runs")
    args = parser.parse_args(argv)
    header = f"{'filter':<34}{'N':>6}{'µs/update':>12}{'µs/robot':>11}{'ratio vs N=1':>14}"
    print(header)
    print("-" * len(header))
    for name, make in FILTERS.items():
        scalar = None
        for n in BATCHES:
            t = time_update(make, n, args.repeats) * 1e6
            per = t / n
            scalar = per if scalar is None else scalar
            print(f"{name:<34}{n:>6}{t:>12.1f}{per:>11.3f}{per / scalar:>14.4f}")
    for gain in ("paper", "integer"):
        t = time_update_one(gain, args.repeats) * 1e6
        print(f"{'fixed_point/' + gain + ' update_one':<34}{1:>6}{t:>12.1f}{t:>11.3f}{'':>14}")


if __name__ == "__main__":
    main()
