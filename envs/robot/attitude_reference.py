"""The posture a motion holds, as the onboard attitude estimate sees it.

The balance strategies and the first recovery step's leg act on the trunk's tilt away from
this reference, not on the raw estimate: the estimate carries the IMU's mounting and bias,
and the gait's own lean, which are no fall.
"""

from __future__ import annotations

Attitude = tuple[float, float]
"""(roll, pitch) in rad from the robot's own IMU filter."""


def track_held_posture(
    held: list[float] | None,
    estimate: Attitude | None,
    stepping: bool,
    dt: float,
    time_constant: float,
) -> list[float] | None:
    """``held`` (the running mean of the estimate, updated in place) after one period of
    ``dt`` s: it starts at the first estimate and follows it with ``time_constant`` s while
    not ``stepping``, so a recovery step's tilt is measured from the posture before it."""
    if estimate is None:
        return held
    if held is None:
        return [estimate[0], estimate[1]]
    if not stepping:
        a = dt / time_constant
        held[0] += a * (estimate[0] - held[0])
        held[1] += a * (estimate[1] - held[1])
    return held


def attitude_error(estimate: Attitude | None, held: list[float] | None) -> Attitude | None:
    """(roll, pitch) of the estimate away from the held posture; None before the first
    estimate."""
    if estimate is None or held is None:
        return None
    return estimate[0] - held[0], estimate[1] - held[1]
