"""The paper's integer filter with a gyro-bias state per axis (``imu_filter="fixed_point_bias"``).

Each real gyro reads its rate plus a bias of its own (a few hundredths of a rad/s, drifting
slowly). The paper's two states ``(Φ, ω)`` cannot tell that bias from a slow tilt: the
accelerometer pulls the integrated angle back, but with its time constant of about a second
the angle keeps an offset of ``bias·δt/K11``. This filter adds the bias ``β`` to the state,
per axis::

    x = (Φ, ω, β)      A = [[1, δt, 0], [0, 1, 0], [0, 0, 1]]      H = [[1, 0, 0], [0, 1, 1]]

(the accelerometer measures ``Φ``, the gyro ``ω + β``), with the steady-state gain of
``(A, H, Q, R)`` computed offline as for the paper's filter
(:func:`~pushbench.envs.sensing.kalman_gain.steady_state_gain`). ``ω`` is then the
bias-corrected rate, which is what :attr:`FilterOutput.rate` reports.

Integer arithmetic
------------------
The same as :class:`~pushbench.envs.sensing.fixed_point_filter.FixedPointKalmanFilter`, and
with the same scale factors: ``Φ`` and ``ω`` in state units ``S = f_ω·f_dt`` (``f_ω`` = 2^s
× gyro sensitivity), and ``β`` in ``S·2^sb`` units — ``sb = bias_shift`` extra fractional
bits, because the bias moves by a small fraction of a state unit per step (its gain is of
order 1e-4) and would otherwise round to a standstill::

    predict   Φ⁻ = Φ + (ω + f_dt/2) // f_dt                ω⁻ = ω        β⁻ = β
    measure   m_Φ = round(c·Δacc)                           m_ω = Δgyro·2^s·f_dt
    innovate  y_Φ = m_Φ − Φ⁻                                y_ω = m_ω − ω − ((β + 2^(sb−1)) >> sb)
    correct   (Φ, ω, β) += round(K_s · y)                   K_s = diag(1, 1, 2^sb) · K

``gain="paper"`` forms ``c·Δacc`` and ``K_s·y`` in float64 and rounds once per result (the
paper's "partially ∈ ℝ due to K"); ``gain="integer"`` uses ``c_q = round(c·2^bc)`` and
``K_q,ij = round(K_s,ij·2^b_ij)`` in int32, each product brought back by its own rounding shift
``(K_q,ij·y_j + 2^(b_ij−1)) >> b_ij`` (the rate row's K ≈ 1 leaves room for few bits against
its innovation, its angle entry of ≈ 0.002 needs many), microcontroller-ready.

Overflow argument
-----------------
As for the two-state filter, with three states. Every rounding is to nearest (error ≤ ½), so
the integer filter is ``x⁺ = F x + u`` with ``F = (I − K_s H_s) A_s`` in integer coordinates
(``H_s = [[1, 0, 0], [0, 1, 2^−sb]]``) and
``|u| ≤ ū = |K_s| m̄ + ½|(I − K_s H_s) e₁| + ½|K_s e₂| + ½`` (the predict's division, the
bias shift and the correction's rounding). The steady-state filter is stable, so
``|x_k| ≤ Σ_j |F^j| ū + sup_j ‖F^j‖∞ · |x₀|`` for every input sequence in the declared ADC
range (:func:`~pushbench.envs.sensing.fixed_point_filter.closed_loop_sums`); every
intermediate (:attr:`FixedPointBiasKalmanFilter.worst_case`) follows, and the filter refuses
to construct if one could leave int32. ``bias_shift`` defaults to the largest of
[0, ``MAX_BIAS_SHIFT``] that the bound admits. ``checked=True`` reruns the arithmetic in
int64 and raises ``OverflowError`` if a value ever leaves int32.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pushbench.envs.sensing.filter_common import (
    DEFAULT_STATE_SHIFT,
    GAIN_FORMS,
    INT32_MAX,
    FilterOutput,
    GainForm,
    check_batch_size,
    check_initial_angle,
    check_rows,
    fdt_from_dt,
    record_peak,
)
from pushbench.envs.sensing.filter_gains import bias_gain_for
from pushbench.envs.sensing.imu_calibration import ImuCalibration, tilt_and_rate_counts
from pushbench.envs.sensing.kalman_gain import DEFAULT_DT
from pushbench.envs.sensing.overflow_bounds import BOUND_MARGIN, blocked_closed_loop_sums

__all__ = [
    "MAX_BIAS_SHIFT",
    "BiasFilterState",
    "FixedPointBiasKalmanFilter",
    "bias_gain_for",
    "blocked_closed_loop_sums",
]

MAX_BIAS_SHIFT = 12
_MAX_GAIN_BITS = 15


class BiasFilterState(NamedTuple):
    """Raw integer state, int32 (N, 2) each: ``S·Φ``, ``S·ω`` and ``S·2^sb·β``."""

    angle: NDArray[np.int32]
    rate: NDArray[np.int32]
    bias: NDArray[np.int32]


def _bias_scale(sb: int) -> NDArray[np.float64]:
    """Row scale of K in integer coordinates: the bias state has ``sb`` extra bits."""
    return np.array([[1.0], [1.0], [2.0**sb]])


def _transition(fdt: int) -> NDArray[np.float64]:
    return np.array([[1.0, 1.0 / fdt, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


def _measurement(sb: int) -> NDArray[np.float64]:
    return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 2.0**-sb]])


def _check_bits(name: str, value: Any, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}={value!r} must be an integer in [0, {hi}]")
    if not 0 <= value <= hi:
        raise ValueError(f"{name}={value!r} is outside the allowed range [0, {hi}]")
    return int(value)


class FixedPointBiasKalmanFilter:
    """Integer three-state (angle, rate, gyro bias) attitude filter for ``batch_size`` robots.

    Parameters
    ----------
    batch_size:
        Number of robots N; all arithmetic is elementwise, so N filters at once are
        bit-identical to N separate ones.
    calibration:
        What the robot believes about its IMU (zeros, sensitivities, ADC range).
    dt:
        Sample period in s; ``1/dt`` must be an integer (0.01).
    Q, R:
        Process (3×3: angle, rate, bias) and measurement (2×2) covariances, SI units;
        defaults :data:`~pushbench.envs.sensing.kalman_gain.DEFAULT_BIAS_Q` and ``_R``.
    gain:
        ``"paper"`` (real K and ``c``, float products rounded once) or ``"integer"`` (int32
        only, ``K`` and ``c`` as fixed-point integers).
    state_shift:
        Extra bits ``s`` of the angle and rate states, as in the two-state filter (0-16).
    bias_shift:
        Extra fractional bits ``sb`` of the bias state (0-``MAX_BIAS_SHIFT``); default the
        largest the overflow bound admits. A forced value that could overflow is refused.
    gain_frac_bits:
        Force every integer gain entry's fractional bits (``gain="integer"`` only); default
        each entry's largest (≤ 15) with which every bound provably fits int32.
    checked:
        Compute in int64, record the largest |intermediate| and raise ``OverflowError`` if
        one leaves int32 (same results, slower).
    """

    def __init__(
        self,
        batch_size: int = 1,
        calibration: ImuCalibration | None = None,
        dt: float = DEFAULT_DT,
        Q: ArrayLike | None = None,
        R: ArrayLike | None = None,
        gain: GainForm = "paper",
        state_shift: int = DEFAULT_STATE_SHIFT,
        bias_shift: int | None = None,
        gain_frac_bits: int | None = None,
        checked: bool = False,
    ) -> None:
        self._n = check_batch_size(batch_size)
        calibration = ImuCalibration() if calibration is None else calibration
        if not isinstance(calibration, ImuCalibration):
            raise ValueError(f"calibration must be an ImuCalibration, got {calibration!r}")
        if gain not in GAIN_FORMS:
            raise ValueError(f"gain={gain!r} is not one of the allowed values {GAIN_FORMS}")
        if gain_frac_bits is not None and gain != "integer":
            raise ValueError("gain_frac_bits applies only to gain='integer'")
        self._cal = calibration
        self._gain_form: GainForm = gain
        self._checked = bool(checked)
        self._fdt = fdt_from_dt(dt)
        self._dt = 1.0 / self._fdt
        self._K = bias_gain_for(self._dt, Q, R)
        self._shift = _check_bits("state_shift", state_shift, 16)
        self._S = calibration.f_omega * self._fdt * 2**self._shift
        self._omega_scale = self._fdt << self._shift
        self._c = self._S / calibration.f_a
        self._A_max = calibration.max_abs_tilt_count()
        self._W_max = calibration.max_abs_rate_count()
        self._bc = 0
        self._c_q = 0
        if gain == "integer":
            self._bc = self._largest(
                "measurement scale", range(_MAX_GAIN_BITS, -1, -1), self._acc_ok
            )
            self._c_q = round(self._c * 2**self._bc)
        self._c_eff = self._c_q / 2**self._bc if gain == "integer" else self._c

        shifts = (
            range(MAX_BIAS_SHIFT, -1, -1)
            if bias_shift is None
            else [_check_bits("bias_shift", bias_shift, MAX_BIAS_SHIFT)]
        )
        forced = (
            None if gain_frac_bits is None else _check_bits("gain_frac_bits", gain_frac_bits, 30)
        )
        self._sb = self._largest("bias_shift", shifts, lambda sb: self._fits(sb, forced))
        self._Ks = self._K * _bias_scale(self._sb)
        if gain == "integer":
            bits = self._gain_bits(self._sb, forced)
            assert bits is not None  # _fits accepted this bias shift with these bits
            self._bits = bits
            self._K_q = np.rint(self._Ks * 2.0**bits).astype(np.int64)
            self._Ks_eff = self._K_q / 2.0**bits
        else:
            self._bits = np.zeros((3, 2), dtype=np.int64)
            self._K_q = np.zeros((3, 2), dtype=np.int64)
            self._Ks_eff = self._Ks.copy()
        self._bounds = self._analyse(
            self._Ks_eff, self._sb, self._K_q if gain == "integer" else None, self._bits
        )
        self._consts = {t: self._integer_constants(t) for t in (np.int32, np.int64)}
        self._max_abs_seen: dict[str, int] = {}
        self.reset()

    # ------------------------------------------------------------------ analysis
    def _largest(self, name: str, candidates: Any, fits: Callable[[int], bool]) -> int:
        """The first of ``candidates`` (largest first) whose bound fits int32."""
        tried = list(candidates)
        for bits in tried:
            if fits(bits):
                return int(bits)
        if len(tried) == 1:
            raise ValueError(
                f"{name}={tried[0]}: products can exceed int32 for the declared ADC range "
                f"[0, {self._cal.adc_max}]; use fewer bits"
            )
        raise ValueError(f"no {name} fits int32 for the ADC range [0, {self._cal.adc_max}]")

    def _acc_ok(self, bc: int) -> bool:
        return self._A_max * round(self._c * 2**bc) + (1 << bc >> 1) <= INT32_MAX

    def _fits(self, sb: int, forced_bits: int | None) -> bool:
        """Does bias shift ``sb`` fit int32 (real K; if integer, with some gain bits)?"""
        try:
            if max(self._analyse(self._K * _bias_scale(sb), sb, None, None).values()) > INT32_MAX:
                return False
        except ValueError:
            return False
        return self._gain_form != "integer" or self._gain_bits(sb, forced_bits) is not None

    def _gain_bits(self, sb: int, forced: int | None) -> NDArray[np.int64] | None:
        """Fractional bits of each gain entry (3×2), or None if none fit int32.

        Each product ``K_q,ij·y_j`` is rounded by its own shift: the rate row's K ≈ 1 leaves
        room for 6 bits against its innovation, while its angle entry (≈ 1e-3, the bias's
        coupling) needs 15 to keep 1 % of its value. Starting from the largest bits the real
        K's bounds allow (at most 15), all are lowered together until the quantised gain's own
        bounds fit."""
        Ks = self._K * _bias_scale(sb)
        if forced is not None:
            start = np.full((3, 2), forced, dtype=np.int64)
        else:
            y_bar = self._analyse(Ks, sb, None, None)
            y = np.array([y_bar["innov_phi"], y_bar["innov_omega"]])
            with np.errstate(divide="ignore"):
                room = np.log2(INT32_MAX / 2.0 / (np.abs(Ks) * y[None, :]))
            start = np.clip(np.floor(room), 0, _MAX_GAIN_BITS).astype(np.int64)
        for lower in range(0, 31 if forced is None else 1):
            bits = np.maximum(start - lower, 0)
            K_q = np.rint(Ks * 2.0**bits)
            try:
                bounds = self._analyse(K_q / 2.0**bits, sb, K_q, bits)
            except ValueError:  # too few bits: the quantised gain no longer stabilises
                continue
            if max(bounds.values()) <= INT32_MAX:
                return bits
            if not bits.any():
                break
        return None

    def _analyse(
        self,
        Ks: NDArray[np.float64],
        sb: int,
        K_q: NDArray[Any] | None,
        bits: NDArray[np.int64] | None,
    ) -> dict[str, float]:
        """Worst-case |value| of every intermediate over all inputs in the ADC range."""
        fdt = self._fdt
        IKH = np.eye(3) - Ks @ _measurement(sb)
        G, sup = blocked_closed_loop_sums(IKH @ _transition(fdt))
        m_bar = np.array([self._c_eff * self._A_max + 0.5, float(self._omega_scale * self._W_max)])
        u_bar = (
            np.abs(Ks) @ m_bar
            + 0.5 * np.abs(IKH[:, 0])
            + 0.5 * np.abs(Ks[:, 1])
            + self._correction_rounding(K_q is not None)
        )
        x0 = round(self._S * math.pi / 2) + 1.0
        x_bar = (G @ u_bar + sup * x0) * BOUND_MARGIN
        prior = x_bar[0] + x_bar[1] / fdt + 0.5
        bias_s = x_bar[2] / 2**sb + 0.5
        y_bar = np.array([m_bar[0] + prior, m_bar[1] + x_bar[1] + bias_s]) * BOUND_MARGIN
        corr = (np.abs(Ks) @ y_bar) * BOUND_MARGIN + self._correction_rounding(K_q is not None)
        bounds = {
            "phi": x_bar[0],
            "omega": x_bar[1],
            "bias": x_bar[2],
            "predict_sum": x_bar[1] + fdt // 2,
            "phi_prior": prior,
            "bias_sum": x_bar[2] + (1 << sb >> 1),
            "bias_state_units": bias_s,
            "phi_meas": m_bar[0],
            "omega_meas": m_bar[1],
            "innov_phi": y_bar[0],
            "innov_omega": y_bar[1],
            "corr_phi": corr[0],
            "corr_omega": corr[1],
            "corr_bias": corr[2],
        }
        if K_q is not None and bits is not None:
            bounds["acc_product"] = float(self._A_max * self._c_q + (1 << self._bc >> 1))
            for i, axis in enumerate(("phi", "omega", "bias")):
                for j, inn in enumerate(("phi", "omega")):
                    half = float(1 << int(bits[i, j]) >> 1)
                    bounds[f"gain_{axis}_{inn}"] = float(abs(K_q[i, j])) * y_bar[j] + half
        return {k: float(v) for k, v in bounds.items()}

    def rounding_error_bound(self, initial_error_counts: float = 0.5) -> NDArray[np.float64]:
        """Max |integer − float64 twin| of (angle rad, rate rad/s, bias rad/s), all inputs.

        Against :class:`~pushbench.envs.sensing.reference_filters.FloatBiasKalmanFilter` with
        :attr:`effective_gain` and the linearised measurement, the difference obeys
        ``d⁺ = F d + w`` with ``|w| ≤ ½|(I−K_sH_s)e₁| + ½|K_s e₂| + |K_s e₁|(½ + |Δc|A) + ½``.
        """
        sb = self._sb
        Ks = self._Ks_eff
        IKH = np.eye(3) - Ks @ _measurement(sb)
        G, sup = blocked_closed_loop_sums(IKH @ _transition(self._fdt))
        dc = abs(self._c_eff - self._c) * self._A_max
        w_bar = (
            0.5 * np.abs(IKH[:, 0])
            + 0.5 * np.abs(Ks[:, 1])
            + np.abs(Ks[:, 0]) * (0.5 + dc)
            + self._correction_rounding(self._gain_form == "integer")
        )
        d = (G @ w_bar + sup * initial_error_counts) * BOUND_MARGIN
        return d / (self._S * np.array([1.0, 1.0, 2.0**sb]))

    @staticmethod
    def _correction_rounding(integer: bool) -> float:
        """Rounding error of one correction: one rounding (paper), one per product (integer)."""
        return 1.0 if integer else 0.5

    def _integer_constants(self, dtype: type[np.signedinteger[Any]]) -> dict[str, Any]:
        ints = {
            "fdt": self._fdt,
            "half_fdt": self._fdt // 2,
            "omega_scale": self._omega_scale,
            "c_q": self._c_q,
            "half_c": 1 << self._bc >> 1,
            "bc": self._bc,
            "sb": self._sb,
            "half_sb": 1 << self._sb >> 1,
        }
        for i in range(3):
            for j in range(2):
                b = int(self._bits[i, j])
                ints[f"k{i}{j}"] = int(self._K_q[i, j])
                ints[f"b{i}{j}"] = b
                ints[f"half{i}{j}"] = 1 << b >> 1
        return {name: dtype(v) for name, v in ints.items()}

    # ------------------------------------------------------------------ API
    @property
    def batch_size(self) -> int:
        """Number of robots N filtered per call."""
        return self._n

    @property
    def calibration(self) -> ImuCalibration:
        """The sensor calibration the filter believes."""
        return self._cal

    @property
    def dt(self) -> float:
        """Sample period in s (exactly ``1/f_dt``)."""
        return self._dt

    @property
    def gain(self) -> NDArray[np.float64]:
        """The real steady-state K (3×2, SI state units), shared by roll and pitch."""
        return self._K.copy()

    @property
    def effective_gain(self) -> NDArray[np.float64]:
        """The K actually applied, in SI state units (the integer form's quantised K)."""
        return self._Ks_eff / np.array([[1.0], [1.0], [2.0**self._sb]])

    @property
    def bias_shift(self) -> int:
        """Extra fractional bits ``sb`` of the bias state."""
        return self._sb

    @property
    def gain_frac_bits(self) -> NDArray[np.int64] | None:
        """Fractional bits of each integer gain entry, 3×2 (``None`` for the paper form)."""
        return self._bits.copy() if self._gain_form == "integer" else None

    @property
    def state_scale(self) -> float:
        """Angle/rate state counts per rad (per rad/s): ``S``; the bias's is ``S·2^sb``."""
        return self._S

    @property
    def integer_constants(self) -> dict[str, int]:
        """Every integer constant of the update (``gain="integer"`` only), the gain entries
        ``k00`` … ``k21`` with their bits ``b00`` … ``b21`` included: with the calibration's
        zeros, all that an integer-only implementation needs."""
        if self._gain_form != "integer":
            raise ValueError("integer_constants needs gain='integer' (the paper form has real K)")
        return {name: int(v) for name, v in self._consts[np.int64].items()}

    @property
    def worst_case(self) -> dict[str, float]:
        """Proven upper bound on |value| of each intermediate (all ≤ ``INT32_MAX``)."""
        return dict(self._bounds)

    @property
    def max_abs_seen(self) -> dict[str, int]:
        """Largest |value| of each intermediate since construction (``checked=True`` only)."""
        return dict(self._max_abs_seen)

    @property
    def raw_state(self) -> BiasFilterState:
        """Copy of the integer state, int32 (N, 2) each."""
        return BiasFilterState(self._phi.copy(), self._omega.copy(), self._bias.copy())

    @property
    def bias(self) -> NDArray[np.float64]:
        """The gyro-bias estimate (N, 2), rad/s (roll, pitch)."""
        return self._bias / (self._S * 2.0**self._sb)

    def reset(self, initial_angle: ArrayLike | None = None) -> FilterOutput:
        """Start from ``initial_angle`` (rad, broadcast to (N, 2); default 0), zero rate and
        zero bias (the unit's bias is unknown at power-up)."""
        angle = check_initial_angle(initial_angle, self._n)
        self._phi = np.rint(angle * self._S).astype(np.int32)
        self._omega = np.zeros((self._n, 2), dtype=np.int32)
        self._bias = np.zeros((self._n, 2), dtype=np.int32)
        return self.output()

    def output(self) -> FilterOutput:
        """Current estimate in SI units (the rate is the bias-corrected one)."""
        return FilterOutput(self._phi / self._S, self._omega / self._S)

    def update(self, acc_counts: ArrayLike, gyro_counts: ArrayLike) -> FilterOutput:
        """One δt step from raw ADC counts, (N, 3) or (N, 2) integer arrays (x, y[, z])."""
        tilt, rate = tilt_and_rate_counts(self._cal, acc_counts, gyro_counts, self._n)
        dtype = np.int64 if self._checked else np.int32
        state = (self._phi, self._omega, self._bias)
        new = self._step(state, tilt, rate, dtype, self._record if self._checked else None)
        self._phi, self._omega, self._bias = (v.astype(np.int32, copy=False) for v in new)
        return self.output()

    def update_one(
        self, acc_counts: Any, gyro_counts: Any
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """:meth:`update` for ``batch_size == 1``: ((roll, pitch), (roll rate, pitch rate))."""
        if self._n != 1:
            raise ValueError(f"update_one needs batch_size=1, this filter has {self._n}")
        out = self.update(np.asarray([acc_counts]), np.asarray([gyro_counts]))
        angle, rate = out.angle[0].tolist(), out.rate[0].tolist()
        return (angle[0], angle[1]), (rate[0], rate[1])

    def reset_rows(self, rows: ArrayLike, state: BiasFilterState | None = None) -> None:
        """Restart the batch rows ``rows`` from zero, or from ``state`` (a :attr:`raw_state`,
        e.g. of a one-robot filter); the other rows run on."""
        idx = self._rows(rows)
        self._phi, self._omega, self._bias = self._phi.copy(), self._omega.copy(), self._bias.copy()
        for mine, theirs in zip(
            (self._phi, self._omega, self._bias), state or (0, 0, 0), strict=True
        ):
            mine[idx] = np.asarray(theirs, dtype=np.int32)

    def update_rows(
        self, rows: ArrayLike, acc_counts: ArrayLike, gyro_counts: ArrayLike
    ) -> FilterOutput:
        """:meth:`update` of the batch rows ``rows`` only, from (len(rows), 3) counts; the
        other rows keep their state. The rows are independent, so the numbers are the same
        bit for bit as a full update. Returns the estimate of those rows."""
        if self._checked:
            raise ValueError("update_rows needs checked=False")
        idx = self._rows(rows)
        if idx.size == 0:
            return FilterOutput(np.zeros((0, 2)), np.zeros((0, 2)))
        tilt, rate = tilt_and_rate_counts(self._cal, acc_counts, gyro_counts, idx.size)
        state = (self._phi[idx], self._omega[idx], self._bias[idx])
        new = self._step(state, tilt, rate, np.int32, None)
        self._phi, self._omega, self._bias = self._phi.copy(), self._omega.copy(), self._bias.copy()
        self._phi[idx], self._omega[idx], self._bias[idx] = new
        return FilterOutput(self._phi[idx] / self._S, self._omega[idx] / self._S)

    def _rows(self, rows: ArrayLike) -> NDArray[np.intp]:
        return check_rows(rows, self._n)

    # ------------------------------------------------------------------ arithmetic
    def _record(self, name: str, value: NDArray[Any]) -> None:
        """Checked mode: the running max |value|, nothing outside int32."""
        record_peak(self._max_abs_seen, name, value)

    def _step(
        self,
        state: tuple[NDArray[Any], NDArray[Any], NDArray[Any]],
        tilt: NDArray[np.int32],
        rate: NDArray[np.int32],
        dtype: type[np.signedinteger[Any]],
        rec: Callable[[str, NDArray[Any]], None] | None,
    ) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
        """Predict, measure, correct; the same code for int32 (fast) and int64 (checked)."""
        k = self._consts[dtype]
        phi, omega, bias = (v.astype(dtype, copy=False) for v in state)
        tilt = tilt.astype(dtype, copy=False)
        rate = rate.astype(dtype, copy=False)
        num = omega + k["half_fdt"]
        phi_prior = phi + num // k["fdt"]
        bias_sum = bias + k["half_sb"]
        bias_s = bias_sum >> k["sb"]  # the bias in state units, rounded
        integer = self._gain_form == "integer"
        if integer:
            prod = tilt * k["c_q"] + k["half_c"]
            phi_meas = prod >> k["bc"]
        else:
            phi_meas = np.rint(tilt * self._c).astype(dtype)
        omega_meas = rate * k["omega_scale"]
        innov_phi = phi_meas - phi_prior
        innov_omega = omega_meas - omega - bias_s
        if integer:
            innov = (innov_phi, innov_omega)
            accs = [
                [k[f"k{i}{j}"] * innov[j] + k[f"half{i}{j}"] for j in range(2)] for i in range(3)
            ]
            corr = [(a[0] >> k[f"b{i}0"]) + (a[1] >> k[f"b{i}1"]) for i, a in enumerate(accs)]
        else:
            Ks = self._Ks
            corr = [
                np.rint(Ks[i, 0] * innov_phi + Ks[i, 1] * innov_omega).astype(dtype)
                for i in range(3)
            ]
        new = (phi_prior + corr[0], omega + corr[1], bias + corr[2])
        if rec is not None:
            for name, value in (
                ("predict_sum", num),
                ("phi_prior", phi_prior),
                ("bias_sum", bias_sum),
                ("bias_state_units", bias_s),
                ("phi_meas", phi_meas),
                ("omega_meas", omega_meas),
                ("innov_phi", innov_phi),
                ("innov_omega", innov_omega),
                ("corr_phi", corr[0]),
                ("corr_omega", corr[1]),
                ("corr_bias", corr[2]),
                ("phi", new[0]),
                ("omega", new[1]),
                ("bias", new[2]),
            ):
                rec(name, value)
            if integer:
                rec("acc_product", prod)
                for i, axis in enumerate(("phi", "omega", "bias")):
                    for j, inn in enumerate(("phi", "omega")):
                        rec(f"gain_{axis}_{inn}", accs[i][j])
        return new
