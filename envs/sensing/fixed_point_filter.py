"""The paper's integer Kalman filter (Radkhah et al., CLAWAR 2010, §2.3), batched over robots.

Per axis (0 = roll, 1 = pitch) the state ``(Φ, ω)`` is kept as the integers
``(f_ω·f_dt·Φ)`` and ``(f_ω·f_dt·ω)`` and updated every δt from raw ADC counts::

    predict   (f_ω f_dt Φ⁻) = (f_ω f_dt Φ) + (f_ω f_dt ω) / f_dt        ω⁻ = ω
    measure   (f_a z_Φ) = ∓ Δacc   (arcsin x ≈ x)                (f_ω z_ω) = Δgyro · 2^s
    correct   x = x⁻ + K [ (f_a z_Φ)·(f_ω f_dt / f_a) − Φ⁻ ,  (f_ω z_ω)·f_dt − ω⁻ ]

Scale factors (the paper's accuracy/overflow compromise)
--------------------------------------------------------
* ``f_a`` = accelerometer counts per radian (small angle) = ``acc_counts_per_mps2·g`` ≈ 93.1
  and the gyro sensitivity ≈ 88.9 counts per rad/s are fixed by the sensor: the raw counts
  *are* the scaled measurements, no multiply is needed to read them.
* ``f_dt = 1/δt`` = 100 /s is forced by the predict step, which adds ``ω·δt`` with one
  integer division by ``f_dt`` (so ``1/δt`` must be an integer).
* ``f_ω = 2^s`` × gyro sensitivity, i.e. ``(f_ω z_ω)`` is the raw gyro count shifted left by
  ``s = state_shift`` bits — the free choice. The state unit is ``S = f_ω·f_dt``. Accuracy
  wants ``s`` large: every correction ``K11·y_Φ`` rounds to 0 while ``|y_Φ| < 1/(2 K11)``
  ≈ 48 counts, a dead band of ±48/S that the state can stall in, ±0.31° at ``s = 0`` (the
  paper's literal form). Overflow wants ``s`` small: every intermediate grows as ``2^s``, and
  for the integer gain the product ``K·y`` must fit int32, so gain bits ``b`` and state bits
  trade one for one (``b + s = 14`` here). Default ``s = 4``: dead band and worst-case
  rounding error 0.02° and 0.04° (``S`` ≈ 142 232 counts per rad), worst case 2.6e6 for the
  paper form (a thousandth of int32) and ``b = 10`` for the integer gain (``K11`` quantised
  by 2.5 %, a 2.5 % change of the ≈ 0.95 s accelerometer time constant; the ≈ 1e-7 cross
  gains quantise to 0 and K22 = 1 − 1e-5 to 1, which changes the angle by far less than one
  sensor count).
* The only real constants are ``c = f_ω f_dt / f_a`` ≈ 1528 (accelerometer count → state
  unit) and ``K``. ``gain="paper"`` keeps both real as the paper does ("partially ∈ ℝ due to
  K"): ``c·Δacc`` and ``K11·y_Φ + K12·y_ω`` are formed in float64 and rounded to the nearest
  integer (one rounding per result). ``gain="integer"`` is microcontroller-ready: ``c`` and
  ``K`` become integers ``round(c·2^bc)`` and ``round(K·2^b)``, multiplied in int32 and
  brought back by a rounding shift ``(v + 2^(b-1)) >> b``. ``b`` and ``bc`` are at most 15
  (Q15) and in practice the largest that the worst case below proves to fit int32
  (``b = 10``, ``bc = 11`` by default, not 15);
  ``gain_frac_bits`` forces ``b`` and is refused if it could overflow.

Overflow argument (worst case from the declared ADC range)
----------------------------------------------------------
Inputs are validated to ``[0, adc_max]``, so the zero-subtracted counts satisfy
``|Δacc| ≤ A = max(zero, adc_max − zero)`` (512 by default) and ``|Δgyro| ≤ W`` (512).
Measurements in state units: ``|m_Φ| ≤ c·A + ½`` (7.8e5) and ``|m_ω| = 2^s f_dt W``
(8.2e5). Every rounding (``ω/f_dt``, ``c·Δacc``, ``K·y``) is to nearest, error ≤ ½, so the
integer filter is the linear system ``x⁺ = F x + u`` with ``F = (I − K)A`` and
``|u| ≤ ū = |K| m̄ + ½|(I−K)e₁| + ½`` (componentwise). A steady-state Kalman filter has
``ρ(F) < 1``, so for *every* input sequence and every step
``|x_k| ≤ Σ_j |F^j| ū + sup_j ‖F^j‖∞ · |x_0|`` with ``|x_0| ≤ S·π/2`` (``reset``) — the ℓ1
norm of the impulse response, computed at construction with a rigorous geometric tail
(:func:`closed_loop_sums`). Defaults: ``|Φ-state| ≤ 1.8e6``, ``|ω-state| ≤ 1.04e6``, prior
1.8e6, innovations ≤ 2.6e6 and 1.9e6, corrections ≤ 1.9e6; integer-gain accumulators
``|K_q,i1 y_Φ| + |K_q,i2 y_ω| + 2^(b-1) ≤ 1.91e9`` and ``Δacc·c_q + 2^(bc-1) ≤ 1.6e9`` — all
below ``2³¹ − 1`` ≈ 2.1e9 (at ``s = 0`` a Q15 gain would reach 3.8e9, hence the rule). The
filter computes every bound (:attr:`FixedPointKalmanFilter.worst_case`) and refuses to
construct if any exceeds int32, so int32 arithmetic can never wrap on validated input;
inputs outside the declared range raise ``ValueError`` before any arithmetic.
``checked=True`` reruns the same arithmetic in int64, records the largest |value| of every
intermediate (:attr:`~FixedPointKalmanFilter.max_abs_seen`) and raises ``OverflowError`` if
one ever leaves int32 — bit-identical to the int32 path whenever it does not.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pushbench.envs.sensing.filter_common import (
    DEFAULT_STATE_SHIFT,
    GAIN_FORMS,
    INT32_MAX,
    AttitudeFilter,
    FilterOutput,
    GainForm,
    check_batch_size,
    check_initial_angle,
    check_rows,
    fdt_from_dt,
    record_peak,
)
from pushbench.envs.sensing.filter_gains import gain_for
from pushbench.envs.sensing.imu_calibration import ImuCalibration, tilt_and_rate_counts
from pushbench.envs.sensing.kalman_gain import DEFAULT_DT
from pushbench.envs.sensing.overflow_bounds import BOUND_MARGIN, closed_loop_sums

__all__ = [
    "GAIN_FORMS",
    "INT32_MAX",
    "AttitudeFilter",
    "FilterOutput",
    "FixedPointKalmanFilter",
    "FixedPointState",
    "GainForm",
    "ImuCalibration",
    "check_batch_size",
    "check_initial_angle",
    "closed_loop_sums",
    "fdt_from_dt",
    "gain_for",
]

_MAX_FRAC_BITS = 15


class FixedPointState(NamedTuple):
    """Raw integer state: ``(f_ω·f_dt·Φ)`` and ``(f_ω·f_dt·ω)``, int32 (N, 2) each."""

    angle: NDArray[np.int32]
    rate: NDArray[np.int32]


class FixedPointKalmanFilter:
    """Integer attitude filter of §2.3 for ``batch_size`` independent robots.

    Parameters
    ----------
    batch_size:
        Number of robots N; every call updates N filters at once (bit-identical to N
        separate filters, since all arithmetic is elementwise).
    calibration:
        What the robot believes about its IMU (zeros, sensitivities, ADC range).
    dt:
        Sample period in s; ``1/dt`` must be an integer (the paper: 0.01).
    Q, R:
        Process/measurement covariances (2×2, SI units) for the offline gain.
    gain:
        ``"paper"`` (real K, float products rounded to integers) or ``"integer"`` (K and
        ``c`` as fixed-point integers with ``gain_frac_bits`` fractional bits, int32 only:
        microcontroller-ready).
    state_shift:
        Extra state bits ``s`` (``f_ω`` = 2^s × gyro sensitivity); the accuracy/overflow
        trade-off of the module docstring. 0 is the paper's literal scaling.
    gain_frac_bits:
        Force the integer gain's fractional bits instead of the largest that provably fits int32
        (``ValueError`` if the forced value could overflow).
    checked:
        Compute in int64, record the largest |intermediate| and raise ``OverflowError`` if
        any leaves int32 (debug/proof mode; same results, slower).
    """

    def __init__(
        self,
        batch_size: int = 1,
        calibration: ImuCalibration | None = None,
        dt: float = DEFAULT_DT,
        Q: ArrayLike | None = None,
        R: ArrayLike | None = None,
        gain: GainForm = "paper",
        gain_frac_bits: int | None = None,
        state_shift: int = DEFAULT_STATE_SHIFT,
        checked: bool = False,
    ) -> None:
        self._n = check_batch_size(batch_size)
        if calibration is None:
            calibration = ImuCalibration()
        if not isinstance(calibration, ImuCalibration):
            raise ValueError(f"calibration must be an ImuCalibration, got {calibration!r}")
        if gain not in GAIN_FORMS:
            raise ValueError(f"gain={gain!r} is not one of the allowed values {GAIN_FORMS}")
        self._cal = calibration
        self._gain_form: GainForm = gain
        self._checked = bool(checked)
        self._fdt = fdt_from_dt(dt)
        self._dt = 1.0 / self._fdt
        self._K = gain_for(self._dt, Q, R)
        if isinstance(state_shift, bool) or not isinstance(state_shift, (int, np.integer)):
            raise ValueError(f"state_shift={state_shift!r} must be an integer in [0, 16]")
        if not 0 <= state_shift <= 16:
            raise ValueError(f"state_shift={state_shift!r} is outside the allowed range [0, 16]")
        self._shift = int(state_shift)
        # State counts per rad (and per rad/s): f_ω·f_dt, with f_ω = 2^s × gyro sensitivity.
        self._S = calibration.f_omega * self._fdt * 2**self._shift
        self._omega_meas_scale = self._fdt << self._shift  # (f_ω z_ω)·f_dt = count·2^s·f_dt
        self._c = self._S / calibration.f_a  # accelerometer tilt count -> state counts
        self._A_max = calibration.max_abs_tilt_count()
        self._W_max = calibration.max_abs_rate_count()

        if gain == "integer":
            self._bc = self._choose_bits(None, self._acc_bound_ok, "measurement scale")
            self._c_q = round(self._c * 2**self._bc)
            self._c_eff = self._c_q / 2**self._bc
            self._b = self._choose_bits(gain_frac_bits, self._gain_bound_ok, "gain_frac_bits")
            self._K_q = np.rint(self._K * 2**self._b).astype(np.int64)
            self._K_eff = self._K_q / 2**self._b
        else:
            if gain_frac_bits is not None:
                raise ValueError("gain_frac_bits applies only to gain='integer'")
            self._bc = self._b = 0
            self._c_q = 0
            self._c_eff = self._c
            self._K_q = np.zeros((2, 2), dtype=np.int64)
            self._K_eff = self._K.copy()
        self._bounds = self._analyse(self._K_eff, self._c_eff)
        worst = max(self._bounds, key=lambda k: self._bounds[k])
        if self._bounds[worst] > INT32_MAX:
            raise ValueError(
                f"calibration/Q/R: worst-case |{worst}| = {self._bounds[worst]:.4g} exceeds int32 "
                f"({INT32_MAX}); the declared ADC range [0, {calibration.adc_max}] is too wide "
                "for these scale factors"
            )
        self._consts = {dt_: self._integer_constants(dt_) for dt_ in (np.int32, np.int64)}
        self._py_consts = {name: int(v) for name, v in self._consts[np.int64].items()}
        self._K_list = self._K.tolist()
        self._offsets_py = (calibration._tilt_offset.tolist(), calibration._rate_offset.tolist())
        self._max_abs_seen: dict[str, int] = {}
        self.reset()

    def _integer_constants(self, dtype: type[np.signedinteger[Any]]) -> dict[str, Any]:
        """Scalars typed at the working width, so no operation promotes or wraps."""
        ints = {
            "fdt": self._fdt,
            "half_fdt": self._fdt // 2,
            "omega_scale": self._omega_meas_scale,
            "c_q": self._c_q,
            "half_c": 1 << self._bc >> 1,
            "bc": self._bc,
            "b": self._b,
            "half_b": 1 << self._b >> 1,
        }
        for i in range(2):
            for j in range(2):
                ints[f"k{i}{j}"] = int(self._K_q[i, j])
        return {name: dtype(v) for name, v in ints.items()}

    # ------------------------------------------------------------------ analysis
    def _choose_bits(self, forced: int | None, fits: Callable[[int], bool], name: str) -> int:
        if forced is not None:
            if isinstance(forced, bool) or not isinstance(forced, (int, np.integer)):
                raise ValueError(f"{name}={forced!r} must be an integer in [0, 30]")
            if not 0 <= forced <= 30:
                raise ValueError(f"{name}={forced!r} is outside the allowed range [0, 30]")
            if not fits(int(forced)):
                raise ValueError(
                    f"{name}={forced}: Q{forced} products can exceed int32 for the declared "
                    f"ADC range [0, {self._cal.adc_max}]; use fewer fractional bits"
                )
            return int(forced)
        for bits in range(_MAX_FRAC_BITS, -1, -1):
            if fits(bits):
                return bits
        raise ValueError(f"no {name} fits int32 for ADC range [0, {self._cal.adc_max}]")

    def _acc_bound_ok(self, bc: int) -> bool:
        c_q = round(self._c * 2**bc)
        return self._A_max * c_q + (1 << bc >> 1) <= INT32_MAX

    def _gain_bound_ok(self, b: int) -> bool:
        K_q = np.rint(self._K * 2**b)
        try:
            bounds = self._analyse(K_q / 2**b, self._c_eff, K_q=K_q, b=b)
        except ValueError:  # quantised K no longer stabilises: too few bits
            return False
        return max(bounds.values()) <= INT32_MAX

    def _analyse(
        self,
        K: NDArray[np.float64],
        c: float,
        K_q: NDArray[Any] | None = None,
        b: int | None = None,
    ) -> dict[str, float]:
        """Worst-case |value| of every intermediate over all inputs in the ADC range."""
        if K_q is None and self._gain_form == "integer":
            K_q, b = self._K_q, self._b
        fdt = self._fdt
        A = np.array([[1.0, 1.0 / fdt], [0.0, 1.0]])
        IK = np.eye(2) - K
        F = IK @ A
        G, sup = closed_loop_sums(F)
        m_bar = np.array([c * self._A_max + 0.5, float(self._omega_meas_scale * self._W_max)])
        u_bar = np.abs(K) @ m_bar + 0.5 * np.abs(IK[:, 0]) + 0.5
        x0 = round(self._S * math.pi / 2) + 1.0
        x_bar = (G @ u_bar + sup * x0) * BOUND_MARGIN
        prior = x_bar[0] + x_bar[1] / fdt + 0.5
        y_bar = np.array([m_bar[0] + prior, m_bar[1] + x_bar[1]]) * BOUND_MARGIN
        bounds = {
            "phi": x_bar[0],
            "omega": x_bar[1],
            "predict_sum": x_bar[1] + fdt // 2,
            "phi_prior": prior,
            "phi_meas": m_bar[0],
            "omega_meas": m_bar[1],
            "innov_phi": y_bar[0],
            "innov_omega": y_bar[1],
        }
        if K_q is not None and b is not None:
            bounds["acc_product"] = float(self._A_max * self._c_q + (1 << self._bc >> 1))
            for i, axis in enumerate(("phi", "omega")):
                bounds[f"gain_acc_{axis}"] = float(np.abs(K_q[i]) @ y_bar) + (1 << b >> 1)
        corr = (np.abs(K) @ y_bar) * BOUND_MARGIN + 0.5
        bounds["corr_phi"], bounds["corr_omega"] = float(corr[0]), float(corr[1])
        return {k: float(v) for k, v in bounds.items()}

    def rounding_error_bound(self, initial_error_counts: float = 0.5) -> NDArray[np.float64]:
        """Max |integer − float64| (angle rad, rate rad/s) for all inputs in the ADC range.

        Against a float64 filter with the same effective gain (:attr:`effective_gain`), the
        same linearised measurement ``arcsin x ≈ x`` and the same initial angle, the
        difference obeys ``d⁺ = F d + w`` with ``|w| ≤ ½|(I−K)e₁| + |K e₁|(½ + |Δc|A) + ½``
        (the three roundings, plus the integer gain's quantisation ``Δc`` of ``c``); hence
        ``|d| ≤ Σ|F^j| w̄ + sup‖F^j‖·|d₀|``.
        """
        K = self._K_eff
        A = np.array([[1.0, 1.0 / self._fdt], [0.0, 1.0]])
        IK = np.eye(2) - K
        G, sup = closed_loop_sums(IK @ A)
        dc = abs(self._c_eff - self._c) * self._A_max
        w_bar = 0.5 * np.abs(IK[:, 0]) + np.abs(K[:, 0]) * (0.5 + dc) + 0.5
        return (G @ w_bar + sup * initial_error_counts) * BOUND_MARGIN / self._S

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
        """The real steady-state K (2×2, shared by roll and pitch)."""
        return self._K.copy()

    @property
    def effective_gain(self) -> NDArray[np.float64]:
        """The K actually applied: K itself (paper) or ``K_q / 2^b`` (integer)."""
        return self._K_eff.copy()

    @property
    def gain_frac_bits(self) -> int | None:
        """Fractional bits b of the integer gain (``None`` for the paper form)."""
        return self._b if self._gain_form == "integer" else None

    @property
    def scale_factors(self) -> dict[str, float]:
        """``f_a``, ``f_omega``, ``f_dt``, state unit ``S``, ``c = S/f_a`` (+ integer-gain ints)."""
        out = {
            "f_a": self._cal.f_a,
            "f_omega": self._cal.f_omega,
            "f_dt": float(self._fdt),
            "state_shift": float(self._shift),
            "S": self._S,
            "c": self._c,
        }
        if self._gain_form == "integer":
            out |= {"c_q": float(self._c_q), "c_frac_bits": float(self._bc)}
            out |= {"gain_frac_bits": float(self._b)}
        return out

    @property
    def integer_constants(self) -> dict[str, int]:
        """The integer constants of the update (``gain="integer"`` only): ``fdt``,
        ``half_fdt``, ``omega_scale``, ``c_q``, ``half_c``, ``bc``, ``b``, ``half_b`` and the
        quantised gain ``k00`` … ``k11``; with the calibration's zeros they are everything
        an integer-only implementation of :meth:`update` needs (the C export bakes them in).
        """
        if self._gain_form != "integer":
            raise ValueError("integer_constants needs gain='integer' (the paper form has real K)")
        return dict(self._py_consts)

    @property
    def state_scale(self) -> float:
        """State counts per rad (angle) and per rad/s (rate): ``S = f_ω·f_dt``."""
        return self._S

    @property
    def worst_case(self) -> dict[str, float]:
        """Proven upper bound on |value| of each intermediate (all ≤ ``INT32_MAX``)."""
        return dict(self._bounds)

    @property
    def max_abs_seen(self) -> dict[str, int]:
        """Largest |value| of each intermediate since construction (``checked=True`` only)."""
        return dict(self._max_abs_seen)

    @property
    def raw_state(self) -> FixedPointState:
        """Copy of the integer state ``(f_ω f_dt Φ, f_ω f_dt ω)``, int32 (N, 2) each."""
        return FixedPointState(self._phi.copy(), self._omega.copy())

    def reset(self, initial_angle: ArrayLike | None = None) -> FilterOutput:
        """Start from ``initial_angle`` (rad, broadcast to (N, 2); default 0) and zero rate."""
        angle = check_initial_angle(initial_angle, self._n)
        self._phi = np.rint(angle * self._S).astype(np.int32)
        self._omega = np.zeros((self._n, 2), dtype=np.int32)
        self._phi_py, self._omega_py = self._phi[0].tolist(), self._omega[0].tolist()
        return self.output()

    def output(self) -> FilterOutput:
        """Current estimate in SI units."""
        return FilterOutput(self._phi / self._S, self._omega / self._S)

    def update(self, acc_counts: ArrayLike, gyro_counts: ArrayLike) -> FilterOutput:
        """One δt step from raw ADC counts, (N, 3) or (N, 2) integer arrays (x, y[, z])."""
        tilt, rate = tilt_and_rate_counts(self._cal, acc_counts, gyro_counts, self._n)
        if self._checked:
            phi, omega = self._step(tilt, rate, np.int64, self._record)
        else:
            phi, omega = self._step(tilt, rate, np.int32, None)
        self._phi = phi.astype(np.int32, copy=False)
        self._omega = omega.astype(np.int32, copy=False)
        self._phi_py, self._omega_py = self._phi[0].tolist(), self._omega[0].tolist()
        return self.output()

    def reset_rows(self, rows: ArrayLike, state: FixedPointState | None = None) -> None:
        """Restart the batch rows ``rows`` only, from zero angle and rate or from ``state``
        (a :attr:`raw_state`, e.g. of a one-robot filter): a vector env restarts one robot's
        filter while the others run on."""
        idx = self._rows(rows)
        self._phi = self._phi.copy()
        self._omega = self._omega.copy()
        if state is None:
            self._phi[idx] = 0
            self._omega[idx] = 0
        else:
            self._phi[idx] = np.asarray(state.angle, dtype=np.int32)
            self._omega[idx] = np.asarray(state.rate, dtype=np.int32)
        self._phi_py, self._omega_py = self._phi[0].tolist(), self._omega[0].tolist()

    def update_rows(
        self, rows: ArrayLike, acc_counts: ArrayLike, gyro_counts: ArrayLike
    ) -> FilterOutput:
        """:meth:`update` of the batch rows ``rows`` only, from (len(rows), 3) counts; the
        other rows keep their state. Returns the estimate of those rows. Same arithmetic as
        :meth:`update` (the rows are independent), so the same numbers bit for bit."""
        if self._checked:
            raise ValueError("update_rows needs checked=False")
        idx = self._rows(rows)
        if idx.size == 0:  # nothing to update (numpy's range checks refuse empty arrays)
            return FilterOutput(np.zeros((0, 2)), np.zeros((0, 2)))
        tilt, rate = tilt_and_rate_counts(self._cal, acc_counts, gyro_counts, idx.size)
        phi_all, omega_all = self._phi.copy(), self._omega.copy()
        self._phi, self._omega = phi_all[idx], omega_all[idx]
        try:
            phi, omega = self._step(tilt, rate, np.int32, None)
        finally:
            self._phi, self._omega = phi_all, omega_all
        phi_all[idx] = phi
        omega_all[idx] = omega
        self._phi_py, self._omega_py = phi_all[0].tolist(), omega_all[0].tolist()
        return FilterOutput(phi_all[idx] / self._S, omega_all[idx] / self._S)

    def _rows(self, rows: ArrayLike) -> NDArray[np.intp]:
        return check_rows(rows, self._n)

    def update_one(
        self, acc_counts: Sequence[int], gyro_counts: Sequence[int]
    ) -> tuple[tuple[float, float], tuple[float, float]]:
        """:meth:`update` for ``batch_size == 1`` on Python ints: ((roll, pitch), rates).

        The estimate in SI units; :meth:`update_one_raw` is the same step returning the raw
        integer state (what a microcontroller, or the exported C module, keeps)."""
        phi_new, omega_new = self.update_one_raw(acc_counts, gyro_counts)
        S = self._S
        return (phi_new[0] / S, phi_new[1] / S), (omega_new[0] / S, omega_new[1] / S)

    def update_one_raw(
        self, acc_counts: Sequence[int], gyro_counts: Sequence[int]
    ) -> tuple[list[int], list[int]]:
        """One step for ``batch_size == 1`` on Python ints: the new raw state
        ``([f_ω f_dt Φ_roll, Φ_pitch], [f_ω f_dt ω_roll, ω_pitch])`` in state counts.

        The env's :meth:`update_one` runs through this every 10 ms; numpy's per-call
        overhead on 2-element arrays costs ~10x the arithmetic. Same operations in the same
        order as :meth:`_step` (floor division, round-half-even, arithmetic shifts), on exact
        integers; the overflow proof bounds every intermediate inside int32, so the result is
        bit-identical (a test checks it). Counts are validated as in :meth:`update`.
        """
        if self._n != 1 or self._checked:
            raise ValueError("update_one needs batch_size=1 and checked=False")
        cal = self._cal
        hi = cal.adc_max
        for name, counts in (("acc_counts", acc_counts), ("gyro_counts", gyro_counts)):
            if len(counts) not in (2, 3) or not all(
                isinstance(c, (int, np.integer)) and 0 <= c <= hi for c in counts
            ):
                raise ValueError(
                    f"{name} must be 2 or 3 integer counts in the ADC range [0, {hi}], "
                    f"got {list(counts)!r}"
                )
        k = self._py_consts
        t_off, r_off = self._offsets_py
        tilt = (int(acc_counts[1]) + t_off[0], -int(acc_counts[0]) + t_off[1])
        rate = (int(gyro_counts[0]) - r_off[0], int(gyro_counts[1]) - r_off[1])
        phi_old, omega_old = self._phi_py, self._omega_py
        phi_new, omega_new = [0, 0], [0, 0]
        fdt, half_fdt, oscale = k["fdt"], k["half_fdt"], k["omega_scale"]
        integer = self._gain_form == "integer"
        for ax in range(2):
            phi, omega = phi_old[ax], omega_old[ax]
            phi_prior = phi + (omega + half_fdt) // fdt
            if integer:
                phi_meas = (tilt[ax] * k["c_q"] + k["half_c"]) >> k["bc"]
            else:
                phi_meas = round(tilt[ax] * self._c)
            y_phi = phi_meas - phi_prior
            y_omega = rate[ax] * oscale - omega
            if integer:
                c0 = (k["k00"] * y_phi + k["k01"] * y_omega + k["half_b"]) >> k["b"]
                c1 = (k["k10"] * y_phi + k["k11"] * y_omega + k["half_b"]) >> k["b"]
            else:
                K = self._K_list
                c0 = round(K[0][0] * y_phi + K[0][1] * y_omega)
                c1 = round(K[1][0] * y_phi + K[1][1] * y_omega)
            phi_new[ax] = phi_prior + c0
            omega_new[ax] = omega + c1
        self._phi_py, self._omega_py = phi_new, omega_new
        self._phi = np.array([phi_new], dtype=np.int32)
        self._omega = np.array([omega_new], dtype=np.int32)
        return phi_new, omega_new

    # ------------------------------------------------------------------ arithmetic
    def _record(self, name: str, value: NDArray[Any]) -> None:
        """Checked mode: the running max |value|, nothing outside int32."""
        record_peak(self._max_abs_seen, name, value)

    def _step(
        self,
        tilt: NDArray[np.int32],
        rate: NDArray[np.int32],
        dtype: type[np.signedinteger[Any]],
        rec: Callable[[str, NDArray[Any]], None] | None,
    ) -> tuple[NDArray[Any], NDArray[Any]]:
        """Predict, measure, correct. Same code for int32 (fast) and int64 (checked)."""
        k = self._consts[dtype]  # integer constants at the working width
        phi = self._phi.astype(dtype, copy=False)  # never mutated in place below
        omega = self._omega.astype(dtype, copy=False)
        tilt = tilt.astype(dtype, copy=False)
        rate = rate.astype(dtype, copy=False)

        # Predict: Φ⁻ = Φ + ω/f_dt, rounded to nearest ((x + f_dt/2) // f_dt, floor division).
        num = omega + k["half_fdt"]
        phi_prior = phi + num // k["fdt"]
        # Measure, in state units: (f_a z_Φ)·(f_ω f_dt/f_a) and (f_ω z_ω)·f_dt.
        if self._gain_form == "integer":
            prod = tilt * k["c_q"] + k["half_c"]
            phi_meas = prod >> k["bc"]
        else:
            prod = np.rint(tilt * self._c)  # real c: "partially ∈ ℝ", rounded once
            if rec is not None:
                rec("phi_meas", prod)
            phi_meas = prod.astype(dtype)
        omega_meas = rate * k["omega_scale"]
        innov_phi = phi_meas - phi_prior
        innov_omega = omega_meas - omega
        # Correct: x = x⁻ + K·y.
        if self._gain_form == "integer":
            prods = [k[f"k{i}0"] * innov_phi + k[f"k{i}1"] * innov_omega for i in range(2)]
            accs = [p + k["half_b"] for p in prods]
            corr = [a >> k["b"] for a in accs]
        else:
            K = self._K
            accs = [np.rint(K[i, 0] * innov_phi + K[i, 1] * innov_omega) for i in range(2)]
            if rec is not None:
                rec("corr_phi", accs[0])
                rec("corr_omega", accs[1])
            corr = [a.astype(dtype) for a in accs]
        phi_new = phi_prior + corr[0]
        omega_new = omega + corr[1]

        if rec is not None:
            rec("predict_sum", num)
            rec("phi_prior", phi_prior)
            rec("phi_meas", phi_meas)
            rec("omega_meas", omega_meas)
            rec("innov_phi", innov_phi)
            rec("innov_omega", innov_omega)
            if self._gain_form == "integer":
                rec("acc_product", prod)
                for i, axis in enumerate(("phi", "omega")):
                    # Partial products are bounded by the same |K_i1||y1| + |K_i2||y2| + half.
                    rec(f"gain_acc_{axis}", k[f"k{i}0"] * innov_phi)
                    rec(f"gain_acc_{axis}", k[f"k{i}1"] * innov_omega)
                    rec(f"gain_acc_{axis}", prods[i])
                    rec(f"gain_acc_{axis}", accs[i])
                rec("corr_phi", corr[0])
                rec("corr_omega", corr[1])
            rec("phi", phi_new)
            rec("omega", omega_new)
        return phi_new, omega_new
