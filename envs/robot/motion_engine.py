"""Open-loop motions that keep the undisturbed robot upright: stand, omnidirectional walk, kick.

The engine produces joint targets for the position servos every control period (10 ms). Leg
targets come from foot poses through the analytic leg IK; arms and head hold the spec's nominal
posture. Like the paper's motion generator, the open-loop motions read no sensor: balance is
what the reflex and the RL agents add on top. Only the step executors take one input from
the robot's sensing, the onboard attitude estimate, and the caller passes it in as an
argument of :meth:`MotionEngine.step` and :meth:`MotionEngine.request_step`
(:class:`pushbench.envs.robot.step_controller.StepController` is that caller for the env and the
reflex).
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.robot.leg_ik import (
    IKUnreachableError,
    LegGeometry,
    Mat3,
    euler_zyx,
    solve_leg_ik_rows,
    solve_leg_ik_tuple,
)
from pushbench.envs.robot.motion_config import (
    CONTROL_DT,
    STEP_EXECUTORS,
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.spec import SIDES, RobotSpec, actuator_for_joint
from pushbench.envs.robots import default_configs

MOTIONS: tuple[str, ...] = ("stand", "walk", "kick")
"""Motions a caller can start; ``"lunge"`` is entered only through :meth:`start_lunge`."""
KICK_LEGS: tuple[str, ...] = ("left", "right")


def smoothstep(s: float) -> float:
    """C1-continuous 0->1 ramp on [0, 1] (zero velocity at both ends)."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


@dataclass
class FootTarget:
    """Desired sole pose relative to the trunk's walking frame (level, at the trunk origin).

    ``x, y, z`` are the sole position (m); ``yaw``, ``pitch``, ``roll`` its rotation (rad),
    applied in that order (Rz Ry Rx).
    """

    x: float
    y: float
    z: float
    yaw: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0


class MotionEngine:
    """Stand, walk and kick for a humanoid described by a :class:`RobotSpec`.

    Usage::

        engine = MotionEngine(model, spec)
        engine.reset("walk", command=(0.1, 0.0, 0.0))
        for _ in range(steps):
            data.ctrl[:] = engine.step()
            mujoco.mj_step(model, data, nstep=engine.n_substeps)

    ``phase`` is the gait phase in [0, 1): the left foot swings during [0, swing_fraction),
    the right one from 0.5. Walking starts and stops smoothly (``start_walking`` /
    ``stop_walking``), commands are rate-limited, and ``command`` is the rate-limited one.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        spec: RobotSpec,
        walk: WalkConfig | None = None,
        kick: KickConfig | None = None,
        dt: float = CONTROL_DT,
        lunge: LungeConfig | None = None,
        capture: CaptureStepConfig | None = None,
        step_executor: str = "capture",
    ) -> None:
        if not dt > 0:
            raise ValueError(f"dt must be > 0 s, got {dt!r}")
        spec.validate_against(model)
        self.model = model
        self.spec = spec
        # A config left None is the robot's own default (the registry's; class defaults for
        # a spec no robot of that name registers).
        robot = default_configs(spec)
        self.walk_config = walk or (robot.walk if robot else WalkConfig())
        self.kick_config = kick or (robot.kick if robot else KickConfig())
        self.lunge_config = lunge or (robot.lunge if robot else LungeConfig())
        self.capture_config = capture or (robot.capture if robot else CaptureStepConfig())
        if step_executor not in STEP_EXECUTORS:
            raise ValueError(
                f"step_executor must be one of {STEP_EXECUTORS}, got {step_executor!r}"
            )
        self.step_executor = step_executor
        self.dt = dt
        self.n_substeps = round(dt / model.opt.timestep)
        if not math.isclose(self.n_substeps * model.opt.timestep, dt, rel_tol=1e-9):
            raise ValueError(
                f"control period dt={dt} s is not a whole number of physics steps "
                f"({model.opt.timestep} s)"
            )
        self.legs = {side: LegGeometry.from_model(model, spec, side) for side in SIDES}
        self._leg_act = {
            side: np.array([actuator_for_joint(model, j) for j in spec.leg_joints(side)])
            for side in SIDES
        }
        self._both_legs_act = np.concatenate([self._leg_act[side] for side in SIDES])
        key = model.key(spec.home_key).id
        self.home_ctrl = model.key_ctrl[key].copy()
        for joint, angle in spec.nominal_posture.items():
            self.home_ctrl[actuator_for_joint(model, joint)] = angle
        self._ctrl = self.home_ctrl.copy()
        self.reset()

    # ------------------------------------------------------------------ state and commands
    def reset(
        self,
        motion: str = "stand",
        command: tuple[float, float, float] = (0.0, 0.0, 0.0),
        kick_leg: str = "left",
    ) -> None:
        """Start ``motion`` from the standing posture. ``walk`` starts already at ``command``
        with full gait amplitude only after the start transition."""
        if motion not in MOTIONS:
            raise ValueError(f"motion must be one of {MOTIONS}, got {motion!r}")
        self.time = 0.0
        self.phase = 0.0
        self.motion = "stand"
        self._amplitude = 0.0
        self._walking_requested = False
        self._stop_countdown = 0.0
        self._target_command = [0.0, 0.0, 0.0]
        self.command = [0.0, 0.0, 0.0]  # the rate-limited command the gait follows
        self._offsets = {side: [0.0, 0.0, 0.0] for side in SIDES}  # x, y, yaw of each foot
        self._lift_offsets = {side: [0.0, 0.0, 0.0] for side in SIDES}
        self._kick_t = 0.0
        self._kick_leg = "left"
        self._last_feet = self._stand_feet(self.walk_config.leg_height)
        self._last_lean = 0.0
        self._lunge: _Lunge | _WalkingLunge | None = None
        self._refractory_until = -1.0
        self._clamp_until = -1.0
        self._recovery: _Recovery | None = None
        self._stepping_gait = False  # stepping started from standing or a kick (not walking)
        self._push_off_leg: str | None = None  # the loaded leg whose first swing pushes off
        self._settle: tuple[float, dict[str, list[float]]] | None = None  # (start, offsets)
        self._swing_target: dict[str, tuple[float, float] | None] = dict.fromkeys(SIDES)
        self._attitude_neutral: list[float] | None = None  # running mean of the estimate
        # (roll, pitch) from the robot's own IMU filter, as the caller passed it with the
        # last step() / request_step(): the executors level the flying foot with it.
        self._attitude: tuple[float, float] | None = None
        self.ik_clamped_steps = 0  # lunge steps whose pose the IK had to clamp
        if motion == "walk":
            self.start_walking(command)
        elif motion == "kick":
            self.start_kick(kick_leg)

    def set_command(self, vx: float, vy: float, yaw_rate: float) -> None:
        """Set the walking velocity command (m/s, m/s, rad/s); checked against the limits."""
        self.walk_config.check_command(vx, vy, yaw_rate)
        self._target_command = [float(vx), float(vy), float(yaw_rate)]

    def start_walking(self, command: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Begin (or keep) walking; sway and lift ramp in over ``start_cycles``."""
        if self.motion == "kick":
            raise ValueError("cannot start walking during a kick; wait for kick_done")
        self.set_command(*command)
        self.motion = "walk"
        self._walking_requested = True

    def stop_walking(self) -> None:
        """Decelerate to zero, step in place for a cycle, ramp the gait out and stand."""
        self._walking_requested = False
        self._target_command = [0.0, 0.0, 0.0]
        self._stop_countdown = self.walk_config.period

    def start_kick(self, leg: str = "left") -> None:
        """Run the scripted kick with ``leg``; only from standing."""
        if leg not in KICK_LEGS:
            raise ValueError(f"kick leg must be one of {KICK_LEGS}, got {leg!r}")
        if self.motion != "stand":
            raise ValueError(f"a kick starts from standing, the engine is in {self.motion!r}")
        self.motion = "kick"
        self._kick_leg = leg
        self._kick_t = 0.0

    @property
    def kick_done(self) -> bool:
        return self.motion != "kick"

    @property
    def stepping(self) -> bool:
        """True while a step request is being carried out: a lunge, a capture-step recovery,
        or the steps in place that bring a robot recovered from standing back to a stand."""
        return (
            self.motion == "lunge"
            or self._recovery is not None
            or self._stepping_gait
            or self._settle is not None
        )

    @property
    def recovering(self) -> bool:
        """True from a capture-step request until ``release_time`` after the last one."""
        return self._recovery is not None

    @property
    def attitude_estimate(self) -> tuple[float, float] | None:
        """The onboard (roll, pitch) estimate passed with the last step() / request_step()."""
        return self._attitude

    def request_step(
        self, dx: float, dy: float, attitude: tuple[float, float] | None = None
    ) -> None:
        """A step request (m, heading frame: x forward, y left), as the step action makes it.

        The configured executor carries it out: ``"capture"`` re-aims the gait's swing
        steps (from standing or kicking it starts stepping at once, see
        :class:`CaptureStepConfig`); ``"lunge"`` starts the paper's one-shot lunge, or
        re-aims its foot while it is in the air. Send it every period for as long as the
        step is wanted: a capture-step recovery ends ``release_time`` after the last one.
        ``attitude`` is the onboard (roll, pitch) estimate of this period (None: none), the
        same the period's :meth:`step` gets; the first step's leg depends on it.
        """
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"step request must be finite, got ({dx!r}, {dy!r})")
        self._attitude = attitude
        if self.step_executor == "lunge":
            if self.can_lunge:
                self.start_lunge(self.choose_lunge_leg(dy), dx, dy)
            elif self.motion == "lunge":
                self.retarget_lunge(dx, dy)
            return
        cfg = self.capture_config
        norm = math.hypot(dx, dy)
        if norm > cfg.max_offset:
            dx, dy = dx * cfg.max_offset / norm, dy * cfg.max_offset / norm
        if self._recovery is None and self.time < self._refractory_until:
            return
        walking = self.motion == "walk" and not self._stepping_gait and not self._settle
        if self._recovery is None and (self.motion in ("stand", "kick") or self._settle):
            self._start_stepping(dx, dy)
        if self._recovery is None:
            self._recovery = _Recovery(
                offset=(dx, dy),
                last_request=self.time,
                direction=_unit(dx, dy),
                walking=walking,
            )
        elif self._recovery.walking and self._recovery.landed < cfg.walk_steer_steps:
            rec = self._recovery
            rec.offset, rec.direction, rec.last_request = (dx, dy), _unit(dx, dy), self.time
        else:
            # Re-aim the length only, along the direction of the first request: the steps
            # themselves tilt the robot sideways, which must not steer them.
            rec = self._recovery
            ux, uy = rec.direction
            length = max(0.0, dx * ux + dy * uy)
            rec.offset = (length * ux, length * uy)
            rec.last_request = self.time

    def first_step_leg(self, dx: float, dy: float) -> str:
        """The leg that takes the first recovery step from standing for a request (dx, dy).

        The falling side is the request's when its sideways part exceeds ``min_lateral``,
        else the side the trunk rolls to (the onboard attitude estimate against its held
        posture). A request with a sideways part steps out with the leg on that side, the
        one the push loads (its step starts with a push-off, see :class:`CaptureStepConfig`;
        the other leg could only land on the capture point by crossing over), unless it is
        at least ``unloaded_leg_ratio`` times as long backward as sideways: stepping back
        with the loaded leg tips the robot over it, and the unloaded leg still reaches the
        capture point's sagittal line (stopped ``min_width`` short of crossing). A sagittal
        request steps with the unloaded leg, lifting the loaded one would drop the support
        under the capture point. With no lateral sign at all, the right leg (the paper's
        Fig. 5). During a kick the kicking leg steps: it is the unloaded one."""
        if self.motion == "kick":
            return self._kick_leg
        cfg = self.capture_config
        sideways = abs(dy) > cfg.min_lateral
        fall = 0.0  # > 0: falling to the left
        if sideways:
            fall = dy
        elif (err := self._attitude_error()) is not None:
            # roll > 0 lifts the left side: the robot falls to its right
            fall = -err[0]
        if fall == 0.0:
            return "right"
        falling_side = "left" if fall > 0 else "right"
        unloaded = "right" if falling_side == "left" else "left"
        if not sideways or -dx >= cfg.unloaded_leg_ratio * abs(dy):
            return unloaded
        return falling_side

    def _start_stepping(self, dx: float, dy: float) -> None:
        """Enter the gait from standing or a kick with a swing of :meth:`first_step_leg`,
        from where the feet are now, without a weight shift first."""
        cfg = self.walk_config
        leg = self.first_step_leg(dx, dy)
        # The falling-side leg carries the push's weight (never so in a kick: the kicking
        # leg is in the air): its first swing pushes off before it lifts.
        loaded = self.motion != "kick" and abs(dy) > self.capture_config.min_lateral
        loaded = loaded and (dy > 0) == (leg == "left")
        self._push_off_leg = leg if loaded and self.capture_config.push_off_depth > 0 else None
        ground = min(f.z for f in self._last_feet.values())
        spread = self._spread()
        self._settle = None
        for side in SIDES:
            f = self._last_feet[side]
            hx, hy, _ = self.legs[side].hip_tuple
            ny = hy + (spread if side == "left" else -spread)
            self._offsets[side] = [f.x - hx, f.y - ny, 0.0]
            self._lift_offsets[side] = list(self._offsets[side])
        # A foot already in the air (the kick) goes on from its height, not from the floor.
        lifted = min(max(self._last_feet[leg].z - ground, 0.0), cfg.foot_lift)
        s0 = math.acos(1.0 - 2.0 * lifted / cfg.foot_lift) / (2.0 * math.pi) if lifted else 0.0
        start = (0.0 if leg == "left" else 0.5) + s0 * cfg.swing_fraction
        # Just before ``start``: the next period's phase advance is the lift-off.
        self.phase = (start - 1e-9) % 1.0
        self._stepping_gait = True
        self.motion = "walk"
        self._walking_requested = False
        self._stop_countdown = 0.0
        self._target_command = [0.0, 0.0, 0.0]
        self.command = [0.0, 0.0, 0.0]

    def _track_attitude(self) -> None:
        """Running mean of the onboard attitude estimate while not stepping: the posture the
        motion holds, from which a recovery step's tilt is measured."""
        est = self._attitude
        if est is None:
            return
        if self._attitude_neutral is None:
            self._attitude_neutral = [est[0], est[1]]
        elif not self.stepping:
            a = self.dt / self.capture_config.level_time_constant
            n = self._attitude_neutral
            n[0] += a * (est[0] - n[0])
            n[1] += a * (est[1] - n[1])

    def _attitude_error(self) -> tuple[float, float] | None:
        """(roll, pitch) of the onboard estimate away from its held posture (its running
        mean); None before the first estimate."""
        est, n = self._attitude, self._attitude_neutral
        if est is None or n is None:
            return None
        return est[0] - n[0], est[1] - n[1]

    def _tilt(self) -> tuple[float, float] | None:
        """(roll, pitch) of the trunk away from its held posture, times ``level_gain`` and
        ``level_pitch_gain``."""
        cc = self.capture_config
        g_roll, g_pitch = cc.level_gain, cc.level_pitch_gain
        err = self._attitude_error()
        if err is None or g_roll == g_pitch == 0.0:
            return None
        return g_roll * err[0], g_pitch * err[1]

    def _update_recovery(self) -> None:
        rec, cfg = self._recovery, self.capture_config
        if rec is None:
            return
        quiet = self.time - rec.last_request >= cfg.release_time
        if not quiet and not (rec.landed >= cfg.max_steps):
            return
        self._recovery = None
        self._clamp_until = self.time + self.walk_config.period
        self._refractory_until = self.time + cfg.refractory_time

    @property
    def can_lunge(self) -> bool:
        """False while a lunge runs and during the refractory period after it."""
        return self._lunge is None and self.time >= self._refractory_until

    def choose_lunge_leg(self, dy: float, min_lateral: float = 0.01) -> str:
        """The leg that steps for a lateral offset ``dy`` (m): the one on that side; for a
        sagittal step the leg now swinging when walking, else the right one (the paper's
        Fig. 5: pushed backwards, the robot steps back with its right foot)."""
        if abs(dy) > min_lateral:
            return "left" if dy > 0 else "right"
        if self.motion == "walk":
            return "left" if self.phase < 0.5 else "right"
        return "right"

    def start_lunge(self, leg: str, dx: float, dy: float) -> tuple[float, float] | None:
        """Step ``leg`` by (dx, dy) m in the trunk's heading frame, then resume the motion.

        The offset is capped at ``max_offset`` and, if the IK cannot place the foot there, cut
        back along the same direction until it can. Returns the offset carried out, or None
        if a lunge is running or refractory (the request is ignored, not queued).
        """
        if leg not in SIDES:
            raise ValueError(f"lunge leg must be one of {SIDES}, got {leg!r}")
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"lunge offset must be finite, got ({dx!r}, {dy!r})")
        if not self.can_lunge:
            return None
        cfg = self.lunge_config
        if self.motion == "walk" and self._amplitude >= 0.5:
            return self._start_walking_lunge(dx, dy)
        stance = "right" if leg == "left" else "left"
        ground = min(f.z for f in self._last_feet.values())
        toward_stance = 1.0 if stance == "left" else -1.0
        # Both feet on the floor, shifted so the trunk sits over the stance foot.
        shifted = {
            side: dataclasses.replace(
                f, z=ground, pitch=0.0, roll=0.0, y=f.y - toward_stance * cfg.shift
            )
            for side, f in self._last_feet.items()
        }
        target, dx, dy = self._capped_target(shifted, leg, stance, dx, dy)
        neutral = self._stand_feet(self.walk_config.leg_height)
        # Where the foot goes back to: beside the stance foot, as in the stand posture.
        back = dataclasses.replace(
            shifted[stance],
            x=shifted[stance].x + neutral[leg].x - neutral[stance].x,
            y=shifted[stance].y + neutral[leg].y - neutral[stance].y,
        )
        resume = (self.motion, tuple(self._target_command), self._walking_requested)
        self._lunge = _Lunge(
            leg=leg,
            stance=stance,
            lift_from=dataclasses.replace(self._last_feet[leg]),
            stance_from=dataclasses.replace(self._last_feet[stance]),
            shifted=shifted,
            target=target,
            back=back,
            lean=self._last_lean,
            resume=resume,
            attitude0=self._attitude,
            direction=_unit(dx, dy),
            unshift_y=toward_stance * cfg.shift,
        )
        self.motion = "lunge"
        return dx, dy

    def _start_walking_lunge(self, dx: float, dy: float) -> tuple[float, float]:
        """While walking the gait already unloads one leg after the other, so the lunge is
        built into it (both legs step in turn: the requested leg does not matter): for
        ``walk_window`` s the gait walks at its command plus (dx, dy) / t_half (t_half: half
        a stance phase), which puts the footfalls in that window (dx, dy) from where the gait
        would put them and moves the stance foot under the trunk by as much; then the gait
        returns to its command without rate limit."""
        norm = math.hypot(dx, dy)
        cap = self.lunge_config.max_offset
        if norm > cap:
            dx, dy = dx * cap / norm, dy * cap / norm
        self._lunge = _WalkingLunge(offset=(dx, dy), direction=_unit(dx, dy))
        self.motion = "lunge"
        return dx, dy

    def retarget_lunge(self, dx: float, dy: float) -> tuple[float, float] | None:
        """Move the landing point of the running lunge while its foot is still in the air.

        A reflex re-plans the step as the fall develops (the push may still be acting when
        the lunge is triggered). Same cap as :meth:`start_lunge`; returns the offset now
        targeted, or None when no lunge foot is in the air (the request is then ignored).
        """
        if not (math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"lunge offset must be finite, got ({dx!r}, {dy!r})")
        lg, cfg = self._lunge, self.lunge_config
        if isinstance(lg, _WalkingLunge):
            if lg.t >= cfg.walk_window:
                return None
            ux, uy = lg.direction
            length = min(cfg.max_offset, max(0.0, dx * ux + dy * uy))
            lg.offset = (length * ux, length * uy)
            return lg.offset
        if lg is None or lg.t >= cfg.shift_time + 0.8 * cfg.swing_time:
            return None
        # Keep the direction chosen at the trigger (where the push sends the robot) and re-aim
        # only the length: the swing itself tilts the robot sideways, which must not steer
        # the step.
        ux, uy = lg.direction
        length = max(0.0, dx * ux + dy * uy)
        lg.target, dx, dy = self._capped_target(
            lg.shifted, lg.leg, lg.stance, length * ux, length * uy
        )
        return dx, dy

    def _capped_target(
        self, shifted: dict[str, FootTarget], leg: str, stance: str, dx: float, dy: float
    ) -> tuple[FootTarget, float, float]:
        """Landing pose for offset (dx, dy): capped at max_offset, then cut back along the
        same direction until the IK reaches it (0 offset if nothing is reachable)."""
        norm = math.hypot(dx, dy)
        cap = self.lunge_config.max_offset
        if norm > cap:
            dx, dy = dx * cap / norm, dy * cap / norm
        for _ in range(20):
            target = dataclasses.replace(shifted[leg], x=shifted[leg].x + dx, y=shifted[leg].y + dy)
            if self._reachable({leg: target, stance: shifted[stance]}, self._last_lean):
                return target, dx, dy
            dx, dy = 0.8 * dx, 0.8 * dy
        return dataclasses.replace(shifted[leg]), 0.0, 0.0

    def _reachable(self, feet: dict[str, FootTarget], lean: float) -> bool:
        try:
            self.ctrl_from_feet(feet, lean)
        except IKUnreachableError:
            return False
        return True

    @property
    def gait_amplitude(self) -> float:
        """0 standing, 1 walking at full sway and lift; in between during transitions."""
        return self._amplitude

    # ------------------------------------------------------------------ stepping
    def step(self, attitude: tuple[float, float] | None = None) -> np.ndarray:
        """Advance one control period and return the actuator targets (nu,).

        ``attitude``: the onboard (roll, pitch) estimate of this period (the robot's own IMU
        filter, never ground truth), or None: the step executors then keep the flying foot
        level with the trunk."""
        feet, lean, clamp = self.advance(attitude)
        return self.ctrl_from_feet(feet, lean, clamp=clamp)

    def advance(
        self, attitude: tuple[float, float] | None = None
    ) -> tuple[dict[str, FootTarget], float, bool]:
        """:meth:`step` up to the IK: advance one period and return its foot targets, lean
        and whether the IK may clamp (``step`` = ``ctrl_from_feet(*advance(attitude))``;
        the vector env runs the IK of all its robots at once, :class:`EngineRows`)."""
        self._attitude = attitude
        # The lunge's last (settle) step ends it, and after a walking lunge the gait needs a
        # cycle to bring the feet back: clamp those too.
        self._update_recovery()
        self._track_attitude()
        lunging = self.stepping or self.time < self._clamp_until
        if self.motion == "walk":
            feet, lean = self._walk_step()
        elif self.motion == "kick":
            feet, lean = self._kick_step()
        elif self.motion == "lunge":
            feet, lean = self._lunge_step()
        elif self._settle is not None:
            feet, lean = self._settle_feet(), 0.0
        else:
            feet, lean = self._stand_feet(self.walk_config.leg_height), 0.0
        self.time += self.dt
        self._last_feet, self._last_lean = feet, lean
        return feet, lean, lunging

    def ctrl_from_feet(
        self, feet: dict[str, FootTarget], lean: float = 0.0, clamp: bool = False
    ) -> np.ndarray:
        """Joint targets that place both feet; ``lean`` pitches the trunk forward (rad).

        ``clamp`` (the lunge): a pose beyond the leg's reach or ranges is clamped, and
        counted in ``ik_clamped_steps``, instead of raising mid-step.
        """
        # Python floats throughout: it runs every 10 ms and numpy's per-call overhead on
        # 3-vectors would cost more than the arithmetic.
        cl, sl = math.cos(lean), math.sin(lean)
        q: list[float] = []
        clamped_any = False
        for side in SIDES:
            geom = self.legs[side]
            sole, r_t = _leg_pose(geom, feet[side], cl, sl)
            q_leg, leg_clamped = solve_leg_ik_tuple(geom, sole, r_t, clamp=clamp)
            q.extend(q_leg)
            clamped_any = clamped_any or leg_clamped
        if clamped_any:
            self.ik_clamped_steps += 1
        self._ctrl[self._both_legs_act] = q
        return self._ctrl.copy()

    def _stand_feet(self, leg_height: float) -> dict[str, FootTarget]:
        feet = {}
        for side in SIDES:
            hip = self.legs[side].hip_point
            sign = 1.0 if side == "left" else -1.0
            feet[side] = FootTarget(hip[0], hip[1] + sign * self._spread(), hip[2] - leg_height)
        return feet

    def _settle_feet(self) -> dict[str, FootTarget]:
        """Standing after a recovery: the feet from where the steps put them back to the
        stand posture over ``settle_time`` (trunk-frame motion of both feet alike)."""
        assert self._settle is not None
        t0, offsets = self._settle
        s = smoothstep((self.time - t0) / self.capture_config.settle_time)
        feet = self._stand_feet(self.walk_config.leg_height)
        for side in SIDES:
            feet[side].x += offsets[side][0] * (1.0 - s)
            feet[side].y += offsets[side][1] * (1.0 - s)
        if s >= 1.0:
            self._settle = None
        return feet

    def _spread(self) -> float:
        return self.walk_config.foot_spread * self._amplitude

    def _walk_step(
        self, lunge_offset: tuple[float, float] | None = None
    ) -> tuple[dict[str, FootTarget], float]:
        """One period of the gait; ``lunge_offset`` (m): a walking lunge's extra step."""
        cfg = self.walk_config
        dt = self.dt
        # Rate-limit the command so feet never jump.
        cmd = self.command
        for k in range(3):
            lim = cfg.accel_limit[k] * dt
            cmd[k] += min(lim, max(-lim, self._target_command[k] - cmd[k]))
        # Gait amplitude: ramp in while walking is requested, out after the stop countdown.
        ramp = dt / (cfg.start_cycles * cfg.period)
        if self._walking_requested:
            self._amplitude = min(1.0, self._amplitude + ramp)
        elif cmd[0] == cmd[1] == cmd[2] == 0.0:
            if self._stop_countdown > 0.0:
                self._stop_countdown -= dt
            else:
                self._amplitude = max(0.0, self._amplitude - ramp)
        prev_phase = self.phase
        rec = self._recovery
        rate = self.capture_config.cadence if rec is not None else 1.0
        self.phase = (self.phase + dt * cfg.step_frequency * rate) % 1.0
        half_stance = 0.5 * (1.0 - cfg.swing_fraction) * cfg.period
        sweep = self.capture_config.sweep
        if rec is not None:
            lunge_offset = (rec.offset[0] * sweep[0], rec.offset[1] * sweep[1])
        if lunge_offset is not None:  # not rate-limited, and not kept in self.command
            cmd = [
                cmd[0] + lunge_offset[0] / half_stance,
                cmd[1] + lunge_offset[1] / half_stance,
                cmd[2],
            ]
        if self._stepping_gait and rec is None:
            # Recovered from standing: once no foot is in the air, stand where the feet are
            # and re-centre the trunk over them (both feet move alike: nothing slides).
            if all(
                (self.phase - (0.0 if side == "left" else 0.5)) % 1.0 >= cfg.swing_fraction
                for side in SIDES
            ):
                self._stepping_gait = False
                self._push_off_leg = None  # (its swing may land in this very period)
                self._settle = (self.time, {sd: list(o) for sd, o in self._offsets.items()})
                for side in SIDES:
                    self._offsets[side] = [0.0, 0.0, 0.0]
                self.motion = "stand"
                self.phase = 0.0
                return self._settle_feet(), 0.0
        if self._amplitude == 0.0 and not self._walking_requested and not self.stepping:
            if max(abs(v) for o in self._offsets.values() for v in o) < 1e-6:
                self.motion = "stand"
                self.phase = 0.0
                return self._stand_feet(cfg.leg_height), 0.0
        feet = {}
        swinging: list[str] = []
        sway = cfg.lateral_sway * self._amplitude * math.sin(2.0 * math.pi * self.phase)
        spread = self._spread()
        # Recovery steps lift the foot fully even from standing or in a start transition.
        lift_amp = 1.0 if rec is not None or self._stepping_gait else self._amplitude
        for side in SIDES:
            shift = 0.0 if side == "left" else 0.5
            leg_phase = (self.phase - shift) % 1.0
            prev_leg_phase = (prev_phase - shift) % 1.0
            o = self._offsets[side]  # x, y, yaw of the foot relative to its neutral place
            if leg_phase < cfg.swing_fraction:
                swinging.append(side)
                if prev_leg_phase >= cfg.swing_fraction or prev_leg_phase > leg_phase:
                    self._lift_offsets[side] = list(o)  # lift-off: remember where we left
                    self._swing_target[side] = None
                lift_o = self._lift_offsets[side]
                s = leg_phase / cfg.swing_fraction
                # Move horizontally while the foot is clear of the floor, not at lift-off/landing.
                margin = cfg.swing_ground_margin
                move = smoothstep((s - margin) / (1.0 - 2.0 * margin))
                # Land half a stance stride ahead of neutral, plus a recovery step's offset.
                target = [cmd[k] * half_stance for k in range(3)]
                if rec is not None and s <= self.capture_config.retarget_until:
                    rest = (rec.offset[0] * (1.0 - sweep[0]), rec.offset[1] * (1.0 - sweep[1]))
                    self._swing_target[side] = self._landing_offset(side, rest, spread, target[1])
                aim = self._swing_target[side]
                if aim is not None:
                    target[0] += aim[0]
                    target[1] += aim[1]
                for k in range(3):
                    o[k] = lift_o[k] + (target[k] - lift_o[k]) * move
                # (1 - cos) lifts and lands at zero vertical speed: no step in the knee's velocity.
                lift = cfg.foot_lift * lift_amp * 0.5 * (1.0 - math.cos(2.0 * math.pi * s))
                if side == self._push_off_leg:
                    lift -= self._push_off(s)
            else:
                if side == self._push_off_leg:
                    self._push_off_leg = None  # its one push-off swing has landed
                if rec is not None and prev_leg_phase < cfg.swing_fraction <= leg_phase:
                    rec.landed += 1  # a recovery step has touched down
                for k in range(3):  # stance feet move backwards at the body velocity
                    o[k] -= cmd[k] * dt
                lift = 0.0
            hx, hy, hz = self.legs[side].hip_tuple
            ny = hy + (spread if side == "left" else -spread)
            # The neutral place rotates with the foot's yaw, so a turning step pivots about the
            # trunk, not about the hip.
            c, s_ = math.cos(o[2]), math.sin(o[2])
            feet[side] = FootTarget(
                x=c * hx - s_ * ny + o[0],
                y=s_ * hx + c * ny + o[1] + sway,
                z=hz - cfg.leg_height + lift,
                yaw=o[2],
            )
            if rec is not None or self._stepping_gait:
                if lift > 0.0:
                    tilt = self._tilt()
                    if tilt is not None:
                        feet[side] = _untilt(feet[side], *tilt)
                else:  # on the floor (a push-off presses into it): the ankle strategy
                    feet[side].pitch += self._ankle_pitch()
        if rec is not None or self._stepping_gait:
            self._keep_feet_apart(feet, swinging)
        lean = (cfg.trunk_lean + cfg.lean_per_vx * cmd[0]) * self._amplitude
        if rec is not None and rec.walking:
            lean -= self._walk_hip_lean()
        return feet, lean

    def _ankle_pitch(self) -> float:
        """The ankle strategy of a recovery: rad of pitch added to a foot on the floor (in the
        trunk frame), ``ankle_gain`` times the trunk's pitch away from its held posture."""
        g = self.capture_config.ankle_gain
        err = self._attitude_error()
        if g == 0.0 or err is None:
            return 0.0
        return g * err[1]

    def _walk_hip_lean(self) -> float:
        """The hip strategy of a walking recovery: rad of trunk lean against the trunk's
        pitch away from its held posture (pitched back: bend forward at the hips), capped."""
        cc = self.capture_config
        err = self._attitude_error()
        if cc.walk_hip_gain == 0.0 or err is None:
            return 0.0
        lean = cc.walk_hip_gain * err[1]
        return max(-cc.max_walk_hip_lean, min(cc.max_walk_hip_lean, lean))

    def _push_off(self, s: float) -> float:
        """How far (m) the push-off lowers the foot target at swing fraction ``s``: a sine
        bump of ``push_off_depth`` over the first ``push_off_fraction`` of the swing (the
        target goes back up to the swing's lift from there on)."""
        cc = self.capture_config
        if s >= cc.push_off_fraction:
            return 0.0
        return cc.push_off_depth * math.sin(math.pi * s / cc.push_off_fraction)

    def _landing_offset(
        self, side: str, offset: tuple[float, float], spread: float, base_y: float
    ) -> tuple[float, float]:
        """A recovery step's offset for the swinging ``side`` (landing at ``base_y`` + its
        y without it), cut sideways so that its sole stays ``min_width`` from the other
        (stance) foot: the legs never cross."""
        dx, dy = offset
        other = "right" if side == "left" else "left"
        ny = {
            sd: self.legs[sd].hip_tuple[1] + (spread if sd == "left" else -spread) for sd in SIDES
        }
        gap = self.capture_config.min_width - (ny["left"] - ny["right"])
        other_y = self._offsets[other][1] - base_y
        if side == "left":
            dy = max(dy, other_y + gap)
        else:
            dy = min(dy, other_y - gap)
        return dx, dy

    def _keep_feet_apart(self, feet: dict[str, FootTarget], swinging: list[str]) -> None:
        """Recovery steps sweep the stance foot sideways too: whenever that brings the soles
        closer than ``min_width``, the swinging foot (both, half each, in double support)
        moves out, in its target and in the gait's offsets (legs never cross or collide)."""
        short = self.capture_config.min_width - (feet["left"].y - feet["right"].y)
        if short <= 0.0:
            return
        movers = swinging or list(SIDES)
        for side in movers:
            shift = short / len(movers) * (1.0 if side == "left" else -1.0)
            feet[side].y += shift
            self._offsets[side][1] += shift

    def _kick_step(self) -> tuple[dict[str, FootTarget], float]:
        cfg = self.kick_config
        self._kick_t += self.dt
        t = self._kick_t
        prev = np.zeros(5)
        values = prev
        for duration, *target in cfg.keyframes:
            target = np.asarray(target)
            if t <= duration:
                values = prev + (target - prev) * smoothstep(t / duration)
                break
            t -= duration
            prev = target
        else:
            self.motion = "stand"
            values = np.zeros(5)
        shift, x, lift, pitch, roll = values
        kick, support = self._kick_leg, ("right" if self._kick_leg == "left" else "left")
        toward_support = -1.0 if support == "right" else 1.0
        feet = self._stand_feet(cfg.leg_height)
        for side in SIDES:
            feet[side].y -= toward_support * shift  # feet move, so the trunk goes over support
        feet[kick].x += x
        feet[kick].z += lift
        feet[kick].pitch = pitch
        feet[support].roll = toward_support * roll
        return feet, 0.0

    def _lunge_step(self) -> tuple[dict[str, FootTarget], float]:
        cfg, lg = self.lunge_config, self._lunge
        assert lg is not None
        lg.t += self.dt
        t = lg.t
        if isinstance(lg, _WalkingLunge):
            feet, lean = self._walk_step(lg.offset)
            if t >= cfg.walk_window:
                self._lunge = None
                self._refractory_until = self.time + cfg.refractory_time
                # The offset feet walk back under the trunk in the next steps: clamp those.
                self._clamp_until = self.time + self.walk_config.period
                self.motion = "walk"
            return feet, lean
        if t <= cfg.shift_time:
            # Put both feet down and move the trunk over the stance foot (feet move the other
            # way in the trunk frame), unloading the leg that will step.
            s = smoothstep(t / cfg.shift_time)
            return {
                lg.leg: _lerp(lg.lift_from, lg.shifted[lg.leg], s),
                lg.stance: _lerp(lg.stance_from, lg.shifted[lg.stance], s),
            }, lg.lean
        t -= cfg.shift_time
        feet = {lg.stance: dataclasses.replace(lg.shifted[lg.stance])}
        if t <= cfg.swing_time:
            foot = _swing(lg.shifted[lg.leg], lg.target, t / cfg.swing_time, cfg.lift)
            # Keep the flying sole parallel to the floor as the trunk tilts, so it lands flat
            # instead of on an edge (from the onboard attitude estimate, if the env gives one).
            if self._attitude is not None and lg.attitude0 is not None:
                foot.roll = -(self._attitude[0] - lg.attitude0[0])
                foot.pitch = -(self._attitude[1] - lg.attitude0[1])
            lg.landed = foot
            feet[lg.leg] = foot
            return feet, lg.lean
        t -= cfg.swing_time
        if t <= cfg.hold_time:
            # Over the wide stance: the trunk moves to the middle of the two feet, then back
            # over the stance foot for the step back (both feet move alike: nothing slides).
            feet[lg.leg] = dataclasses.replace(lg.landed)
            u = t / cfg.hold_time
            s = smoothstep(u / 0.4) if u < 0.5 else smoothstep((1.0 - u) / 0.4)
            ddx = -0.5 * (lg.landed.x - lg.shifted[lg.leg].x) * s
            ddy = -0.5 * (lg.landed.y - lg.shifted[lg.leg].y) * s + lg.unshift_y * s
            for f in feet.values():
                f.x += ddx
                f.y += ddy
            return feet, self._hip_strategy(lg.lean)
        t -= cfg.hold_time
        if t <= cfg.return_time:
            feet[lg.leg] = _swing(lg.landed, lg.back, t / cfg.return_time, cfg.lift)
            return feet, self._hip_strategy(lg.lean)
        t -= cfg.return_time
        neutral = self._stand_feet(self.walk_config.leg_height)
        s = smoothstep(t / cfg.settle_time)
        # Both feet move together: the trunk re-centres over them, nothing slides.
        feet = {
            lg.stance: _lerp(lg.shifted[lg.stance], neutral[lg.stance], s),
            lg.leg: _lerp(lg.back, neutral[lg.leg], s),
        }
        if t >= cfg.settle_time:
            self._finish_lunge()
        return feet, lg.lean * (1.0 - s)

    def _hip_strategy(self, lean: float) -> float:
        """Trunk lean during the hold and the step back: bend at the hips against the trunk's
        tilt from the onboard estimate (pitched back: lean forward), moving the upper body's
        mass back over the feet. Without an estimate, the lean the lunge started with."""
        lg, cfg = self._lunge, self.lunge_config
        if self._attitude is None or lg is None or lg.attitude0 is None:
            return lean
        error = self._attitude[1] - lg.attitude0[1]
        return lean - max(-cfg.max_hip_lean, min(cfg.max_hip_lean, cfg.hip_gain * error))

    def _finish_lunge(self) -> None:
        lg = self._lunge
        assert lg is not None
        motion, command, walking = lg.resume
        self._lunge = None
        self._refractory_until = self.time + self.lunge_config.refractory_time
        self.motion = "stand"
        self.phase = 0.0
        self._amplitude = 0.0
        self.command = [0.0, 0.0, 0.0]
        for side in SIDES:
            self._offsets[side] = [0.0, 0.0, 0.0]
        if motion == "walk" and walking:
            self.start_walking(tuple(command))


@dataclass
class _Lunge:
    """A lunge in progress: the feet it starts from, goes through and returns to."""

    leg: str
    stance: str
    lift_from: FootTarget
    stance_from: FootTarget
    shifted: dict[str, FootTarget]
    target: FootTarget
    back: FootTarget
    lean: float
    resume: tuple
    attitude0: tuple[float, float] | None = None
    direction: tuple[float, float] = (0.0, 0.0)
    unshift_y: float = 0.0  # moves the feet back under a centred trunk
    landed: FootTarget | None = None
    t: float = 0.0


@dataclass
class _Recovery:
    """A capture-step recovery in progress: the latest requested offset (m) and when."""

    offset: tuple[float, float]
    last_request: float
    direction: tuple[float, float] = (0.0, 0.0)
    landed: int = 0  # recovery steps that have touched down
    walking: bool = False  # started while walking (not from standing or a kick)


@dataclass
class _WalkingLunge:
    """A lunge built into the walking gait: its extra step (m), its direction, its age (s)."""

    offset: tuple[float, float]
    direction: tuple[float, float]
    t: float = 0.0


def _unit(dx: float, dy: float) -> tuple[float, float]:
    n = math.hypot(dx, dy)
    return (dx / n, dy / n) if n > 0 else (0.0, 0.0)


def _untilt(f: FootTarget, roll: float, pitch: float) -> FootTarget:
    """``f`` given in the gravity-levelled frame, expressed in a trunk frame tilted by
    ``Ry(pitch) Rx(roll)`` from it (pitch > 0 nose down, roll > 0 left side up)."""
    r = euler_zyx(0.0, pitch, roll)  # trunk -> level; its transpose maps level -> trunk
    p = (f.x, f.y, f.z)
    x, y, z = (sum(r[i][k] * p[i] for i in range(3)) for k in range(3))
    rf = euler_zyx(f.yaw, f.pitch, f.roll)
    m = [[sum(r[i][j] * rf[i][k] for i in range(3)) for k in range(3)] for j in range(3)]
    return FootTarget(
        x,
        y,
        z,
        yaw=math.atan2(m[1][0], m[0][0]),
        pitch=-math.asin(max(-1.0, min(1.0, m[2][0]))),
        roll=math.atan2(m[2][1], m[2][2]),
    )


def _lerp(a: FootTarget, b: FootTarget, s: float) -> FootTarget:
    return FootTarget(
        a.x + (b.x - a.x) * s,
        a.y + (b.y - a.y) * s,
        a.z + (b.z - a.z) * s,
        a.yaw + (b.yaw - a.yaw) * s,
        a.pitch + (b.pitch - a.pitch) * s,
        a.roll + (b.roll - a.roll) * s,
    )


def _swing(a: FootTarget, b: FootTarget, s: float, lift: float) -> FootTarget:
    """Lift-move-place from ``a`` to ``b``: horizontal motion while the foot is clear."""
    f = _lerp(a, b, smoothstep((s - 0.1) / 0.8))
    f.z = (
        a.z
        + (b.z - a.z) * smoothstep(s)
        + lift * 0.5 * (1.0 - math.cos(2.0 * math.pi * min(s, 1.0)))
    )
    return f


def _leg_pose(
    geom: LegGeometry, f: FootTarget, cl: float, sl: float
) -> tuple[tuple[float, float, float], Mat3]:
    """A foot target as the IK's input: the sole in the hip frame and the foot rotation,
    both seen from the trunk pitched by the lean (``cl``, ``sl``: its cos and sin)."""
    hx, hy, hz = geom.hip_tuple
    # Ry(lean)^T applied to the sole position and to the foot rotation.
    sole = (cl * f.x - sl * f.z - hx, f.y - hy, sl * f.x + cl * f.z - hz)
    if f.yaw == 0.0 and f.pitch == 0.0 and f.roll == 0.0:  # the common case
        return sole, ((cl, 0.0, -sl), (0.0, 1.0, 0.0), (sl, 0.0, cl))
    r0, r1, r2 = euler_zyx(f.yaw, f.pitch, f.roll)
    return sole, (
        (cl * r0[0] - sl * r2[0], cl * r0[1] - sl * r2[1], cl * r0[2] - sl * r2[2]),
        r1,
        (sl * r0[0] + cl * r2[0], sl * r0[1] + cl * r2[1], sl * r0[2] + cl * r2[2]),
    )


_FOOT_FIELDS = operator.attrgetter("x", "y", "z", "yaw", "pitch", "roll")


class EngineRows:
    """:meth:`MotionEngine.ctrl_from_feet` of many engines at once (the native vector env's
    robots), bit for bit: each engine's targets, lean and clamp flag as it returned them
    from :meth:`MotionEngine.advance`, both legs of every engine through one
    :func:`solve_leg_ik_rows`, the foot poses as arrays (:func:`_leg_pose`'s operations; a
    rotated foot, rare, through :func:`_leg_pose` itself). A leg the scalar IK would refuse
    sends its engine through :meth:`MotionEngine.ctrl_from_feet`, which raises the same
    error.

    The engines' actuator-target buffers become the rows of one array here, so the IK's
    angles reach all of them in one assignment (each engine still reads and writes its
    own row); the engines must drive the same robot (one actuator layout).
    """

    def __init__(self, engines: Sequence[MotionEngine]) -> None:
        self.engines = list(engines)
        if not self.engines:
            raise ValueError("engines must hold at least one MotionEngine, got none")
        first = self.engines[0]
        for k, e in enumerate(self.engines):
            if e._ctrl.shape != first._ctrl.shape or not np.array_equal(
                e._both_legs_act, first._both_legs_act
            ):
                raise ValueError(
                    f"engines[{k}] drives another actuator layout than engines[0]; "
                    "EngineRows needs engines of one robot"
                )
        legs = [e.legs[side] for e in self.engines for side in SIDES]
        self._a = np.array([g.thigh for g in legs])
        self._b = np.array([g.shin for g in legs])
        self._h = np.array([g.sole_offset for g in legs])
        self._lower = np.array([g.lower for g in legs]).reshape(len(legs), 6)
        self._upper = np.array([g.upper for g in legs]).reshape(len(legs), 6)
        self._hip = np.array([g.hip_point for g in legs]).reshape(len(legs), 3)
        self._act = first._both_legs_act
        self._all = np.stack([e._ctrl for e in self.engines])
        for k, e in enumerate(self.engines):
            e._ctrl = self._all[k]

    def ctrl(
        self, rows: Sequence[int], targets: Sequence[tuple[dict[str, FootTarget], float, bool]]
    ) -> np.ndarray:
        """Actuator targets (len(rows), nu) of engines ``rows``, one ``advance`` result
        each (what ``engines[i].ctrl_from_feet(*targets[k])`` returns, row ``k``)."""
        m = len(rows)
        if m == 0:
            return np.empty((0, self._all.shape[1]))
        vals: list[float] = []
        leans: list[float] = []
        clamps: list[bool] = []
        pose_of = _FOOT_FIELDS
        for feet, lean, clamp in targets:
            for side in SIDES:
                vals.extend(pose_of(feet[side]))
            leans.append(lean)
            clamps.append(clamp)
        f = np.array(vals).reshape(2 * m, 6)
        rows_arr = np.asarray(rows)
        legs_of = np.repeat(2 * rows_arr, 2)
        legs_of[1::2] += 1
        cl = np.repeat(np.array(list(map(math.cos, leans))), 2)
        sl = np.repeat(np.array(list(map(math.sin, leans))), 2)
        hip = self._hip[legs_of]
        fx, fz = f[:, 0], f[:, 2]
        p = np.empty((2 * m, 3))
        p[:, 0] = cl * fx - sl * fz - hip[:, 0]
        p[:, 1] = f[:, 1] - hip[:, 1]
        p[:, 2] = sl * fx + cl * fz - hip[:, 2]
        r = np.zeros((2 * m, 9))  # Ry(lean)^T: the common case of an unrotated foot
        r[:, 0], r[:, 2], r[:, 4], r[:, 6], r[:, 8] = cl, -sl, 1.0, sl, cl
        rotated = np.flatnonzero((f[:, 3:] != 0.0).any(axis=1))
        for j in rotated.tolist():  # yaw, pitch or roll: _leg_pose's general case
            engine, side = self.engines[rows[j // 2]], SIDES[j % 2]
            sole, r_t = _leg_pose(
                engine.legs[side], targets[j // 2][0][side], cl[j].item(), sl[j].item()
            )
            p[j], r[j] = sole, [v for row in r_t for v in row]
        q, clamped, failed = solve_leg_ik_rows(
            self._a[legs_of],
            self._b[legs_of],
            self._h[legs_of],
            self._lower[legs_of],
            self._upper[legs_of],
            p,
            r,
            np.repeat(np.array(clamps, dtype=bool), 2),
        )
        failed_any = failed[0::2] | failed[1::2]
        ok = ~failed_any
        self._all[rows_arr[ok, None], self._act] = q.reshape(m, 12)[ok]
        out = self._all[rows_arr]
        for k in np.flatnonzero(clamped[0::2] | clamped[1::2]).tolist():
            self.engines[rows[k]].ik_clamped_steps += 1
        for k in np.flatnonzero(failed_any).tolist():  # the scalar IK raises (or copes)
            feet, lean, clamp = targets[k]
            out[k] = self.engines[rows[k]].ctrl_from_feet(feet, lean, clamp=clamp)
        return out
