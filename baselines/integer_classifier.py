"""Integer twin of the paper's classifier, and the integer detector a microcontroller runs.

:class:`~pushbench.baselines.classifier.InstabilityClassifier` works on floats (rad, rad/s).
On the robot the filter state is an integer (``S`` state counts per rad and per rad/s,
:attr:`FixedPointKalmanFilter.state_scale`), and the paper's point is that the whole chain
runs in integer arithmetic every 10 ms. :class:`IntegerInstabilityClassifier` is that chain's
second half, on the filter's raw state, with only integer operations that C99 reproduces
exactly (``pushbench export-c`` writes them as C; a test compiles it and compares every
output bit for bit):

* ``L = (a_Φ·Φ + a_ω·ω + 2^15) >> 16`` in state counts, ``a = round(α·2^16)``
  (:data:`ALPHA_BITS`).
* Adaptive neutral with :data:`NEUTRAL_BITS` fractional bits,
  ``N += (β_q·(L·2^8 − N) + 2^15) >> 16``, ``β_q = round(β·2^16)``;
  ``D = L − round(N / 2^8)``. An EMA step never overshoots its target, so ``|N| ≤ 2^8·L_max``.
* Every bound ``B`` (rad) becomes a reciprocal ``m = round(2^40 / (B·S))`` and a ratio
  ``|D|/B`` in Q16 (:data:`RATIO_BITS`, 1.0 = 65 536) is ``(|D|·m + 2^23) >> 24``. Per axis
  as in the float classifier (an ``inf`` bound is off: ratio 0); the vector ratio is
  ``isqrt(r_roll² + r_pitch²)`` with ``r`` the ratios to the lateral and the forward or
  backward semi-axis — exactly ``|D|/bound(θ)`` of the ellipse, without a division by θ.
* ``score = max(ratios) (+ memory)``, ``unstable = score > 65 536``.
* The §5.2 memory: ``I = (leak_q·I + 2^29) >> 30 + max(0, intensity − fraction_q)``,
  ``leak_q = round(exp(−δt/τ)·2^30)``, score ``+= (g_q·I + 2^15) >> 16`` with
  ``g_q = round(memory_gain·δt·2^16)``.
* Direction: CORDIC vectoring of ``(D_pitch, −D_roll)`` (28 iterations, a table of
  ``atan 2^−i`` in micro-degrees) to centidegrees in ``[0, 36000)``, 0 forward, 9000 left
  (as :func:`~pushbench.baselines.classifier.fall_direction_deg`); −1 for a zero vector.

Every ``>>`` is a floor shift (Python's, and the C's helper, which never shifts a negative
number: that is implementation-defined in C99). The constructor proves from the filter's
proven state bounds that no value leaves its type (int32 for the state and per-sample
values, int64 for the products) and refuses parameters that could, naming them. The twin
may differ from the float classifier by the quantisation of α, β and the bounds;
``pushbench classifier-agreement`` measures how often the two disagree.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pushbench.baselines.classifier import PAPER_DT, ClassifierParams
from pushbench.baselines.integer_bias_step import BiasFilterStepper
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter
from pushbench.envs.sensing.fixed_point_filter import FixedPointKalmanFilter

__all__ = [
    "ALPHA_BITS",
    "BIAS_OUTPUT_FIELDS",
    "CORDIC_ATAN_UDEG",
    "DETECTOR_FILTERS",
    "INT32_MAX",
    "INT64_MAX",
    "NEUTRAL_BITS",
    "OUTPUT_FIELDS",
    "RATIO_BITS",
    "RATIO_ONE",
    "DetectorSample",
    "IntegerDetector",
    "IntegerInstabilityClassifier",
    "IntegerVerdict",
    "cordic_direction_cdeg",
]

INT32_MAX = 2**31 - 1
INT64_MAX = 2**63 - 1
ALPHA_BITS = 16  # fractional bits of α_Φ, α_ω
BETA_BITS = 16  # fractional bits of β
NEUTRAL_BITS = 8  # fractional bits of the neutral N (state counts)
RATIO_BITS = 16  # Q16 ratios and score: 1.0 = RATIO_ONE
RATIO_ONE = 1 << RATIO_BITS
RECIP_SHIFT = 24  # ratio = (|D|·m + 2^23) >> 24, m = round(2^(24+16) / (B·S))
LEAK_BITS = 30  # fractional bits of the memory leak exp(-dt/τ)
MEM_GAIN_BITS = 16  # fractional bits of memory_gain·dt
# A reciprocal below this loses more than 0.2 % of the bound: the bound is too large (in
# state counts) for the fixed point (≈ 15 000 rad at the default scaling, never a real one).
_MIN_RECIP = 512
CORDIC_ITERATIONS = 28
CORDIC_INPUT_SHIFT = 16  # D is shifted up so that small vectors keep their angle
# atan(2^-i) in micro-degrees: the CORDIC rotation angles (2^-27 rad < 1e-5 deg, so 28 do).
CORDIC_ATAN_UDEG: tuple[int, ...] = tuple(
    round(math.degrees(math.atan(2.0**-i)) * 1e6) for i in range(CORDIC_ITERATIONS)
)
# One row of :meth:`IntegerDetector.replay` (and of the C driver's replay), all integers.
OUTPUT_FIELDS: tuple[str, ...] = (
    "status",
    "phi_roll",
    "phi_pitch",
    "omega_roll",
    "omega_pitch",
    "L_roll",
    "L_pitch",
    "neutral_roll",
    "neutral_pitch",
    "D_roll",
    "D_pitch",
    "unstable",
    "direction_cdeg",
    "score",
    "intensity",
)
# The bias filter's replay rows (and its C driver's) end with the raw bias state.
BIAS_OUTPUT_FIELDS: tuple[str, ...] = (*OUTPUT_FIELDS, "bias_roll", "bias_pitch")
# The integer filters the detector (and the C export) can run, by the env's imu_filter names.
DETECTOR_FILTERS: tuple[str, ...] = ("fixed_point", "fixed_point_bias")
STATUS_OK, STATUS_RANGE = 0, 1
_UDEG_PER_CDEG = 10_000
_FULL_TURN_CDEG = 36_000


def _rshift_round(value: int, bits: int) -> int:
    """``(value + 2^(bits-1)) >> bits``: round half up, floor shift (C: see the module)."""
    return (value + (1 << bits >> 1)) >> bits


def cordic_direction_cdeg(d_roll: int, d_pitch: int) -> int:
    """Fall direction in centidegrees [0, 36000) (0 forward, 9000 left) of the integer
    deviation, by integer CORDIC on ``(x, y) = (D_pitch, −D_roll)``; −1 for a zero vector."""
    if d_roll == 0 and d_pitch == 0:
        return -1
    x, y = d_pitch << CORDIC_INPUT_SHIFT, -d_roll << CORDIC_INPUT_SHIFT
    z = 0
    if x < 0:  # rotate by 180° into the right half-plane, where CORDIC converges
        x, y, z = -x, -y, 180_000_000
    for i, step in enumerate(CORDIC_ATAN_UDEG):
        dx, dy = y >> i, x >> i
        if y > 0:
            x, y, z = x + dx, y - dy, z + step
        else:
            x, y, z = x - dx, y + dy, z - step
    return ((z + _UDEG_PER_CDEG // 2) // _UDEG_PER_CDEG) % _FULL_TURN_CDEG


class IntegerVerdict(NamedTuple):
    """One step of :class:`IntegerInstabilityClassifier` (all integers).

    ``L``, ``deviation``: state counts per axis (roll, pitch); ``neutral``: state counts ×
    2^:data:`NEUTRAL_BITS`; ``score``, ``intensity``: Q16 (:data:`RATIO_ONE` = 1.0);
    ``direction_cdeg``: centidegrees [0, 36000) or −1.
    """

    L: tuple[int, int]
    neutral: tuple[int, int]
    deviation: tuple[int, int]
    unstable: bool
    score: int
    intensity: int
    direction_cdeg: int


class IntegerInstabilityClassifier:
    """The §3 classifier in integer arithmetic on the filter's raw state (module docstring).

    Parameters
    ----------
    params:
        The float classifier's parameters (default :class:`ClassifierParams`), quantised here.
    state_scale:
        State counts per rad (and per rad/s), :attr:`FixedPointKalmanFilter.state_scale`.
    state_bounds:
        Proven max |Φ-state| and |ω-state| (the filter's ``worst_case["phi"]``,
        ``["omega"]``): the overflow proof of this classifier starts from them.
    dt:
        Sample period in s (for the memory's leak and gain).
    neutral_int64:
        Prove the neutral ``N`` inside int64 instead of int32 (the C then stores it as
        ``int64_t``). The values are the same; the bias filter's larger proven state bounds
        (``IntegerDetector(filter="fixed_point_bias")``) put ``L·2^8`` past int32.
    """

    def __init__(
        self,
        params: ClassifierParams | None = None,
        state_scale: float = 0.0,
        state_bounds: tuple[float, float] = (0.0, 0.0),
        dt: float = PAPER_DT,
        neutral_int64: bool = False,
    ) -> None:
        p = params or ClassifierParams()
        if not isinstance(p, ClassifierParams):
            raise TypeError(f"params must be a ClassifierParams, got {type(p).__name__}")
        if not (isinstance(state_scale, int | float) and math.isfinite(state_scale)):
            raise ValueError(f"state_scale={state_scale!r} must be a finite number > 0")
        if state_scale <= 0:
            raise ValueError(f"state_scale={state_scale!r} is outside the allowed range (0, inf)")
        try:
            phi_max, omega_max = (float(v) for v in state_bounds)
        except (TypeError, ValueError):
            raise ValueError(
                f"state_bounds={state_bounds!r} must be a (phi, omega) pair of numbers >= 0"
            ) from None
        if not all(math.isfinite(v) and 0 <= v <= INT32_MAX for v in (phi_max, omega_max)):
            raise ValueError(
                f"state_bounds={state_bounds!r} must be finite and in [0, {INT32_MAX}]"
            )
        if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt={dt!r} must be a finite number > 0 s")
        self.params, self.state_scale, self.dt = p, float(state_scale), float(dt)
        self.neutral_int64 = bool(neutral_int64)
        S = self.state_scale
        self.a_phi = tuple(round(a * 2**ALPHA_BITS) for a in p.alpha_phi)
        self.a_omega = tuple(round(a * 2**ALPHA_BITS) for a in p.alpha_omega)
        self.beta_q = round(p.beta * 2**BETA_BITS)
        # Reciprocals of the bounds in state counts; 0 = off (an inf bound: ratio 0).
        self.m_roll = self._recip("roll_bound", p.roll_bound, S)
        self.m_fwd = self._recip("pitch_bounds", p.pitch_bounds[0], S)
        self.m_back = self._recip("pitch_bounds", p.pitch_bounds[1], S)
        self.m_lat = self._recip("lateral_bound", p.lateral_bound, S)
        self.m_vfwd = self._recip("forward_bound", p.forward_bound, S)
        self.m_vback = self._recip("backward_bound", p.backward_bound, S)
        self.memory = p.memory
        self.fraction_q = round(p.memory_fraction * RATIO_ONE)
        self.leak_q = round(math.exp(-self.dt / p.memory_time_constant_s) * 2**LEAK_BITS)
        self.gain_q = round(p.memory_gain * self.dt * 2**MEM_GAIN_BITS)
        self.bounds = self._prove(math.ceil(phi_max), math.ceil(omega_max))
        self.reset()

    @staticmethod
    def _recip(name: str, bound: float, S: float) -> int:
        if bound == math.inf:
            return 0
        m = round(2.0 ** (RECIP_SHIFT + RATIO_BITS) / (bound * S))
        if m < _MIN_RECIP:
            raise ValueError(
                f"ClassifierParams.{name}={bound!r} rad is too large for the integer "
                f"classifier (allowed: finite bounds up to "
                f"{2.0 ** (RECIP_SHIFT + RATIO_BITS) / (_MIN_RECIP * S):.4g} rad, or inf)"
            )
        return int(m)

    def _prove(self, phi_max: int, omega_max: int) -> dict[str, int]:
        """Worst-case |value| of every intermediate; refuses what could leave its type."""
        b: dict[str, int] = {}
        b["L_acc"] = max(
            self.a_phi[i] * phi_max + self.a_omega[i] * omega_max + (1 << ALPHA_BITS >> 1)
            for i in range(2)
        )
        L_max = (b["L_acc"] >> ALPHA_BITS) + 1
        b["L"] = L_max
        b["neutral"] = L_max << NEUTRAL_BITS  # an EMA step never passes its target
        b["neutral_diff"] = 2 * b["neutral"]
        b["neutral_acc"] = self.beta_q * b["neutral_diff"] + (1 << BETA_BITS >> 1)
        b["deviation"] = 2 * L_max + 1
        m_max = max(self.m_roll, self.m_fwd, self.m_back, self.m_lat, self.m_vfwd, self.m_vback)
        b["ratio_acc"] = b["deviation"] * m_max + (1 << RECIP_SHIFT >> 1)
        r_max = (b["ratio_acc"] >> RECIP_SHIFT) + 1
        b["ratio"] = r_max
        b["ratio_sq_sum"] = 2 * r_max * r_max
        b["intensity"] = math.isqrt(b["ratio_sq_sum"]) + 1
        score = b["intensity"]
        if self.memory:
            # I⁺ ≤ leak·I + 1 + e_max, so I ≤ (e_max + 1) / (1 − leak) + 1.
            e_max = b["intensity"]
            one_minus = (1 << LEAK_BITS) - self.leak_q
            if one_minus <= 0:
                raise ValueError(
                    "ClassifierParams.memory_time_constant_s is too long for the integer "
                    "memory: its leak rounds to 1 (the integral would never be forgotten)"
                )
            b["memory"] = -(-((e_max + 1) << LEAK_BITS) // one_minus) + 1
            b["memory_acc"] = self.leak_q * b["memory"] + (1 << LEAK_BITS >> 1)
            b["memory_gain_acc"] = self.gain_q * b["memory"] + (1 << MEM_GAIN_BITS >> 1)
            score += (b["memory_gain_acc"] >> MEM_GAIN_BITS) + 1
        b["score"] = score
        # |(x, y)| ≤ √2·max|D|·2^16 grows by the CORDIC gain 1.647: below 2.33× that.
        b["cordic"] = 3 * (b["deviation"] << CORDIC_INPUT_SHIFT)
        int32_names = ("L", "deviation") if self.neutral_int64 else ("L", "neutral", "deviation")
        for name, value in b.items():
            limit = INT32_MAX if name in int32_names else INT64_MAX
            if value > limit:
                raise ValueError(
                    f"ClassifierParams {self.params!r}: worst-case |{name}| = {value:.4g} exceeds "
                    f"{'int32' if limit == INT32_MAX else 'int64'} for the filter's state bounds "
                    f"(phi {phi_max}, omega {omega_max}); use smaller alpha weights or bounds"
                )
        return b

    def reset(self) -> None:
        """Start a new episode: neutral 0, memory empty (as the float classifier)."""
        self._n = [0, 0]
        self._mem = 0
        self.last = IntegerVerdict((0, 0), (0, 0), (0, 0), False, 0, 0, -1)

    @staticmethod
    def _ratio(value: int, m: int) -> int:
        """Q16 ``|value| / B`` for the reciprocal ``m`` of B (0: the bound is off)."""
        return (abs(value) * m + (1 << RECIP_SHIFT >> 1)) >> RECIP_SHIFT

    def update(self, phi: Sequence[int], omega: Sequence[int]) -> IntegerVerdict:
        """One step on the filter's raw state (roll, pitch) in state counts."""
        L = [
            _rshift_round(self.a_phi[i] * phi[i] + self.a_omega[i] * omega[i], ALPHA_BITS)
            for i in range(2)
        ]
        n = self._n
        for i in range(2):
            n[i] += _rshift_round(self.beta_q * ((L[i] << NEUTRAL_BITS) - n[i]), BETA_BITS)
        dr = L[0] - _rshift_round(n[0], NEUTRAL_BITS)
        dp = L[1] - _rshift_round(n[1], NEUTRAL_BITS)
        rx = self._ratio(dr, self.m_lat)
        ry = self._ratio(dp, self.m_vfwd if dp >= 0 else self.m_vback)
        intensity = math.isqrt(rx * rx + ry * ry)
        score = max(
            self._ratio(dr, self.m_roll),
            self._ratio(dp, self.m_fwd if dp >= 0 else self.m_back),
            intensity,
        )
        if self.memory:
            excess = max(0, intensity - self.fraction_q)
            self._mem = _rshift_round(self.leak_q * self._mem, LEAK_BITS) + excess
            score += _rshift_round(self.gain_q * self._mem, MEM_GAIN_BITS)
        self.last = IntegerVerdict(
            (L[0], L[1]),
            (n[0], n[1]),
            (dr, dp),
            score > RATIO_ONE,
            score,
            intensity,
            cordic_direction_cdeg(dr, dp),
        )
        return self.last

    @property
    def memory_integral(self) -> int:
        """The memory's leaky sum of Q16 excesses (0 when the memory is off)."""
        return self._mem


class DetectorSample(NamedTuple):
    """One step of :class:`IntegerDetector`: the filter's raw state (state counts; the
    scale is :attr:`IntegerDetector.state_scale` counts per rad and per rad/s) and the
    classifier's :class:`IntegerVerdict`."""

    phi: tuple[int, int]
    omega: tuple[int, int]
    verdict: IntegerVerdict


class IntegerDetector:
    """Filter (``gain="integer"``) + integer classifier: the chain the C export runs.

    ``filter`` picks the integer filter (:data:`DETECTOR_FILTERS`, the env's ``imu_filter``
    names): ``"fixed_point"`` (default) the paper's :class:`FixedPointKalmanFilter`,
    ``"fixed_point_bias"`` the :class:`FixedPointBiasKalmanFilter` with a gyro-bias state,
    stepped on Python ints by :class:`~pushbench.baselines.integer_bias_step.BiasFilterStepper`
    (its state is the stepper's, :attr:`bias_state`; ``filter`` holds the constants and the
    proof). ``filter_kwargs`` go to the filter (``calibration``, ``dt``, ``Q``, ``R``,
    ``state_shift``; the bias filter's 3×3 ``Q``, ``bias_shift``, ``gain_frac_bits``);
    ``gain`` is always ``"integer"`` (the paper form has real products and cannot be
    exported). Both filters give the angle and the (bias-corrected) rate in the same state
    units, so the classifier takes them alike, its overflow proof starting from the chosen
    filter's own proven bounds.
    """

    def __init__(
        self,
        params: ClassifierParams | None = None,
        filter: str = "fixed_point",  # the env's imu_filter name, as --filter
        **filter_kwargs: object,
    ) -> None:
        if filter not in DETECTOR_FILTERS:
            raise ValueError(
                f"filter={filter!r} is not one of the allowed values {DETECTOR_FILTERS}"
            )
        if "gain" in filter_kwargs and filter_kwargs["gain"] != "integer":
            gain = filter_kwargs["gain"]
            raise ValueError(f"gain={gain!r}: the integer detector needs gain='integer'")
        filter_kwargs["gain"] = "integer"
        self.filter_kind = filter
        self.filter: FixedPointKalmanFilter | FixedPointBiasKalmanFilter
        self._stepper: BiasFilterStepper | None = None
        if filter == "fixed_point_bias":
            self.filter = FixedPointBiasKalmanFilter(1, **filter_kwargs)  # type: ignore[arg-type]
            self._stepper = BiasFilterStepper(self.filter)
            self._step = self._stepper.update_one_raw
        else:
            self.filter = FixedPointKalmanFilter(1, **filter_kwargs)  # type: ignore[arg-type]
            self._step = self.filter.update_one_raw
        wc = self.filter.worst_case
        self.classifier = IntegerInstabilityClassifier(
            params,
            self.filter.state_scale,
            (wc["phi"], wc["omega"]),
            self.filter.dt,
            neutral_int64=self._stepper is not None,  # see c_templates_bias's NEUTRAL_T
        )

    @property
    def output_fields(self) -> tuple[str, ...]:
        """Columns of :meth:`replay`: :data:`OUTPUT_FIELDS`, and with the bias filter
        ``bias_roll``, ``bias_pitch`` after them (:data:`BIAS_OUTPUT_FIELDS`)."""
        return OUTPUT_FIELDS if self._stepper is None else BIAS_OUTPUT_FIELDS

    @property
    def bias_state(self) -> tuple[int, int] | None:
        """The bias filter's raw bias (roll, pitch), state counts × 2^``bias_shift``;
        ``None`` for the paper filter."""
        return None if self._stepper is None else self._stepper.bias

    @property
    def state_scale(self) -> float:
        """State counts per rad (angle) and per rad/s (rate)."""
        return self.filter.state_scale

    def reset(self) -> None:
        """Filter at zero angle and rate (and bias), classifier neutral 0 (the C ``init``)."""
        self.filter.reset()
        if self._stepper is not None:
            self._stepper.sync()
        self.classifier.reset()

    def update(self, acc_counts: Sequence[int], gyro_counts: Sequence[int]) -> DetectorSample:
        """One 10 ms step from raw ADC counts (x, y[, z]); ``ValueError`` outside the ADC range."""
        phi, omega = self._step(acc_counts, gyro_counts)
        verdict = self.classifier.update(phi, omega)
        return DetectorSample((phi[0], phi[1]), (omega[0], omega[1]), verdict)

    def replay(self, counts: ArrayLike) -> NDArray[np.int64]:
        """From :meth:`reset`, every row of (n, 6) counts (acc xyz, gyro xyz): an (n, 15)
        int64 array in :data:`OUTPUT_FIELDS` order (n, 17 with the bias filter:
        :attr:`output_fields`). A row outside the ADC range gets status 1 and zeros and
        leaves the state unchanged (as the C ``update``)."""
        arr = np.asarray(counts)
        if arr.ndim != 2 or arr.shape[1] != 6 or arr.dtype.kind not in "iu":
            raise ValueError(f"counts must be an (n, 6) integer array, got {arr.shape} {arr.dtype}")
        self.reset()
        rows = []
        width = len(self.output_fields)
        rejected = [STATUS_RANGE] + [0] * (width - 1)
        update, stepper = self.update, self._stepper
        for row in arr.tolist():
            try:
                s = update(row[:3], row[3:])
            except ValueError:
                rows.append(rejected)
                continue
            v = s.verdict
            rows.append(
                [
                    STATUS_OK,
                    *s.phi,
                    *s.omega,
                    *v.L,
                    *v.neutral,
                    *v.deviation,
                    int(v.unstable),
                    v.direction_cdeg,
                    v.score,
                    v.intensity,
                    *(() if stepper is None else stepper.bias),
                ]
            )
        return np.array(rows, dtype=np.int64).reshape(len(rows), width)
