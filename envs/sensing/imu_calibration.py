"""What the attitude filters *believe* about the IMU, and the shared count conventions.

The IMU model (``envs/sensing/imu.py``) produces raw ADC counts::

    count = round(zero + sensitivity * value), saturated to [0, adc_max], int32

for the accelerometer (x, y, z specific force, (0, 0, +g) at rest upright) and the gyro
(x, y, z body rates). The filters never see SI values: they only know the *nominal*
calibration below. A unit whose true zero or sensitivity differs (the miscalibrated
accelerometer of the paper's Fig. 3) is modelled by the IMU differing from this, never by
editing it.

Axis convention (index 0 = roll φ about body x, 1 = pitch θ about body y):

* roll:  ``f_y = +g sin φ``  → tilt count ``+(acc_y - zero_y)``, rate count ``gyro_x - zero``
* pitch: ``f_x = -g sin θ``  → tilt count ``-(acc_x - zero_x)``, rate count ``gyro_y - zero``

which is the paper's ``(f_a z_Φ) = ∓ z_a`` (§2.3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["ADC_COUNTS_PER_VOLT", "G", "ImuCalibration", "tilt_and_rate_counts"]

G = 9.81
"""Gravity used by the paper (§2.2) and by the nominal calibration, m/s²."""

ADC_COUNTS_PER_VOLT = 1024.0 / 3.3
"""10-bit ADC referenced to a 3.3 V supply (same figure as ``envs/sensing/imu_params.py``)."""

# ADXL330 (±3 g): 300 mV/g typical → 0.3 * 310.3 / 9.81 ≈ 9.50 counts per m/s² (≈ 93 counts/g).
_ACC_COUNTS_PER_MPS2 = 0.300 * ADC_COUNTS_PER_VOLT / G
# ADXRS300 (±300 °/s; IDG-300 class): 5 mV/(°/s) → ≈ 1.55 counts per °/s ≈ 88.9 per rad/s.
_GYRO_COUNTS_PER_RADPS = 0.005 * ADC_COUNTS_PER_VOLT * 180.0 / math.pi


def _zero_tuple(name: str, value: Any, adc_max: int) -> tuple[int, int, int]:
    """Normalise a zero offset (scalar or per-axis x, y, z) to three integer counts.

    The microcontroller stores zeros as integers, so a fractional nominal zero is rounded;
    the ≤ 0.5 count residual is part of the sensor's miscalibration, not of the filter.
    """
    arr = np.asarray(value, dtype=np.float64) if not isinstance(value, str) else None
    if arr is None or arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != 3):
        raise ValueError(f"{name}={value!r} must be a scalar or a length-3 (x, y, z) sequence")
    arr = np.broadcast_to(arr, (3,))
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > adc_max):
        raise ValueError(f"{name}={value!r} is outside the ADC range [0, {adc_max}]")
    return tuple(round(float(v)) for v in arr)  # type: ignore[return-value]


@dataclass(frozen=True)
class ImuCalibration:
    """The sensor as the robot believes it is: single source of truth for the filters.

    Defaults model a 2010-era kid-size board: an **ADXL330**-class ±3 g accelerometer
    (300 mV/g) and an **ADXRS300**-class ±300 °/s gyro (5 mV/(°/s); IDG-300 is the same
    class), both read by a 10-bit ADC at 3.3 V with the zero at mid-scale (512).

    ``acc_zero`` and ``gyro_zero`` accept a scalar or an (x, y, z) triple and are stored as
    three integer counts. The paper's scale factors follow from this (§2.3): the raw counts
    *are* the scaled quantities, ``f_a`` counts per radian of tilt (small angles) and ``f_ω``
    counts per rad/s.
    """

    acc_zero: Any = 512
    acc_counts_per_mps2: float = _ACC_COUNTS_PER_MPS2
    gyro_zero: Any = 512
    gyro_counts_per_radps: float = _GYRO_COUNTS_PER_RADPS
    adc_max: int = 1023
    g: float = G

    def __post_init__(self) -> None:
        if isinstance(self.adc_max, bool) or not isinstance(self.adc_max, (int, np.integer)):
            raise ValueError(f"adc_max={self.adc_max!r} must be an integer in [1, 2**24 - 1]")
        # 24 bits is generous for any ADC and keeps every count exactly representable.
        if not 1 <= int(self.adc_max) <= 2**24 - 1:
            raise ValueError(
                f"adc_max={self.adc_max!r} is outside the allowed range [1, 2**24 - 1]"
            )
        object.__setattr__(self, "adc_max", int(self.adc_max))
        for name in ("acc_counts_per_mps2", "gyro_counts_per_radps", "g"):
            v = getattr(self, name)
            if not isinstance(v, (int, float, np.integer, np.floating)) or isinstance(v, bool):
                raise ValueError(f"{name}={v!r} must be a positive finite number")
            if not (math.isfinite(float(v)) and float(v) > 0):
                raise ValueError(f"{name}={v!r} is outside the allowed range (0, inf)")
            object.__setattr__(self, name, float(v))
        for name in ("acc_zero", "gyro_zero"):
            object.__setattr__(self, name, _zero_tuple(name, getattr(self, name), self.adc_max))
        # Precomputed for tilt_and_rate_counts (hot path): see the axis convention above.
        tilt_offset = np.array([-self.acc_zero[1], self.acc_zero[0]], dtype=np.int32)
        rate_offset = np.array(self.gyro_zero[:2], dtype=np.int32)
        object.__setattr__(self, "_tilt_offset", tilt_offset)
        object.__setattr__(self, "_rate_offset", rate_offset)

    @property
    def f_a(self) -> float:
        """Accelerometer counts per radian of tilt at small angles (``sin x ≈ x``)."""
        return self.acc_counts_per_mps2 * self.g

    @property
    def f_omega(self) -> float:
        """Gyro counts per rad/s."""
        return self.gyro_counts_per_radps

    def max_abs_tilt_count(self) -> int:
        """Largest |tilt count| the ADC can deliver on the x/y accelerometer axes."""
        return max(max(z, self.adc_max - z) for z in self.acc_zero[:2])

    def max_abs_rate_count(self) -> int:
        """Largest |rate count| the ADC can deliver on the x/y gyro axes."""
        return max(max(z, self.adc_max - z) for z in self.gyro_zero[:2])


_TILT_AXES = np.array([1, 0])
_TILT_SIGN = np.array([1, -1], dtype=np.int32)


def _check_counts(name: str, counts: ArrayLike, batch_size: int, adc_max: int) -> NDArray[Any]:
    """Reject anything that is not an (N, 3) or (N, 2) integer array inside [0, adc_max].

    The integer filter's overflow proof holds only inside the declared ADC range, so this
    check is what makes overflow impossible; it runs before any arithmetic.
    """
    arr = np.asarray(counts)
    if arr.dtype.kind not in "iu":  # signed or unsigned integers only (not bool, not float)
        raise ValueError(
            f"{name} must have an integer dtype (raw ADC counts), got dtype {arr.dtype}"
        )
    if arr.ndim != 2 or arr.shape[0] != batch_size or arr.shape[1] not in (2, 3):
        raise ValueError(
            f"{name} must have shape ({batch_size}, 3) or ({batch_size}, 2) (x, y[, z] per "
            f"robot), got shape {arr.shape}"
        )
    lo, hi = arr.min(), arr.max()
    if lo < 0 or hi > adc_max:
        raise ValueError(
            f"{name} values must be in the declared ADC range [0, {adc_max}], "
            f"got min {int(lo)} and max {int(hi)}"
        )
    return arr


def tilt_and_rate_counts(
    calibration: ImuCalibration,
    acc_counts: ArrayLike,
    gyro_counts: ArrayLike,
    batch_size: int,
) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """Validated zero-subtracted counts in filter axis order (roll, pitch), int32 (N, 2).

    ``tilt`` is ``(f_a·z_Φ)`` of the paper (``+Δacc_y`` for roll, ``-Δacc_x`` for pitch) and
    ``rate`` is ``(f_ω·z_ω)`` (``Δgyro_x``, ``Δgyro_y``). Both lie in
    ``[-max_abs_*_count(), +max_abs_*_count()]`` by construction.
    """
    acc = _check_counts("acc_counts", acc_counts, batch_size, calibration.adc_max)
    gyro = _check_counts("gyro_counts", gyro_counts, batch_size, calibration.adc_max)
    # Cast only after the range check: unsigned input would wrap on subtraction otherwise.
    # tilt = (+(acc_y - zero_y), -(acc_x - zero_x)) = acc[:, (1, 0)] * (1, -1) + (-zy, zx).
    tilt = acc[:, _TILT_AXES].astype(np.int32) * _TILT_SIGN + calibration._tilt_offset
    rate = gyro[:, :2].astype(np.int32) - calibration._rate_offset
    return tilt, rate
