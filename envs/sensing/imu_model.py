"""The IMU board's digitising: MuJoCo sensor values to integer ADC counts (:class:`ImuModel`).

Per-unit miscalibration, a drifting gyro bias, noise, saturation, quantisation, dropped
samples and switchable faults (``envs/sensing/imu.py`` describes the sensor convention and
the fixed order of the random draws).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
from pushbench.envs.sensing.imu_params import ImuParams, _is_real

__all__ = ["FAULT_KINDS", "ImuModel", "ImuSample", "ImuSequence"]

# Standard normals drawn per sample, in this order (fixed so that streams never shift):
# [0:6] white noise (acc xyz, gyro xyz), [6:12] bias random-walk steps, [12] drop decision.
_Z_DROP = 12
_N_Z_SAMPLE = 13
_N_Z_RESET = 12  # acc offset, acc scale, gyro bias, gyro scale (3 each)
_BLOCK = 4096  # normals drawn per generator call

FAULT_KINDS: tuple[str, ...] = SENSOR_FAULT_KINDS
"""The sensor faults that :meth:`ImuModel.set_fault` accepts (``envs/sensing/fault_kinds.py``)."""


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
