"""The bias filter's integer update on Python ints: the one-robot path the C export equals.

:class:`~pushbench.envs.sensing.bias_filter.FixedPointBiasKalmanFilter` steps N robots with
numpy; for one robot the per-call overhead on 2-element arrays costs ~100x the arithmetic
(a 100 000-sample replay would take minutes). :class:`BiasFilterStepper` runs the same
operations in the same order as the filter's ``_step`` (``gain="integer"``: floor division,
floor shifts, no rounding to even anywhere) on exact Python ints. The filter's overflow proof
bounds every intermediate inside int32, so exact ints and numpy's int32 give the same bits;
a test compares the two on rail-to-rail inputs. The filter object supplies the constants and
the proof; the state advanced here is the stepper's own (:attr:`BiasFilterStepper.raw_state`),
because writing it back into the filter's arrays every step would cost more than the step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pushbench.envs.sensing.bias_filter import BiasFilterState, FixedPointBiasKalmanFilter

__all__ = ["BiasFilterStepper"]


class BiasFilterStepper:
    """:meth:`update_one_raw` of a one-robot ``gain="integer"`` bias filter, on Python ints.

    Like :meth:`FixedPointKalmanFilter.update_one_raw`: counts are validated first (the
    overflow proof holds only inside the ADC range), then the state advances.
    """

    def __init__(self, flt: FixedPointBiasKalmanFilter) -> None:
        if not isinstance(flt, FixedPointBiasKalmanFilter) or flt.batch_size != 1:
            raise ValueError(f"flt={flt!r} must be a FixedPointBiasKalmanFilter with batch_size=1")
        self.filter = flt
        self._k = flt.integer_constants  # refuses gain="paper" (real K, not exportable)
        cal = flt.calibration
        # tilt = (+(acc_y - zero_y), -(acc_x - zero_x)), rate = gyro - zero (imu_calibration)
        self._tilt_off = (-int(cal.acc_zero[1]), int(cal.acc_zero[0]))
        self._rate_off = (int(cal.gyro_zero[0]), int(cal.gyro_zero[1]))
        k = self._k  # per row i (angle, rate, bias), per innovation j: (K_q,ij, 2^(b-1), b)
        self._gains = [
            [(k[f"k{i}{j}"], k[f"half{i}{j}"], k[f"b{i}{j}"]) for j in range(2)] for i in range(3)
        ]
        self.sync()

    def sync(self) -> None:
        """Start from the filter's current raw state (e.g. after its ``reset``)."""
        st = self.filter.raw_state
        self._phi = st.angle[0].tolist()
        self._omega = st.rate[0].tolist()
        self._bias = st.bias[0].tolist()

    @property
    def raw_state(self) -> BiasFilterState:
        """The stepper's integer state as the filter's :class:`BiasFilterState` (int32 (1, 2))."""
        return BiasFilterState(
            *(np.array([v], dtype=np.int32) for v in (self._phi, self._omega, self._bias))
        )

    @property
    def bias(self) -> tuple[int, int]:
        """The raw bias state (roll, pitch), state counts × 2^``bias_shift``."""
        return self._bias[0], self._bias[1]

    def update_one_raw(
        self, acc_counts: Sequence[int], gyro_counts: Sequence[int]
    ) -> tuple[list[int], list[int]]:
        """One step from raw counts (x, y[, z]): the new ``([Φ_roll, Φ_pitch], [ω_roll,
        ω_pitch])`` in state counts; ``ValueError`` outside the ADC range (state unchanged)."""
        hi = self.filter.calibration.adc_max
        for name, counts in (("acc_counts", acc_counts), ("gyro_counts", gyro_counts)):
            if len(counts) not in (2, 3) or not all(
                isinstance(c, (int, np.integer)) and not isinstance(c, bool) and 0 <= c <= hi
                for c in counts
            ):
                raise ValueError(
                    f"{name} must be 2 or 3 integer counts in the ADC range [0, {hi}], "
                    f"got {list(counts)!r}"
                )
        k = self._k
        tilt = (int(acc_counts[1]) + self._tilt_off[0], -int(acc_counts[0]) + self._tilt_off[1])
        rate = (int(gyro_counts[0]) - self._rate_off[0], int(gyro_counts[1]) - self._rate_off[1])
        fdt, half_fdt, oscale = k["fdt"], k["half_fdt"], k["omega_scale"]
        sb, half_sb, c_q, half_c, bc = k["sb"], k["half_sb"], k["c_q"], k["half_c"], k["bc"]
        gains = self._gains
        phi_new, omega_new, bias_new = [0, 0], [0, 0], [0, 0]
        for ax in range(2):
            phi, omega, bias = self._phi[ax], self._omega[ax], self._bias[ax]
            phi_prior = phi + (omega + half_fdt) // fdt
            bias_s = (bias + half_sb) >> sb  # the bias in state units, rounded
            phi_meas = (tilt[ax] * c_q + half_c) >> bc
            innov = (phi_meas - phi_prior, rate[ax] * oscale - omega - bias_s)
            corr = [
                sum((kq * innov[j] + half) >> b for j, (kq, half, b) in enumerate(row))
                for row in gains
            ]
            phi_new[ax] = phi_prior + corr[0]
            omega_new[ax] = omega + corr[1]
            bias_new[ax] = bias + corr[2]
        self._phi, self._omega, self._bias = phi_new, omega_new, bias_new
        return phi_new, omega_new
