"""Compiling the exported C module with the host driver, and replaying counts through it."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pushbench.baselines.c_templates import DRIVER_SOURCE, SOURCE_NAME
from pushbench.baselines.integer_classifier import BIAS_OUTPUT_FIELDS, OUTPUT_FIELDS

__all__ = ["CFLAGS", "compile_driver", "find_c_compiler", "replay_c"]

CFLAGS: tuple[str, ...] = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2")


def find_c_compiler() -> str | None:
    """``$CC``, else the first of ``cc``, ``gcc``, ``clang`` on PATH, else ``None``."""
    env = os.environ.get("CC")
    if env and shutil.which(env):
        return shutil.which(env)
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


def compile_driver(src_dir: str | os.PathLike[str], build_dir: str | os.PathLike[str]) -> Path:
    """Compile the module (``-c``, to ``pushbench_detector.o``) and the host driver with
    :data:`CFLAGS`; returns the driver's path. ``RuntimeError`` with the compiler's message
    if either does not build, or when no compiler is installed."""
    cc = find_c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (set CC, or install gcc: apt-get install gcc)")
    src, build = Path(src_dir), Path(build_dir)
    build.mkdir(parents=True, exist_ok=True)
    (build / "driver.c").write_text(DRIVER_SOURCE)
    obj = build / "pushbench_detector.o"
    exe = build / "pushbench_driver"
    cmds = [
        [cc, *CFLAGS, "-c", str(src / SOURCE_NAME), "-o", str(obj)],
        [cc, *CFLAGS, f"-I{src}", str(build / "driver.c"), str(obj), "-o", str(exe)],
    ]
    for cmd in cmds:
        res = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if res.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{res.stderr}")
    return exe


def replay_c(driver: str | os.PathLike[str], counts: NDArray[np.integer]) -> NDArray[np.int64]:
    """Run ``driver replay`` on (n, 6) counts; (n, len(OUTPUT_FIELDS)) int64 outputs, or
    (n, len(BIAS_OUTPUT_FIELDS)) for a bias-filter module (its driver prints the bias)."""
    arr = np.asarray(counts)
    if arr.ndim != 2 or arr.shape[1] != 6 or arr.dtype.kind not in "iu":
        raise ValueError(f"counts must be an (n, 6) integer array, got {arr.shape} {arr.dtype}")
    text = "\n".join(" ".join(map(str, row)) for row in arr.tolist()) + "\n"
    res = subprocess.run(
        [str(driver), "replay"], input=text, capture_output=True, text=True, check=True
    )
    lines = res.stdout.splitlines()
    width = len(lines[0].split()) if lines else len(OUTPUT_FIELDS)
    if width not in (len(OUTPUT_FIELDS), len(BIAS_OUTPUT_FIELDS)):
        raise RuntimeError(f"driver replay printed {width} fields per line: {lines[0]!r}")
    out = np.array(res.stdout.split(), dtype=np.int64)
    return out.reshape(-1, width)
