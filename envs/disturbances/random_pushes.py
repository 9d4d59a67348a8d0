"""Random pushes: the distribution a random disturbance schedule is drawn from, and presets.

:class:`RandomPushes` is data; :func:`~pushbench.envs.disturbances.random_schedule.draw_schedule`
draws one episode's events from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pushbench.envs.disturbances.field_checks import Range, check_non_negative, check_range
from pushbench.envs.disturbances.projectile import COLLISION_RADIUS, PHYSICS_TIMESTEP
from pushbench.envs.validation import check_fields

__all__ = ["BOUNDARY_PUSHES", "TRAIN_PUSHES", "RandomPushes"]


@dataclass(frozen=True)
class RandomPushes:
    """The training distribution of pushes: a schedule drawn at reset from the env's RNG.

    Pushes arrive with gaps drawn uniformly from ``interval`` (s) after ``first_after`` s;
    each draws force, duration, direction and height uniformly from its range. Sensor faults
    and collisions are off unless their probabilities are > 0.

    The optional fields describe the family the training suite ``train-push-v0`` was drawn
    from (:data:`TRAIN_PUSHES`); left at their defaults they draw nothing, so a schedule
    without them is the same as before they existed:

    | field | meaning |
    |---|---|
    | ``impulse`` | (min, max) N·s drawn log-uniformly; the force is impulse / duration |
    | ``first_interval`` | (min, max) s of the first gap (later gaps: ``interval``) |
    | ``max_events`` | the episode holds 1 .. ``max_events`` events (uniform count) |
    | ``phase_probability`` | share of walking pushes that wait for a random gait phase |
    """

    interval: Range = (2.0, 4.0)
    first_after: float = 1.0
    force: Range = (5.0, 40.0)
    duration: Range = (0.05, 0.15)
    direction_deg: Range = (0.0, 360.0)
    height: Range = (0.0, 0.12)
    collision_probability: float = 0.0
    collision_mass: Range = (0.2, 0.6)
    collision_speed: Range = (2.0, 5.0)
    sensor_fault_probability: float = 0.0
    impulse: Range | None = None
    first_interval: Range | None = None
    max_events: int | None = None
    phase_probability: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self)
        owner = type(self).__name__
        if self.impulse is not None:
            object.__setattr__(
                self, "impulse", check_range(owner, "impulse", self.impulse, 1e-6, 1e3)
            )
        if self.first_interval is not None:
            object.__setattr__(
                self,
                "first_interval",
                check_range(owner, "first_interval", self.first_interval, 0.0, math.inf),
            )
        if self.max_events is not None and not 1 <= self.max_events <= 1000:
            raise ValueError(
                f"{owner}.max_events must be in [1, 1000] or None, got {self.max_events!r}"
            )
        for name, low, high in (
            ("interval", 0.05, math.inf),
            ("force", 0.0, math.inf),
            ("duration", 1e-3, 5.0),
            ("direction_deg", -360.0, 720.0),
            ("height", -0.1, 0.25),
            ("collision_mass", 1e-3, 20.0),
            # A 5 cm ball faster than this crosses the robot between physics steps.
            ("collision_speed", 0.0, COLLISION_RADIUS / PHYSICS_TIMESTEP),
        ):
            object.__setattr__(self, name, check_range(owner, name, getattr(self, name), low, high))
        check_non_negative(self, "first_after")
        for name in ("collision_probability", "sensor_fault_probability", "phase_probability"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{owner}.{name} must be in [0, 1], got {p!r}")


TRAIN_PUSHES = RandomPushes(
    interval=(2.0, 3.5),
    first_after=0.0,
    first_interval=(1.0, 3.0),
    impulse=(0.3, 6.0),
    duration=(0.05, 0.15),
    direction_deg=(0.0, 360.0),
    height=(0.0, 0.12),
    max_events=3,
    phase_probability=0.5,
)
"""The family ``train-push-v0`` was drawn from (``scripts/make_suites.py``): 1-3 trunk pushes,
impulse log-uniform 0.3..6 N·s over 0.05..0.15 s, any direction, 0..0.12 m high, the first at
1..3 s, then every 2..3.5 s, half of the walking ones at a random gait phase. The env's
``disturbances="train"`` (its default) draws from it with the episode's own seed."""

BOUNDARY_PUSHES = RandomPushes(
    interval=(3.0, 4.5),
    first_after=0.0,
    first_interval=(1.0, 3.0),
    impulse=(0.8, 3.0),
    duration=(0.05, 0.15),
    direction_deg=(0.0, 360.0),
    height=(0.0, 0.12),
    max_events=2,
    phase_probability=0.5,
)
"""Pushes near the kid-size robot's survival boundary, for training step reflexes
(``disturbances="boundary"``): 1-2 pushes, impulse log-uniform 0.8..3 N·s (walking, the
robot survives about 1.2 N·s without a reflex and 1.8 with the paper's, by direction from
well below to well above), the first at 1..3 s, then after 3..4.5 s. Under
:data:`TRAIN_PUSHES` (0.3..6 N·s, up to 3 pushes) 11 of train-push-v0's first 20 walking
episodes fall with and without the reflex and 5 survive either way: a step policy can change
only 4 of them."""
