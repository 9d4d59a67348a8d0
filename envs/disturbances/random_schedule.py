"""Random disturbance schedules: one episode's events drawn at reset from a RandomPushes.

:func:`draw_schedule` draws the whole schedule from the episode's generator alone, in a fixed
order and a fixed number of draws per slot, so the same seed gives the same events and a
change of probability does not shift the other events' draws. :func:`check_random_horizon`
bounds how many events an episode horizon lets it draw.
"""

from __future__ import annotations

import math

import numpy as np

from pushbench.envs.disturbances.events import (
    Collision,
    Event,
    Push,
    RandomPushes,
    SensorFault,
)
from pushbench.envs.sensing.fault_kinds import (
    ACC_OFFSET,
    DROPOUT,
    GYRO_DRIFT,
    NOISE,
    SENSOR_FAULT_KINDS,
    SIGNED_FAULT_KINDS,
)

__all__ = [
    "FAULT_DURATION_RANGE",
    "FAULT_MAGNITUDE_RANGES",
    "MAX_RANDOM_EVENTS",
    "check_random_horizon",
    "draw_schedule",
    "random_event_bound",
]

FAULT_MAGNITUDE_RANGES: dict[str, tuple[float, float]] = {
    ACC_OFFSET: (0.5, 2.0),  # m/s², random sign (≈ 3–12° of false tilt)
    GYRO_DRIFT: (0.02, 0.1),  # rad/s, random sign (≈ 1–6 °/s)
    NOISE: (2.0, 5.0),  # factor on the white-noise std
    DROPOUT: (0.05, 0.3),  # probability that a sample is lost
}
"""Magnitudes :func:`draw_schedule` draws random sensor faults from (uniform)."""
FAULT_DURATION_RANGE: tuple[float, float] = (1.0, 5.0)
"""s; a random sensor fault lasts this long (uniform)."""

MAX_RANDOM_EVENTS = 1000
"""Most events a random schedule may hold (:func:`random_event_bound`): the schedule is drawn
whole at reset and scanned every step, so an unbounded horizon would hang ``reset``."""


def random_event_bound(config: RandomPushes, horizon_s: float) -> int:
    """Most pushes and collisions :func:`draw_schedule` can draw before ``horizon_s``: one
    per ``interval[0]`` s after ``first_after`` (the shortest gap, every time)."""
    span = max(0.0, float(horizon_s) - config.first_after)
    if config.first_interval is not None:  # the first gap may be shorter than interval[0]
        first = config.first_interval[0]
        bound = 0 if span <= first else 1 + math.ceil((span - first) / config.interval[0])
    else:
        bound = math.ceil(span / config.interval[0])
    return bound if config.max_events is None else min(bound, config.max_events)


def check_random_horizon(config: RandomPushes, horizon_s: float) -> None:
    """``ValueError`` if ``horizon_s`` lets ``config`` draw more than MAX_RANDOM_EVENTS."""
    bound = random_event_bound(config, horizon_s)
    if bound > MAX_RANDOM_EVENTS:
        longest = config.first_after + MAX_RANDOM_EVENTS * config.interval[0]
        raise ValueError(
            f"episode_horizon_s={horizon_s!r} s lets the random schedule draw up to {bound} "
            f"events at reset (one per RandomPushes.interval min {config.interval[0]} s after "
            f"first_after {config.first_after} s); at most {MAX_RANDOM_EVENTS} are allowed, "
            f"so episode_horizon_s <= {longest:g} s for this schedule"
        )


def draw_schedule(
    config: RandomPushes, horizon_s: float, rng: np.random.Generator, walking: bool = True
) -> list[Event]:
    """The whole episode's events, drawn at reset from ``rng`` alone.

    Event ``i`` starts at ``first_after + gap_0 + ... + gap_i`` (gaps uniform in
    ``interval``) while that is before ``horizon_s``; it is a :class:`Collision` with
    probability ``collision_probability``, otherwise a :class:`Push`. Every slot draws the
    same 8 numbers (gap, type, force, duration, direction, height, ball mass, ball speed)
    whatever its type, and the optional sensor fault 6 more (whether, kind, magnitude, sign,
    start, duration), so changing a probability does not shift the other events' draws
    (common random numbers across configurations). The sensor fault (at most one per
    episode, with probability ``sensor_fault_probability``) starts uniformly in
    ``[first_after, horizon_s)`` with a magnitude from :data:`FAULT_MAGNITUDE_RANGES` and a
    duration from :data:`FAULT_DURATION_RANGE`. A horizon that could hold more than
    :data:`MAX_RANDOM_EVENTS` slots raises ``ValueError`` (:func:`check_random_horizon`).

    The optional fields of :class:`RandomPushes` draw extra numbers only when set: the event
    count first (``max_events``), then 2 per slot (``phase_probability``: whether, phase),
    so a config without them draws what it always drew. ``impulse`` reuses the force's draw
    (log-uniform in it), ``first_interval`` the first gap's. Pushes wait for a gait phase
    only when ``walking``.
    """
    if not isinstance(config, RandomPushes):
        raise ValueError(f"config must be a RandomPushes, got {config!r}")
    if not (isinstance(horizon_s, int | float) and math.isfinite(horizon_s) and horizon_s > 0):
        raise ValueError(f"horizon_s must be a finite number of seconds > 0, got {horizon_s!r}")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng)!r}")
    check_random_horizon(config, horizon_s)
    if config.force[1] <= 0.0:
        raise ValueError(f"RandomPushes.force must allow a force > 0, got {config.force!r}")
    if config.collision_probability > 0 and config.collision_speed[1] <= 0.0:
        raise ValueError(
            "RandomPushes.collision_speed must allow a speed > 0 when collisions are on, "
            f"got {config.collision_speed!r}"
        )

    events: list[Event] = []
    t = float(config.first_after)
    n_max = None
    if config.max_events is not None:
        n_max = 1 + min(int(rng.random() * config.max_events), config.max_events - 1)
    while True:
        u = rng.random(8)
        phase_u = rng.random(2) if config.phase_probability > 0 else None
        gap = config.interval
        if not events and config.first_interval is not None:
            gap = config.first_interval
        t += _uniform(gap, u[0])
        if t >= horizon_s or (n_max is not None and len(events) >= n_max):
            break
        events.append(_slot_event(config, t, u, phase_u, walking))
    fault = _draw_sensor_fault(config, horizon_s, rng)
    if fault is not None:
        events.append(fault)
    return events


def _uniform(r: tuple[float, float], x: float) -> float:
    """``x`` in [0, 1) mapped onto the range ``r``."""
    return r[0] + (r[1] - r[0]) * x


def _slot_event(
    config: RandomPushes,
    t: float,
    u: np.ndarray,
    phase_u: np.ndarray | None,
    walking: bool,
) -> Event:
    """The push or collision of a slot starting at ``t`` from the slot's 8 draws ``u`` (and
    its 2 phase draws ``phase_u``, when the config has them)."""
    direction, height = _uniform(config.direction_deg, u[4]), _uniform(config.height, u[5])
    if u[1] < config.collision_probability:
        speed = max(_uniform(config.collision_speed, u[7]), 1e-6)
        mass = _uniform(config.collision_mass, u[6])
        return Collision(
            mass=mass, speed=speed, direction_deg=direction, start_time=t, height=height
        )
    duration = _uniform(config.duration, u[3])
    if config.impulse is not None:
        lo, hi = (math.log(v) for v in config.impulse)
        force = math.exp(lo + (hi - lo) * u[2]) / duration
    else:
        force = max(_uniform(config.force, u[2]), 1e-6)
    phase = None
    if walking and phase_u is not None and phase_u[0] < config.phase_probability:
        phase = float(phase_u[1])
    return Push(
        force=force,
        duration=duration,
        direction_deg=direction,
        start_time=t,
        height=height,
        start_phase=phase,
    )


def _draw_sensor_fault(
    config: RandomPushes, horizon_s: float, rng: np.random.Generator
) -> SensorFault | None:
    """The schedule's one sensor fault, or None; draws its 6 numbers either way."""
    u = rng.random(6)
    start = _uniform((config.first_after, horizon_s), u[4])
    if not (u[0] < config.sensor_fault_probability and start < horizon_s):
        return None
    kind = SENSOR_FAULT_KINDS[min(int(u[1] * len(SENSOR_FAULT_KINDS)), len(SENSOR_FAULT_KINDS) - 1)]
    magnitude = _uniform(FAULT_MAGNITUDE_RANGES[kind], u[2])
    if kind in SIGNED_FAULT_KINDS and u[3] < 0.5:
        magnitude = -magnitude
    return SensorFault(
        kind=kind,  # type: ignore[arg-type]
        magnitude=magnitude,
        start_time=start,
        duration=_uniform(FAULT_DURATION_RANGE, u[5]),
    )
