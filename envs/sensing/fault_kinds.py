"""The IMU's sensor fault kinds: their names, the magnitudes each allows, how overlaps combine.

The one table that :class:`~pushbench.envs.disturbances.events.SensorFault` (what an event may
ask for), :class:`~pushbench.envs.sensing.imu.ImuModel` (what the sensor carries out) and the
disturbance manager (how overlapping faults of one kind add up) all read, so a kind is named
once. What each kind does to the samples is :meth:`ImuModel.set_fault`'s.
"""

from __future__ import annotations

from typing import Literal, get_args

__all__ = [
    "ACC_OFFSET",
    "DROPOUT",
    "GYRO_DRIFT",
    "NOISE",
    "SENSOR_FAULT_KINDS",
    "SIGNED_FAULT_KINDS",
    "SensorFaultKind",
    "combine_fault_magnitudes",
    "fault_magnitude_problem",
]

SensorFaultKind = Literal["acc_offset", "gyro_drift", "noise", "dropout"]
"""A fault kind: ``SensorFault.kind``'s annotation, which its dataclass check enforces."""

SENSOR_FAULT_KINDS: tuple[str, ...] = get_args(SensorFaultKind)
"""Every kind, in the order random schedules index them by a uniform draw: a new kind goes
last, so that the schedules drawn so far keep their kinds."""

ACC_OFFSET, GYRO_DRIFT, NOISE, DROPOUT = SENSOR_FAULT_KINDS

SIGNED_FAULT_KINDS: tuple[str, ...] = (ACC_OFFSET, GYRO_DRIFT)
"""Kinds whose magnitude is an offset of either sign (random schedules draw the sign)."""


def fault_magnitude_problem(kind: str, magnitude: float) -> str | None:
    """What is wrong with a finite ``magnitude`` for ``kind`` (``"must be >= 1"``), or None.

    The caller names the argument: the message reads ``"<argument> for 'noise' <problem>"``.
    """
    if kind == NOISE and magnitude < 1.0:
        return "must be >= 1"
    if kind == DROPOUT and not 0.0 <= magnitude <= 1.0:
        return "must be in [0, 1]"
    return None


def combine_fault_magnitudes(kind: str, current: float, added: float) -> float:
    """The magnitude of two overlapping faults of one ``kind``: offsets and drifts add, noise
    factors multiply, dropouts are independent losses."""
    if kind == NOISE:
        return current * added
    if kind == DROPOUT:
        return 1.0 - (1.0 - current) * (1.0 - added)
    return current + added
