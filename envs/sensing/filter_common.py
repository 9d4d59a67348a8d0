"""What the integer attitude filters share: their output, the protocol, the argument checks.

:class:`FilterOutput` and :class:`AttitudeFilter` (what every estimator offers the env), the
int32 limit and the gain forms, and the checks of the batch size, the initial angle and
``δt`` (``f_dt = 1/δt``). :mod:`~pushbench.envs.sensing.fixed_point_filter` (the paper's
filter) and :mod:`~pushbench.envs.sensing.bias_filter` both use them and re-export them.
"""

from __future__ import annotations

import math
from typing import Any, Literal, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "DEFAULT_STATE_SHIFT",
    "GAIN_FORMS",
    "INT32_MAX",
    "AttitudeFilter",
    "FilterOutput",
    "GainForm",
    "check_batch_size",
    "check_initial_angle",
    "fdt_from_dt",
]

INT32_MAX = int(np.iinfo(np.int32).max)
GainForm = Literal["paper", "integer"]
GAIN_FORMS: tuple[str, ...] = ("paper", "integer")  # the values ``gain=`` accepts
DEFAULT_STATE_SHIFT = 4


class FilterOutput(NamedTuple):
    """Filter estimate in SI units, axis order (roll, pitch): angle (N, 2) rad, rate rad/s."""

    angle: NDArray[np.float64]
    rate: NDArray[np.float64]


@runtime_checkable
class AttitudeFilter(Protocol):
    """What every attitude estimator offers the env (the integer filters of
    :mod:`~pushbench.envs.sensing.fixed_point_filter` and
    :mod:`~pushbench.envs.sensing.bias_filter`, the float references of
    :mod:`pushbench.envs.sensing.reference_filters`): N robots' raw ADC counts in, their
    roll/pitch angle and rate out, one control period per ``update``."""

    def reset(self, initial_angle: ArrayLike | None = None) -> FilterOutput:
        """Start from ``initial_angle`` (rad, broadcast to (N, 2); default 0), zero rate."""
        ...

    def update(self, acc_counts: ArrayLike, gyro_counts: ArrayLike) -> FilterOutput:
        """One period from (N, 3) or (N, 2) integer counts (x, y[, z])."""
        ...


def fdt_from_dt(dt: float) -> int:
    """``f_dt = 1/δt`` as an integer; the predict step divides by it, so it must be one."""
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)):
        raise ValueError(f"dt={dt!r} must be a real number of seconds in (0, 1]")
    if not (math.isfinite(dt) and 0 < dt <= 1):
        raise ValueError(f"dt={dt!r} is outside the allowed range (0, 1] seconds")
    fdt = round(1.0 / dt)
    if abs(fdt * dt - 1.0) > 1e-9:
        raise ValueError(
            f"dt={dt!r}: 1/dt must be an integer (f_dt is an integer divisor), e.g. 0.01 or 0.005"
        )
    return int(fdt)


def check_batch_size(batch_size: Any) -> int:
    """Validate the number of independent robots filtered per call."""
    if isinstance(batch_size, bool) or not isinstance(batch_size, (int, np.integer)):
        raise ValueError(f"batch_size={batch_size!r} must be an integer >= 1")
    if batch_size < 1:
        raise ValueError(f"batch_size={batch_size!r} is outside the allowed range [1, inf)")
    return int(batch_size)


def check_initial_angle(initial_angle: ArrayLike | None, batch_size: int) -> NDArray[np.float64]:
    """Initial roll/pitch in rad, broadcast to (N, 2); must be finite and within ±π/2."""
    if initial_angle is None:
        return np.zeros((batch_size, 2))
    try:
        arr = np.array(initial_angle, dtype=np.float64)
        arr = np.broadcast_to(arr, (batch_size, 2)).copy()
    except (TypeError, ValueError):
        raise ValueError(
            f"initial_angle must broadcast to shape ({batch_size}, 2) (roll, pitch in rad), "
            f"got {initial_angle!r}"
        ) from None
    if not np.all(np.isfinite(arr)) or np.any(np.abs(arr) > math.pi / 2):
        raise ValueError(
            f"initial_angle values must be finite and in [-pi/2, pi/2] rad, got {arr.tolist()}"
        )
    return arr


def check_rows(rows: ArrayLike, batch_size: int) -> NDArray[np.intp]:
    """Batch rows for ``reset_rows`` / ``update_rows``: distinct indices in [0, batch_size)."""
    idx = np.asarray(rows, dtype=np.intp).reshape(-1)
    if idx.size and (idx.min() < 0 or idx.max() >= batch_size or np.unique(idx).size < idx.size):
        raise ValueError(
            f"rows must be distinct indices in [0, {batch_size}), got {idx.tolist()!r}"
        )
    return idx


def record_peak(seen: dict[str, int], name: str, value: NDArray[Any]) -> None:
    """Checked mode: keep the running max |value| of ``name`` in ``seen``; an intermediate
    outside int32 raises ``OverflowError``."""
    peak = float(max(value.max(), -value.min())) if value.size else 0.0
    if peak > INT32_MAX:
        raise OverflowError(
            f"fixed-point intermediate {name!r} reached |{peak:.6g}| > int32 max {INT32_MAX}"
        )
    seen[name] = max(seen.get(name, 0), int(peak))
