"""The IMU board's configuration: what the simulated sensor really is (:class:`ImuParams`).

The datasheet figures (ADXL330 accelerometer, ADXRS300-class gyro, 10-bit ADC at 3.3 V) and
the field checks; :class:`~pushbench.envs.sensing.imu_model.ImuModel` digitises with them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from pushbench.envs.sensing.imu_calibration import ImuCalibration
from pushbench.envs.validation import check_fields

__all__ = ["ImuParams", "Vec3"]

# Nominal ADC: 10 bits referenced to the 3.3 V supply, so one count is 3.3 V / 1024.
_ADC_COUNTS_PER_VOLT = 1024.0 / 3.3
_G = 9.81
# ADXL330: 300 mV/g typical (ratiometric, datasheet at Vs = 3 V) → ≈ 9.49 counts per m/s².
_ACC_COUNTS_PER_MPS2 = 0.300 * _ADC_COUNTS_PER_VOLT / _G
# ADXRS300: 5 mV/(°/s) typical → ≈ 88.9 counts per rad/s (≈ ±330 °/s across the ADC).
_GYRO_COUNTS_PER_RADPS = 0.005 * _ADC_COUNTS_PER_VOLT * 180.0 / math.pi

Vec3 = tuple[float, float, float]
# Per-axis ImuParams fields, normalised to tuples of floats (hashable, frozen).
_VEC_FIELDS = ("acc_offset_error_mps2", "acc_scale_error", "gyro_bias_radps", "gyro_scale_error")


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
