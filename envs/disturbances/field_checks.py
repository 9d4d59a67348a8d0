"""Checks of a dataclass's numeric fields, shared by the event types and the random configs.

Each raises ``ValueError`` naming ``ClassName.field``, the value and what is allowed.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["Range", "check_non_negative", "check_positive", "check_range"]

Range = tuple[float, float]
"""A ``(min, max)`` pair."""


def check_positive(obj: object, *names: str) -> None:
    """Each field ``names`` of ``obj`` is a finite number > 0."""
    for name in names:
        v = getattr(obj, name)
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{type(obj).__name__}.{name} must be a finite number > 0, got {v!r}")


def check_non_negative(obj: object, *names: str) -> None:
    """Each field ``names`` of ``obj`` is a finite number >= 0."""
    for name in names:
        v = getattr(obj, name)
        if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
            raise ValueError(f"{type(obj).__name__}.{name} must be a finite number >= 0, got {v!r}")


def check_range(
    owner: str, name: str, value: Any, low: float = -math.inf, high: float = math.inf
) -> Range:
    """Validate a ``(min, max)`` pair inside ``[low, high]``; return it as a float tuple."""
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a (min, max) pair, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi or lo < low or hi > high:
        raise ValueError(
            f"{owner}.{name} must be (min, max) with {low} <= min <= max <= {high}, got {value!r}"
        )
    return lo, hi
