"""Export the integer filter + classifier as a self-contained C99 module for a microcontroller.

:func:`generate_c` turns an :class:`~pushbench.baselines.integer_classifier.IntegerDetector`
into ``pushbench_detector.h`` / ``pushbench_detector.c``: the per-axis fixed-point Kalman
filter (``gain="integer"``; the paper's, or with ``filter="fixed_point_bias"`` the one with a
gyro-bias state, whose C adds ``bias[2]`` to the state and the output and defines
``PUSHBENCH_HAS_BIAS``) and the integer classifier, with every constant read from the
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
output field per line (:data:`OUTPUT_FIELDS`; for the bias filter's module, which defines
``PUSHBENCH_HAS_BIAS``, the raw bias after them: :data:`BIAS_OUTPUT_FIELDS`); ``driver bench
N`` times N updates over the samples read.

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
    PAPER_FILTER_PIECES,
    SOURCE_NAME,
    SOURCE_TEMPLATE,
)
from pushbench.baselines.c_templates_bias import BIAS_FILTER_PIECES
from pushbench.baselines.integer_classifier import (
    ALPHA_BITS,
    BETA_BITS,
    BIAS_OUTPUT_FIELDS,
    CORDIC_ATAN_UDEG,
    CORDIC_INPUT_SHIFT,
    DETECTOR_FILTERS,
    LEAK_BITS,
    MEM_GAIN_BITS,
    NEUTRAL_BITS,
    OUTPUT_FIELDS,
    RATIO_BITS,
    RECIP_SHIFT,
    IntegerDetector,
    IntegerInstabilityClassifier,
)

__all__ = [
    "BIAS_OUTPUT_FIELDS",
    "CFLAGS",
    "DETECTOR_FILTERS",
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


def _fill(template: str, values: Mapping[str, str], final: bool = True) -> str:
    out = template
    for key, val in values.items():
        out = out.replace(f"@{key}@", val)
    left = re.findall(r"@[A-Z0-9_]+@", out)
    if left and final:
        raise RuntimeError(f"template placeholders left unfilled: {sorted(set(left))}")
    return out


def _paper_filter_values(k: Mapping[str, int]) -> dict[str, str]:
    """The paper filter's constants (:class:`FixedPointKalmanFilter`, one gain shift)."""
    return {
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
    }


def _bias_filter_values(k: Mapping[str, int], state_scale: float) -> dict[str, str]:
    """The bias filter's constants (:class:`FixedPointBiasKalmanFilter`, a shift per gain)."""
    values = {
        "FDT": _i32(k["fdt"]),
        "HALF_FDT": _i32(k["half_fdt"]),
        "OMEGA_SCALE": _i32(k["omega_scale"]),
        "C_Q": _i32(k["c_q"]),
        "HALF_C": _i32(k["half_c"]),
        "BC": str(k["bc"]),
        "SB": str(k["sb"]),
        "HALF_SB": _i32(k["half_sb"]),
        "BIAS_SCALE": f"{state_scale * 2 ** k['sb']:.10g}",
    }
    for i in range(3):
        for j in range(2):
            values[f"K{i}{j}"] = _i32(k[f"k{i}{j}"])
            values[f"HALF{i}{j}"] = _i32(k[f"half{i}{j}"])
            values[f"B{i}{j}"] = str(k[f"b{i}{j}"])
    return values


def _classifier_values(c: IntegerInstabilityClassifier) -> dict[str, str]:
    table = ",\n".join(f"    {_i64(v)}" for v in CORDIC_ATAN_UDEG)
    return {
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


def generate_c(det: IntegerDetector) -> dict[str, str]:
    """``{file name: text}`` of the C module for ``det`` (deterministic), with the filter it
    runs (:attr:`IntegerDetector.filter_kind`)."""
    f = det.filter
    cal = f.calibration
    k = f.integer_constants
    bias = det.filter_kind == "fixed_point_bias"
    pieces = BIAS_FILTER_PIECES if bias else PAPER_FILTER_PIECES
    values = {
        "HASH": params_hash(det),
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
        **(_bias_filter_values(k, f.state_scale) if bias else _paper_filter_values(k)),
        # tilt = (acc_y - zero_y, -acc_x + zero_x), rate = gyro - zero (imu_calibration)
        "TILT_OFF_ROLL": _i32(-cal.acc_zero[1]),
        "TILT_OFF_PITCH": _i32(cal.acc_zero[0]),
        "RATE_OFF_ROLL": _i32(cal.gyro_zero[0]),
        "RATE_OFF_PITCH": _i32(cal.gyro_zero[1]),
        **_classifier_values(det.classifier),
    }
    # The filter's pieces first: they hold placeholders of the constants.
    return {
        name: _fill(_fill(template, pieces, final=False), values)
        for name, template in ((HEADER_NAME, HEADER_TEMPLATE), (SOURCE_NAME, SOURCE_TEMPLATE))
    }


def export_c(
    out_dir: str | os.PathLike[str],
    params: str | os.PathLike[str] | None = None,
    filter: str | None = None,  # the env's imu_filter name, as --filter
) -> tuple[list[Path], str]:
    """Write the module for the parameters file ``params`` (defaults if ``None``) into
    ``out_dir``; ``filter`` (:data:`DETECTOR_FILTERS`), if given, overrides the file's
    ``filter.kind``. Returns the paths and the parameters' hash."""
    filter_kwargs, clf_params = load_params(params)
    if filter is not None:
        filter_kwargs["filter"] = filter
    det = build_detector(filter_kwargs, clf_params)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in generate_c(det).items():
        path = out / name
        path.write_text(text)
        paths.append(path)
    return paths, params_hash(det)
