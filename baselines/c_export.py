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
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shutil
import subprocess
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushbench.baselines.classifier import ClassifierParams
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
from pushbench.envs.sensing.imu_calibration import ImuCalibration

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

FORMAT_VERSION = 1
HEADER_NAME = "pushbench_detector.h"
SOURCE_NAME = "pushbench_detector.c"
CFLAGS: tuple[str, ...] = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2")
_FILTER_KEYS = frozenset({"dt", "Q", "R", "state_shift", "calibration"})
_CAL_KEYS = frozenset(f.name for f in fields(ImuCalibration))
_CLF_KEYS = frozenset(f.name for f in fields(ClassifierParams))


# ----------------------------------------------------------------------------- parameters
def load_params(path: str | os.PathLike[str] | None) -> tuple[dict[str, Any], ClassifierParams]:
    """``(filter_kwargs, classifier_params)`` from a JSON file, or the defaults for ``None``.

    The file is ``{"filter": {...}, "classifier": {...}}``, both optional: ``filter`` takes
    ``dt``, ``Q``, ``R`` (2×2, SI), ``state_shift`` and ``calibration`` (the fields of
    :class:`~pushbench.envs.sensing.imu_calibration.ImuCalibration`); ``classifier`` the fields of
    :class:`~pushbench.baselines.classifier.ClassifierParams` (``"inf"`` for an off bound).
    Unknown keys are refused, naming them.
    """
    if path is None:
        return {}, ClassifierParams()
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"params={str(path)!r}: cannot read it ({exc.strerror})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"params={str(path)!r} is not valid JSON: {exc}") from None
    if not isinstance(data, dict) or set(data) - {"filter", "classifier"}:
        raise ValueError(
            f"params={str(path)!r} must be a JSON object with the keys 'filter' and/or "
            f"'classifier', got {sorted(data) if isinstance(data, dict) else type(data).__name__}"
        )
    flt = _section(data, "filter", _FILTER_KEYS, path)
    clf = _section(data, "classifier", _CLF_KEYS, path)
    kwargs: dict[str, Any] = {k: v for k, v in flt.items() if k != "calibration"}
    if "calibration" in flt:
        cal = flt["calibration"]
        if not isinstance(cal, dict) or set(cal) - _CAL_KEYS:
            raise ValueError(
                f"params={str(path)!r}: filter.calibration must be an object with keys from "
                f"{sorted(_CAL_KEYS)}, got {cal!r}"
            )
        kwargs["calibration"] = ImuCalibration(**cal)
    clf_kw = {k: _inf(v) for k, v in clf.items()}
    return kwargs, ClassifierParams(**clf_kw)


def _section(data: dict[str, Any], name: str, keys: frozenset[str], path: Any) -> dict[str, Any]:
    sec = data.get(name, {})
    if not isinstance(sec, dict):
        raise ValueError(f"params={str(path)!r}: {name!r} must be an object, got {sec!r}")
    unknown = set(sec) - keys
    if unknown:
        raise ValueError(
            f"params={str(path)!r}: unknown {name} keys {sorted(unknown)}; allowed: {sorted(keys)}"
        )
    return sec


def _inf(value: Any) -> Any:
    """JSON has no infinity: ``"inf"`` stands for an off bound (also inside pairs)."""
    if value == "inf":
        return math.inf
    if isinstance(value, list):
        return tuple(_inf(v) for v in value)
    return value


def build_detector(
    filter_kwargs: Mapping[str, Any] | None = None, params: ClassifierParams | None = None
) -> IntegerDetector:
    """The Python integer path for these parameters (what the C reproduces)."""
    return IntegerDetector(params, **dict(filter_kwargs or {}))


def params_spec(det: IntegerDetector) -> dict[str, Any]:
    """Everything the generated C depends on: source parameters and baked integers."""
    f, c = det.filter, det.classifier
    cal = f.calibration
    k = f.integer_constants
    return {
        "format": FORMAT_VERSION,
        "filter": {
            "dt": f.dt,
            "gain": f.gain.tolist(),
            "state_scale": f.state_scale,
            "calibration": {
                "acc_zero": list(cal.acc_zero),
                "acc_counts_per_mps2": cal.acc_counts_per_mps2,
                "gyro_zero": list(cal.gyro_zero),
                "gyro_counts_per_radps": cal.gyro_counts_per_radps,
                "adc_max": cal.adc_max,
                "g": cal.g,
            },
            "integers": k,
        },
        "classifier": {
            "params": {
                fl.name: _json_number(getattr(c.params, fl.name)) for fl in fields(c.params)
            },
            "integers": {
                "a_phi": list(c.a_phi),
                "a_omega": list(c.a_omega),
                "beta_q": c.beta_q,
                "m_roll": c.m_roll,
                "m_fwd": c.m_fwd,
                "m_back": c.m_back,
                "m_lat": c.m_lat,
                "m_vfwd": c.m_vfwd,
                "m_vback": c.m_vback,
                "memory": int(c.memory),
                "fraction_q": c.fraction_q,
                "leak_q": c.leak_q,
                "gain_q": c.gain_q,
                "cordic_atan_udeg": list(CORDIC_ATAN_UDEG),
            },
        },
    }


def _json_number(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_json_number(v) for v in value]
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return value


def params_hash(det: IntegerDetector) -> str:
    """SHA-256 (hex) of the canonical JSON of :func:`params_spec`."""
    text = json.dumps(params_spec(det), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


# ----------------------------------------------------------------------------- generation
def _i32(v: int) -> str:
    if not -(2**31) <= v <= 2**31 - 1:
        raise ValueError(f"constant {v} does not fit int32_t")
    return f"((int32_t){v})" if v < 0 else f"INT32_C({v})"


def _i64(v: int) -> str:
    if not -(2**63) <= v <= 2**63 - 1:
        raise ValueError(f"constant {v} does not fit int64_t")
    return f"(-INT64_C({-v}))" if v < 0 else f"INT64_C({v})"


_HEADER = """\
/* pushbench_detector.h - generated by `pushbench export-c`; do not edit.
 *
 * The fixed-point Kalman filter (Radkhah et al., CLAWAR 2010, section 2.3) and the
 * instability classifier (section 3) of pushbench, integer only: bit-identical to
 * pushbench.baselines.integer_classifier.IntegerDetector with the same parameters.
 * Parameters sha256: @HASH@
 *
 * Call pushbench_init() once, then pushbench_update() every @DT_MS@ ms with raw ADC counts.
 *
 * Units
 *   input   raw ADC counts in [0, @ADC_MAX@] (acc x, y, z; gyro x, y, z). Zeros: acc
 *           (@ACC_ZERO@), gyro (@GYRO_ZERO@); @F_A@ acc counts per rad of tilt,
 *           @F_OMEGA@ gyro counts per rad/s.
 *   phi, omega, L, deviation   state counts: @STATE_SCALE@ counts = 1 rad (angle, L, D)
 *           or 1 rad/s (rate); axis 0 = roll (left side up > 0), 1 = pitch (nose down > 0).
 *   neutral  state counts * 2^@NEUTRAL_BITS@.
 *   score, intensity  Q@RATIO_BITS@ (PUSHBENCH_RATIO_ONE = 1.0): score = the largest
 *           ratio |D| / bound; unstable = score > PUSHBENCH_RATIO_ONE; intensity = the
 *           vector ratio |D| / bound(direction).
 *   direction_cdeg  fall direction in 0.01 deg [0, 36000): 0 forward, 9000 left,
 *           -1 for a zero deviation.
 *
 * Overflow bound (proved by the Python constructors for every input in [0, @ADC_MAX@]):
@BOUNDS@ *   int32_t values stay within +-2147483647, int64_t values within +-9.22e18.
 *   Counts outside [0, @ADC_MAX@] are refused (status PUSHBENCH_ERR_RANGE, state unchanged).
 */
#ifndef PUSHBENCH_DETECTOR_H
#define PUSHBENCH_DETECTOR_H

#include <stdint.h>

#define PUSHBENCH_PARAMS_SHA256 "@HASH@"
#define PUSHBENCH_ADC_MAX @ADC_MAX@
#define PUSHBENCH_RATIO_ONE INT64_C(@RATIO_ONE@)
#define PUSHBENCH_OK 0
#define PUSHBENCH_ERR_RANGE 1

typedef struct {
    int32_t acc[3];  /* x, y, z */
    int32_t gyro[3]; /* x, y, z */
} pushbench_counts;

typedef struct {
    int32_t phi[2];     /* filter angle state, state counts */
    int32_t omega[2];   /* filter rate state, state counts */
    int32_t neutral[2]; /* adaptive neutral N_L, state counts * 2^@NEUTRAL_BITS@ */
    int64_t memory;     /* leaky integral of the section 5.2 memory (0 when off) */
} pushbench_state;

typedef struct {
    int32_t status; /* PUSHBENCH_OK or PUSHBENCH_ERR_RANGE (then nothing else is set) */
    int32_t phi[2];
    int32_t omega[2];
    int32_t L[2];
    int32_t neutral[2];
    int32_t deviation[2];
    int32_t unstable; /* 1: score > PUSHBENCH_RATIO_ONE */
    int32_t direction_cdeg;
    int64_t score;
    int64_t intensity;
} pushbench_output;

extern const char pushbench_params_sha256[];

void pushbench_init(pushbench_state *s);
pushbench_output pushbench_update(pushbench_state *s, const pushbench_counts *in);

#endif /* PUSHBENCH_DETECTOR_H */
"""

_SOURCE = """\
/* pushbench_detector.c - generated by `pushbench export-c`; do not edit.
 * Parameters sha256: @HASH@ */
#include "pushbench_detector.h"

const char pushbench_params_sha256[] = PUSHBENCH_PARAMS_SHA256;

/* filter (pushbench.envs.sensing.fixed_point_filter, gain="integer") */
#define FDT @FDT@
#define HALF_FDT @HALF_FDT@
#define OMEGA_SCALE @OMEGA_SCALE@
#define C_Q @C_Q@
#define HALF_C @HALF_C@
#define BC @BC@
#define K00 @K00@
#define K01 @K01@
#define K10 @K10@
#define K11 @K11@
#define HALF_B @HALF_B@
#define GB @GB@
#define TILT_OFF_ROLL @TILT_OFF_ROLL@
#define TILT_OFF_PITCH @TILT_OFF_PITCH@
#define RATE_OFF_ROLL @RATE_OFF_ROLL@
#define RATE_OFF_PITCH @RATE_OFF_PITCH@

/* classifier (pushbench.baselines.integer_classifier) */
#define ALPHA_BITS @ALPHA_BITS@
#define A_PHI_ROLL @A_PHI_ROLL@
#define A_PHI_PITCH @A_PHI_PITCH@
#define A_OMEGA_ROLL @A_OMEGA_ROLL@
#define A_OMEGA_PITCH @A_OMEGA_PITCH@
#define BETA_BITS @BETA_BITS@
#define BETA_Q @BETA_Q@
#define NEUTRAL_BITS @NEUTRAL_BITS@
#define NEUTRAL_ONE @NEUTRAL_ONE@
#define RECIP_SHIFT @RECIP_SHIFT@
#define M_ROLL @M_ROLL@
#define M_FWD @M_FWD@
#define M_BACK @M_BACK@
#define M_LAT @M_LAT@
#define M_VFWD @M_VFWD@
#define M_VBACK @M_VBACK@
#define MEMORY @MEMORY@
#define FRACTION_Q @FRACTION_Q@
#define LEAK_BITS @LEAK_BITS@
#define LEAK_Q @LEAK_Q@
#define MEM_GAIN_BITS @MEM_GAIN_BITS@
#define GAIN_Q @GAIN_Q@
#define CORDIC_N @CORDIC_N@
#define CORDIC_ONE @CORDIC_ONE@

static const int64_t cordic_atan_udeg[CORDIC_N] = {
@CORDIC_TABLE@
};

/* floor(v / 2^s) without shifting a negative number (implementation-defined in C99) */
static int32_t fshr32(int32_t v, int s)
{
    return v >= 0 ? (int32_t)(v >> s) : (int32_t)(-(int32_t)((uint32_t)(-(v + 1)) >> s) - 1);
}

static int64_t fshr64(int64_t v, int s)
{
    return v >= 0 ? (v >> s) : -(int64_t)((uint64_t)(-(v + 1)) >> s) - 1;
}

/* floor(a / b) for b > 0 (C's / truncates towards zero) */
static int32_t floor_div32(int32_t a, int32_t b)
{
    int32_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

static int64_t floor_div64(int64_t a, int64_t b)
{
    int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

static uint64_t isqrt64(uint64_t n)
{
    uint64_t r = 0, bit = (uint64_t)1 << 62;
    while (bit > n) {
        bit >>= 2;
    }
    while (bit != 0) {
        if (n >= r + bit) {
            n -= r + bit;
            r = (r >> 1) + bit;
        } else {
            r >>= 1;
        }
        bit >>= 2;
    }
    return r;
}

/* Q@RATIO_BITS@ |v| / B for the reciprocal m of B (m = 0: the bound is off, ratio 0) */
static int64_t ratio(int32_t v, int64_t m)
{
    int64_t a = v < 0 ? -(int64_t)v : (int64_t)v;
    return (a * m + (INT64_C(1) << (RECIP_SHIFT - 1))) >> RECIP_SHIFT;
}

static int32_t direction_cdeg(int32_t d_roll, int32_t d_pitch)
{
    int64_t x, y, z = 0, dx, dy;
    int i;
    if (d_roll == 0 && d_pitch == 0) {
        return -1;
    }
    x = (int64_t)d_pitch * CORDIC_ONE;
    y = -(int64_t)d_roll * CORDIC_ONE;
    if (x < 0) {
        x = -x;
        y = -y;
        z = INT64_C(180000000);
    }
    for (i = 0; i < CORDIC_N; ++i) {
        dx = fshr64(y, i);
        dy = fshr64(x, i);
        if (y > 0) {
            x += dx;
            y -= dy;
            z += cordic_atan_udeg[i];
        } else {
            x -= dx;
            y += dy;
            z -= cordic_atan_udeg[i];
        }
    }
    z = floor_div64(z + 5000, 10000) % 36000;
    return (int32_t)(z < 0 ? z + 36000 : z);
}

void pushbench_init(pushbench_state *s)
{
    int i;
    for (i = 0; i < 2; ++i) {
        s->phi[i] = 0;
        s->omega[i] = 0;
        s->neutral[i] = 0;
    }
    s->memory = 0;
}

pushbench_output pushbench_update(pushbench_state *s, const pushbench_counts *in)
{
    static const pushbench_output zero;
    pushbench_output o = zero;
    int32_t tilt[2], rate[2];
    int64_t r_lat, r_sag, intensity, score, r;
    int i;

    for (i = 0; i < 3; ++i) {
        if (in->acc[i] < 0 || in->acc[i] > PUSHBENCH_ADC_MAX || in->gyro[i] < 0 ||
            in->gyro[i] > PUSHBENCH_ADC_MAX) {
            o.status = PUSHBENCH_ERR_RANGE;
            return o;
        }
    }
    /* roll: +(acc_y - zero_y), pitch: -(acc_x - zero_x); rates: gyro_x, gyro_y - zero */
    tilt[0] = in->acc[1] + TILT_OFF_ROLL;
    tilt[1] = -in->acc[0] + TILT_OFF_PITCH;
    rate[0] = in->gyro[0] - RATE_OFF_ROLL;
    rate[1] = in->gyro[1] - RATE_OFF_PITCH;

    for (i = 0; i < 2; ++i) {
        int32_t phi = s->phi[i], omega = s->omega[i];
        int32_t phi_prior = phi + floor_div32(omega + HALF_FDT, FDT);
        int32_t phi_meas = fshr32(tilt[i] * C_Q + HALF_C, BC);
        int32_t y_phi = phi_meas - phi_prior;
        int32_t y_omega = rate[i] * OMEGA_SCALE - omega;
        int32_t c0 = fshr32(K00 * y_phi + K01 * y_omega + HALF_B, GB);
        int32_t c1 = fshr32(K10 * y_phi + K11 * y_omega + HALF_B, GB);
        s->phi[i] = phi_prior + c0;
        s->omega[i] = omega + c1;
        o.phi[i] = s->phi[i];
        o.omega[i] = s->omega[i];
    }

    o.L[0] = (int32_t)fshr64((int64_t)A_PHI_ROLL * s->phi[0] + (int64_t)A_OMEGA_ROLL * s->omega[0] +
                                 (INT64_C(1) << (ALPHA_BITS - 1)),
                             ALPHA_BITS);
    o.L[1] = (int32_t)fshr64((int64_t)A_PHI_PITCH * s->phi[1] +
                                 (int64_t)A_OMEGA_PITCH * s->omega[1] +
                                 (INT64_C(1) << (ALPHA_BITS - 1)),
                             ALPHA_BITS);
    for (i = 0; i < 2; ++i) {
        int64_t diff = (int64_t)o.L[i] * NEUTRAL_ONE - s->neutral[i];
        int64_t step = fshr64(BETA_Q * diff + (INT64_C(1) << (BETA_BITS - 1)), BETA_BITS);
        s->neutral[i] += (int32_t)step;
        o.neutral[i] = s->neutral[i];
        o.deviation[i] =
            o.L[i] - fshr32(s->neutral[i] + (INT32_C(1) << (NEUTRAL_BITS - 1)), NEUTRAL_BITS);
    }

    r_lat = ratio(o.deviation[0], M_LAT);
    r_sag = ratio(o.deviation[1], o.deviation[1] >= 0 ? M_VFWD : M_VBACK);
    intensity = (int64_t)isqrt64((uint64_t)(r_lat * r_lat + r_sag * r_sag));
    score = intensity;
    r = ratio(o.deviation[0], M_ROLL);
    score = r > score ? r : score;
    r = ratio(o.deviation[1], o.deviation[1] >= 0 ? M_FWD : M_BACK);
    score = r > score ? r : score;
#if MEMORY
    {
        int64_t excess = intensity > FRACTION_Q ? intensity - FRACTION_Q : 0;
        s->memory =
            fshr64(LEAK_Q * s->memory + (INT64_C(1) << (LEAK_BITS - 1)), LEAK_BITS) + excess;
        score += fshr64(GAIN_Q * s->memory + (INT64_C(1) << (MEM_GAIN_BITS - 1)), MEM_GAIN_BITS);
    }
#endif
    o.score = score;
    o.intensity = intensity;
    o.unstable = score > PUSHBENCH_RATIO_ONE ? 1 : 0;
    o.direction_cdeg = direction_cdeg(o.deviation[0], o.deviation[1]);
    o.status = PUSHBENCH_OK;
    return o;
}
"""

DRIVER_SOURCE = """\
/* Host driver for pushbench_detector (tests and benchmark; not part of the module). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "pushbench_detector.h"

static int read_counts(pushbench_counts *c)
{
    return scanf("%d %d %d %d %d %d", &c->acc[0], &c->acc[1], &c->acc[2], &c->gyro[0],
                 &c->gyro[1], &c->gyro[2]) == 6;
}

int main(int argc, char **argv)
{
    pushbench_state s;
    pushbench_counts c;
    pushbench_init(&s);
    if (argc >= 2 && strcmp(argv[1], "replay") == 0) {
        while (read_counts(&c)) {
            pushbench_output o = pushbench_update(&s, &c);
            printf("%d %d %d %d %d %d %d %d %d %d %d %d %d %lld %lld\\n", (int)o.status,
                   (int)o.phi[0], (int)o.phi[1], (int)o.omega[0], (int)o.omega[1], (int)o.L[0],
                   (int)o.L[1], (int)o.neutral[0], (int)o.neutral[1], (int)o.deviation[0],
                   (int)o.deviation[1], (int)o.unstable, (int)o.direction_cdeg,
                   (long long)o.score, (long long)o.intensity);
        }
        return 0;
    }
    if (argc >= 3 && strcmp(argv[1], "bench") == 0) {
        long n = strtol(argv[2], NULL, 10), cap = 1024, len = 0, i;
        pushbench_counts *buf = malloc((size_t)cap * sizeof *buf);
        struct timespec t0, t1;
        long long total = 0, best = -1;
        volatile int64_t sink = 0;
        while (buf != NULL && read_counts(&c)) {
            if (len == cap) {
                cap *= 2;
                buf = realloc(buf, (size_t)cap * sizeof *buf);
                if (buf == NULL) {
                    break;
                }
            }
            buf[len++] = c;
        }
        if (buf == NULL || len == 0 || n <= 0) {
            fprintf(stderr, "bench: need samples on stdin and N > 0\\n");
            return 2;
        }
        /* n updates in passes over the samples: total time and the fastest pass (the
           least disturbed by other processes on a shared machine) */
        for (i = 0; i < n; i += len) {
            long j, m = n - i < len ? n - i : len;
            long long ns;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            for (j = 0; j < m; ++j) {
                pushbench_output o = pushbench_update(&s, &buf[j]);
                sink += o.score;
            }
            clock_gettime(CLOCK_MONOTONIC, &t1);
            ns = (long long)(t1.tv_sec - t0.tv_sec) * 1000000000LL + (t1.tv_nsec - t0.tv_nsec);
            total += ns;
            if (m == len && (best < 0 || ns < best)) {
                best = ns;
            }
        }
        printf("%ld %lld %lld %ld %zu\\n", n, total, best, len, sizeof(pushbench_state));
        free(buf);
        return (int)(sink & 0);
    }
    if (argc >= 2 && strcmp(argv[1], "sizeof") == 0) {
        printf("%zu\\n", sizeof(pushbench_state));
        return 0;
    }
    fprintf(stderr, "usage: %s replay | bench N | sizeof\\n", argv[0]);
    return 2;
}
"""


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
    return {HEADER_NAME: _fill(_HEADER, values), SOURCE_NAME: _fill(_SOURCE, values)}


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


# ----------------------------------------------------------------------------- host build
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
    """Run ``driver replay`` on (n, 6) counts; (n, len(OUTPUT_FIELDS)) int64 outputs."""
    arr = np.asarray(counts)
    if arr.ndim != 2 or arr.shape[1] != 6 or arr.dtype.kind not in "iu":
        raise ValueError(f"counts must be an (n, 6) integer array, got {arr.shape} {arr.dtype}")
    text = "\n".join(" ".join(map(str, row)) for row in arr.tolist()) + "\n"
    res = subprocess.run(
        [str(driver), "replay"], input=text, capture_output=True, text=True, check=True
    )
    out = np.array(res.stdout.split(), dtype=np.int64)
    return out.reshape(-1, len(OUTPUT_FIELDS))
