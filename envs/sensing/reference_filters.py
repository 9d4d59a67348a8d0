"""Float64 references beside the integer filter: the paper's Fig. 2 comparison, in code.

* :class:`FloatKalmanFilter` — the same model and the same steady-state K as
  :class:`~pushbench.envs.sensing.fixed_point_filter.FixedPointKalmanFilter`, in float64 with the
  exact ``arcsin`` measurement (or the same linearisation, for apples-to-apples checks).
* :class:`FloatBiasKalmanFilter` — the float64 twin of
  :class:`~pushbench.envs.sensing.bias_filter.FixedPointBiasKalmanFilter` (angle, rate and
  gyro bias per axis).
* :class:`AccelerometerEstimator` — angle from the accelerometer alone: unbiased at rest,
  but every vibration and push acceleration goes straight into the angle ("very noisy").
* :class:`GyroIntegrator` — angle by integrating the gyro alone: smooth, but any bias
  integrates into a drift that grows without bound.

All share the integer filter's batched API: ``update(acc_counts, gyro_counts)`` with raw
(N, 3) or (N, 2) ADC counts → :class:`FilterOutput` of (N, 2) roll/pitch angle and rate,
and ``reset(initial_angle=None)``.

Accelerometer ratios beyond ±1 g: a tilt axis reading ``|a/g| > 1`` cannot come from
gravity alone (dynamic acceleration, an impact, or the ±3 g part near saturation), and
``arcsin`` is undefined there. We clip the ratio to ±1, i.e. report the nearest physically
possible tilt (±90°), rather than propagate NaN; the Kalman filter then treats it as one
more (large) noisy measurement. :attr:`clipped_count` counts such samples for diagnostics.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pushbench.envs.sensing.bias_filter import bias_gain_for
from pushbench.envs.sensing.fixed_point_filter import (
    FilterOutput,
    check_batch_size,
    check_initial_angle,
    gain_for,
)
from pushbench.envs.sensing.imu_calibration import ImuCalibration, tilt_and_rate_counts
from pushbench.envs.sensing.kalman_gain import DEFAULT_DT, attitude_model

__all__ = ["AccelerometerEstimator", "FloatBiasKalmanFilter", "FloatKalmanFilter", "GyroIntegrator"]


class _CountsEstimator:
    """Shared validation and count → SI conversion (same rules as the integer filter)."""

    def __init__(
        self,
        batch_size: int,
        calibration: ImuCalibration | None,
        dt: float,
        linearize: bool,
    ) -> None:
        self._n = check_batch_size(batch_size)
        if calibration is None:
            calibration = ImuCalibration()
        if not isinstance(calibration, ImuCalibration):
            raise ValueError(f"calibration must be an ImuCalibration, got {calibration!r}")
        attitude_model(dt)  # validates dt > 0 with the shared message
        self._cal = calibration
        self._dt = float(dt)
        self._linearize = bool(linearize)
        self.clipped_count = 0

    @property
    def batch_size(self) -> int:
        """Number of robots N filtered per call."""
        return self._n

    @property
    def dt(self) -> float:
        """Sample period in s."""
        return self._dt

    def _measure(
        self, acc_counts: ArrayLike, gyro_counts: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Accelerometer angle (rad) and gyro rate (rad/s), (N, 2) each."""
        tilt, rate = tilt_and_rate_counts(self._cal, acc_counts, gyro_counts, self._n)
        ratio = tilt / (self._cal.acc_counts_per_mps2 * self._cal.g)  # a/g along the axis
        if self._linearize:
            angle = ratio  # the integer filter's arcsin x ≈ x
        else:
            beyond = np.abs(ratio) > 1.0
            if beyond.any():
                self.clipped_count += int(beyond.sum())
                ratio = np.clip(ratio, -1.0, 1.0)
            angle = np.arcsin(ratio)
        return angle, rate / self._cal.gyro_counts_per_radps


class FloatKalmanFilter(_CountsEstimator):
    """Float64 steady-state Kalman filter of the paper's model (exact or linearised arcsin).

    ``gain`` overrides the K computed from ``(dt, Q, R)``, e.g. to mirror the quantised
    gain of the integer filter's integer-gain form exactly.
    """

    def __init__(
        self,
        batch_size: int = 1,
        calibration: ImuCalibration | None = None,
        dt: float = DEFAULT_DT,
        Q: ArrayLike | None = None,
        R: ArrayLike | None = None,
        gain: ArrayLike | None = None,
        linearize: bool = False,
    ) -> None:
        super().__init__(batch_size, calibration, dt, linearize)
        if gain is None:
            self._K = gain_for(self._dt, Q, R)
        else:
            K = np.array(gain, dtype=np.float64)
            if K.shape != (2, 2) or not np.all(np.isfinite(K)):
                raise ValueError(f"gain must be a finite 2x2 matrix, got {gain!r}")
            self._K = K
        self.reset()

    @property
    def gain(self) -> NDArray[np.float64]:
        """The steady-state K in use."""
        return self._K.copy()

    def reset(self, initial_angle: ArrayLike | None = None) -> FilterOutput:
        """Start from ``initial_angle`` (rad, broadcast to (N, 2); default 0), zero rate."""
        self._phi = check_initial_angle(initial_angle, self._n)
        self._omega = np.zeros((self._n, 2))
        return self.output()

    def output(self) -> FilterOutput:
        """Current estimate (copies)."""
        return FilterOutput(self._phi.copy(), self._omega.copy())

    def update(self, acc_counts: ArrayLike, gyro_counts: ArrayLike) -> FilterOutput:
        """One δt step: predict with A, correct with the constant K (elementwise per robot)."""
        z_phi, z_omega = self._measure(acc_counts, gyro_counts)
        phi_prior = self._phi + self._omega * self._dt
        y_phi = z_phi - phi_prior
        y_omega = z_omega - self._omega
        K = self._K
        self._phi = phi_prior + (K[0, 0] * y_phi + K[0, 1] * y_omega)
        self._omega = self._omega + (K[1, 0] * y_phi + K[1, 1] * y_omega)
        return self.output()


class FloatBiasKalmanFilter(_CountsEstimator):
    """Float64 steady-state Kalman filter with a gyro-bias state, ``(Φ, ω, β)`` per axis.

    The same model and gain as the integer bias filter; ``gain`` (3×2) overrides the K of
    ``(dt, Q, R)``, e.g. with the integer filter's :attr:`effective_gain`, and
    ``linearize=True`` uses its ``arcsin x ≈ x``: together, the exact twin of the integer
    arithmetic but for its roundings.
    """

    def __init__(
        self,
        batch_size: int = 1,
        calibration: ImuCalibration | None = None,
        dt: float = DEFAULT_DT,
        Q: ArrayLike | None = None,
        R: ArrayLike | None = None,
        gain: ArrayLike | None = None,
        linearize: bool = False,
    ) -> None:
        super().__init__(batch_size, calibration, dt, linearize)
        if gain is None:
            self._K = bias_gain_for(self._dt, Q, R)
        else:
            K = np.array(gain, dtype=np.float64)
            if K.shape != (3, 2) or not np.all(np.isfinite(K)):
                raise ValueError(f"gain must be a finite 3x2 matrix, got {gain!r}")
            self._K = K
        self.reset()

    @property
    def gain(self) -> NDArray[np.float64]:
        """The steady-state K in use (3×2)."""
        return self._K.copy()

    @property
    def bias(self) -> NDArray[np.float64]:
        """The gyro-bias estimate (N, 2), rad/s."""
        return self._bias.copy()

    def reset(self, initial_angle: ArrayLike | None = None) -> FilterOutput:
        """Start from ``initial_angle`` (rad, broadcast to (N, 2); default 0), zero rate, bias."""
        self._phi = check_initial_angle(initial_angle, self._n)
        self._omega = np.zeros((self._n, 2))
        self._bias = np.zeros((self._n, 2))
        return self.output()

    def output(self) -> FilterOutput:
        """Current estimate (copies); the rate is the bias-corrected one."""
        return FilterOutput(self._phi.copy(), self._omega.copy())

    def update(self, acc_counts: ArrayLike, gyro_counts: ArrayLike) -> FilterOutput:
        """One δt step: predict, then correct with the constant K (elementwise per robot)."""
        z_phi, z_omega = self._measure(acc_counts, gyro_counts)
        phi_prior = self._phi + self._omega * self._dt
        y_phi = z_phi - phi_prior
        y_omega = z_omega - self._omega - self._bias
        K = self._K
        self._phi = phi_prior + (K[0, 0] * y_phi + K[0, 1] * y_omega)
        self._omega = self._omega + (K[1, 0] * y_phi + K[1, 1] * y_omega)
        self._bias = self._bias + (K[2, 0] * y_phi + K[2, 1] * y_omega)
        return self.output()


class AccelerometerEstimator(_CountsEstimator):
    """Angle straight from the accelerometer (no filtering).

    ``rate_source="difference"`` (default) gives the finite difference of successive angles
    divided by δt (0 on the first update after a reset, when there is no previous sample) —
    what an accelerometer-only board could offer, and even noisier than the angle.
    ``rate_source="gyro"`` passes the raw gyro rate through instead (a "no filter"
    observation: raw accelerometer angle + raw gyro rate).
    """

    def __init__(
        self,
        batch_size: int = 1,
        calibration: ImuCalibration | None = None,
        dt: float = DEFAULT_DT,
        linearize: bool = False,
        rate_source: Literal["difference", "gyro"] = "difference",
    ) -> None:
        super().__init__(batch_size, calibration, dt, linearize)
        if rate_source not in ("difference", "gyro"):
            raise ValueError(
                f"rate_source={rate_source!r} is not one of the allowed values "
                "('difference', 'gyro')"
            )
        self._rate_source = rate_source
        self.reset()

    def reset(self, initial_angle: ArrayLike | None = None) -> FilterOutput:
        """Forget the previous sample; ``initial_angle`` is only what ``output()`` shows."""
        self._angle = check_initial_angle(initial_angle, self._n)
        self._rate = np.zeros((self._n, 2))
        self._has_previous = False
        return self.output()

    def output(self) -> FilterOutput:
        """Last estimate (copies)."""
        return FilterOutput(self._angle.copy(), self._rate.copy())

    def update(self, acc_counts: ArrayLike, gyro_counts: ArrayLike) -> FilterOutput:
        """Angle = arcsin(a/g) of this sample; rate per ``rate_source``."""
        angle, gyro_rate = self._measure(acc_counts, gyro_counts)
        if self._rate_source == "gyro":
            self._rate = gyro_rate
        elif self._has_previous:
            self._rate = (angle - self._angle) / self._dt
        else:
            self._rate = np.zeros((self._n, 2))
        self._angle = angle
        self._has_previous = True
        return self.output()


class GyroIntegrator(_CountsEstimator):
    """Angle by integrating the gyro alone (rectangle rule, current sample): drifts.

    A constant rate bias ``b`` makes the angle error grow as ``b·δt·k`` after k steps;
    nothing ever pulls it back, which is the paper's case against gyros alone (Fig. 2).
    """

    def __init__(
        self,
        batch_size: int = 1,
        calibration: ImuCalibration | None = None,
        dt: float = DEFAULT_DT,
    ) -> None:
        super().__init__(batch_size, calibration, dt, linearize=True)
        self.reset()

    def reset(self, initial_angle: ArrayLike | None = None) -> FilterOutput:
        """Start integrating from ``initial_angle`` (rad, default 0)."""
        self._angle = check_initial_angle(initial_angle, self._n)
        self._rate = np.zeros((self._n, 2))
        return self.output()

    def output(self) -> FilterOutput:
        """Current estimate (copies)."""
        return FilterOutput(self._angle.copy(), self._rate.copy())

    def update(self, acc_counts: ArrayLike, gyro_counts: ArrayLike) -> FilterOutput:
        """Φ += ω·δt with this sample's gyro rate; the accelerometer is validated, unused."""
        _, rate = self._measure(acc_counts, gyro_counts)
        self._rate = rate
        self._angle = self._angle + rate * self._dt
        return self.output()
