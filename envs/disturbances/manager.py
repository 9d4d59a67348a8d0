"""Carrying out disturbance events: pushes, collisions with a real ball, IMU faults.

The events are data that apply themselves (:mod:`pushbench.envs.disturbances.events`) through
the :class:`~pushbench.envs.disturbances.context.DisturbanceContext` this manager implements:
it owns the runtime, the channels that turn the active events into MuJoCo forces, a flying body
and :class:`~pushbench.envs.sensing.imu.ImuModel` faults once per control period, and records
what actually happened for ``info``. It names no event type, so a new one needs no edit here.

Timing model. :meth:`DisturbanceManager.apply` runs once per control period, at the period's
start ``t`` and *before* the physics substeps, so anything it sets holds for the whole period
``[t, t + control_dt)``. Forces therefore change only at period boundaries. A push of force F
and duration T is still delivered *exactly*: in each period it overlaps, the force applied is
``F × (overlapping time) / (period)``, so ``Σ F_k · period = F · T`` to rounding while its start
and end are smeared over at most one control period each. The reported impulse is F · T.

Robot-agnostic: everything is found through the :class:`~pushbench.envs.robot.spec.RobotSpec`
(trunk body) and the ball of :mod:`pushbench.envs.disturbances.projectile`. The random
schedules (:func:`draw_schedule`) are :mod:`pushbench.envs.disturbances.random_schedule`'s;
both are importable from here too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from pushbench.envs.disturbances.context import DisturbanceRun, ProjectileLaunch
from pushbench.envs.disturbances.events import Disturbance, Event, event_type_names
from pushbench.envs.disturbances.projectile import (
    PARK_POS,
    PROJECTILE_BODY,
    PROJECTILE_GEOM,
    PROJECTILE_MASS,
    add_projectile,
    load_model_with_projectile,
)
from pushbench.envs.disturbances.random_schedule import (
    FAULT_DURATION_RANGE,
    FAULT_MAGNITUDE_RANGES,
    MAX_RANDOM_EVENTS,
    check_random_horizon,
    draw_schedule,
    random_event_bound,
)
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.envs.robot.spec import RobotSpec, heading, subtree_bodies
from pushbench.envs.sensing.fault_kinds import SENSOR_FAULT_KINDS, combine_fault_magnitudes
from pushbench.envs.sensing.imu import ImuModel

__all__ = [
    "FAULT_DURATION_RANGE",
    "FAULT_MAGNITUDE_RANGES",
    "MAX_RANDOM_EVENTS",
    "PARK_POS",
    "PROJECTILE_BODY",
    "PROJECTILE_GEOM",
    "PROJECTILE_MASS",
    "DisturbanceManager",
    "add_projectile",
    "check_random_horizon",
    "draw_schedule",
    "load_model_with_projectile",
    "random_event_bound",
]

_EPS_T = 1e-9  # s: time comparisons tolerate the float drift of data.time
_MISS_MARGIN_S = 0.5  # a ball with no contact this long after its nominal arrival missed


# --------------------------------------------------------------------------- channel runs
@dataclass
class _PushRun:
    """A trunk force in progress."""

    start: float
    force_world: np.ndarray  # N, fixed in the world at the start
    remaining: float  # s of the duration not delivered yet
    duration: float  # s, as the event gave it: the record's end is start + duration
    height: float  # m up the trunk's z axis
    first: bool = True
    record: dict[str, Any] = field(default_factory=dict)


@dataclass
class _CollisionRun:
    """The ball in flight."""

    launch: ProjectileLaunch
    launch_time: float
    deadline: float
    hit: bool = False
    record: dict[str, Any] = field(default_factory=dict)


@dataclass
class _FaultRun:
    """A sensor fault in progress."""

    kind: str
    magnitude: float
    end: float  # math.inf for "to the end of the episode"
    record: dict[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------- the manager
class DisturbanceManager:
    """Carries out one episode's events on a model/data pair.

    Usage, per episode::

        manager.reset(events)              # after mj_resetDataKeyframe
        for each control period:
            manager.apply(data.time, engine.phase)
            data.ctrl[:] = ...; mujoco.mj_step(model, data, nstep=n_substeps)
            imu.sample(...)                # sensor faults set in apply hit this sample

    What an event does is its class's (:class:`~pushbench.envs.disturbances.events.Disturbance`:
    when it starts, :meth:`~pushbench.envs.disturbances.events.Disturbance.begin`), which
    the manager calls with itself as the event's
    :class:`~pushbench.envs.disturbances.context.DisturbanceContext`. It offers the channels
    the built-in types use (:meth:`add_trunk_force`: a trunk wrench summed over the active
    pushes; :meth:`launch_projectile`: the one ball; :meth:`add_sensor_fault`: the IMU's
    combined faults) and advances any
    :class:`~pushbench.envs.disturbances.context.DisturbanceRun` an event's ``begin``
    returns, once per period after those channels.

    ``imu`` receives the sensor faults; it may be None if no event is a ``SensorFault``.
    The model must come from :func:`load_model_with_projectile` for ``Collision`` events.

    Pushes act through ``data.xfrc_applied[trunk]``: the force plus the torque
    ``(p - com) × F`` that moves it from the point of application ``p`` (``height`` m up the
    trunk's z axis from the trunk origin) to the trunk's centre of mass, where MuJoCo applies
    ``xfrc_applied``. The manager writes that row only while one of its pushes is active and
    zeroes it once in the period after the last one ends. Its direction is fixed in the world
    at the push's start from the trunk heading then. The point of application follows the
    trunk, read at the period start (MuJoCo's kinematics after ``mj_step`` are one substep
    old; 2 ms of motion is far below the accuracy of a hand on a robot).

    ``phase`` passed to :meth:`apply` must be the gait phase *at* ``t``, i.e. read before
    ``engine.step()`` advances it. A collision writes the ball's mass, inertia and radius
    into the model at launch (``model.body_mass`` etc., then ``mj_setConst``) and toggles
    its ``body_gravcomp``, so a model must not be shared by two managers. The ball is
    parked again as soon as it has hit and left the robot (or has missed).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        robot_spec: RobotSpec,
        control_dt: float = CONTROL_DT,
        imu: ImuModel | None = None,
    ) -> None:
        if not (isinstance(control_dt, int | float) and math.isfinite(control_dt)):
            raise ValueError(f"control_dt must be a finite number of seconds, got {control_dt!r}")
        n_sub = round(control_dt / model.opt.timestep)
        if n_sub < 1 or not math.isclose(n_sub * model.opt.timestep, control_dt, rel_tol=1e-9):
            raise ValueError(
                f"control_dt={control_dt!r} s must be a whole number (>= 1) of physics steps "
                f"of {model.opt.timestep} s"
            )
        robot_spec.validate_against(model)
        self.model = model
        self.data = data
        self.spec = robot_spec
        self.control_dt = float(control_dt)
        # The time the physics actually integrates per period: the divisor that makes
        # Σ F_k · period equal F · T to rounding.
        self._period = n_sub * float(model.opt.timestep)
        self.imu = imu
        self._trunk = model.body(robot_spec.trunk_body).id
        self._robot_bodies = np.array(subtree_bodies(model, self._trunk))
        self._robot_geom = np.isin(model.geom_bodyid, self._robot_bodies)
        pid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PROJECTILE_BODY)
        self._ball = int(pid)
        if pid >= 0:
            jnt = int(model.body_jntadr[pid])
            if model.body_jntnum[pid] != 1 or model.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
                raise ValueError(f"body {PROJECTILE_BODY!r} must have exactly one free joint")
            self._ball_qpos = int(model.jnt_qposadr[jnt])
            self._ball_dof = int(model.jnt_dofadr[jnt])
            self._ball_geom = int(
                mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, PROJECTILE_GEOM)
            )
            if self._ball_geom < 0 or model.geom_bodyid[self._ball_geom] != pid:
                raise ValueError(f"body {PROJECTILE_BODY!r} must carry geom {PROJECTILE_GEOM!r}")
        self._scratch: mujoco.MjData | None = None  # for mj_setConst at launch
        # Episode state, set by reset().
        self._pending: list[Event] = []
        self._pushes: list[_PushRun] = []
        self._ball_run: _CollisionRun | None = None
        self._faults: list[_FaultRun] = []
        self._runs: list[DisturbanceRun] = []  # runs of event types outside the channels
        self._records: list[dict[str, Any]] = []
        self._prev_phase: tuple[float, float] | None = None  # (t, phase) at the last apply
        self._xfrc_owned = False
        self._fault_state: dict[str, float] = {}
        self.reset([])

    @property
    def trunk(self) -> int:
        """Body id of the trunk (where pushes act)."""
        return self._trunk

    @property
    def has_ball(self) -> bool:
        """Whether the model carries the collision ball (:func:`add_projectile`)."""
        return self._ball >= 0

    @property
    def has_imu(self) -> bool:
        """Whether there is an IMU to receive sensor faults."""
        return self.imu is not None

    # ------------------------------------------------------------------ the trunk, for events
    def trunk_heading(self) -> float:
        """rad: the trunk's heading (world yaw of its forward axis) as of the period start."""
        return heading(self.data.xmat[self._trunk])

    def trunk_point(self, height: float) -> np.ndarray:
        """m, world: the point ``height`` m up the trunk's z axis from the trunk origin."""
        d = self.data
        return d.xpos[self._trunk] + d.xmat[self._trunk].reshape(3, 3)[:, 2] * height

    # ------------------------------------------------------------------ episode
    def reset(self, events: Sequence[Event]) -> None:
        """Forget the last episode, park the ball, clear faults, schedule ``events``."""
        events = list(events)
        for i, ev in enumerate(events):
            if not isinstance(ev, Disturbance):
                raise ValueError(f"events[{i}] must be a {event_type_names()}, got {ev!r}")
            problem = ev.unmet_requirement(self)
            if problem is not None:
                raise ValueError(f"events[{i}] {problem}")
        self._pending = events
        self._pushes = []
        self._ball_run = None
        self._faults = []
        self._runs = []
        self._records = []
        self._prev_phase = None
        self._xfrc_owned = False
        self.data.xfrc_applied[self._trunk] = 0.0
        if self._ball >= 0:
            self._park()
        self._fault_state = {}
        if self.imu is not None:
            for kind in SENSOR_FAULT_KINDS:
                self.imu.clear_fault(kind)

    @property
    def active(self) -> bool:
        """Whether any event is in progress (push force on, ball in flight, fault on)."""
        return bool(self._pushes or self._ball_run is not None or self._faults or self._runs)

    def events_so_far(self) -> list[dict[str, Any]]:
        """One JSON-ready dict per started event, in start order (copies).

        Keys: ``type`` (``push``/``collision``/``sensor_fault``), ``start_time`` (actual, s),
        ``end_time`` (s, None while in progress), ``direction_deg`` (heading frame) and
        ``direction_world_deg`` for pushes and collisions; pushes add ``force``,
        ``duration``, ``height`` and ``impulse`` (N·s = force × duration); collisions add
        ``mass``, ``speed``, ``momentum`` (kg·m/s carried in), ``hit`` and
        ``transferred_impulse`` (N·s, the horizontal momentum the ball lost along
        ``direction``, measured; None until it has left the robot); sensor faults add
        ``kind`` and ``magnitude``.
        """
        return [dict(r) for r in self._records]

    # ------------------------------------------------------------------ per period
    def apply(self, t: float, phase: float | None = None) -> None:
        """Start, continue and end events for the period ``[t, t + control_dt)``.

        ``t`` is the simulation time at the period start (``data.time``); ``phase`` the gait
        phase in [0, 1) (``engine.phase``) or None when there is none; a push with a
        ``start_phase`` waits for a phase to cross.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be a finite time in s, got {t!r}")
        if phase is not None and not (math.isfinite(phase) and 0.0 <= phase <= 1.0):
            raise ValueError(f"phase must be in [0, 1) or None, got {phase!r}")
        due: list[tuple[Event, float]] = []
        keep: list[Event] = []
        for ev in self._pending:
            start = ev.start_in(self, t, phase)
            if start is None:
                keep.append(ev)
            else:
                due.append((ev, start))
        self._pending = keep
        if phase is not None:
            self._prev_phase = (t, float(phase))
        for ev, start in due:
            run = ev.begin(self, t, start)
            if run is not None:
                self._runs.append(run)
        self._apply_pushes(t, self.control_dt)
        if self._ball_run is not None:
            self._track_ball(t)
        self._update_faults(t)
        if self._runs:
            self._runs = [run for run in self._runs if run.advance(t)]

    # ------------------------------------------------------------------ starting
    def start_within_period(self, start_time: float, t: float) -> float | None:
        """An event due at ``start_time`` starts inside the period starting at ``t`` that
        contains it (a push at its exact time, a ball placed on its path as of ``t``); one
        already overdue starts at ``t``. None: not in this period."""
        if start_time < t + self.control_dt - _EPS_T:
            return max(float(start_time), t)
        return None

    def start_at_period_start(self, start_time: float, t: float) -> float | None:
        """An event due at ``start_time`` starts at the first period start at or after it."""
        return t if t >= start_time - _EPS_T else None

    def phase_crossing(
        self, start_phase: float, start_time: float, t: float, phase: float | None
    ) -> float | None:
        """When in this period the gait phase crosses ``start_phase``, no earlier than
        ``start_time`` (None: not in this period).

        The phase rate is estimated from the last two periods, so the crossing is predicted
        inside the coming period; one already missed (the rate changed) starts now.
        """
        if phase is None or self._prev_phase is None or start_phase is None:
            return None
        t0, p0 = self._prev_phase
        if t <= t0:
            return None
        step = (phase - p0) % 1.0
        if step == 0.0:
            return None  # phase frozen (standing): no crossing
        target = start_phase
        if t0 >= start_time - _EPS_T and 0.0 < (target - p0) % 1.0 < step:
            return t  # crossed during the last period without being predicted
        ahead = (target - phase) % 1.0
        rate = step / (t - t0)
        tau = t + ahead / rate
        if tau < t + self.control_dt - _EPS_T and tau >= start_time - _EPS_T:
            return tau
        return None

    def new_record(self, event_type: str, start: float, **extra: Any) -> dict[str, Any]:
        """Open the ``info["disturbances"]`` record of an event that starts at ``start``
        (``end_time`` None until its run sets it); returns it for the run to update."""
        rec: dict[str, Any] = {"type": event_type, "start_time": float(start), "end_time": None}
        rec.update(extra)
        self._records.append(rec)
        return rec

    # ------------------------------------------------------------------ pushes
    def add_trunk_force(
        self,
        force_world: np.ndarray,
        start: float,
        duration: float,
        height: float,
        record: dict[str, Any],
    ) -> None:
        """The trunk-wrench channel: the force joins the pushes summed each period; it sets
        ``record["end_time"]`` to ``start + duration`` once delivered."""
        self._pushes.append(
            _PushRun(start, force_world, float(duration), duration, height, record=record)
        )

    def _apply_pushes(self, t: float, dt: float) -> None:
        if not self._pushes:
            if self._xfrc_owned:
                self.data.xfrc_applied[self._trunk] = 0.0
                self._xfrc_owned = False
            return
        d = self.data
        com = d.xipos[self._trunk]
        rot = d.xmat[self._trunk].reshape(3, 3)
        total = np.zeros(6)
        still: list[_PushRun] = []
        for run in self._pushes:
            avail = (t + dt - run.start) if run.first else dt
            active = min(max(avail, 0.0), run.remaining)
            if run.remaining - active <= _EPS_T * 1e-3:
                active = run.remaining  # finish now: no sliver period of ~1e-16 s
            run.first = False
            run.remaining -= active
            f = run.force_world * (active / self._period)
            point = d.xpos[self._trunk] + rot[:, 2] * run.height
            total[:3] += f
            total[3:] += np.cross(point - com, f)
            if run.remaining > 0.0:
                still.append(run)
            else:
                run.record["end_time"] = float(run.start + run.duration)
        self._pushes = still
        d.xfrc_applied[self._trunk] = total
        self._xfrc_owned = True

    # ------------------------------------------------------------------ collisions
    def _set_ball_constants(self, mass: float, radius: float) -> None:
        """Give the ball the event's mass and radius and recompute what depends on them.

        ``mj_setConst`` recomputes the subtree masses and inverse weights (contact softness)
        exactly as the compiler would; it leaves ``stat`` alone.
        """
        m, b, g = self.model, self._ball, self._ball_geom
        m.body_mass[b] = mass
        m.body_inertia[b] = 0.4 * mass * radius**2  # solid sphere
        m.geom_size[g, 0] = radius
        m.geom_rbound[g] = radius
        m.geom_aabb[g] = [0.0, 0.0, 0.0, radius, radius, radius]
        if self._scratch is None:
            self._scratch = mujoco.MjData(m)
        mujoco.mj_setConst(m, self._scratch)

    def _park(self) -> None:
        d, q, v = self.data, self._ball_qpos, self._ball_dof
        d.qpos[q : q + 7] = [*PARK_POS, 1.0, 0.0, 0.0, 0.0]
        d.qvel[v : v + 6] = 0.0
        d.qacc_warmstart[v : v + 6] = 0.0
        d.xfrc_applied[self._ball] = 0.0
        self.model.body_gravcomp[self._ball] = 1.0

    def launch_projectile(self, launch: ProjectileLaunch, t: float, record: dict[str, Any]) -> None:
        """The ball channel: throw the ball at the period start ``t``; a new throw ends the
        previous one (there is one ball). It then keeps ``record``'s ``hit``,
        ``transferred_impulse`` and ``end_time`` (:meth:`_track_ball`)."""
        if self._ball_run is not None:
            self._finish_ball(t, measured=False)
        d = self.data
        self._set_ball_constants(launch.mass, launch.radius)
        self.model.body_gravcomp[self._ball] = 0.0
        q, v = self._ball_qpos, self._ball_dof
        d.qpos[q : q + 7] = [*launch.position, 1.0, 0.0, 0.0, 0.0]
        d.qvel[v : v + 3] = launch.velocity
        d.qvel[v + 3 : v + 6] = 0.0
        self._ball_run = _CollisionRun(
            launch,
            launch_time=t,
            deadline=launch.arrival_time + _MISS_MARGIN_S,
            record=record,
        )

    def _ball_touches_robot(self) -> bool:
        d = self.data
        n = d.ncon
        if n == 0:
            return False
        pairs = d.contact.geom[:n]
        g = self._ball_geom
        other = np.where(pairs[:, 0] == g, pairs[:, 1], np.where(pairs[:, 1] == g, pairs[:, 0], -1))
        other = other[other >= 0]
        return bool(other.size and self._robot_geom[other].any())

    def _track_ball(self, t: float) -> None:
        """Detect the hit and the separation; measure the horizontal impulse, park the ball.

        In free flight the ball's horizontal velocity changes only by gravity's horizontal
        part (none on a level floor), so any other change means contact: that and the
        contact list (as of the last substep) detect a hit even if it lasted less than a
        period.
        """
        run = self._ball_run
        assert run is not None
        v = self.data.qvel[self._ball_dof : self._ball_dof + 2]
        touching = self._ball_touches_robot()
        changed = np.linalg.norm(v - self._free_flight_velocity(run, t)) > 1e-9 * run.launch.speed
        if touching or changed:
            run.hit = True
            run.record["hit"] = True
        if run.hit and not touching:
            self._finish_ball(t, measured=True)
        elif not run.hit and t >= run.deadline:
            self._finish_ball(t, measured=False)

    def _free_flight_velocity(self, run: _CollisionRun, t: float) -> np.ndarray:
        """Horizontal velocity the ball would have at ``t`` had it touched nothing."""
        launch = run.launch
        return launch.reference_velocity + self.model.opt.gravity[:2] * (t - launch.reference_time)

    def _finish_ball(self, t: float, measured: bool) -> None:
        run = self._ball_run
        assert run is not None
        if measured:
            v = self.data.qvel[self._ball_dof : self._ball_dof + 2]
            lost = run.launch.mass * (self._free_flight_velocity(run, t) - v)
            run.record["transferred_impulse"] = float(lost @ run.launch.direction[:2])
        else:
            run.record["transferred_impulse"] = 0.0 if not run.hit else None
        run.record["end_time"] = float(t)
        self._ball_run = None
        self._park()

    # ------------------------------------------------------------------ sensor faults
    def add_sensor_fault(
        self, kind: str, magnitude: float, end: float, record: dict[str, Any]
    ) -> None:
        """The IMU channel: the fault joins the faults combined each period until ``end``
        (s; ``math.inf``: to the episode's end), when it sets ``record["end_time"]``."""
        self._faults.append(_FaultRun(kind, magnitude, end, record=record))

    def _update_faults(self, t: float) -> None:
        still = []
        for run in self._faults:
            if t >= run.end - _EPS_T:
                run.record["end_time"] = float(t)
            else:
                still.append(run)
        self._faults = still
        # Overlapping faults of one kind combine into one magnitude per kind, in start order.
        state: dict[str, float] = {}
        for run in self._faults:
            k, x = run.kind, float(run.magnitude)
            state[k] = x if k not in state else combine_fault_magnitudes(k, state[k], x)
        if state != self._fault_state:
            assert self.imu is not None
            for k in self._fault_state.keys() - state.keys():
                self.imu.clear_fault(k)
            for k, x in state.items():
                if self._fault_state.get(k) != x:
                    self.imu.set_fault(k, x)
            self._fault_state = state
