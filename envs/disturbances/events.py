"""Disturbance events and random schedules, as validated data.

Everything here is plain data: a suite file or a user's script lists events, the env's
:class:`~pushbench.envs.disturbances.manager.DisturbanceManager` carries them out.

Every event type is one subclass of :class:`Disturbance`, and defining it registers it
(:data:`EVENT_TYPES`): the class carries its ``tag`` (the ``type`` of its dicts, suite
entries and ``info["disturbances"]`` records), whether it is ``mechanical`` (it acts on the
body, so an episode with one counts as disturbed), which record fields its per-episode
summary keeps, when it starts and how it is carried out (:meth:`Disturbance.begin`). A new
disturbance is one such class; the env, the suites and the runner need no edit. Directions are in
the robot's *heading frame* (horizontal, x forward, y left), in degrees counter-clockwise from
forward, and name where the robot is pushed *towards*: 0 = pushed forward, 90 = pushed to its
left, 180 = pushed backwards.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING, Any, ClassVar, Literal, Protocol

from pushbench.envs.validation import check_fields

if TYPE_CHECKING:
    from pushbench.envs.disturbances.manager import DisturbanceManager

Range = tuple[float, float]
SENSOR_FAULT_KINDS: tuple[str, ...] = ("acc_offset", "gyro_drift", "noise", "dropout")
PHYSICS_TIMESTEP = 0.002
"""s, the shipped scenes' physics step (``<option timestep>``): what a Collision's speed is
checked against when it is made (the env checks the model's own again)."""
COLLISION_RADIUS = 0.05  # m, Collision's default ball (RandomPushes draws it)


def _positive(obj: object, *names: str) -> None:
    for name in names:
        v = getattr(obj, name)
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{type(obj).__name__}.{name} must be a finite number > 0, got {v!r}")


def _non_negative(obj: object, *names: str) -> None:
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


class DisturbanceRun(Protocol):
    """An event in progress that the manager advances once per control period."""

    def advance(self, t: float) -> bool:
        """Carry the event on through the period starting at ``t``; False once it is over
        (it has then set its record's ``end_time``)."""
        ...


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

    def unmet_requirement(self, manager: DisturbanceManager) -> str | None:
        """Why ``manager`` cannot carry this event out (None: it can)."""
        return None

    def start_in(self, manager: DisturbanceManager, t: float, phase: float | None) -> float | None:
        """When the event starts if that is in the period starting at ``t``, else None: by
        default inside the period that contains ``start_time``."""
        return manager.start_within_period(self.start_time, t)

    def begin(self, manager: DisturbanceManager, t: float, start: float) -> DisturbanceRun | None:
        """Start the event at ``start`` (in the period starting at ``t``): write its record
        (``manager.new_record``) and act on the model, the data or the IMU. Return a
        :class:`DisturbanceRun` the manager advances each period, or None when the event
        needs no more calls (it ends at once, or a manager channel carries it on)."""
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
        _positive(self, "force", "duration")
        _non_negative(self, "start_time")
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

    def start_in(self, manager: DisturbanceManager, t: float, phase: float | None) -> float | None:
        if self.start_phase is not None:
            return manager.phase_crossing(self, t, phase)
        return manager.start_within_period(self.start_time, t)

    def begin(self, manager: DisturbanceManager, t: float, start: float) -> None:
        manager.start_push(self, start)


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
        _positive(self, "mass", "speed", "radius", "distance")
        _non_negative(self, "start_time")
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

    def unmet_requirement(self, manager: DisturbanceManager) -> str | None:
        if not manager.has_ball:
            return (
                "is a Collision but the model has no 'projectile' body; "
                "build it with load_model_with_projectile()"
            )
        return self.unresolved_speed(float(manager.model.opt.timestep))

    def begin(self, manager: DisturbanceManager, t: float, start: float) -> None:
        manager.launch_ball(self, t)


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
    kind: Literal["acc_offset", "gyro_drift", "noise", "dropout"]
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
        if self.kind == "noise" and self.magnitude < 1.0:
            raise ValueError(
                f"SensorFault.magnitude for 'noise' must be >= 1, got {self.magnitude!r}"
            )
        if self.kind == "dropout" and not 0.0 <= self.magnitude <= 1.0:
            raise ValueError(
                f"SensorFault.magnitude for 'dropout' must be in [0, 1], got {self.magnitude!r}"
            )
        _non_negative(self, "start_time")
        if self.duration is not None:
            _positive(self, "duration")

    def unmet_requirement(self, manager: DisturbanceManager) -> str | None:
        return None if manager.imu is not None else "is a SensorFault but the manager has no imu"

    def start_in(self, manager: DisturbanceManager, t: float, phase: float | None) -> float | None:
        # On at the first period start at or after start_time: it affects the IMU samples
        # taken after that period's substeps.
        return manager.start_at_period_start(self.start_time, t)

    def begin(self, manager: DisturbanceManager, t: float, start: float) -> None:
        manager.start_fault(self, t)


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
        _non_negative(self, "first_after")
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


@dataclass(frozen=True)
class DomainRandomization:
    """Model parameters drawn at reset (off by default in the env: pass one to enable).

    Scales are multiplicative factors ``(min, max)`` on the nominal model; latencies are whole
    control periods ``(min, max)``, inclusive.
    """

    mass_scale: Range = (0.9, 1.1)
    friction_scale: Range = (0.7, 1.3)
    servo_gain_scale: Range = (0.8, 1.2)
    action_latency_steps: tuple[int, int] = (0, 1)
    sensor_latency_steps: tuple[int, int] = (0, 1)

    def __post_init__(self) -> None:
        check_fields(self)
        owner = type(self).__name__
        for name in ("mass_scale", "friction_scale", "servo_gain_scale"):
            object.__setattr__(
                self, name, check_range(owner, name, getattr(self, name), 1e-3, 10.0)
            )
        for name in ("action_latency_steps", "sensor_latency_steps"):
            lo, hi = check_range(owner, name, getattr(self, name), 0, 20)
            if lo != int(lo) or hi != int(hi):
                raise ValueError(
                    f"{owner}.{name} must be whole control periods, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, (int(lo), int(hi)))
