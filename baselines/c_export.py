"""Export the integer filter + classifier as a self-contained C99 module for a microcontroller.

:func:`generate_c` turns an :class:`~pushbench.baselines.integer_classifier.IntegerDetector`
into ``pushbench_detector.h`` / ``pushbench_detector.c``: the per-axis fixed-point Kalman
filter (``gain="integer"``) and the integer classifier, with every constant read from the
Python objects at export time (nothing numeric lives in the template, so the export follows
whatever the defaults are). The update path is integer only (``int32_t`` where the filter's
overflow proof bounds a value inside int32, ``int64_t`` where the classifier's proof needs
it), no ``float``/``double``, no libm, no ``malloc``; the state is one struct. Right shifts
and divisions of possibly negative values go through floor helpers (C99 leaves ``>>`` of a
negative number implementation-defined and ``/`` truncates, Python floors), and no negative
value is shifted left (undefined in C99): the C equals the Python integer path bit for bit.

The generated text depends only on the parameters (no date, no path), and carries the
SHA-256 of their canonical JSON (:func:`params_hash`), so the same parameters give the same
files and a robot's firmware names the parameters it runs.

:data:`DRIVER_SOURCE` is a small host program around the module (tests and the benchmark):
``driver replay`` reads ``acc_x acc_y acc_z gyro_x gyro_y gyro_z`` per line and prints every
output field per line; ``driver bench N`` times N updates over the samples read.

The parameters (:mod:`~pushbench.baselines.c_export_params`), the C text
(:mod:`~pushbench.baselines.c_templates`) and the host build
(:mod:`~pushbench.baselines.c_build`) are modules of their own, re-exported here.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from pathlib import Path

from pushbench.baselines.c_build import CFLAGS, compile_driver, find_c_compiler, replay_c
from pushbench.baselines.c_export_params import FORMAT_VERSION as FORMAT_VERSION
from pushbench.baselines.c_export_params import (
    build_detector,
    load_params,
    params_hash,
    params_spec,
)
from pushbench.baselines.c_templates import (
    DRIVER_SOURCE,
    HEADER_NAME,
    HEADER_TEMPLATE,
    SOURCE_NAME,
    SOURCE_TEMPLATE,
)
from pushbench.baselines.integer_classifier import (
    ALPHA_BITS,
    BETA_BITS,
    CORDIC_ATAN_UDEG,
    CORDIC_INPUT_SHIFT,
    LEAK_BITS,
    MEM_GAIN_BITS,
    NEUTRAL_BITS,
    OUTPUT_FIELDS,
    RATIO_BITS,
    RECIP_SHIFT,
    IntegerDetector,
)

__all__ = [
    "CFLAGS",
    "DRIVER_SOURCE",
    "OUTPUT_FIELDS",
    "build_detector",
    "compile_driver",
    "export_c",
    "find_c_compiler",
    "generate_c",
    "load_params",
    "params_hash",
    "params_spec",
    "replay_c",
]


# ----------------------------------------------------------------------------- generation
def _i32(v: int) -> str:
    if not -(2**31) <= v <= 2**31 - 1:
        raise ValueError(f"constant {v} does not fit int32_t")
    return f"((int32_t){v})" if v < 0 else f"INT32_C({v})"


def _i64(v: int) -> str:
    if not -(2**63) <= v <= 2**63 - 1:
        raise ValueError(f"constant {v} does not fit int64_t")
    return f"(-INT64_C({-v}))" if v < 0 else f"INT64_C({v})"


def _bounds_comment(det: IntegerDetector) -> str:
    lines = [" *   filter (int32):"]
    for name, v in sorted(det.filter.worst_case.items()):
        lines.append(f" *     |{name}| <= {v:.6g}")
    lines.append(" *   classifier:")
    for name, v in sorted(det.classifier.bounds.items()):
        lines.append(f" *     |{name}| <= {v:.6g}")
    return "\n".join(lines) + "\n"


def _fill(template: str, values: Mapping[str, str]) -> str:
    out = template
    for key, val in values.items():
        out = out.replace(f"@{key}@", val)
    left = re.findall(r"@[A-Z0-9_]+@", out)
    if left:
        raise RuntimeError(f"template placeholders left unfilled: {sorted(set(left))}")
    return out


def generate_c(det: IntegerDetector) -> dict[str, str]:
    """``{file name: text}`` of the C module for ``det`` (deterministic)."""
    f, c = det.filter, det.classifier
    cal = f.calibration
    k = f.integer_constants
    digest = params_hash(det)
    table = ",\n".join(f"    {_i64(v)}" for v in CORDIC_ATAN_UDEG)
    values = {
        "HASH": digest,
        "DT_MS": f"{f.dt * 1000:g}",
        "ADC_MAX": str(cal.adc_max),
        "ACC_ZERO": ", ".join(str(z) for z in cal.acc_zero),
        "GYRO_ZERO": ", ".join(str(z) for z in cal.gyro_zero),
        "F_A": f"{cal.f_a:.10g}",
        "F_OMEGA": f"{cal.f_omega:.10g}",
        "STATE_SCALE": f"{f.state_scale:.10g}",
        "NEUTRAL_BITS": str(NEUTRAL_BITS),
        "RATIO_BITS": str(RATIO_BITS),
        "RATIO_ONE": str(1 << RATIO_BITS),
        "BOUNDS": _bounds_comment(det),
        "FDT": _i32(k["fdt"]),
        "HALF_FDT": _i32(k["half_fdt"]),
        "OMEGA_SCALE": _i32(k["omega_scale"]),
        "C_Q": _i32(k["c_q"]),
        "HALF_C": _i32(k["half_c"]),
        "BC": str(k["bc"]),
        "K00": _i32(k["k00"]),
        "K01": _i32(k["k01"]),
        "K10": _i32(k["k10"]),
        "K11": _i32(k["k11"]),
        "HALF_B": _i32(k["half_b"]),
        "GB": str(k["b"]),
        # tilt = (acc_y - zero_y, -acc_x + zero_x), rate = gyro - zero (imu_calibration)
        "TILT_OFF_ROLL": _i32(-cal.acc_zero[1]),
        "TILT_OFF_PITCH": _i32(cal.acc_zero[0]),
        "RATE_OFF_ROLL": _i32(cal.gyro_zero[0]),
        "RATE_OFF_PITCH": _i32(cal.gyro_zero[1]),
        "ALPHA_BITS": str(ALPHA_BITS),
        "A_PHI_ROLL": _i64(c.a_phi[0]),
        "A_PHI_PITCH": _i64(c.a_phi[1]),
        "A_OMEGA_ROLL": _i64(c.a_omega[0]),
        "A_OMEGA_PITCH": _i64(c.a_omega[1]),
        "BETA_BITS": str(BETA_BITS),
        "BETA_Q": _i64(c.beta_q),
        "NEUTRAL_ONE": _i64(1 << NEUTRAL_BITS),
        "RECIP_SHIFT": str(RECIP_SHIFT),
        "M_ROLL": _i64(c.m_roll),
        "M_FWD": _i64(c.m_fwd),
        "M_BACK": _i64(c.m_back),
        "M_LAT": _i64(c.m_lat),
        "M_VFWD": _i64(c.m_vfwd),
        "M_VBACK": _i64(c.m_vback),
        "MEMORY": "1" if c.memory else "0",
        "FRACTION_Q": _i64(c.fraction_q),
        "LEAK_BITS": str(LEAK_BITS),
        "LEAK_Q": _i64(c.leak_q),
        "MEM_GAIN_BITS": str(MEM_GAIN_BITS),
        "GAIN_Q": _i64(c.gain_q),
        "CORDIC_N": str(len(CORDIC_ATAN_UDEG)),
        "CORDIC_ONE": _i64(1 << CORDIC_INPUT_SHIFT),
        "CORDIC_TABLE": table,
    }
    return {
        HEADER_NAME: _fill(HEADER_TEMPLATE, values),
        SOURCE_NAME: _fill(SOURCE_TEMPLATE, values),
    }


def export_c(
    out_dir: str | os.PathLike[str], params: str | os.PathLike[str] | None = None
) -> tuple[list[Path], str]:
    """Write the module for the parameters file ``params`` (defaults if ``None``) into
    ``out_dir``; returns the paths and the parameters' hash."""
    det = build_detector(*load_params(params))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in generate_c(det).items():
        path = out / name
        path.write_text(text)
        paths.append(path)
    return paths, params_hash(det)
