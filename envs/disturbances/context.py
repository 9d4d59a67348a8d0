"""What a disturbance event may do to the simulation: the interface its hooks are handed.

An event type (:class:`~pushbench.envs.disturbances.events.Disturbance`) is data plus how it
applies itself, and it applies itself only through a :class:`DisturbanceContext`. The
:class:`~pushbench.envs.disturbances.manager.DisturbanceManager` implements that interface and
passes itself to the hooks, so the event types never import the manager and the manager names
no event type: it offers the period timing, the episode's records and three channels that carry
the active events on each period (a force on the trunk, the scene's one ball, the IMU's
faults). An event outside the channels acts on ``model`` and ``data`` itself, through the
:class:`DisturbanceRun` its ``begin`` returns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    import mujoco

__all__ = ["DisturbanceContext", "DisturbanceRun", "ProjectileLaunch"]


class DisturbanceRun(Protocol):
    """An event in progress that the manager advances once per control period."""

    def advance(self, t: float) -> bool:
        """Carry the event on through the period starting at ``t``; False once it is over
        (it has then set its record's ``end_time``)."""
        ...


@dataclass(frozen=True)
class ProjectileLaunch:
    """A throw of the scene's ball: where it starts, and what the ball channel watches for.

    The channel gives the ball ``mass`` and ``radius`` and puts it at ``position`` with the
    linear ``velocity`` (world frame, as of the launch). It then compares the ball's horizontal
    velocity with the free flight ``reference_velocity + g_xy * (t - reference_time)``: a
    difference of more than ``1e-9 * speed`` or a contact with the robot is a hit, and the
    horizontal momentum lost along ``direction`` by the time the ball has left the robot is
    the impulse it transferred. A ball that has touched nothing some time after
    ``arrival_time`` missed.
    """

    position: np.ndarray
    """m, world: the ball's centre at the launch."""
    velocity: np.ndarray
    """m/s, world: its linear velocity at the launch."""
    mass: float
    """kg."""
    radius: float
    """m."""
    speed: float
    """m/s: its nominal speed, the scale a velocity change is told from rounding by."""
    direction: np.ndarray
    """Horizontal world unit vector (3-D, z = 0) the transferred impulse is measured along."""
    reference_time: float
    """s: the time at which its free-flight horizontal velocity is ``reference_velocity``."""
    reference_velocity: np.ndarray
    """m/s, world x and y."""
    arrival_time: float
    """s: when it nominally reaches the robot."""


class DisturbanceContext(Protocol):
    """The operations an event's hooks use (the manager is one); times are s after reset.

    Reading: ``model``, ``data`` and the trunk's pose as of the period start. Timing: when an
    event due at some time starts. Recording: ``new_record`` opens the event's
    ``info["disturbances"]`` record. Acting: a trunk force, the ball or a sensor fault, each
    carried on by the manager until it ends (it then sets the record's ``end_time``).
    """

    @property
    def model(self) -> mujoco.MjModel:
        """The simulated model (an event may read it; the ball channel writes the ball's
        constants)."""
        ...

    @property
    def data(self) -> mujoco.MjData:
        """The simulation state, as of the period start."""
        ...

    @property
    def control_dt(self) -> float:
        """s per control period."""
        ...

    @property
    def trunk(self) -> int:
        """Body id of the trunk."""
        ...

    @property
    def has_ball(self) -> bool:
        """Whether the scene carries the ball that :meth:`launch_projectile` throws."""
        ...

    @property
    def has_imu(self) -> bool:
        """Whether there is an IMU for :meth:`add_sensor_fault`."""
        ...

    def trunk_heading(self) -> float:
        """rad: the trunk's heading (world yaw of its forward axis)."""
        ...

    def trunk_point(self, height: float) -> np.ndarray:
        """m, world: the point ``height`` m up the trunk's z axis from the trunk origin."""
        ...

    def start_within_period(self, start_time: float, t: float) -> float | None:
        """When an event due at ``start_time`` starts if that is in the period starting at
        ``t`` (an overdue one: at ``t``); None: not in this period."""
        ...

    def start_at_period_start(self, start_time: float, t: float) -> float | None:
        """``t`` if it is the first period start at or after ``start_time``, else None."""
        ...

    def phase_crossing(
        self, start_phase: float, start_time: float, t: float, phase: float | None
    ) -> float | None:
        """When in the period starting at ``t`` the gait phase crosses ``start_phase``, no
        earlier than ``start_time``; None: not in this period."""
        ...

    def new_record(self, event_type: str, start: float, **extra: Any) -> dict[str, Any]:
        """Open the record of an event of type ``event_type`` starting at ``start`` with the
        fields ``extra``; returns it for the event's run to update."""
        ...

    def add_trunk_force(
        self,
        force_world: np.ndarray,
        start: float,
        duration: float,
        height: float,
        record: dict[str, Any],
    ) -> None:
        """Push the trunk with ``force_world`` (N, world) from ``start`` for ``duration`` s,
        at ``height`` m up its z axis; ``force x duration`` is delivered exactly."""
        ...

    def launch_projectile(self, launch: ProjectileLaunch, t: float, record: dict[str, Any]) -> None:
        """Throw the ball at the period start ``t`` (ending any throw still in flight); the
        channel keeps ``record``'s ``hit``, ``transferred_impulse`` and ``end_time``."""
        ...

    def add_sensor_fault(
        self, kind: str, magnitude: float, end: float, record: dict[str, Any]
    ) -> None:
        """Switch an IMU fault on from now until ``end`` (s; ``math.inf``: to the episode's
        end), combined with the other faults of its kind."""
        ...
