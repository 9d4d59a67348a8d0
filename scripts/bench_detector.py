"""ns per update: the exported C detector against the Python ``update_one``, in one run.

Run: ``pushbench bench-detector [--c-updates 2000000] [--py-updates 50000]
[--filter fixed_point|fixed_point_bias]``. Exports the module with the current defaults (and
the chosen integer filter, the paper's by default) into a temporary folder, compiles it with
``cc -std=c99 -Wall -Wextra -Werror -O2`` (:data:`~pushbench.baselines.c_export.CFLAGS`),
and replays the shipped sample log's counts in a loop: the C ``pushbench_update`` (filter +
classifier), that Python filter's ``update_one`` (both gain forms; the env runs
``"paper"``) and the Python integer detector (filter + integer classifier, what the C
equals). Prints ns per update and the ratios to the C, plus ``size`` of the compiled object
and ``sizeof(pushbench_state)``.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from pushbench.baselines.c_export import DETECTOR_FILTERS, compile_driver, export_c
from pushbench.baselines.imu_log import read_log, sample_log_path
from pushbench.baselines.integer_classifier import IntegerDetector
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter
from pushbench.envs.sensing.fixed_point_filter import FixedPointKalmanFilter
from pushbench.scripts.cli_support import ArgumentParser


def _time_python(
    step: Callable[[list[int], list[int]], object], rows: list, n: int
) -> tuple[float, float]:
    """(mean, fastest pass) ns per call over ``n`` calls in passes over ``rows`` — the same
    protocol as the C driver's ``bench``."""
    total, best, done = 0, float("inf"), 0
    while done < n:
        m = min(len(rows), n - done)
        t0 = time.perf_counter_ns()
        for r in rows[:m]:
            step(r[0], r[1])
        ns = time.perf_counter_ns() - t0
        total += ns
        if m == len(rows):
            best = min(best, ns / m)
        done += m
    return total / n, best


def main(argv: Sequence[str] | None = None) -> int:
    ap = ArgumentParser(prog="pushbench bench-detector", description=__doc__)
    ap.add_argument("--c-updates", type=int, default=2_000_000)
    ap.add_argument("--py-updates", type=int, default=100_000)
    ap.add_argument("--filter", choices=DETECTOR_FILTERS, default="fixed_point")
    args = ap.parse_args(argv)
    if args.c_updates < 1 or args.py_updates < 1:
        ap.error("--c-updates and --py-updates must be >= 1")
    counts = read_log(sample_log_path()).counts
    rows = [(r[:3], r[3:]) for r in counts.tolist()]
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp)
        export_c(src, filter=args.filter)
        exe = compile_driver(src, src / "build")
        text = "\n".join(" ".join(map(str, r)) for r in counts.tolist()) + "\n"
        res = subprocess.run(
            [str(exe), "bench", str(args.c_updates)],
            input=text,
            capture_output=True,
            text=True,
            check=True,
        )
        n, total, best_pass, passlen, state_bytes = (int(v) for v in res.stdout.split())
        c_mean, c_best = total / n, best_pass / passlen
        size_tool = shutil.which("size")
        size_out = (
            subprocess.run(
                [size_tool, str(src / "build" / "pushbench_detector.o")],
                capture_output=True,
                text=True,
                check=True,
            ).stdout.strip()
            if size_tool
            else "(no `size` tool on PATH)"
        )
    timings = {"C pushbench_update (filter + classifier)": (c_mean, c_best)}
    bias = args.filter == "fixed_point_bias"
    cls = FixedPointBiasKalmanFilter if bias else FixedPointKalmanFilter
    for gain in ("paper", "integer"):
        f = cls(1, gain=gain)  # type: ignore[arg-type]
        timings[f"Python update_one, gain={gain!r} ({'bias ' if bias else ''}filter)"] = (
            _time_python(f.update_one, rows, args.py_updates)
        )
    det = IntegerDetector(filter=args.filter)
    timings["Python IntegerDetector.update (filter + classifier)"] = _time_python(
        det.update, rows, args.py_updates
    )
    print(f"{len(rows)}-sample passes (the shipped log); mean over all updates and fastest pass")
    print(f"{'path':<54}{'ns mean':>10}{'× C':>8}{'ns fastest':>12}{'× C':>8}")
    for name, (mean, fast) in timings.items():
        print(f"{name:<54}{mean:>10.1f}{mean / c_mean:>8.1f}{fast:>12.1f}{fast / c_best:>8.1f}")
    print(f"sizeof(pushbench_state) = {state_bytes} bytes")
    print(f"size pushbench_detector.o ({' '.join(['cc', '-std=c99', '-O2'])}):\n{size_out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
