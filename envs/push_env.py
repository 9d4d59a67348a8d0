"""The Gymnasium environment: a humanoid (kid-size by default) that stands, walks or kicks while
it is pushed."""

from __future__ import annotations

import copy
import math
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from pushbench.envs import validation
from pushbench.envs.disturbances.events import DomainRandomization, RandomPushes
from pushbench.envs.disturbances.manager import (
    DisturbanceManager,
    add_projectile,
    check_random_horizon,
    draw_schedule,
)
from pushbench.envs.domain_randomization import DomainRandomizer
from pushbench.envs.env_arguments import (
    ACTION_MODES,
    IMU_FILTERS,
    MAX_STEP_OFFSET,
    OBS_MODES,
    RENDER_MODES,
    EnvArguments,
    check_env_arguments,
)
from pushbench.envs.episode_options import EpisodeOptions
from pushbench.envs.rewards import MAX_REWARD_WEIGHT, REWARD_TERMS
from pushbench.envs.robot.falls import FallCriteria, add_ground_contact_sensors
from pushbench.envs.robot.motion_config import (
    CONTROL_DT,
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.motion_reach import check_lunge_phases, check_motion_reachable
from pushbench.envs.robot.simulation import HumanoidSim, ResetNoise
from pushbench.envs.robot.spec import RobotSpec
from pushbench.envs.robot.step_controller import StepController
from pushbench.envs.robots import DEFAULT_ROBOT, Robot
from pushbench.envs.sensing.imu import ImuParams
from pushbench.envs.step_phases import SensorChain, StepPhases

__all__ = [  # the argument choices and limits, re-exported from where they live
    "ACTION_MODES",
    "IMU_FILTERS",
    "MAX_REWARD_WEIGHT",
    "MAX_STEP_OFFSET",
    "OBS_MODES",
    "RENDER_MODES",
    "REWARD_TERMS",
    "PushRecoveryEnv",
    "build_env_model",
]


class PushRecoveryEnv(gym.Env):
    """Push recovery for a humanoid (Radkhah et al., CLAWAR 2010).

    ## Description

    A humanoid (``robot``: the 0.56 m, 3.7 kg kid-size one with 20 position servos by
    default, or the 0.95 m, 8.5 kg teen-size one with 22) runs an open-loop motion (``stand``,
    ``walk`` or ``kick``) from pushbench's motion engine while it is pushed, hit by a ball or
    its IMU fails. The policy sees what the paper's robot sees: a hip IMU (2-axis gyro and
    accelerometer, 10-bit ADC counts every 10 ms) filtered by the paper's fixed-point Kalman
    filter, plus the gait phase and the motion command; it answers with a step request (the
    paper's lunge) or with joint offsets on top of the motion.

    ``env.phases`` (:class:`~pushbench.envs.step_phases.StepPhases`) is the control period in
    its phases, with the state they carry (the IMU chain ``phases.sensors``, the fall
    record): ``step`` runs ``phases.begin``, ``phases.physics`` and ``phases.end``, and the
    native vector env runs the same phases per robot.

    ## Action space

    | action_mode | shape | index | meaning | range | unit after scaling |
    |---|---|---|---|---|---|
    | step | (3,) | 0 | trigger: > 0 requests a recovery step (send it every period) | [-1, 1] | - |
    | step | (3,) | 1 | step offset forward (x, heading frame) / max_step_offset | [-1, 1] | m |
    | step | (3,) | 2 | step offset left (y, heading frame) / max_step_offset | [-1, 1] | m |
    | joint_residual | (20,) | 0-19 | actuator target offset / residual_scale | [-1, 1] | rad |

    (Joint counts are the kid-size robot's 20; the teen-size one has 22.)

    In ``joint_residual`` mode the offset target goes to the servo, which (like a real one)
    holds it within its joint range: MuJoCo clamps ``ctrl`` to ``ctrlrange``.

    In ``step`` mode the motion engine carries the request out, as ``step_executor`` says:
    ``"capture"`` (default, ``CaptureStepConfig``) or ``"lunge"`` (the paper's literal
    one-shot lunge, ``LungeConfig``). Capture steps are the gait's own swing steps: they
    land the offset from where the gait puts them, and the stance foot sweeps it too, for as
    long as requests come (the recovery ends ``release_time`` after the last one); from
    standing or a kick the stepping starts at once with the leg on the offset's side. The
    lunge, from standing or a kick, shifts the weight, lifts, moves and places the foot,
    holds, steps back and resumes the motion; while walking it is a velocity burst of
    ``walk_window``; a request while its foot is in the air re-aims it.

    ``pushbench bench-lunge --executor ...`` measures what either executor can do with a
    perfectly timed trigger.

    ## Observation space

    ``env.unwrapped.observation_structure`` gives the layout; float32, unbounded.

    | obs_mode | name | size | meaning | unit |
    |---|---|---|---|---|
    | minimal | roll | 1 | filtered trunk roll | rad |
    | minimal | pitch | 1 | filtered trunk pitch | rad |
    | minimal | roll_rate | 1 | filtered roll rate | rad/s |
    | minimal | pitch_rate | 1 | filtered pitch rate | rad/s |
    | minimal | gait_phase | 2 | sin and cos of 2π·phase (0 when not walking) | - |
    | minimal | command | 3 | walking command (vx, vy, yaw rate) being followed | m/s, rad/s |
    | minimal | lunge_active | 1 | 1 while a recovery step or lunge runs, else 0 | - |
    | proprio | joint_pos | 20 | actuated joint angles (spec order) | rad |
    | proprio | joint_vel | 20 | actuated joint velocities | rad/s |

    ``imu_filter`` picks how the IMU counts become ``roll`` ... ``pitch_rate``:
    ``fixed_point`` (the paper's integer filter, default), ``fixed_point_bias`` (the same
    integer arithmetic with a gyro-bias state per axis), ``float`` (float64 Kalman filter
    with exact arcsin), ``none`` (accelerometer angle and raw gyro rate, unfiltered).

    ## Rewards

    The reward is the sum of the terms in ``info`` (costs are negative):

    | term | value |
    |---|---|
    | reward_alive | ``alive_reward`` per step while up (0 on the falling step) |
    | reward_upright | ``-upright_weight * (true_roll² + true_pitch²)`` (rad²) |
    | reward_effort | ``-effort_weight * mean(action²)`` |
    | reward_fall | ``-fall_penalty`` on the step the robot falls (or the physics diverges) |
    | reward_step | ``-step_cost`` per period of a step request before any disturbance (step mode) |

    ``reward_step`` charges the requests nothing has asked for: in an undisturbed episode and
    before the episode's first push, collision or sensor fault starts (the window the
    benchmark's "lunges per minute undisturbed" counts), so an agent is not paid for useless
    steps; once something has pushed the robot stepping is free. ``info["is_success"]`` is
    True while the robot has neither fallen nor diverged (on the last step: survived), the
    key SB3's Monitor and EvalCallback read as the success rate.

    ## Episode end

    | condition | kind |
    |---|---|
    | trunk tilt beyond ``FallCriteria.max_tilt`` (50°) | terminated (fall) |
    | trunk origin below ``FallCriteria.min_trunk_height`` (0.18 m) | terminated (fall) |
    | a robot geom other than a foot touches the floor | terminated (fall) |
    | the physics diverges (NaN, MuJoCo warning) | terminated, ``info["physics_diverged"]`` |
    | ``max_episode_steps`` reached (registration) | truncated |

    ## Arguments

    Every argument is checked when the env is made: a wrong type raises ``TypeError``, a
    value outside what the meaning column allows ``ValueError``, each naming the argument
    (and the config field), the value and what is allowed. Numbers must be real and finite;
    configs must be instances of their class (fields checked against their annotations).
    The motion's foot targets (standing, and the walk at ``command`` through its start and
    two cycles, or the whole kick) are run through the leg IK once, so a gait the legs cannot
    reach or whose joints leave their ranges is refused here, not mid-episode. ``command``
    must lie in the walk_config's ranges. The random schedule is drawn whole at reset, so
    ``episode_horizon_s`` may hold at most 1000 events: ``episode_horizon_s <= first_after +
    1000 * interval[0]`` of the RandomPushes (2001 s for the default one).

    | argument | default | meaning |
    |---|---|---|
    | motion | "walk" | "stand", "walk" or "kick" |
    | command | (0.1, 0.0, 0.0) | walking command (vx m/s, vy m/s, yaw rate rad/s) |
    | kick_leg | "left" | leg of the kick motion |
    | imu_filter | "fixed_point" | "fixed_point", "fixed_point_bias", "float" or "none" |
    | obs_mode | "minimal" | "minimal" or "proprio" |
    | action_mode | "step" | "step" or "joint_residual" |
    | disturbances | "train" | "train" (TRAIN_PUSHES), "boundary" (BOUNDARY_PUSHES), \
"random" (RandomPushes()), "none", events |
    | domain_randomization | None | a DomainRandomization to draw model parameters at reset |
    | imu_params | None | ImuParams of the simulated sensor (None: defaults; adc_bits <= 24) |
    | reset_noise | None | ResetNoise on the home posture (None: defaults; <= 0.5 rad, 10 rad/s) |
    | fall_criteria | None | FallCriteria (None: the robot's) |
    | max_step_offset | None | m in (0, 1] at action ±1 (step mode; None: the robot's, kid 0.1) |
    | residual_scale | 0.15 | rad in (0, π], joint offset at action ±1 (joint_residual mode) |
    | alive_reward | 1.0 | per step, in [0, 1e6] |
    | upright_weight | 1.0 | per rad², in [0, 1e6] |
    | effort_weight | 0.01 | per mean squared action, in [0, 1e6] |
    | fall_penalty | 10.0 | on falling, in [0, 1e6] |
    | step_cost | 0.0 | per period of an unprovoked step request (step mode), in [0, 1e6] |
    | episode_horizon_s | 10.0 | s > 0 of random schedule drawn at reset (≥ time limit; see above) |
    | render_mode | None | "rgb_array" or "human" (None: the model has no textures) |
    | width, height | 640, 480 | rendered image size (px), integers in [16, 4096] |
    | robot | "kidsize" | registered robot name (envs.robots), its Robot entry or RobotSpec |
    | walk_config | None | WalkConfig of the walk (None: the robot's; start transition ≤ 30 s) |
    | kick_config | None | KickConfig of the kick (None: the robot's; kick ≤ 30 s) |
    | lunge_config | None | LungeConfig of the lunge executor (None: the robot's) |
    | step_executor | "capture" | "capture" (capture steps) or "lunge" (the paper's lunge) |
    | capture_config | None | CaptureStepConfig of the capture-step executor (None: the robot's) |

    ## Reset options

    ``reset(seed=..., options=...)`` may change one episode; the next reset without options
    is the env's own again. The values are checked as the arguments of the same name are
    (the command's walk through the leg IK too, once per command); any other key is refused.

    | key | value |
    |---|---|
    | command | this episode's walking command (vx, vy, yaw rate); ``motion="walk"`` only |
    | disturbances | this episode's disturbances, any value the argument takes |

    ## Version history

    | version | change |
    |---|---|
    | v1, pushbench 0.8 | frozen: ``-v0`` of 0.7 bit for bit; a change to dynamics, defaults, \
observation, action or reward registers ``-v2`` |
    | v0, pushbench 0.1–0.7 | unstable: behaviour changed under the same id; now an alias \
of ``-v1`` that warns (``UnstableEnvIdWarning``) |
    | v0, pushbench 0.2 | capture steps by default (0.1: ``step_executor="lunge"``), IMU changes |
    | v0, pushbench 0.3 | default pushes ``"train"``, ``step_cost``; first step: unloaded leg |
    | v0, pushbench 0.4 | a sideways first step: the loaded leg, after a push-off; attitude lead |
    | v0, pushbench 0.5–0.7 | the capture step's levelling, the ankle strategy (CHANGELOG.md) |
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": list(RENDER_MODES),
        "render_fps": round(1.0 / CONTROL_DT),
    }

    def __init__(
        self,
        motion: str = "walk",
        command: Sequence[float] = (0.1, 0.0, 0.0),
        kick_leg: str = "left",
        imu_filter: str = "fixed_point",
        obs_mode: str = "minimal",
        action_mode: str = "step",
        disturbances: str | RandomPushes | Sequence[Any] = "train",
        domain_randomization: DomainRandomization | None = None,
        imu_params: ImuParams | None = None,
        reset_noise: ResetNoise | None = None,
        fall_criteria: FallCriteria | None = None,
        max_step_offset: float | None = None,
        residual_scale: float = 0.15,
        alive_reward: float = 1.0,
        upright_weight: float = 1.0,
        effort_weight: float = 0.01,
        fall_penalty: float = 10.0,
        step_cost: float = 0.0,
        episode_horizon_s: float = 10.0,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        robot: str | RobotSpec = DEFAULT_ROBOT,
        walk_config: WalkConfig | None = None,
        kick_config: KickConfig | None = None,
        lunge_config: LungeConfig | None = None,
        step_executor: str = "capture",
        capture_config: CaptureStepConfig | None = None,
    ) -> None:
        # Every argument is checked first (envs/env_arguments.py), so that a bad one fails
        # at make and never inside reset or step.
        args = check_env_arguments(
            motion=motion, command=command, kick_leg=kick_leg, imu_filter=imu_filter,
            obs_mode=obs_mode, action_mode=action_mode, disturbances=disturbances,
            domain_randomization=domain_randomization, imu_params=imu_params,
            reset_noise=reset_noise, fall_criteria=fall_criteria,
            max_step_offset=max_step_offset, residual_scale=residual_scale,
            alive_reward=alive_reward, upright_weight=upright_weight,
            effort_weight=effort_weight, fall_penalty=fall_penalty, step_cost=step_cost,
            episode_horizon_s=episode_horizon_s, render_mode=render_mode, width=width,
            height=height, robot=robot, walk_config=walk_config, kick_config=kick_config,
            lunge_config=lunge_config, step_executor=step_executor,
            capture_config=capture_config,
        )  # fmt: skip
        self._args = args
        self._robot = args.robot
        self._motion = args.motion
        self._command = args.command
        self.render_mode = args.render_mode
        self._build_sim(args)
        self._build_phases(args)
        self._renderer = None

    def _build_sim(self, args: EnvArguments) -> None:
        """The simulation, checked against the motion (leg IK) and the lunge's phases."""
        with validation.argument("robot"):
            # An env made to never render carries no textures (5 MB less per env).
            model = build_env_model(args.robot.spec, textures=args.render_mode is not None)
            self.sim = HumanoidSim(
                args.robot,
                walk=args.walk_config,
                kick=args.kick_config,
                falls=args.fall_criteria,
                lunge=args.lunge_config,
                model=model,
                capture=args.capture_config,
                step_executor=args.step_executor,
            )
        engine, motion, kick_leg = self.sim.engine, args.motion, args.kick_leg
        check_motion_reachable(engine, motion, args.command, kick_leg)
        self._episodes = EpisodeOptions(
            motion=motion,
            command=args.command,
            schedule=args.schedule,
            walk_config=engine.walk_config,
            check_reachable=lambda c: check_motion_reachable(engine, motion, c, kick_leg),
            check_horizon=lambda pushes: check_random_horizon(pushes, args.episode_horizon_s),
        )
        check_lunge_phases(args.lunge_config, self.sim.control_dt)
        self.model, self.data = self.sim.model, self.sim.data

    def _build_phases(self, args: EnvArguments) -> None:
        """The step phases (sensor chain, disturbances, step controller) and the spaces."""
        robot = args.robot.spec
        steps = StepController(self.sim.engine, args.max_step_offset)
        sensors = SensorChain(
            self.model, self.data, robot, args.imu_params, args.imu_filter, self.sim.control_dt
        )
        self.disturbances = DisturbanceManager(
            self.model, self.data, robot, CONTROL_DT, imu=sensors.board
        )
        with validation.argument("robot"):  # its trunk and feet, not the kid-size names
            self._randomizer = DomainRandomizer.from_spec(self.model, robot)
        joints = robot.all_joints()
        structure: OrderedDict[str, int] = OrderedDict(
            roll=1, pitch=1, roll_rate=1, pitch_rate=1, gait_phase=2, command=3, lunge_active=1
        )
        if args.obs_mode == "proprio":
            structure["joint_pos"] = len(joints)
            structure["joint_vel"] = len(joints)
        self.observation_structure = structure
        n_obs = sum(structure.values())
        self.observation_space = spaces.Box(-np.inf, np.inf, (n_obs,), np.float32)
        n_act = 3 if args.action_mode == "step" else self.model.nu
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        self.phases = StepPhases(
            self.sim, steps, self.disturbances, sensors,
            action_mode=args.action_mode, obs_mode=args.obs_mode,
            residual_scale=args.residual_scale, weights=args.weights,
            joint_ids=[self.model.joint(j).id for j in joints], obs_size=n_obs,
        )  # fmt: skip

    @property
    def action_mode(self) -> str:
        return self._args.action_mode

    @property
    def robot(self) -> str:
        """The registered name of the robot the env simulates."""
        return self._robot.name

    @property
    def robot_entry(self) -> Robot:
        """The :class:`~pushbench.envs.robots.Robot` the env simulates (given as a name, a
        spec or the entry itself): what a policy needs of an unregistered robot."""
        return self._robot

    @property
    def max_step_offset(self) -> float:
        """m of step offset at action +-1 (``step`` mode)."""
        return self._args.max_step_offset

    @property
    def step_executor(self) -> str:
        """How a step request is carried out: ``"capture"`` or the paper's ``"lunge"``."""
        return self.sim.engine.step_executor

    @property
    def residual_scale(self) -> float:
        """rad of joint offset at action +-1 (``joint_residual`` mode)."""
        return self._args.residual_scale

    @property
    def control_dt(self) -> float:
        return self.sim.control_dt

    @property
    def motion(self) -> str:
        """The motion the env runs (configuration; the engine's current one is in info)."""
        return self._motion

    @property
    def command(self) -> tuple[float, float, float]:
        return self._command

    @property
    def kick_leg(self) -> str:
        return self._args.kick_leg

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        command, schedule = self._episodes.episode(options)  # before any state changes
        super().reset(seed=seed)
        self._command = command
        rng = self.np_random
        args, phases = self._args, self.phases
        # Independent streams for each consumer, all drawn from the episode's seed.
        child = rng.spawn(4)
        action_latency, sensor_latency = self._randomizer.apply(child[0], args.domain_randomization)
        self.sim.reset(
            child[1],
            motion=self._motion,
            command=command,
            kick_leg=args.kick_leg,
            noise=args.reset_noise,
        )
        phases.sensors.start(child[2])
        if isinstance(schedule, RandomPushes):
            events = draw_schedule(
                schedule, args.episode_horizon_s, child[3], walking=self._motion == "walk"
            )
        else:
            events = list(schedule)
        self.disturbances.reset(events)
        phases.reset(action_latency, sensor_latency)
        sample = phases.sensors.sense()
        info = phases.info(sample, False, self.disturbances.events_so_far(), None)
        return phases.observation(sample), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control period: ``phases.begin``, ``phases.physics``, ``phases.end``
        (envs/step_phases.py; the native vector env runs the same phases per robot)."""
        values = self._check_action(action)
        self.phases.begin(values)
        diverged = self.phases.physics()
        obs, reward, terminated, info = self.phases.end(values, diverged)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    def _check_action(self, action: Any) -> list[float]:
        """The action as Python floats, or a ValueError naming what is wrong with it."""
        try:
            arr = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):  # a string, a dict, complex numbers, a ragged list
            raise validation.ArgumentTypeError(
                f"action must be an array of {self.action_space.shape} real numbers in [-1, 1], "
                f"got {validation.describe(action)}"
            ) from None
        if arr.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {arr.shape}")
        values = arr.tolist()
        for v in values:
            if not math.isfinite(v):
                raise ValueError(f"action must be finite, got {values!r}")
            if abs(v) > 1.0 + 1e-6:
                raise ValueError(f"action must lie in [-1, 1] (the action space), got {values!r}")
        return values

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to make")
            return None
        if self._renderer is None:
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            self._renderer = MujocoRenderer(
                self.model,
                self.data,
                width=self._args.width,
                height=self._args.height,
                camera_id=self.model.camera(self._robot.tracking_camera).id,
            )
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def build_env_model(robot: RobotSpec, textures: bool = True) -> mujoco.MjModel:
    """The robot's scene plus the collision ball and the fall-check contact sensors.

    Compiled once per robot spec and process, then copied (``mj_copyModel``: the same
    arrays, so the same physics bit for bit): compiling costs ~150 ms, a copy about a tenth
    of that, which is what lets a vector env build hundreds of robots. Each env gets its own copy
    because disturbances and domain randomization write into their model.

    ``textures=False`` leaves the scene's textures out (the skybox and the floor's checker:
    about 5 MB of texture data per copy, most of a copy's memory). Only what is drawn
    changes: every array the physics reads is the same (``tests/test_env.py`` checks it), so
    an env that never renders gets the same episodes from it.
    """
    # The spec is a frozen dataclass of plain values (not hashable: it holds dicts), so its
    # repr names it completely.
    key = (repr(robot), textures)
    template = _MODEL_TEMPLATES.get(key)
    if template is None:
        spec = mujoco.MjSpec.from_file(str(robot.scene_xml))
        add_projectile(spec)
        add_ground_contact_sensors(spec, robot)
        if not textures:
            for texture in list(spec.textures):
                spec.delete(texture)
            for material in spec.materials:
                material.textures = [""] * len(material.textures)
        template = spec.compile()
        robot.validate_against(template)
        _MODEL_TEMPLATES[key] = template
    return copy.copy(template)


_MODEL_TEMPLATES: dict[tuple[str, bool], mujoco.MjModel] = {}
