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

import math

import mujoco
import numpy as np

from pushbench.envs.robot.attitude_reference import attitude_error, track_held_posture
from pushbench.envs.robot.capture_step import CaptureStepExecutor, Recovery
from pushbench.envs.robot.foot_target import FootTarget, smoothstep
from pushbench.envs.robot.leg_ik import LegGeometry, solve_leg_ik_tuple
from pushbench.envs.robot.leg_pose import leg_pose
from pushbench.envs.robot.levelling import untilt as _untilt  # noqa: F401  (tests import it here)
from pushbench.envs.robot.lunge import Lunge, LungeExecutor, WalkingLunge
from pushbench.envs.robot.motion_config import (
    CONTROL_DT,
    STEP_EXECUTORS,
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.open_loop_gait import KICK_LEGS, MOTIONS, OpenLoopGait
from pushbench.envs.robot.spec import SIDES, RobotSpec, actuator_for_joint

__all__ = ["KICK_LEGS", "MOTIONS", "FootTarget", "MotionEngine", "smoothstep"]


class MotionEngine(CaptureStepExecutor, LungeExecutor, OpenLoopGait):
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

    The engine holds the state and the configs; its parts are modules of their own: the
    open-loop gait (:class:`~pushbench.envs.robot.open_loop_gait.OpenLoopGait`), the two
    step executors (:class:`~pushbench.envs.robot.capture_step.CaptureStepExecutor`,
    :class:`~pushbench.envs.robot.lunge.LungeExecutor`) and the balance strategies they
    use (``levelling``, ``ankle_strategy``, ``hip_strategy``). A config left None is its
    class default: the env hands down its robot's (``Robot.walk`` etc.).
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
        # A config left None is its class default; the engine never looks a robot up: the
        # caller that resolved the robot hands its configs down.
        self.walk_config = walk or WalkConfig()
        self.kick_config = kick or KickConfig()
        self.lunge_config = lunge or LungeConfig()
        self.capture_config = capture or CaptureStepConfig()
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
        self._lunge: Lunge | WalkingLunge | None = None
        self._refractory_until = -1.0
        self._clamp_until = -1.0
        self._recovery: Recovery | None = None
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
        self._request_capture_step(dx, dy)

    def _track_attitude(self) -> None:
        """Running mean of the onboard attitude estimate while not stepping: the posture the
        motion holds, from which a recovery step's tilt is measured."""
        self._attitude_neutral = track_held_posture(
            self._attitude_neutral,
            self._attitude,
            self.stepping,
            self.dt,
            self.capture_config.level_time_constant,
        )

    def _attitude_error(self) -> tuple[float, float] | None:
        """(roll, pitch) of the onboard estimate away from its held posture (its running
        mean); None before the first estimate."""
        return attitude_error(self._attitude, self._attitude_neutral)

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
        the vector env runs the IK of all its robots at once,
        :class:`~pushbench.envs.engine_rows.EngineRows`)."""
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
            sole, r_t = leg_pose(geom, feet[side], cl, sl)
            q_leg, leg_clamped = solve_leg_ik_tuple(geom, sole, r_t, clamp=clamp)
            q.extend(q_leg)
            clamped_any = clamped_any or leg_clamped
        if clamped_any:
            self.ik_clamped_steps += 1
        self._ctrl[self._both_legs_act] = q
        return self._ctrl.copy()
