"""Carrying out disturbance events: pushes, collisions with a real ball, IMU faults.

The events themselves are plain data (:mod:`pushbench.envs.disturbances.events`); this module
turns them into MuJoCo forces, a flying body and :class:`~pushbench.envs.sensing.imu.ImuModel`
faults, once per control period, and records what actually happened for ``info``.

Timing model. :meth:`DisturbanceManager.apply` runs once per control period, at the period's
start ``t`` and *before* the physics substeps, so anything it sets holds for the whole period
``[t, t + control_dt)``. Forces therefore change only at period boundaries. A push of force F
and duration T is still delivered *exactly*: in each period it overlaps, the force applied is
``F × (overlapping time) / (period)``, so ``Σ F_k · period = F · T`` to rounding while its start
and end are smeared over at most one control period each. The reported impulse is F · T.

Robot-agnostic: everything is found through the :class:`~pushbench.envs.robot.spec.RobotSpec`
(trunk body) and :func:`add_projectile` works on any scene MJCF whose robot geoms collide with
free bodies of contype 1 (the kid-size convention: robot contype 2 / conaffinity 1).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from pushbench.envs.disturbances.events import (
    SENSOR_FAULT_KINDS,
    Collision,
    Disturbance,
    DisturbanceRun,
    Event,
    Push,
    RandomPushes,
    SensorFault,
    event_type_names,
)
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.envs.robot.spec import RobotSpec, heading, subtree_bodies
from pushbench.envs.sensing.imu import ImuModel

__all__ = [
    "FAULT_DURATION_RANGE",
    "FAULT_MAGNITUDE_RANGES",
    "PARK_POS",
    "PROJECTILE_BODY",
    "PROJECTILE_GEOM",
    "DisturbanceManager",
    "add_projectile",
    "draw_schedule",
    "load_model_with_projectile",
]

PROJECTILE_BODY = "projectile"
PROJECTILE_GEOM = "projectile"
PROJECTILE_MASS = 0.4
"""kg in the compiled model; a collision sets its own mass at launch."""
PARK_POS: tuple[float, float, float] = (0.0, 0.0, 50.0)
"""Where the ball waits: 50 m straight above the origin, out of reach of any episode."""

FAULT_MAGNITUDE_RANGES: dict[str, tuple[float, float]] = {
    "acc_offset": (0.5, 2.0),  # m/s², random sign (≈ 3–12° of false tilt)
    "gyro_drift": (0.02, 0.1),  # rad/s, random sign (≈ 1–6 °/s)
    "noise": (2.0, 5.0),  # factor on the white-noise std
    "dropout": (0.05, 0.3),  # probability that a sample is lost
}
"""Magnitudes :func:`draw_schedule` draws random sensor faults from (uniform)."""
FAULT_DURATION_RANGE: tuple[float, float] = (1.0, 5.0)
"""s; a random sensor fault lasts this long (uniform)."""

_EPS_T = 1e-9  # s: time comparisons tolerate the float drift of data.time
_MISS_MARGIN_S = 0.5  # a ball with no contact this long after its nominal arrival missed


# --------------------------------------------------------------------------- the projectile
def add_projectile(
    spec: mujoco.MjSpec, radius: float = 0.05, mass: float = PROJECTILE_MASS
) -> None:
    """Add the collision ball (free body ``projectile``) to a scene spec, parked.

    Parking choice: the ball floats at :data:`PARK_POS` with ``gravcomp = 1`` (gravity
    cancelled) and zero velocity, so it stays there exactly, touches nothing and costs only its
    6 decoupled dofs and a trivial gravity-compensation force; the manager switches
    ``model.body_gravcomp`` off at launch and back on when it parks the ball again. (Resting it
    on the floor far away would keep a floor contact in the solver at every step.) Its cost
    unused is that of 6 more dofs in the solver: measured 43.6 vs 41.1 µs per physics step for
    the kid-size robot standing (+6 %), so build it only where collisions can happen.

    The model statistics (``extent``, ``center``, ``meansize``, ``meanmass``: the renderer's
    and the viewer's scales) are frozen at the robot-only values so that a ball parked 50 m
    away does not change how the scene is drawn. Every keyframe's ``qpos`` (and
    ``qvel`` where given) is extended with the parked pose, so ``home`` still loads.
    """
    if not (isinstance(radius, int | float) and math.isfinite(radius) and 0 < radius <= 0.15):
        raise ValueError(f"radius must be in (0, 0.15] m, got {radius!r}")
    if not (isinstance(mass, int | float) and math.isfinite(mass) and mass > 0):
        raise ValueError(f"mass must be a finite number > 0 kg, got {mass!r}")
    if any(b.name == PROJECTILE_BODY for b in spec.bodies):
        raise ValueError(f"the spec already has a body named {PROJECTILE_BODY!r}")
    robot_only = spec.compile()  # for its nq and statistics
    for name in ("meanmass", "meansize", "extent"):
        setattr(spec.stat, name, float(getattr(robot_only.stat, name)))
    spec.stat.center = robot_only.stat.center.copy()
    # Appended as the last child of the world: its 7 qpos / 6 qvel come last.
    body = spec.worldbody.add_body(name=PROJECTILE_BODY, pos=list(PARK_POS), gravcomp=1.0)
    body.add_freejoint(name=PROJECTILE_BODY)
    body.add_geom(
        name=PROJECTILE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[radius, 0.0, 0.0],
        mass=mass,
        contype=1,
        conaffinity=3,
        condim=3,
        rgba=[0.9, 0.3, 0.1, 1.0],
    )
    for key in spec.keys:
        if len(key.qpos) == robot_only.nq:
            key.qpos = [*key.qpos, *PARK_POS, 1.0, 0.0, 0.0, 0.0]
        if len(key.qvel) == robot_only.nv:
            key.qvel = [*key.qvel, *([0.0] * 6)]


def load_model_with_projectile(robot_spec: RobotSpec, radius: float = 0.05) -> mujoco.MjModel:
    """The robot's scene plus the parked collision ball, checked against the spec."""
    spec = mujoco.MjSpec.from_file(str(robot_spec.scene_xml))
    add_projectile(spec, radius=radius)
    model = spec.compile()
    robot_spec.validate_against(model)
    return model


# --------------------------------------------------------------------------- run records
@dataclass
class _PushRun:
    event: Push
    start: float
    force_world: np.ndarray  # N, fixed in the world at the start
    remaining: float  # s of the duration not delivered yet
    first: bool = True
    record: dict[str, Any] = field(default_factory=dict)


@dataclass
class _CollisionRun:
    event: Collision
    launch_time: float
    direction: np.ndarray  # horizontal unit vector, world
    v_launch: np.ndarray  # horizontal launch velocity, world
    deadline: float
    hit: bool = False
    record: dict[str, Any] = field(default_factory=dict)


@dataclass
class _FaultRun:
    event: SensorFault
    start: float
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
    when it starts, :meth:`~pushbench.envs.disturbances.events.Disturbance.begin`); the
    manager offers the channels the built-in types use (a trunk wrench summed over the
    active pushes, the one ball, the IMU's combined faults) and advances any
    :class:`~pushbench.envs.disturbances.events.DisturbanceRun` an event's ``begin`` returns,
    once per period after those channels.

    ``imu`` receives the sensor faults; it may be None if no event is a :class:`SensorFault`.
    The model must come from :func:`load_model_with_projectile` for :class:`Collision` events.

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

    def phase_crossing(self, ev: Push, t: float, phase: float | None) -> float | None:
        """When in this period the gait phase crosses ``start_phase`` (None: not in it).

        The phase rate is estimated from the last two periods, so the crossing is predicted
        inside the coming period; one already missed (the rate changed) starts now.
        """
        if phase is None or self._prev_phase is None or ev.start_phase is None:
            return None
        t0, p0 = self._prev_phase
        if t <= t0:
            return None
        step = (phase - p0) % 1.0
        if step == 0.0:
            return None  # phase frozen (standing): no crossing
        target = ev.start_phase
        if t0 >= ev.start_time - _EPS_T and 0.0 < (target - p0) % 1.0 < step:
            return t  # crossed during the last period without being predicted
        ahead = (target - phase) % 1.0
        rate = step / (t - t0)
        tau = t + ahead / rate
        if tau < t + self.control_dt - _EPS_T and tau >= ev.start_time - _EPS_T:
            return tau
        return None

    def new_record(self, event_type: str, start: float, **extra: Any) -> dict[str, Any]:
        """Open the ``info["disturbances"]`` record of an event that starts at ``start``
        (``end_time`` None until its run sets it); returns it for the run to update."""
        rec: dict[str, Any] = {"type": event_type, "start_time": float(start), "end_time": None}
        rec.update(extra)
        self._records.append(rec)
        return rec

    def start_push(self, ev: Push, start: float) -> None:
        """The trunk-wrench channel: ``ev`` joins the pushes summed each period."""
        yaw = heading(self.data.xmat[self._trunk])
        psi = yaw + math.radians(ev.direction_deg)
        force = ev.force * np.array([math.cos(psi), math.sin(psi), 0.0])
        rec = self.new_record(
            "push",
            start,
            force=float(ev.force),
            duration=float(ev.duration),
            impulse=float(ev.impulse),
            direction_deg=float(ev.direction_deg),
            direction_world_deg=float(math.degrees(psi)),
            height=float(ev.height),
            start_phase=ev.start_phase,
        )
        self._pushes.append(_PushRun(ev, start, force, float(ev.duration), record=rec))

    # ------------------------------------------------------------------ pushes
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
            point = d.xpos[self._trunk] + rot[:, 2] * run.event.height
            total[:3] += f
            total[3:] += np.cross(point - com, f)
            if run.remaining > 0.0:
                still.append(run)
            else:
                run.record["end_time"] = float(run.start + run.event.duration)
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

    def launch_ball(self, ev: Collision, t: float) -> None:
        """The ball channel: put the ball on a ballistic path through the aim point at speed
        ``ev.speed``.

        The aim point is ``height`` up the trunk's z axis; the ball is ``distance`` m short
        of it (horizontally) at ``start_time`` and its vertical launch speed cancels the drop
        over the nominal flight ``distance / speed``, so it arrives at the aim height with
        horizontal speed exactly ``speed`` towards ``direction``. Launched at the period start
        ``t <= start_time``, it is placed where that path has it at ``t``.
        """
        if self._ball_run is not None:  # one ball: a new throw ends the previous one
            self._finish_ball(t, measured=False)
        d = self.data
        yaw = heading(d.xmat[self._trunk])
        psi = yaw + math.radians(ev.direction_deg)
        u = np.array([math.cos(psi), math.sin(psi), 0.0])
        aim = d.xpos[self._trunk] + d.xmat[self._trunk].reshape(3, 3)[:, 2] * ev.height
        flight = ev.distance / ev.speed
        grav = np.asarray(self.model.opt.gravity, dtype=float)
        v0 = ev.speed * u - grav * (flight / 2.0)
        tau = t - ev.start_time  # <= 0: the period start is at or before start_time
        pos = aim - ev.distance * u + v0 * tau + 0.5 * grav * tau**2
        self._set_ball_constants(ev.mass, ev.radius)
        self.model.body_gravcomp[self._ball] = 0.0
        q, v = self._ball_qpos, self._ball_dof
        d.qpos[q : q + 7] = [*pos, 1.0, 0.0, 0.0, 0.0]
        d.qvel[v : v + 3] = v0 + grav * tau
        d.qvel[v + 3 : v + 6] = 0.0
        rec = self.new_record(
            "collision",
            ev.start_time,
            mass=float(ev.mass),
            speed=float(ev.speed),
            momentum=float(ev.momentum),
            direction_deg=float(ev.direction_deg),
            direction_world_deg=float(math.degrees(psi)),
            height=float(ev.height),
            radius=float(ev.radius),
            hit=False,
            transferred_impulse=None,
        )
        self._ball_run = _CollisionRun(
            ev,
            launch_time=t,
            direction=u,
            v_launch=(ev.speed * u)[:2].copy(),
            deadline=ev.start_time + flight + _MISS_MARGIN_S,
            record=rec,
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
        changed = np.linalg.norm(v - self._free_flight_velocity(run, t)) > 1e-9 * run.event.speed
        if touching or changed:
            run.hit = True
            run.record["hit"] = True
        if run.hit and not touching:
            self._finish_ball(t, measured=True)
        elif not run.hit and t >= run.deadline:
            self._finish_ball(t, measured=False)

    def _free_flight_velocity(self, run: _CollisionRun, t: float) -> np.ndarray:
        """Horizontal velocity the ball would have at ``t`` had it touched nothing."""
        return run.v_launch + self.model.opt.gravity[:2] * (t - run.event.start_time)

    def _finish_ball(self, t: float, measured: bool) -> None:
        run = self._ball_run
        assert run is not None
        if measured:
            v = self.data.qvel[self._ball_dof : self._ball_dof + 2]
            lost = run.event.mass * (self._free_flight_velocity(run, t) - v)
            run.record["transferred_impulse"] = float(lost @ run.direction[:2])
        else:
            run.record["transferred_impulse"] = 0.0 if not run.hit else None
        run.record["end_time"] = float(t)
        self._ball_run = None
        self._park()

    # ------------------------------------------------------------------ sensor faults
    def start_fault(self, ev: SensorFault, t: float) -> None:
        """The IMU channel: ``ev`` joins the faults combined each period."""
        end = math.inf if ev.duration is None else t + ev.duration
        rec = self.new_record(
            "sensor_fault", t, kind=ev.kind, magnitude=float(ev.magnitude), duration=ev.duration
        )
        self._faults.append(_FaultRun(ev, t, end, record=rec))

    def _update_faults(self, t: float) -> None:
        still = []
        for run in self._faults:
            if t >= run.end - _EPS_T:
                run.record["end_time"] = float(t)
            else:
                still.append(run)
        self._faults = still
        # Overlapping faults of one kind combine: offsets and drifts add, noise factors
        # multiply, dropouts are independent losses.
        state: dict[str, float] = {}
        for run in self._faults:
            k, x = run.event.kind, float(run.event.magnitude)
            if k not in state:
                state[k] = x
            elif k == "noise":
                state[k] *= x
            elif k == "dropout":
                state[k] = 1.0 - (1.0 - state[k]) * (1.0 - x)
            else:
                state[k] += x
        if state != self._fault_state:
            assert self.imu is not None
            for k in self._fault_state.keys() - state.keys():
                self.imu.clear_fault(k)
            for k, x in state.items():
                if self._fault_state.get(k) != x:
                    self.imu.set_fault(k, x)
            self._fault_state = state


# --------------------------------------------------------------------------- schedules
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

    def uni(r: tuple[float, float], x: float) -> float:
        return r[0] + (r[1] - r[0]) * x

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
        t += uni(gap, u[0])
        if t >= horizon_s or (n_max is not None and len(events) >= n_max):
            break
        direction, height = uni(config.direction_deg, u[4]), uni(config.height, u[5])
        if u[1] < config.collision_probability:
            speed = max(uni(config.collision_speed, u[7]), 1e-6)
            mass = uni(config.collision_mass, u[6])
            events.append(
                Collision(
                    mass=mass, speed=speed, direction_deg=direction, start_time=t, height=height
                )
            )
        else:
            duration = uni(config.duration, u[3])
            if config.impulse is not None:
                lo, hi = (math.log(v) for v in config.impulse)
                force = math.exp(lo + (hi - lo) * u[2]) / duration
            else:
                force = max(uni(config.force, u[2]), 1e-6)
            phase = None
            if walking and phase_u is not None and phase_u[0] < config.phase_probability:
                phase = float(phase_u[1])
            events.append(
                Push(
                    force=force,
                    duration=duration,
                    direction_deg=direction,
                    start_time=t,
                    height=height,
                    start_phase=phase,
                )
            )
    u = rng.random(6)
    start = uni((config.first_after, horizon_s), u[4])
    if u[0] < config.sensor_fault_probability and start < horizon_s:
        kind = SENSOR_FAULT_KINDS[
            min(int(u[1] * len(SENSOR_FAULT_KINDS)), len(SENSOR_FAULT_KINDS) - 1)
        ]
        magnitude = uni(FAULT_MAGNITUDE_RANGES[kind], u[2])
        if kind in ("acc_offset", "gyro_drift") and u[3] < 0.5:
            magnitude = -magnitude
        events.append(
            SensorFault(
                kind=kind,  # type: ignore[arg-type]
                magnitude=magnitude,
                start_time=start,
                duration=uni(FAULT_DURATION_RANGE, u[5]),
            )
        )
    return events
