"""Many IMU units sampled at once, as arrays (a vector env's boards): :class:`ImuRows`.

Bit-identical to each unit's own :meth:`~pushbench.envs.sensing.imu_model.ImuModel.sample`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pushbench.envs.sensing.imu_model import _N_Z_SAMPLE, _Z_DROP, ImuModel, ImuSample

__all__ = ["ImuRows", "sample_units"]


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
