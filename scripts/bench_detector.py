"""ns per update: the exported C detector against the Python ``update_one``, in one run.

Run: ``pushbench bench-detector [--c-updates 2000000] [--py-updates 50000]``. Exports the
module with the current defaults into a temporary folder, compiles it with
``cc -std=c99 -Wall -Wextra -Werror -O2`` (:data:`~pushbench.baselines.c_export.CFLAGS`),
and replays the shipped sample log's counts in a loop: the C ``pushbench_update`` (filter +
classifier), the Python filter's ``update_one`` (both gain forms; the env runs
``"paper"``) and the Python integer detector (filter + integer classifier, what the C
equals). Prints ns per update and the ratios to the C, plus ``size`` of the compiled object
and ``sizeof(pushbench_state)``.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from pushbench.baselines.c_export import compile_driver, export_c
from pushbench.baselines.imu_log import read_log, sample_log_path
from pushbench.baselines.integer_classifier import IntegerDetector
from pushbench.envs.fixed_point_filter import FixedPointKalmanFilter


def _time_python(step: Callable[[list[int], list[int]], object], rows: list, n: int) -> float:
    """ns per call, best of 3 passes of ``n`` calls."""
    best = float("inf")
    k = len(rows)
    for _ in range(3):
        t0 = time.perf_counter_ns()
        for i in range(n):
            r = rows[i % k]
            step(r[0], r[1])
        best = min(best, (time.perf_counter_ns() - t0) / n)
    return best


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--c-updates", type=int, default=2_000_000)
    ap.add_argument("--py-updates", type=int, default=50_000)
    args = ap.parse_args(argv)
    if args.c_updates < 1 or args.py_updates < 1:
        ap.error("--c-updates and --py-updates must be >= 1")
    counts = read_log(sample_log_path()).counts
    rows = [(r[:3], r[3:]) for r in counts.tolist()]
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp)
        export_c(src)
        exe = compile_driver(src, src / "build")
        text = "\n".join(" ".join(map(str, r)) for r in counts.tolist()) + "\n"
        best = float("inf")
        for _ in range(3):
            res = subprocess.run(
                [str(exe), "bench", str(args.c_updates)],
                input=text,
                capture_output=True,
                text=True,
                check=True,
            )
            n, ns, state_bytes = (int(v) for v in res.stdout.split())
            best = min(best, ns / n)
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
    timings = {"C pushbench_update (filter + classifier)": best}
    for gain in ("paper", "integer"):
        f = FixedPointKalmanFilter(1, gain=gain)  # type: ignore[arg-type]
        timings[f"Python update_one, gain={gain!r} (filter)"] = _time_python(
            f.update_one, rows, args.py_updates
        )
    det = IntegerDetector()
    timings["Python IntegerDetector.update (filter + classifier)"] = _time_python(
        det.update, rows, args.py_updates
    )
    print(f"{'path':<54}{'ns/update':>11}{'× C':>9}")
    for name, ns in timings.items():
        print(f"{name:<54}{ns:>11.1f}{ns / best:>9.1f}")
    print(f"sizeof(pushbench_state) = {state_bytes} bytes")
    print(f"size pushbench_detector.o ({' '.join(['cc', '-std=c99', '-O2'])}):\n{size_out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
