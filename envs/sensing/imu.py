"""IMU model: MuJoCo sensor values → integer ADC counts, plus attitude ground truth.

The paper's robot (Radkhah et al., CLAWAR 2010, §2) reads a two-axis gyroscope and a
two-axis accelerometer at the trunk through a 10-bit ADC every δt = 10 ms and runs an
*integer* Kalman filter on the raw counts. To reproduce that pipeline the benchmark cannot
hand the filter MuJoCo's exact floats: it needs the counts a real board would produce, with
the defects the paper's filter and classifier exist to survive (gyro drift, accelerometer
miscalibration as in Fig. 3, noise, saturation, quantization, dropped samples).

Sensor convention (shared with ``envs/sensing/imu_calibration.py``, which the filters decode with)::

    count = round(zero + sensitivity * ((1 + scale_error) * value + offset + bias + noise))

saturated to ``[0, adc_max]``, returned as int32. ``value`` is MuJoCo's ``accelerometer``
(specific force in the site frame, (0, 0, +g) at rest upright) — by default its mean over the
sample period, as a board that averages its oversampled ADC reports it
(:meth:`MujocoImuReader.read_period_mean`, ``ImuParams.acc_period_mean``) — or ``gyro`` (body
rates in the site frame). With the ZYX (yaw-pitch-roll) convention used by
:func:`attitude_ground_truth`, a static tilt gives ``f_x = -g sin(pitch)`` and
``f_y = g cos(pitch) sin(roll)`` (so ``f_y = g sin(roll)`` for a pure roll), which is the
paper's ``Φ_x = arcsin(g_y / g)``, ``Φ_y = arcsin(g_x / g)`` up to the sign of the pitch axis.

Faults (kinds named in ``envs/sensing/fault_kinds.py``, scheduled by the disturbance manager):
:meth:`ImuModel.set_fault` switches on an accelerometer offset, extra gyro bias, a noise factor
or sample dropout mid-episode and :meth:`ImuModel.clear_fault` switches it off. They change
only the arithmetic on the draws, never the number of draws, so a faulty run and a healthy run
share their noise.

Randomness: every draw comes from the ``numpy.random.Generator`` handed to
:class:`ImuModel`, in a fixed order and a fixed number per sample regardless of which
effects are enabled, so the same seed gives the same counts bit for bit and a faulty and a
healthy sensor built from the same seed see the same noise (common random numbers).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import ndtri

from pushbench.envs.sensing.fault_kinds import (
    ACC_OFFSET,
    DROPOUT,
    GYRO_DRIFT,
    NOISE,
    SENSOR_FAULT_KINDS,
    fault_magnitude_problem,
)
from pushbench.envs.sensing.imu_calibration import ImuCalibration
from pushbench.envs.validation import check_fields

__all__ = [
    "FAULT_KINDS",
    "ImuModel",
    "ImuParams",
    "ImuRows",
    "ImuSample",
    "ImuSequence",
    "MujocoImuReader",
    "attitude_from_site",
    "attitude_ground_truth",
    "euler_rates",
    "sample_units",
]

# Nominal ADC: 10 bits referenced to the 3.3 V supply, so one count is 3.3 V / 1024.
_ADC_COUNTS_PER_VOLT = 1024.0 / 3.3
_G = 9.81
# ADXL330: 300 mV/g typical (ratiometric, datasheet at Vs = 3 V) → ≈ 9.49 counts per m/s².
_ACC_COUNTS_PER_MPS2 = 0.300 * _ADC_COUNTS_PER_VOLT / _G
# ADXRS300: 5 mV/(°/s) typical → ≈ 88.9 counts per rad/s (≈ ±330 °/s across the ADC).
_GYRO_COUNTS_PER_RADPS = 0.005 * _ADC_COUNTS_PER_VOLT * 180.0 / math.pi

# Standard normals drawn per sample, in this order (fixed so that streams never shift):
# [0:6] white noise (acc xyz, gyro xyz), [6:12] bias random-walk steps, [12] drop decision.
_Z_DROP = 12
_N_Z_SAMPLE = 13
_N_Z_RESET = 12  # acc offset, acc scale, gyro bias, gyro scale (3 each)
_BLOCK = 4096  # normals drawn per generator call

Vec3 = tuple[float, float, float]
# Per-axis ImuParams fields, normalised to tuples of floats (hashable, frozen).
_VEC_FIELDS = ("acc_offset_error_mps2", "acc_scale_error", "gyro_bias_radps", "gyro_scale_error")
FAULT_KINDS: tuple[str, ...] = SENSOR_FAULT_KINDS
"""The sensor faults that :meth:`ImuModel.set_fault` accepts (``envs/sensing/fault_kinds.py``)."""


def _range_error(name: str, value: Any, allowed: str) -> ValueError:
    return ValueError(f"ImuParams.{name}={value!r} is outside the allowed range {allowed}")


@dataclass(frozen=True)
class ImuParams:
    """What the simulated IMU board really is (as opposed to what the robot believes).

    Defaults model a RoboCup kid-size board of about 2010: an Analog Devices **ADXL330**
    3-axis accelerometer and an **ADXRS300**-class rate gyro (the InvenSense IDG-300 is the
    two-axis equivalent), both read by a 10-bit ADC referenced to 3.3 V.

    Noise is given as a **per-sample standard deviation in physical units** (m/s², rad/s),
    i.e. the datasheet noise density times √(equivalent noise bandwidth) of the sensor's
    output filter: ADXL330 280 µg/√Hz over 50 Hz (×1.6 for a single-pole roll-off) ≈ 2.5 mg
    ≈ 0.025 m/s² rms; ADXRS300 0.1 °/s/√Hz over 40 Hz (×1.57) ≈ 0.8 °/s ≈ 0.014 rad/s rms.
    Calibration spreads are *residuals after a user calibration* (datasheet raw spreads are
    far larger: ADXL330 0 g offset ±300 mV ≈ ±1 g and sensitivity ±10 %; ADXRS300 null
    ±300 mV ≈ ±60 °/s and sensitivity ±8 %), since no team runs on uncalibrated parts.
    Every effect can be switched off by setting its field to zero (or ``None``).

    Per-axis fields (``*_offset_error_mps2``, ``*_scale_error``, ``gyro_bias_radps``) are
    fixed, deterministic faults (e.g. the miscalibrated accelerometer of the paper's
    Fig. 3); the matching ``*_std`` fields add a per-unit random realisation drawn at
    :meth:`ImuModel.reset`.
    """

    # -- sampling and ADC ------------------------------------------------------------------
    dt: float = 0.01
    """Sample period in s (the paper's δt); scales the bias random walk."""
    adc_bits: int = 10
    """ADC resolution; counts span ``[0, 2**adc_bits - 1]``."""

    # -- accelerometer (ADXL330) -----------------------------------------------------------
    acc_counts_per_mps2: float = _ACC_COUNTS_PER_MPS2
    """True nominal sensitivity, counts per m/s² (300 mV/g at 3.3 V / 1024 counts)."""
    acc_zero_counts: float = 512.0
    """Nominal 0 g output in counts (ratiometric Vs/2)."""
    acc_noise_std_mps2: float = 0.025
    """White noise, per-sample std in m/s² (≈ 0.23 counts)."""
    acc_offset_error_mps2: Vec3 = (0.0, 0.0, 0.0)
    """Fixed zero-offset error per axis in m/s² (Fig. 3 style miscalibration)."""
    acc_offset_error_std_mps2: float = 0.1
    """Random zero-offset error per unit, std in m/s² (≈ 10 mg ≈ 0.6° of tilt, 1 count)."""
    acc_scale_error: Vec3 = (0.0, 0.0, 0.0)
    """Fixed relative sensitivity error per axis (0.02 = reads 2 % high)."""
    acc_scale_error_std: float = 0.01
    """Random relative sensitivity error per unit, std (1 %)."""
    acc_bias_random_walk: float = 0.0
    """Accelerometer bias random walk in m/s²/√s (off by default: the ADXL330 drifts mainly
    with temperature, which an episode does not see)."""
    acc_full_scale_mps2: float | None = 3.6 * _G
    """Analog clip of the sensor itself in m/s² (ADXL330 ±3.6 g typical); ``None`` = only the
    ADC range (±5.5 g at the nominal sensitivity) limits."""

    # -- gyroscope (ADXRS300 / IDG-300 class) ----------------------------------------------
    gyro_counts_per_radps: float = _GYRO_COUNTS_PER_RADPS
    """True nominal sensitivity, counts per rad/s (5 mV/(°/s) at 3.3 V / 1024 counts)."""
    gyro_zero_counts: float = 512.0
    """Nominal zero-rate output in counts."""
    gyro_noise_std_radps: float = 0.014
    """White noise (angle random walk), per-sample std in rad/s (≈ 1.2 counts)."""
    gyro_bias_radps: Vec3 = (0.0, 0.0, 0.0)
    """Fixed initial bias per axis in rad/s (a drift fault)."""
    gyro_bias_std_radps: float = 0.01
    """Random initial bias per unit, std in rad/s (≈ 0.6 °/s left after a start-up
    zero-rate calibration)."""
    gyro_bias_random_walk: float = 0.001
    """Bias random walk (drift) in rad/s/√s: the bias std grows as this × √t
    (≈ 0.6 °/s after 100 s, the warm-up drift of an uncompensated MEMS gyro)."""
    gyro_scale_error: Vec3 = (0.0, 0.0, 0.0)
    """Fixed relative sensitivity error per axis."""
    gyro_scale_error_std: float = 0.03
    """Random relative sensitivity error per unit, std (3 %: teams rarely calibrate gyro
    scale, and the ADXRS300 is ±8 % off the shelf)."""
    gyro_full_scale_radps: float | None = None
    """Analog clip of the gyro in rad/s; ``None`` = only the ADC range (±5.76 rad/s ≈
    ±330 °/s, about the ADXRS300's ±300 °/s rating) limits."""

    # -- sampling of the signal -------------------------------------------------------------
    acc_period_mean: bool = True
    """The board reports the accelerometer's *mean* over each sample period (ADC oversampled
    and averaged), as :meth:`MujocoImuReader.read_period_mean` computes it; ``False`` samples
    MuJoCo's instantaneous value once per period, which aliases foot impacts (see there)."""

    # -- transport -------------------------------------------------------------------------
    drop_probability: float = 0.0
    """Probability that a sample is lost (bus error, missed ADC interrupt); a dropped sample
    repeats the last delivered counts and is flagged in :attr:`ImuSample.dropped`."""

    def __post_init__(self) -> None:
        """Validate every field; the message names the field, its value and the range."""
        for name in _VEC_FIELDS:
            raw = getattr(self, name)
            try:
                arr = np.asarray(raw, dtype=np.float64)
            except (TypeError, ValueError, OverflowError):  # a string, a ragged list, 10**400
                raise _range_error(name, raw, "(3 finite floats)") from None
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise _range_error(name, raw, "(3 finite floats)")
            if name.endswith("scale_error") and np.any(arr <= -1.0):
                raise _range_error(name, raw, "(-1, inf) per axis")
            object.__setattr__(self, name, tuple(float(v) for v in arr))

        # 24 bits at most: the filters' calibration (ImuCalibration.adc_max) allows counts up
        # to 2**24 - 1, so the limit is said here, on the field the user sets.
        bits = self.adc_bits
        if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)) or not 1 <= bits <= 24:
            raise _range_error("adc_bits", self.adc_bits, "integer in [1, 24]")
        self._check("dt", self.dt, positive=True)
        for name in ("acc_counts_per_mps2", "gyro_counts_per_radps"):
            self._check(name, getattr(self, name), positive=True)
        for name in ("acc_zero_counts", "gyro_zero_counts"):
            value = getattr(self, name)
            if not _is_real(value) or not 0.0 <= value <= self.adc_max:
                allowed = f"[0, adc_max={self.adc_max}] (2**ImuParams.adc_bits - 1 = {bits} bits)"
                raise _range_error(name, value, allowed)
        for name in (
            "acc_noise_std_mps2",
            "acc_offset_error_std_mps2",
            "acc_scale_error_std",
            "acc_bias_random_walk",
            "gyro_noise_std_radps",
            "gyro_bias_std_radps",
            "gyro_bias_random_walk",
            "gyro_scale_error_std",
        ):
            self._check(name, getattr(self, name), positive=False)
        for name in ("acc_full_scale_mps2", "gyro_full_scale_radps"):
            value = getattr(self, name)
            if value is not None:
                self._check(name, value, positive=True, allowed="None or (0, inf)")
        if not isinstance(self.acc_period_mean, bool):
            raise _range_error("acc_period_mean", self.acc_period_mean, "True or False")
        p = self.drop_probability
        if not _is_real(p) or not 0.0 <= p <= 1.0:
            raise _range_error("drop_probability", p, "[0, 1]")
        check_fields(self)  # what the checks above let through: bools as numbers, ...

    @staticmethod
    def _check(name: str, value: Any, *, positive: bool, allowed: str | None = None) -> None:
        try:  # an int beyond float's range (10**400) is not finite either
            ok = (
                _is_real(value) and math.isfinite(value) and (value > 0 if positive else value >= 0)
            )
        except OverflowError:
            ok = False
        if not ok:
            raise _range_error(name, value, allowed or ("(0, inf)" if positive else "[0, inf)"))

    @property
    def adc_max(self) -> int:
        """Largest ADC count (1023 for 10 bits)."""
        return (1 << int(self.adc_bits)) - 1

    @classmethod
    def ideal(cls, **overrides: Any) -> ImuParams:
        """Nominal sensitivities and offsets with every noise, error and fault off.

        Used by tests and as a "perfect sensor" ablation: counts are then exactly
        ``round(zero + sensitivity * value)`` within the ADC range.
        """
        off = dict(
            acc_noise_std_mps2=0.0,
            acc_offset_error_std_mps2=0.0,
            acc_scale_error_std=0.0,
            acc_bias_random_walk=0.0,
            acc_full_scale_mps2=None,
            gyro_noise_std_radps=0.0,
            gyro_bias_std_radps=0.0,
            gyro_bias_random_walk=0.0,
            gyro_scale_error_std=0.0,
            gyro_full_scale_radps=None,
            drop_probability=0.0,
        )
        off.update(overrides)
        return cls(**off)

    def nominal_calibration(self) -> ImuCalibration:
        """The calibration a robot built with these parts believes in (datasheet values).

        The filter consumes counts through this, so the filter's zero and sensitivity are
        the *nominal* ones while :class:`ImuModel` adds the unit's real errors: that
        difference is exactly the miscalibration the paper's adaptive neutral copes with.
        """
        return ImuCalibration(
            acc_zero=self.acc_zero_counts,
            acc_counts_per_mps2=self.acc_counts_per_mps2,
            gyro_zero=self.gyro_zero_counts,
            gyro_counts_per_radps=self.gyro_counts_per_radps,
            adc_max=self.adc_max,
            g=_G,
        )

    def as_dict(self) -> dict[str, Any]:
        """Plain dict of the public fields (for logging episode metadata)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.init}


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


# eq=False: numpy arrays have no boolean equality; compare the fields.
@dataclass(frozen=True, slots=True, eq=False)
class ImuSample:
    """One IMU reading as the microcontroller sees it.

    ``acc_counts`` and ``gyro_counts`` are int32 arrays of shape (3,) (x, y, z).
    ``dropped``: the sample was lost and the counts repeat the previous delivered ones
    (ground truth for ``info``; whether the policy may see it is the env's choice).
    ``saturated``: at least one axis hit the sensor's analog clip or the ADC rails.
    """

    acc_counts: NDArray[np.int32]
    gyro_counts: NDArray[np.int32]
    dropped: bool
    saturated: bool


@dataclass(frozen=True, slots=True, eq=False)
class ImuSequence:
    """N consecutive readings from :meth:`ImuModel.sample_sequence` (arrays (N, 3), (N,))."""

    acc_counts: NDArray[np.int32]
    gyro_counts: NDArray[np.int32]
    dropped: NDArray[np.bool_]
    saturated: NDArray[np.bool_]


class ImuModel:
    """Stateful IMU board: per-unit miscalibration, drifting gyro bias, last sample held.

    Call :meth:`reset` at every episode start (the constructor does it once) with the
    episode's generator; then :meth:`sample` once per control step.

    The six channels (acc x, y, z, gyro x, y, z) share one code path. :meth:`sample` works
    on Python floats (a 6-element numpy pipeline costs ~2–3× more in call overhead, and it
    runs every 10 ms step); :meth:`sample_sequence` is the numpy twin. Both evaluate the
    same IEEE operations in the same order, so they agree bit for bit (a test checks it).
    """

    def __init__(self, params: ImuParams, rng: np.random.Generator) -> None:
        self.params = params
        p = params
        zero = [float(p.acc_zero_counts)] * 3 + [float(p.gyro_zero_counts)] * 3
        sens = [float(p.acc_counts_per_mps2)] * 3 + [float(p.gyro_counts_per_radps)] * 3
        sqrt_dt = math.sqrt(p.dt)
        walk = [float(p.acc_bias_random_walk) * sqrt_dt] * 3
        walk += [float(p.gyro_bias_random_walk) * sqrt_dt] * 3
        self._zero, self._sens, self._walk = zero, sens, walk
        self._noise = [float(p.acc_noise_std_mps2)] * 3 + [float(p.gyro_noise_std_radps)] * 3
        # Delivered counts lie in [lo, hi]: the ADC rails, narrowed by the sensor's analog
        # clip where it has one. Clipping the rounded count to rounded bounds equals
        # rounding the clipped signal, because rounding is monotone.
        fs = [p.acc_full_scale_mps2] * 3 + [p.gyro_full_scale_radps] * 3
        self._lo = [
            0 if f is None else max(0, round(z - s * f))
            for z, s, f in zip(zero, sens, fs, strict=True)
        ]
        self._hi = [
            p.adc_max if f is None else min(p.adc_max, round(z + s * f))
            for z, s, f in zip(zero, sens, fs, strict=True)
        ]
        self._np = {
            k: np.array(getattr(self, "_" + k))
            for k in ("zero", "sens", "walk", "noise", "lo", "hi")
        }
        # A standard normal below Φ⁻¹(p) has probability p: the drop decision then uses the
        # same normal stream as everything else, which keeps batched and per-step sampling
        # bit-identical (numpy fills an (N, 13) array exactly like N fills of 13).
        self._drop_threshold = float(ndtri(p.drop_probability))
        self._faults: dict[str, float] = {}
        # What the samplers use: the unit's numbers with the faults on (_apply_faults).
        self._offset_eff: list[float] = []
        self._noise_eff: list[float] = []
        self._drop_threshold_eff = self._drop_threshold
        # Counts every change of the numbers above (reset, faults): ImuRows keeps them as
        # arrays and refreshes a unit's row when its version moves.
        self._version = 0
        self.reset(rng)

    def _normals(self, n: int) -> list[float]:
        """The next ``n`` standard normals of the unit's stream.

        Drawn from the generator in blocks (one numpy call per ~300 samples instead of one
        per sample: the per-call overhead dominated). NumPy's normal stream does not depend
        on how it is chunked, so the values, and the fixed order they are consumed in, are
        exactly those of drawing each sample's normals on its own.
        """
        pos, buf = self._buffer_pos, self._buffer
        if pos + n > len(buf):
            buf = buf[pos:] + self._rng.standard_normal(max(n, _BLOCK)).tolist()
            self._buffer, pos = buf, 0
        self._buffer_pos = pos + n
        return buf[pos : pos + n]

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Draw this unit's miscalibration and initial bias; forget the held sample.

        ``rng=None`` keeps the current generator (continues its stream).
        """
        if rng is not None:
            if not isinstance(rng, np.random.Generator):
                raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng)!r}")
            self._rng = rng
            self._buffer: list[float] = []
            self._buffer_pos = 0
        p = self.params
        z = np.asarray(self._normals(_N_Z_RESET))
        acc_offset = np.asarray(p.acc_offset_error_mps2) + p.acc_offset_error_std_mps2 * z[0:3]
        acc_scale = np.asarray(p.acc_scale_error) + p.acc_scale_error_std * z[3:6]
        gyro_bias = np.asarray(p.gyro_bias_radps) + p.gyro_bias_std_radps * z[6:9]
        gyro_scale = np.asarray(p.gyro_scale_error) + p.gyro_scale_error_std * z[9:12]
        # A many-σ random scale error could flip a sensor's sign; no real part does that.
        self._gain: list[float] = np.maximum(
            1.0 + np.concatenate([acc_scale, gyro_scale]), 1e-3
        ).tolist()
        # Fixed per-unit offset (acc only) and the drifting part (acc walk, gyro bias).
        self._offset: list[float] = [*acc_offset.tolist(), 0.0, 0.0, 0.0]
        self._bias: list[float] = [0.0, 0.0, 0.0, *gyro_bias.tolist()]
        self._last: ImuSample | None = None
        # A fault belongs to an episode: a new episode starts healthy.
        self._faults.clear()
        self._apply_faults()

    # -- faults ----------------------------------------------------------------------------
    def set_fault(self, kind: str, magnitude: float) -> None:
        """Switch a sensor fault on (or change its magnitude) from the next sample on.

        ``acc_offset``: m/s² added to the accelerometer's x and y (a Fig. 3 style
        miscalibration); ``gyro_drift``: rad/s of extra bias on the gyro's x and y;
        ``noise``: factor (>= 1) on both sensors' white-noise std; ``dropout``: probability
        in [0, 1] that a sample is lost, combined with ``params.drop_probability`` as an
        independent loss. Setting a kind again replaces its magnitude (the caller combines
        overlapping faults). :meth:`reset` clears every fault.
        """
        if kind not in FAULT_KINDS:
            raise ValueError(f"fault kind {kind!r} is not one of the allowed {FAULT_KINDS}")
        if not _is_real(magnitude) or not math.isfinite(magnitude):
            raise ValueError(f"fault magnitude for {kind!r} must be finite, got {magnitude!r}")
        problem = fault_magnitude_problem(kind, magnitude)
        if problem is not None:
            raise ValueError(f"fault magnitude for {kind!r} {problem}, got {magnitude!r}")
        self._faults[kind] = float(magnitude)
        self._apply_faults()

    def clear_fault(self, kind: str) -> None:
        """Switch a fault off (no-op if it is not on)."""
        if kind not in FAULT_KINDS:
            raise ValueError(f"fault kind {kind!r} is not one of the allowed {FAULT_KINDS}")
        if self._faults.pop(kind, None) is not None:
            self._apply_faults()

    @property
    def faults(self) -> dict[str, float]:
        """The faults on now, kind → magnitude (a copy)."""
        return dict(self._faults)

    def _apply_faults(self) -> None:
        """Recompute the effective offset, noise and drop threshold the samplers use.

        Channels without a fault keep the unit's own numbers (no ``+ 0.0``), so a healthy
        sensor gives exactly the counts it gave before faults existed.
        """
        f = self._faults
        off = list(self._offset)
        if ACC_OFFSET in f:
            off[0] += f[ACC_OFFSET]
            off[1] += f[ACC_OFFSET]
        if GYRO_DRIFT in f:
            off[3] += f[GYRO_DRIFT]
            off[4] += f[GYRO_DRIFT]
        self._offset_eff = off
        if NOISE in f:
            self._noise_eff = [n * f[NOISE] for n in self._noise]
        else:
            self._noise_eff = list(self._noise)
        self._np["noise"] = np.array(self._noise_eff)
        if DROPOUT in f:
            p = 1.0 - (1.0 - float(self.params.drop_probability)) * (1.0 - f[DROPOUT])
            self._drop_threshold_eff = float(ndtri(p))
        else:
            self._drop_threshold_eff = self._drop_threshold
        self._version += 1

    # -- read-only views of the realisation (ground truth for analysis, not for the policy)
    @property
    def acc_offset_error_mps2(self) -> NDArray[np.float64]:
        """This unit's accelerometer zero-offset error plus its drift so far, m/s²."""
        return np.add(self._offset[:3], self._bias[:3])

    @property
    def acc_scale_error(self) -> NDArray[np.float64]:
        """This unit's relative accelerometer sensitivity error per axis."""
        return np.subtract(self._gain[:3], 1.0)

    @property
    def gyro_bias_radps(self) -> NDArray[np.float64]:
        """Current true gyro bias (initial bias + random walk so far), rad/s."""
        return np.array(self._bias[3:])

    @property
    def gyro_scale_error(self) -> NDArray[np.float64]:
        """This unit's relative gyro sensitivity error per axis."""
        return np.subtract(self._gain[3:], 1.0)

    # -- sampling --------------------------------------------------------------------------
    @staticmethod
    def _stack_inputs(acc_si: ArrayLike, gyro_si: ArrayLike, ndim: int) -> NDArray[np.float64]:
        acc = np.asarray(acc_si, dtype=np.float64)
        gyro = np.asarray(gyro_si, dtype=np.float64)
        shape = "(3,)" if ndim == 1 else "(N, 3)"
        for name, arr in (("acc_si", acc), ("gyro_si", gyro)):
            if arr.ndim != ndim or arr.shape[-1] != 3:
                raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
        if acc.shape != gyro.shape:
            raise ValueError(f"acc_si {acc.shape} and gyro_si {gyro.shape} differ in length")
        x = np.concatenate((acc, gyro), axis=-1)
        # NaN has no count; a diverged simulation must be caught, not digitised.
        if np.isnan(x).any():
            raise ValueError(
                f"sensor input contains NaN (diverged physics?): acc={acc!r}, gyro={gyro!r}"
            )
        return x

    def sample(self, acc_si: ArrayLike, gyro_si: ArrayLike) -> ImuSample:
        """Digitise one reading: specific force (m/s², site frame) and body rates (rad/s).

        Time advances by ``params.dt`` per call (bias random walk), dropped or not.
        """
        acc = np.asarray(acc_si, dtype=np.float64)
        gyro = np.asarray(gyro_si, dtype=np.float64)
        if acc.shape != (3,) or gyro.shape != (3,):
            self._stack_inputs(acc, gyro, 1)  # raises, saying what is wrong
        return self.sample_values(acc.tolist() + gyro.tolist())

    def sample_values(self, x: list[float]) -> ImuSample:
        """:meth:`sample` of one reading as six Python floats: specific force x, y, z
        (m/s²), then body rates x, y, z (rad/s), site frame (the env's every-10-ms path,
        with no numpy conversions in front)."""
        if len(x) != 6:
            raise ValueError(f"x must hold 6 readings (acc x, y, z, gyro x, y, z), got {x!r}")
        if any(map(math.isnan, x)):
            self._stack_inputs(x[:3], x[3:], 1)  # raises, naming the NaN
        z = self._normals(_N_Z_SAMPLE)
        self._bias = bias = [
            b + w * s for b, w, s in zip(self._bias, self._walk, z[6:12], strict=True)
        ]
        # The first sample after reset has nothing to repeat, so it is never dropped.
        last = self._last
        if last is not None and z[_Z_DROP] < self._drop_threshold_eff:
            return ImuSample(last.acc_counts.copy(), last.gyro_counts.copy(), True, last.saturated)
        counts = []
        saturated = False
        channels = zip(
            self._gain, x, self._offset_eff, bias, self._noise_eff, z[:6], self._zero, self._sens,
            self._lo, self._hi, strict=True,
        )  # fmt: skip
        for gain, xi, off, b, noise, zi, zero, sens, lo, hi in channels:
            # Same expression, same order as the numpy twin in sample_sequence().
            analog = zero + sens * (gain * xi + off + b + noise * zi)
            if math.isinf(analog):  # cannot be rounded, but rails like any large value
                c, saturated = (hi if analog > 0 else lo), True
            else:
                c = round(analog)  # half to even, like np.rint
                if c < lo or c > hi:  # clip before the int32 cast: rail, never wrap
                    c, saturated = (lo if c < lo else hi), True
            counts.append(c)
        acc_c = np.array(counts[:3], dtype=np.int32)
        gyro_c = np.array(counts[3:], dtype=np.int32)
        # Hold a private copy: the caller may modify the arrays it was given.
        self._last = ImuSample(acc_c.copy(), gyro_c.copy(), False, saturated)
        return ImuSample(acc_c, gyro_c, False, saturated)

    def sample_sequence(self, acc_si: ArrayLike, gyro_si: ArrayLike) -> ImuSequence:
        """Digitise N consecutive readings ((N, 3) each) at once.

        Bit-identical to N calls of :meth:`sample` (same draws, same state afterwards);
        meant for offline signals and Monte Carlo studies.
        """
        x = self._stack_inputs(acc_si, gyro_si, 2)
        n = x.shape[0]
        if n == 0:
            empty = np.zeros((0, 3), dtype=np.int32)
            return ImuSequence(empty, empty.copy(), np.zeros(0, bool), np.zeros(0, bool))
        c = self._np
        z = np.asarray(self._normals(n * _N_Z_SAMPLE)).reshape(n, _N_Z_SAMPLE)
        # cumsum over [previous bias; steps] adds in the same order as the per-step loop.
        bias = np.cumsum(np.vstack([self._bias, c["walk"] * z[:, 6:12]]), axis=0)[1:]
        sig = (
            np.asarray(self._gain) * x + np.asarray(self._offset_eff) + bias + c["noise"] * z[:, :6]
        )
        counts = np.rint(c["zero"] + c["sens"] * sig)  # np.rint: half to even, like round()
        saturated = ((counts < c["lo"]) | (counts > c["hi"])).any(axis=1)
        counts = np.minimum(np.maximum(counts, c["lo"]), c["hi"]).astype(np.int32)
        dropped = z[:, _Z_DROP] < self._drop_threshold_eff
        if self._last is None:
            dropped[0] = False
        if dropped.any():
            # Forward-fill each dropped row from the last delivered one; leading drops get
            # index -1, which after the append below is the sample held from before.
            idx = np.where(dropped, -1, np.arange(n))
            np.maximum.accumulate(idx, out=idx)
            if idx[0] < 0 and self._last is not None:
                held = np.concatenate([self._last.acc_counts, self._last.gyro_counts])
                counts = np.vstack([counts, held])
                saturated = np.append(saturated, self._last.saturated)
            counts, saturated = counts[idx], saturated[idx]
        self._bias = bias[-1].tolist()
        last = counts[-1]
        self._last = ImuSample(last[:3].copy(), last[3:].copy(), False, bool(saturated[-1]))
        return ImuSequence(counts[:, :3], counts[:, 3:], dropped, saturated)


def sample_units(
    units: list[ImuModel], acc_si: NDArray[np.float64], gyro_si: NDArray[np.float64]
) -> list[ImuSample]:
    """:meth:`ImuModel.sample` of many units at once, one reading each ((N, 3) arrays).

    For a vector env's robots: each unit keeps its own noise stream, bias walk, faults and
    held sample; only the arithmetic runs as arrays, the same IEEE operations in the same
    order as :meth:`ImuModel.sample` (numpy's elementwise ops never fuse), so each unit's
    samples are bit-identical to calling its ``sample`` (a test checks it). Inputs with NaN,
    or an analog value that cannot be rounded, go through ``sample`` itself (its errors).
    (:class:`ImuRows` is the same for a fixed set of units, stepped again and again.)
    """
    out = ImuRows(units).sample(range(len(units)), acc_si, gyro_si)[0]
    # Arrays of the caller's own (ImuRows hands out the held samples themselves).
    return [
        ImuSample(s.acc_counts.copy(), s.gyro_counts.copy(), s.dropped, s.saturated) for s in out
    ]


class ImuRows:
    """:func:`sample_units` for a fixed list of units sampled every period (a vector env's
    boards): the units' calibration, noise and fault numbers are kept as arrays, a unit's
    row refreshed only when its reset or a fault changed them (``ImuModel._version``), and
    :meth:`sample` also returns the delivered counts as one array (what the filter takes)."""

    _FIELDS = ("_gain", "_offset_eff", "_noise_eff", "_zero", "_sens", "_lo", "_hi", "_walk")

    def __init__(self, units: Sequence[ImuModel]) -> None:
        self.units = list(units)
        n = len(self.units)
        self._versions: list[int | None] = [None] * n
        self._par = np.zeros((len(self._FIELDS), n, 6))
        self._thr = np.zeros(n)
        # The drifting bias as an array too, valid for a unit while its ``_bias`` is the
        # list written here (every sampler and reset assigns a new list, never edits one).
        self._bias = np.zeros((n, 6))
        self._bias_of: list[list[float] | None] = [None] * n

    def _refresh(self) -> None:
        versions = [u._version for u in self.units]
        if versions == self._versions:
            return
        for k, (u, v, old) in enumerate(zip(self.units, versions, self._versions, strict=True)):
            if v != old:
                for f, name in enumerate(self._FIELDS):
                    self._par[f, k] = getattr(u, name)
                self._thr[k] = u._drop_threshold_eff
        self._versions = versions

    def sample(
        self, rows: Sequence[int], acc_si: NDArray[np.float64], gyro_si: NDArray[np.float64]
    ) -> tuple[list[ImuSample], NDArray[np.int32]]:
        """The samples of units ``rows`` (one reading each, (len(rows), 3) arrays) and their
        delivered counts (len(rows), 6) int32 (acc, gyro; a dropped sample's are the held
        ones). A delivered sample is the unit's held sample itself (its arrays rows of one
        shared array): read its counts, do not write them (copy first)."""
        units = [self.units[i] for i in rows]
        x = np.concatenate([np.asarray(acc_si, np.float64), np.asarray(gyro_si, np.float64)], 1)
        if x.shape != (len(units), 6) or np.isnan(x).any():
            return _one_by_one(units, acc_si, gyro_si)
        self._refresh()
        idx = np.asarray(rows, dtype=np.intp)
        gain, off, noise, zero, sens, lo, hi, walk = self._par[:, idx]
        z = np.array([u._normals(_N_Z_SAMPLE) for u in units])
        bias_of = self._bias_of
        for i, u in zip(rows, units, strict=True):
            if u._bias is not bias_of[i]:
                self._bias[i] = u._bias
        bias = self._bias[idx] + walk * z[:, 6:12]
        analog = zero + sens * (gain * x + off + bias + noise * z[:, :6])
        if np.isnan(analog).any():  # round() would raise: let sample() say so, unit by unit
            for u in units:  # put the draws back: sample() draws them itself
                u._buffer_pos -= _N_Z_SAMPLE
            return _one_by_one(units, acc_si, gyro_si)
        inf = np.isinf(analog)
        c = np.rint(np.where(inf, 0.0, analog))
        c = np.where(inf, np.where(analog > 0, hi, lo), c)
        saturated = (inf | (c < lo) | (c > hi)).any(axis=1).tolist()
        counts = np.clip(c, lo, hi).astype(np.int32)
        held = counts.copy()  # the units' own copy of what they deliver
        drop = (z[:, _Z_DROP] < self._thr[idx]).tolist()
        self._bias[idx] = bias
        out = []
        for k, (i, u, b, acc_c, gyro_c, sat, dropped) in enumerate(
            zip(rows, units, bias.tolist(), held[:, :3], held[:, 3:], saturated, drop, strict=True)
        ):
            u._bias = bias_of[i] = b
            last = u._last
            if last is not None and dropped:
                out.append(
                    ImuSample(last.acc_counts.copy(), last.gyro_counts.copy(), True, last.saturated)
                )
                counts[k, :3], counts[k, 3:] = last.acc_counts, last.gyro_counts
                continue
            # A delivered sample is also the unit's held one (ImuSample is frozen; its
            # arrays are rows of ``held``, which nothing writes): one object, not two.
            u._last = sample = ImuSample(acc_c, gyro_c, False, sat)
            out.append(sample)
        return out, counts


def _one_by_one(
    units: list[ImuModel], acc_si: ArrayLike, gyro_si: ArrayLike
) -> tuple[list[ImuSample], NDArray[np.int32]]:
    """Each unit's own :meth:`ImuModel.sample` (its checks and errors), and their counts."""
    out = [u.sample(a, g) for u, a, g in zip(units, acc_si, gyro_si, strict=True)]
    counts = np.array([[*s.acc_counts, *s.gyro_counts] for s in out], dtype=np.int32)
    return out, counts.reshape(len(out), 6)


class MujocoImuReader:
    """Reads one accelerometer and one gyro sensor of a compiled MuJoCo model.

    Addresses are resolved once, so :meth:`read` is two slices (it runs every 10 ms step).
    Names come from the robot spec, never from here, so any MJCF humanoid plugs in.
    Note that MuJoCo's own sensor ``noise`` attribute is ignored by the simulator and a
    sensor ``cutoff`` clips the value before this model sees it; leave both unset and let
    :class:`ImuParams` own noise and saturation.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        accelerometer: str,
        gyro: str,
        site: str | None = None,
    ) -> None:
        self._acc_adr = self._resolve(model, accelerometer, mujoco.mjtSensor.mjSENS_ACCELEROMETER)
        self._gyro_adr = self._resolve(model, gyro, mujoco.mjtSensor.mjSENS_GYRO)
        acc_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, accelerometer)
        gyro_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, gyro)
        acc_site = int(model.sensor_objid[acc_id])
        gyro_site = int(model.sensor_objid[gyro_id])
        if site is None:
            site_id = acc_site
        else:
            site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            if site_id < 0:
                names = _names(model, mujoco.mjtObj.mjOBJ_SITE, model.nsite)
                raise ValueError(f"site {site!r} not in the model; available sites: {names}")
        # The filter's accelerometer/gyro relations hold in one frame only.
        if acc_site != site_id or gyro_site != site_id:
            site_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, site_id)
            raise ValueError(
                f"accelerometer {accelerometer!r} and gyro {gyro!r} must both sit on site "
                f"{site_name!r}; they are on "
                f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, acc_site)!r} and "
                f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, gyro_site)!r}"
            )
        self.site_id: int = int(site_id)
        self.site_name: str = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, site_id)
        self._model = model
        self._gravity: tuple[float, float, float] = tuple(model.opt.gravity.tolist())
        self._vel6 = np.empty(6)
        # (site velocity (3), row-major orientation (9)) opening the averaging window, as
        # Python floats: the period mean runs every 10 ms on 3-vectors, where numpy's
        # per-call cost is most of the time.
        self._window_start: tuple[list[float], list[float]] | None = None

    @classmethod
    def from_spec(cls, model: mujoco.MjModel, spec: Any) -> MujocoImuReader:
        """Reader for a robot spec with ``accelerometer``, ``gyro`` and ``imu_site`` names."""
        return cls(model, accelerometer=spec.accelerometer, gyro=spec.gyro, site=spec.imu_site)

    @staticmethod
    def _resolve(model: mujoco.MjModel, name: str, kind: mujoco.mjtSensor) -> int:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        same_kind = [
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, i)
            for i in range(model.nsensor)
            if model.sensor_type[i] == kind
        ]
        if sid < 0:
            raise ValueError(
                f"sensor {name!r} not in the model; available {kind.name} sensors: {same_kind}; "
                f"all sensors: {_names(model, mujoco.mjtObj.mjOBJ_SENSOR, model.nsensor)}"
            )
        if model.sensor_type[sid] != kind:
            actual = mujoco.mjtSensor(int(model.sensor_type[sid])).name
            raise ValueError(
                f"sensor {name!r} is {actual}, expected {kind.name}; "
                f"available {kind.name} sensors: {same_kind}"
            )
        if model.sensor_objtype[sid] != mujoco.mjtObj.mjOBJ_SITE or model.sensor_dim[sid] != 3:
            raise ValueError(f"sensor {name!r} must be a 3-axis sensor attached to a site")
        return int(model.sensor_adr[sid])

    def _site_state(self, data: mujoco.MjData) -> tuple[list[float], list[float]]:
        """World linear velocity of the site and its orientation (row-major 9), as floats;
        after ``mj_step`` both describe the start of the last substep, like the sensors, so
        successive windows are exactly one control period long."""
        mujoco.mj_objectVelocity(
            self._model, data, mujoco.mjtObj.mjOBJ_SITE, self.site_id, self._vel6, 0
        )
        return self._vel6[3:].tolist(), data.site_xmat[self.site_id].tolist()

    @property
    def window_start(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """(site velocity (3,), orientation (3, 3)) opening the current averaging window, or
        None."""
        if self._window_start is None:
            return None
        v, r = self._window_start
        return np.array(v), np.array(r).reshape(3, 3)

    @property
    def gyro_adr(self) -> int:
        """Address of the gyro's three values in ``data.sensordata``."""
        return self._gyro_adr

    def start_period(self, data: mujoco.MjData) -> None:
        """Open the first averaging window of :meth:`read_period_mean` (call after reset)."""
        self._window_start = self._site_state(data)

    def read_period_mean(
        self, data: mujoco.MjData, period: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(specific force averaged over the last ``period`` s, gyro now), site frame.

        A board that oversamples its ADC and averages (or an integrating sensor) reports the
        *mean* specific force of the sample period, not its value at one instant. MuJoCo's
        ``accelerometer`` is instantaneous: a foot impact spread over one 2 ms substep reads
        as several g in that substep and nothing in the next, so sampling it once per 10 ms
        keeps or misses the impact by chance of phase — and the gait's phase is locked to
        the control step, so the misses do not average out: on the walking kid-size robot the
        instantaneous reading's accelerometer pitch is +0.5° off the truth on average, the
        period mean −0.17° (the part that is physics: trunk acceleration correlated with
        tilt). The mean world acceleration over the window is exactly the change of the
        site's velocity divided by the period; it is rotated into the site frame with the
        mean of the window's start and end orientations (the trunk turns ≲ 1° in 10 ms).
        The gyro is MuJoCo's instantaneous reading (its period mean differs by < 0.01 °/s on
        average while walking). Call :meth:`start_period` at reset, then this once per
        control period.
        """
        acc, gyro = self.read_period_mean_values(data, period)
        return np.array(acc), np.array(gyro)

    def read_period_mean_values(
        self, data: mujoco.MjData, period: float
    ) -> tuple[list[float], list[float]]:
        """:meth:`read_period_mean` as Python floats (the env's every-10-ms path).

        The rotation ``acc = (0.5 (R0 + R1))^T f`` is written out term by term, each sum
        from left to right (what numpy's 3x3 matmul computes; no fused multiply-add), so
        :class:`~pushbench.envs.vector_env.PushVectorEnv`'s array version, written the same
        way, gives the same bits on every machine."""
        if self._window_start is None:
            raise ValueError("read_period_mean needs start_period(data) after each reset")
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise ValueError(f"period={period!r} must be a finite number of seconds > 0")
        v0, r0 = self._window_start
        v1, r1 = self._window_start = self._site_state(data)
        g = self._gravity
        f0 = (v1[0] - v0[0]) / period - g[0]
        f1 = (v1[1] - v0[1]) / period - g[1]
        f2 = (v1[2] - v0[2]) / period - g[2]
        m = [0.5 * (a + b) for a, b in zip(r0, r1, strict=True)]  # row-major 0.5 (R0 + R1)
        acc = [m[i] * f0 + m[3 + i] * f1 + m[6 + i] * f2 for i in range(3)]
        a = self._gyro_adr
        return acc, data.sensordata[a : a + 3].tolist()

    def read(self, data: mujoco.MjData) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(specific force m/s², body rates rad/s), both in the site frame, as copies.

        Copies, because ``data.sensordata`` is overwritten by the next step. After
        ``mj_step`` (Euler or implicit integrator) the values belong to the state at the
        *start* of that step, as do
        ``site_xmat`` and ``cvel``, so :func:`attitude_ground_truth` on the same ``data``
        describes the same instant.
        """
        sd = data.sensordata
        a, g = self._acc_adr, self._gyro_adr
        return sd[a : a + 3].copy(), sd[g : g + 3].copy()


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, n: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or f"<unnamed {i}>" for i in range(n)]


def attitude_ground_truth(
    model: mujoco.MjModel, data: mujoco.MjData, site_id: int
) -> tuple[float, float, float, float]:
    """True (roll, pitch, roll_rate, pitch_rate) of the IMU site, from MuJoCo's state.

    Angles: ZYX (yaw-pitch-roll, intrinsic) Euler angles of the site frame, R = Rz·Ry·Rx,
    so roll = atan2(R[2,1], R[2,2]) and pitch = -asin(R[2,0]). They are independent of yaw
    and match the accelerometer at rest: f = g·R[2,:] gives f_x = -g sin(pitch),
    f_y = g cos(pitch) sin(roll).

    Rates: the site's angular velocity in its own frame (x → ``roll_rate``, y →
    ``pitch_rate``), i.e. what an ideal gyro reads. The benchmark calls these the rates
    because the paper's filter state ω is the gyro rate and its classifier weighs
    L = α_Φ·Φ + α_ω·ω with that ω; the Euler-angle derivatives differ by O(tilt · other
    rates) (see :func:`euler_rates`) and would make a perfect filter look wrong.
    """
    if not 0 <= site_id < model.nsite:
        raise ValueError(f"site_id={site_id} is outside the allowed range [0, {model.nsite})")
    vel = np.empty(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site_id, vel, 1)
    return attitude_from_site(data.site_xmat[site_id], vel[:3])


def attitude_from_site(
    site_xmat: ArrayLike, gyro_si: ArrayLike
) -> tuple[float, float, float, float]:
    """(roll, pitch, roll_rate, pitch_rate) from the site's row-major ``xmat`` (9,) and its
    site-frame angular velocity: MuJoCo's noise-free ``gyro`` sensor in the env's per-step
    path (no ``mj_objectVelocity`` call), ``mj_objectVelocity`` in
    :func:`attitude_ground_truth`. ``tests/test_env.py`` checks that the two agree."""
    r = site_xmat  # r[6], r[7], r[8] is the third row
    roll = math.atan2(r[7], r[8])
    pitch = -math.asin(min(1.0, max(-1.0, r[6])))  # clamp: rounding can leave |r| > 1
    return roll, pitch, float(gyro_si[0]), float(gyro_si[1])


def euler_rates(roll: float, pitch: float, body_rates: ArrayLike) -> tuple[float, float]:
    """d(roll)/dt and d(pitch)/dt (ZYX) from body rates (ω_x, ω_y, ω_z) in the site frame.

    For comparing with finite differences of the angles; the benchmark's ``roll_rate`` /
    ``pitch_rate`` are the body rates themselves (see :func:`attitude_ground_truth`).
    """
    wx, wy, wz = (float(v) for v in np.asarray(body_rates, dtype=np.float64))
    sr, cr = math.sin(roll), math.cos(roll)
    droll = wx + math.tan(pitch) * (sr * wy + cr * wz)
    dpitch = cr * wy - sr * wz
    return droll, dpitch
