"""Disturbance events: the event types as validated data that apply themselves.

A suite file or a user's script lists events; the env's
:class:`~pushbench.envs.disturbances.manager.DisturbanceManager` carries them out by calling
each event's hooks with itself as a
:class:`~pushbench.envs.disturbances.context.DisturbanceContext`, the only thing an event
reaches the simulation through (this module never imports the manager).

Every event type is one subclass of :class:`Disturbance`, and defining it registers it
(:data:`EVENT_TYPES`): the class carries its ``tag`` (the ``type`` of its dicts, suite
entries and ``info["disturbances"]`` records), whether it is ``mechanical`` (it acts on the
body, so an episode with one counts as disturbed), which record fields its per-episode
summary keeps, when it starts and how it applies itself (:meth:`Disturbance.begin`). A new
disturbance is one such class, in one file; the manager, the env, the suites and the runner
need no edit. Directions are in the robot's *heading frame* (horizontal, x forward, y left),
in degrees counter-clockwise from forward, and name where the robot is pushed *towards*:
0 = pushed forward, 90 = pushed to its left, 180 = pushed backwards.

The random schedules' distribution (:class:`RandomPushes` and its presets) and the domain
randomization's configuration live in :mod:`~pushbench.envs.disturbances.random_pushes` and
:mod:`~pushbench.envs.disturbances.model_randomization` and are importable from here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, ClassVar

import numpy as np

from pushbench.envs.disturbances.context import (
    DisturbanceContext,
    DisturbanceRun,
    ProjectileLaunch,
)
from pushbench.envs.disturbances.field_checks import (
    Range,
    check_non_negative,
    check_positive,
    check_range,
)
from pushbench.envs.disturbances.model_randomization import DomainRandomization
from pushbench.envs.disturbances.projectile import COLLISION_RADIUS, PHYSICS_TIMESTEP
from pushbench.envs.disturbances.random_pushes import BOUNDARY_PUSHES, TRAIN_PUSHES, RandomPushes
from pushbench.envs.sensing.fault_kinds import (
    SENSOR_FAULT_KINDS,
    SensorFaultKind,
    fault_magnitude_problem,
)
from pushbench.envs.validation import check_fields

__all__ = [
    "BOUNDARY_PUSHES",
    "COLLISION_RADIUS",
    "EVENT_TYPES",
    "PHYSICS_TIMESTEP",
    "SENSOR_FAULT_KINDS",
    "TRAIN_PUSHES",
    "Collision",
    "Disturbance",
    "DisturbanceRun",
    "DomainRandomization",
    "Event",
    "Push",
    "RandomPushes",
    "Range",
    "SensorFault",
    "check_range",
    "event_from_dict",
    "event_to_dict",
    "event_type",
    "event_type_names",
    "is_mechanical",
]


EVENT_TYPES: dict[str, type[Disturbance]] = {}
"""tag -> event class, filled as :class:`Disturbance` subclasses are defined."""


class Disturbance:
    """Base of the event types (frozen dataclasses); subclassing registers the type.

    A subclass sets the class attributes ``tag``, ``mechanical`` and ``summary_fields``,
    has a ``start_time`` field (s after reset), and implements :meth:`begin`; it may
    override :meth:`start_in` (when it starts) and :meth:`unmet_requirement` (what the
    manager must have for it).
    """

    tag: ClassVar[str]
    """The ``type`` of its dicts and records."""
    mechanical: ClassVar[bool]
    """It acts on the body (a push, a ball): what makes an episode "disturbed" for the
    metrics, as opposed to a sensor fault."""
    summary_fields: ClassVar[tuple[tuple[str, str], ...]] = ()
    """``(summary key, record key)`` pairs an episode summary keeps after ``type``,
    ``start_time`` and ``end_time``."""
    start_time: float

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        tag = cls.__dict__.get("tag")
        if not (isinstance(tag, str) and tag):
            raise TypeError(f"{cls.__name__}.tag must be a non-empty string, got {tag!r}")
        if not isinstance(cls.__dict__.get("mechanical"), bool):
            raise TypeError(f"{cls.__name__}.mechanical must be a bool")
        old = EVENT_TYPES.get(tag)
        if old is not None and (old.__module__, old.__qualname__) != (
            cls.__module__,
            cls.__qualname__,
        ):  # the same class defined again (a reloaded module) replaces itself
            raise TypeError(f"disturbance tag {tag!r} is taken by {old.__qualname__}")
        EVENT_TYPES[tag] = cls

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with the ``type`` tag (the inverse of :func:`event_from_dict`)."""
        return {"type": self.tag, **asdict(self)}  # type: ignore[call-overload]

    @classmethod
    def summarize(cls, record: Mapping[str, Any]) -> dict[str, Any]:
        """What an episode summary keeps of one of its ``info["disturbances"]`` records."""
        out = {k: record[k] for k in ("type", "start_time", "end_time") if k in record}
        for key, source in cls.summary_fields:
            out[key] = record.get(source)
        return out

    def unmet_requirement(self, ctx: DisturbanceContext) -> str | None:
        """Why ``ctx`` cannot carry this event out (None: it can)."""
        return None

    def start_in(self, ctx: DisturbanceContext, t: float, phase: float | None) -> float | None:
        """When the event starts if that is in the period starting at ``t``, else None: by
        default inside the period that contains ``start_time``."""
        return ctx.start_within_period(self.start_time, t)

    def begin(self, ctx: DisturbanceContext, t: float, start: float) -> DisturbanceRun | None:
        """Start the event at ``start`` (in the period starting at ``t``): open its record
        (``ctx.new_record``) and act through ``ctx``'s channels or on its model and data.
        Return a :class:`DisturbanceRun` the manager advances each period, or None when the
        event needs no more calls (it ends at once, or a channel carries it on)."""
        raise NotImplementedError(f"{type(self).__name__}.begin")


def event_type(tag: str) -> type[Disturbance]:
    """The registered class of ``tag``; ``ValueError`` naming the registered tags."""
    cls = EVENT_TYPES.get(tag)
    if cls is None:
        raise ValueError(f"unknown disturbance type {tag!r}; allowed: {sorted(EVENT_TYPES)}")
    return cls


def is_mechanical(tag: str) -> bool:
    """Whether events of type ``tag`` act on the body (pushes, balls; not sensor faults)."""
    return event_type(tag).mechanical


def event_type_names() -> str:
    """The registered classes' names for messages: ``"Push, Collision or SensorFault"``."""
    names = [cls.__name__ for cls in EVENT_TYPES.values()]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


@dataclass(frozen=True)
class Push(Disturbance):
    """A force on the trunk for ``duration`` seconds; the impulse reported is force x duration.

    It starts at ``start_time`` (s after reset) or, if ``start_phase`` is given, at the first
    time after ``start_time`` that the gait phase crosses ``start_phase`` (for walking).
    ``height`` is the point of application above the trunk origin on the trunk's z axis (m).
    """

    tag: ClassVar[str] = "push"
    mechanical: ClassVar[bool] = True
    summary_fields: ClassVar[tuple[tuple[str, str], ...]] = (
        ("direction_deg", "direction_deg"),
        ("impulse", "impulse"),
    )
    force: float
    duration: float
    direction_deg: float
    start_time: float = 1.0
    start_phase: float | None = None
    height: float = 0.08

    def __post_init__(self) -> None:
        check_fields(self)
        check_positive(self, "force", "duration")
        check_non_negative(self, "start_time")
        if not math.isfinite(self.direction_deg):
            raise ValueError(f"Push.direction_deg must be finite, got {self.direction_deg!r}")
        if self.start_phase is not None and not 0.0 <= self.start_phase < 1.0:
            raise ValueError(f"Push.start_phase must be in [0, 1), got {self.start_phase!r}")
        if not -0.1 <= self.height <= 0.25:
            raise ValueError(
                f"Push.height must be in [-0.1, 0.25] m on the trunk, got {self.height!r}"
            )

    @property
    def impulse(self) -> float:
        """N*s: what the benchmark reports and bisects on."""
        return self.force * self.duration

    def start_in(self, ctx: DisturbanceContext, t: float, phase: float | None) -> float | None:
        if self.start_phase is not None:
            return ctx.phase_crossing(self.start_phase, self.start_time, t, phase)
        return ctx.start_within_period(self.start_time, t)

    def begin(self, ctx: DisturbanceContext, t: float, start: float) -> None:
        """A trunk force fixed in the world at ``start`` from the trunk's heading then."""
        psi = ctx.trunk_heading() + math.radians(self.direction_deg)
        force = self.force * np.array([math.cos(psi), math.sin(psi), 0.0])
        record = ctx.new_record(
            self.tag,
            start,
            force=float(self.force),
            duration=float(self.duration),
            impulse=float(self.impulse),
            direction_deg=float(self.direction_deg),
            direction_world_deg=float(math.degrees(psi)),
            height=float(self.height),
            start_phase=self.start_phase,
        )
        ctx.add_trunk_force(force, start, self.duration, self.height, record)


@dataclass(frozen=True)
class Collision(Disturbance):
    """A free ball of ``mass`` launched at ``speed`` so that contact does the pushing.

    It starts ``distance`` m from the trunk, on the side opposite ``direction_deg``, at
    ``height`` above the trunk origin, flying towards the trunk (so the robot is hit towards
    ``direction_deg``). ``momentum`` = mass x speed is what it carries in; the impulse it
    transfers depends on the contact and is measured, not assumed.

    The physics sees the ball once per physics step: a ball that travels more than its
    radius in one step can pass through the robot without a contact, so ``speed`` is refused
    above ``radius / PHYSICS_TIMESTEP`` (25 m/s for the default 5 cm ball), and against the
    model's own timestep when the env runs it.
    """

    tag: ClassVar[str] = "collision"
    mechanical: ClassVar[bool] = True
    summary_fields: ClassVar[tuple[tuple[str, str], ...]] = (
        ("direction_deg", "direction_deg"),
        ("momentum", "momentum"),
        ("impulse", "transferred_impulse"),
        ("hit", "hit"),
    )
    mass: float
    speed: float
    direction_deg: float
    start_time: float = 1.0
    radius: float = COLLISION_RADIUS
    height: float = 0.08
    distance: float = 0.35

    def __post_init__(self) -> None:
        check_fields(self)
        check_positive(self, "mass", "speed", "radius", "distance")
        check_non_negative(self, "start_time")
        if not math.isfinite(self.direction_deg):
            raise ValueError(f"Collision.direction_deg must be finite, got {self.direction_deg!r}")
        if self.radius > 0.15:
            raise ValueError(f"Collision.radius must be <= 0.15 m, got {self.radius!r}")
        refusal = self.unresolved_speed(PHYSICS_TIMESTEP)
        if refusal is not None:
            raise ValueError(refusal)

    @property
    def momentum(self) -> float:
        return self.mass * self.speed

    def unresolved_speed(self, timestep: float) -> str | None:
        """Why the physics cannot resolve this ball at ``timestep`` s per step, or None."""
        limit = self.radius / timestep
        if self.speed <= limit:
            return None
        return (
            f"Collision.speed must be <= radius / physics timestep = {limit:g} m/s (radius "
            f"{self.radius:g} m, timestep {timestep:g} s): a faster ball crosses the robot "
            f"between two physics steps without a contact; got {self.speed!r}"
        )

    def unmet_requirement(self, ctx: DisturbanceContext) -> str | None:
        if not ctx.has_ball:
            return (
                "is a Collision but the model has no 'projectile' body; "
                "build it with load_model_with_projectile()"
            )
        return self.unresolved_speed(float(ctx.model.opt.timestep))

    def begin(self, ctx: DisturbanceContext, t: float, start: float) -> None:
        """Throw the ball on a ballistic path through the aim point at speed ``speed``.

        The aim point is ``height`` up the trunk's z axis; the ball is ``distance`` m short
        of it (horizontally) at ``start_time`` and its vertical launch speed cancels the drop
        over the nominal flight ``distance / speed``, so it arrives at the aim height with
        horizontal speed exactly ``speed`` towards ``direction_deg``. Launched at the period
        start ``t <= start_time``, it is placed where that path has it at ``t``.
        """
        psi = ctx.trunk_heading() + math.radians(self.direction_deg)
        u = np.array([math.cos(psi), math.sin(psi), 0.0])
        aim = ctx.trunk_point(self.height)
        flight = self.distance / self.speed
        grav = np.asarray(ctx.model.opt.gravity, dtype=float)
        v0 = self.speed * u - grav * (flight / 2.0)
        tau = t - self.start_time  # <= 0: the period start is at or before start_time
        pos = aim - self.distance * u + v0 * tau + 0.5 * grav * tau**2
        launch = ProjectileLaunch(
            position=pos,
            velocity=v0 + grav * tau,
            mass=self.mass,
            radius=self.radius,
            speed=self.speed,
            direction=u,
            reference_time=self.start_time,
            reference_velocity=(self.speed * u)[:2].copy(),
            arrival_time=self.start_time + flight,
        )
        record = ctx.new_record(
            self.tag,
            self.start_time,
            mass=float(self.mass),
            speed=float(self.speed),
            momentum=float(self.momentum),
            direction_deg=float(self.direction_deg),
            direction_world_deg=float(math.degrees(psi)),
            height=float(self.height),
            radius=float(self.radius),
            hit=False,
            transferred_impulse=None,
        )
        ctx.launch_projectile(launch, t, record)


@dataclass(frozen=True)
class SensorFault(Disturbance):
    """An IMU fault from ``start_time`` for ``duration`` s (None: to the end of the episode).

    ``magnitude`` by kind: ``acc_offset`` m/s^2 added to the accelerometer's x and y (a
    miscalibration as in the paper's Fig. 3); ``gyro_drift`` rad/s of extra gyro bias on x and
    y; ``noise`` a factor on both sensors' white noise (>= 1); ``dropout`` the probability that
    a sample is lost (the last one repeats).
    """

    tag: ClassVar[str] = "sensor_fault"
    mechanical: ClassVar[bool] = False
    summary_fields: ClassVar[tuple[tuple[str, str], ...]] = (
        ("kind", "kind"),
        ("magnitude", "magnitude"),
    )
    kind: SensorFaultKind
    magnitude: float
    start_time: float = 0.0
    duration: float | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if self.kind not in SENSOR_FAULT_KINDS:
            raise ValueError(
                f"SensorFault.kind must be one of {SENSOR_FAULT_KINDS}, got {self.kind!r}"
            )
        if not math.isfinite(self.magnitude):
            raise ValueError(f"SensorFault.magnitude must be finite, got {self.magnitude!r}")
        problem = fault_magnitude_problem(self.kind, self.magnitude)
        if problem is not None:
            raise ValueError(
                f"SensorFault.magnitude for {self.kind!r} {problem}, got {self.magnitude!r}"
            )
        check_non_negative(self, "start_time")
        if self.duration is not None:
            check_positive(self, "duration")

    def unmet_requirement(self, ctx: DisturbanceContext) -> str | None:
        return None if ctx.has_imu else "is a SensorFault but the manager has no imu"

    def start_in(self, ctx: DisturbanceContext, t: float, phase: float | None) -> float | None:
        # On at the first period start at or after start_time: it affects the IMU samples
        # taken after that period's substeps.
        return ctx.start_at_period_start(self.start_time, t)

    def begin(self, ctx: DisturbanceContext, t: float, start: float) -> None:
        """The fault joins the IMU's faults from the period start ``t`` on."""
        end = math.inf if self.duration is None else t + self.duration
        record = ctx.new_record(
            self.tag, t, kind=self.kind, magnitude=float(self.magnitude), duration=self.duration
        )
        ctx.add_sensor_fault(self.kind, self.magnitude, end, record)


Event = Disturbance
"""Any registered event type (kept as the name the env and the suites annotate with)."""


def event_to_dict(event: Event) -> dict[str, Any]:
    """JSON-ready dict with a ``type`` tag (the inverse of :func:`event_from_dict`)."""
    return event.to_dict()


def event_from_dict(data: Mapping[str, Any]) -> Event:
    """Build an event from a dict; unknown types or fields raise ``ValueError`` naming them."""
    if not isinstance(data, Mapping) or "type" not in data:
        raise ValueError(f"a disturbance event must be a mapping with a 'type', got {data!r}")
    tag = data["type"]
    cls = event_type(tag)
    allowed = {f.name for f in fields(cls)}
    extra = sorted(set(data) - allowed - {"type"})
    if extra:
        raise ValueError(f"{tag} event has unknown fields {extra}; allowed: {sorted(allowed)}")
    try:
        return cls(**{k: v for k, v in data.items() if k != "type"})
    except TypeError as exc:  # a required field is missing
        raise ValueError(f"{tag} event {dict(data)!r}: {exc}") from None
