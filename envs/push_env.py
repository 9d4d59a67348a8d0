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
from pushbench.envs.disturbances.events import (
    DomainRandomization,
    RandomPushes,
)
from pushbench.envs.disturbances.manager import (
    DisturbanceManager,
    add_projectile,
    check_random_horizon,
    draw_schedule,
)
from pushbench.envs.domain_randomization import DomainRandomizer, LatencyBuffer
from pushbench.envs.episode_options import (
    EpisodeOptions,
    checked_command,
    parse_disturbances,
)
from pushbench.envs.robot.falls import FallCriteria, add_ground_contact_sensors
from pushbench.envs.robot.motion_config import (
    CONTROL_DT,
    STEP_EXECUTORS,
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.motion_engine import KICK_LEGS, MOTIONS
from pushbench.envs.robot.motion_reach import check_lunge_phases, check_motion_reachable
from pushbench.envs.robot.simulation import HumanoidSim, ResetNoise
from pushbench.envs.robot.spec import RobotSpec
from pushbench.envs.robot.step_controller import StepController
from pushbench.envs.robots import DEFAULT_ROBOT, Robot, resolve_robot
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter
from pushbench.envs.sensing.fixed_point_filter import AttitudeFilter, FixedPointKalmanFilter
from pushbench.envs.sensing.imu import ImuModel, ImuParams, MujocoImuReader, attitude_from_site
from pushbench.envs.sensing.reference_filters import AccelerometerEstimator, FloatKalmanFilter

_INTEGER_FILTERS = ("fixed_point", "fixed_point_bias")  # these filters offer update_one
IMU_FILTERS: tuple[str, ...] = ("fixed_point", "fixed_point_bias", "float", "none")
OBS_MODES: tuple[str, ...] = ("minimal", "proprio")
ACTION_MODES: tuple[str, ...] = ("step", "joint_residual")
RENDER_MODES: tuple[str, ...] = ("rgb_array", "human")
REWARD_TERMS: tuple[str, ...] = (
    "reward_alive",
    "reward_upright",
    "reward_effort",
    "reward_fall",
    "reward_step",
)
MAX_STEP_OFFSET = 1.0  # m: four times the leg's reach; LungeConfig.max_offset caps it anyway
MAX_REWARD_WEIGHT = 1e6  # keeps every reward term finite (tilt^2 <= pi^2, effort <= 1)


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
        # Every argument is checked here, by name (envs/validation.py), so that a bad one
        # fails at make and never inside reset or step.
        entry: Robot = resolve_robot(robot, "robot")  # its defaults fill the Nones below
        robot = entry.spec
        if max_step_offset is None:
            max_step_offset = entry.max_step_offset
        motion = validation.choice("motion", motion, MOTIONS)
        kick_leg = validation.choice("kick_leg", kick_leg, KICK_LEGS)
        imu_filter = validation.choice("imu_filter", imu_filter, IMU_FILTERS)
        obs_mode = validation.choice("obs_mode", obs_mode, OBS_MODES)
        action_mode = validation.choice("action_mode", action_mode, ACTION_MODES)
        step_executor = validation.choice("step_executor", step_executor, STEP_EXECUTORS)
        if render_mode is not None:
            validation.choice("render_mode", render_mode, RENDER_MODES)
        max_step_offset = validation.real(
            "max_step_offset", max_step_offset, 0.0, MAX_STEP_OFFSET, low_open=True, unit="m"
        )
        residual_scale = validation.real(
            "residual_scale", residual_scale, 0.0, math.pi, low_open=True, unit="rad"
        )
        episode_horizon_s = validation.real(
            "episode_horizon_s", episode_horizon_s, 0.0, low_open=True, unit="s"
        )
        weights = {
            name: validation.real(name, value, 0.0, MAX_REWARD_WEIGHT)
            for name, value in (
                ("alive_reward", alive_reward),
                ("upright_weight", upright_weight),
                ("effort_weight", effort_weight),
                ("fall_penalty", fall_penalty),
                ("step_cost", step_cost),
            )
        }
        width = validation.integer("width", width, 16, 4096, unit="px")
        height = validation.integer("height", height, 16, 4096, unit="px")
        walk_config = validation.config(
            "walk_config", entry.walk if walk_config is None else walk_config, WalkConfig
        )
        kick_config = validation.config(
            "kick_config", entry.kick if kick_config is None else kick_config, KickConfig
        )
        lunge_config = validation.config(
            "lunge_config", entry.lunge if lunge_config is None else lunge_config, LungeConfig
        )
        capture_config = validation.config(
            "capture_config",
            entry.capture if capture_config is None else capture_config,
            CaptureStepConfig,
        )
        fall_criteria = validation.config(
            "fall_criteria", entry.falls if fall_criteria is None else fall_criteria, FallCriteria
        )
        imu_params = validation.config("imu_params", imu_params, ImuParams)
        reset_noise = validation.config("reset_noise", reset_noise, ResetNoise)
        if domain_randomization is not None:
            domain_randomization = validation.config(
                "domain_randomization", domain_randomization, DomainRandomization
            )
        command = checked_command("command", command, walk_config)
        schedule = parse_disturbances(disturbances)
        if isinstance(schedule, RandomPushes):
            check_random_horizon(schedule, episode_horizon_s)
        self._robot = entry
        self._walk_config = walk_config
        self._motion = motion
        self._command = command
        self._kick_leg = kick_leg
        self._imu_filter = imu_filter
        self._obs_mode = obs_mode
        self._action_mode = action_mode
        self._schedule = schedule
        self._domain_randomization = domain_randomization
        self._imu_params = imu_params
        self._reset_noise = reset_noise
        self._max_step_offset = max_step_offset
        self._residual_scale = residual_scale
        self._alive_reward = weights["alive_reward"]
        self._upright_weight = weights["upright_weight"]
        self._effort_weight = weights["effort_weight"]
        self._fall_penalty = weights["fall_penalty"]
        self._step_cost = weights["step_cost"]
        self._episode_horizon_s = episode_horizon_s
        self.render_mode = render_mode
        self._width, self._height = width, height

        with validation.argument("robot"):
            # An env made to never render carries no textures (5 MB less per env).
            model = build_env_model(robot, textures=render_mode is not None)
            self.sim = HumanoidSim(
                entry,
                walk=walk_config,
                kick=kick_config,
                falls=fall_criteria,
                lunge=lunge_config,
                model=model,
                capture=capture_config,
                step_executor=step_executor,
            )
        check_motion_reachable(self.sim.engine, motion, command, kick_leg)
        self._episodes = EpisodeOptions(
            motion=motion,
            command=command,
            schedule=schedule,
            walk_config=self.sim.engine.walk_config,
            check_reachable=lambda c: check_motion_reachable(self.sim.engine, motion, c, kick_leg),
            check_horizon=lambda pushes: check_random_horizon(pushes, episode_horizon_s),
        )
        check_lunge_phases(lunge_config, self.sim.control_dt)
        self.model, self.data = self.sim.model, self.sim.data
        self._steps = StepController(self.sim.engine, max_step_offset)
        self._nu = self.model.nu
        self._imu_site = self.model.site(robot.imu_site).id
        self._imu_reader = MujocoImuReader.from_spec(self.model, robot)
        with validation.argument("imu_params"):  # the filters' own limits on the ADC range
            self._calibration = self._imu_params.nominal_calibration()
            self._imu = ImuModel(self._imu_params, np.random.default_rng(0))
            self._filter = self._make_filter()
        self.disturbances = DisturbanceManager(
            self.model, self.data, robot, CONTROL_DT, imu=self._imu
        )
        with validation.argument("robot"):  # its trunk and feet, not the kid-size names
            self._randomizer = DomainRandomizer.from_spec(self.model, robot)
        joints = robot.all_joints()
        jids = [self.model.joint(j).id for j in joints]
        self._qpos_adr = self.model.jnt_qposadr[jids]
        self._dof_adr = self.model.jnt_dofadr[jids]

        structure: OrderedDict[str, int] = OrderedDict(
            roll=1, pitch=1, roll_rate=1, pitch_rate=1, gait_phase=2, command=3, lunge_active=1
        )
        if obs_mode == "proprio":
            structure["joint_pos"] = len(joints)
            structure["joint_vel"] = len(joints)
        self.observation_structure = structure
        n_obs = sum(structure.values())
        self.observation_space = spaces.Box(-np.inf, np.inf, (n_obs,), np.float32)
        n_act = 3 if action_mode == "step" else self._nu
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        self._renderer = None
        self._action_delay = LatencyBuffer(0, np.zeros(self._nu))
        self._sensor_delay: LatencyBuffer | None = None
        self._fallen = False
        self._fall_time = 0.0  # s; read only once _fallen
        self._fall_cause: str | None = None
        self._attitude: tuple[float, float] = (0.0, 0.0)  # the filter's roll, pitch (rad)
        self._rate: tuple[float, float] = (0.0, 0.0)  # and its roll, pitch rates (rad/s)

    @property
    def action_mode(self) -> str:
        return self._action_mode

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
        return self._max_step_offset

    @property
    def step_executor(self) -> str:
        """How a step request is carried out: ``"capture"`` or the paper's ``"lunge"``."""
        return self.sim.engine.step_executor

    @property
    def residual_scale(self) -> float:
        """rad of joint offset at action +-1 (``joint_residual`` mode)."""
        return self._residual_scale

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
        return self._kick_leg

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        command, schedule = self._episodes.episode(options)  # before any state changes
        super().reset(seed=seed)
        self._command = command
        rng = self.np_random
        # Independent streams for each consumer, all drawn from the episode's seed.
        child = rng.spawn(4)
        action_latency, sensor_latency = self._randomizer.apply(
            child[0], self._domain_randomization
        )
        self.sim.reset(
            child[1],
            motion=self._motion,
            command=command,
            kick_leg=self._kick_leg,
            noise=self._reset_noise,
        )
        self._imu.reset(child[2])
        self._imu_reader.start_period(self.data)
        if isinstance(schedule, RandomPushes):
            events = draw_schedule(
                schedule, self._episode_horizon_s, child[3], walking=self._motion == "walk"
            )
        else:
            events = list(schedule)
        self.disturbances.reset(events)
        self._filter = self._make_filter()
        self._action_delay = LatencyBuffer(action_latency, self.sim.engine.home_ctrl.copy())
        self._sensor_delay = LatencyBuffer(sensor_latency, None) if sensor_latency else None
        self._fallen = False
        sample = self._sense()
        return self._observation(sample), self._info(sample, diverged=False, rewards=None)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        values = self._check_action(action)
        self._begin_step(values)
        diverged = self._physics_step()
        obs, reward, terminated, info = self._end_step(values, diverged)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    # The three parts of step(), apart so that the native vector env (envs/vector_env.py)
    # runs the very same code per robot and batches only the physics between them.
    def _begin_step(self, action: list[float]) -> None:
        """Everything before the physics: step request, disturbances, engine, ctrl."""
        self._set_ctrl(action, self._steps.ctrl(self._request(action)))

    # _begin_step in parts: the vector env runs the leg IK of all robots at once between
    # them (engine_rows.EngineRows).
    def _request(self, action: list[float]) -> tuple[float, float]:
        """The period's step request and disturbances; the attitude the engine gets (the
        step controller already predicted it: ``_begin_step`` passes it on without a rate)."""
        engine = self.sim.engine
        attitude, rate = self._attitude, self._rate  # the onboard filter's, never ground truth
        if self._action_mode == "step":
            self._steps.request(*self._steps.decode(action), attitude=attitude, rate=rate)
        self.disturbances.apply(self.data.time, engine.phase if engine.motion == "walk" else None)
        # The engine gets the estimate predicted ahead along its rate (the filter's lag).
        return self._steps.predicted(attitude, rate)

    def _set_ctrl(self, action: list[float], ctrl: np.ndarray) -> None:
        """The engine's actuator targets (plus the residual) through the action latency."""
        if self._action_mode == "joint_residual":
            ctrl = ctrl + np.asarray(action) * self._residual_scale
        self.data.ctrl[:] = self._action_delay.push(ctrl)

    def _physics_step(self) -> bool:
        """The control period's substeps; whether the physics diverged (thread-safe: MuJoCo
        releases the GIL in ``mj_step`` and touches only this env's model and data)."""
        t_before = self.data.time
        try:
            mujoco.mj_step(self.model, self.data, nstep=self.sim.n_substeps)
            # On NaN/inf state or a bad acceleration MuJoCo warns and resets the data, so
            # time going backwards is the cheap test; the warning counters confirm it.
            return bool(self.data.time <= t_before and _diverged(self.data))
        except mujoco.FatalError:
            return True

    def _end_step(
        self, action: list[float], diverged: bool, sample: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, float, bool, dict[str, Any]]:
        """Everything after the physics: sensing (unless ``sample`` holds it already), fall
        check, rewards, observation, info."""
        if sample is None:
            sample = self._sense(diverged)
        cause = self._check_fall(diverged)
        terminated = diverged or cause is not None
        requested = self._action_mode == "step" and action[0] > 0.0
        unprovoked = requested and not self.disturbances.events_so_far()
        rewards = self._rewards(sample, action, fell=terminated, unprovoked_step=unprovoked)
        obs = self._observation(sample, diverged)
        info = self._info(sample, diverged=diverged, rewards=rewards)
        return obs, sum(rewards.values()), terminated, info

    def _check_fall(self, diverged: bool) -> str | None:
        """This step's fall cause (None: standing, or the physics diverged), recorded as the
        episode's fall the first time (the native vector env's step end calls it too)."""
        cause = None if diverged else self.sim.fall_cause()
        if cause is not None and not self._fallen:
            self._fallen, self._fall_time, self._fall_cause = True, float(self.data.time), cause
        return cause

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
                width=self._width,
                height=self._height,
                camera_id=self.model.camera(self._robot.tracking_camera).id,
            )
        return self._renderer.render(self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ internals
    def _make_filter(self) -> AttitudeFilter:
        if self._imu_filter == "fixed_point":
            return FixedPointKalmanFilter(1, calibration=self._calibration, dt=CONTROL_DT)
        if self._imu_filter == "fixed_point_bias":
            return FixedPointBiasKalmanFilter(1, calibration=self._calibration, dt=CONTROL_DT)
        if self._imu_filter == "float":
            return FloatKalmanFilter(1, calibration=self._calibration, dt=CONTROL_DT)
        return AccelerometerEstimator(
            1, calibration=self._calibration, dt=CONTROL_DT, rate_source="gyro"
        )

    def _read_imu(self) -> tuple[list[float], list[float]]:
        """The sensor values the board digitises this step (period mean or instantaneous),
        as Python floats."""
        if self._imu_params.acc_period_mean:
            return self._imu_reader.read_period_mean_values(self.data, self.sim.control_dt)
        acc, gyro = self._imu_reader.read(self.data)
        return acc.tolist(), gyro.tolist()

    def _sense(self, diverged: bool = False) -> dict[str, Any]:
        """IMU sample (counts), the filter's estimate and MuJoCo's ground truth, this step."""
        if diverged:  # NaN physics: the step reports it; feed the sensor a resting reading
            acc_si, gyro_si = _RESTING_ACC.tolist(), [0.0, 0.0, 0.0]
        else:
            acc_si, gyro_si = self._read_imu()
        sample = self._digitise(acc_si, gyro_si)
        if self._imu_filter in _INTEGER_FILTERS:
            angle, rate = self._filter.update_one(
                sample.acc_counts.tolist(), sample.gyro_counts.tolist()
            )
        else:
            est = self._filter.update(sample.acc_counts[None, :], sample.gyro_counts[None, :])
            angle, rate = est.angle[0].tolist(), est.rate[0].tolist()
        return self._sensed(sample, angle, rate, gyro_si)

    # _sense in parts: the vector env reads the IMUs and runs the filter for all robots at
    # once and calls these two per robot around it.
    def _digitise(self, acc_si: list[float], gyro_si: list[float]) -> Any:
        """The board's sample of this reading (after the sensor latency, if any)."""
        return self._delayed(self._imu.sample_values(acc_si + gyro_si))

    def _delayed(self, sample: Any) -> Any:
        """``sample`` through the sensor latency (itself without one)."""
        if self._sensor_delay is not None:
            sample = self._sensor_delay.push(sample) or sample
        return sample

    def _sensed(
        self, sample: Any, angle: Sequence[float], rate: Sequence[float], gyro_si: Sequence[float]
    ) -> dict[str, Any]:
        self._attitude = (angle[0], angle[1])
        self._rate = (rate[0], rate[1])
        truth = attitude_from_site(self.data.site_xmat[self._imu_site], gyro_si)
        return {"imu": sample, "angle": angle, "rate": rate, "truth": truth}

    def _observation(self, sample: dict[str, Any], diverged: bool = False) -> np.ndarray:
        if diverged:
            return np.zeros(self.observation_space.shape, dtype=np.float32)
        engine = self.sim.engine
        angle, rate = sample["angle"], sample["rate"]
        if engine.motion == "walk":
            phase = 2.0 * math.pi * engine.phase
            gait = [math.sin(phase), math.cos(phase)]
        else:
            gait = [0.0, 0.0]
        values = [angle[0], angle[1], rate[0], rate[1], *gait, *engine.command]
        values.append(1.0 if engine.stepping else 0.0)
        if self._obs_mode == "minimal":
            return np.array(values, dtype=np.float32)
        return np.concatenate(
            [
                np.array(values, dtype=np.float32),
                self.data.qpos[self._qpos_adr].astype(np.float32),
                self.data.qvel[self._dof_adr].astype(np.float32),
            ]
        )

    def _rewards(
        self, sample: dict[str, Any], action: list[float], fell: bool, unprovoked_step: bool = False
    ) -> dict[str, float]:
        roll, pitch = sample["truth"][0], sample["truth"][1]
        tilt2 = roll * roll + pitch * pitch if math.isfinite(roll + pitch) else 0.0
        effort = sum(a * a for a in action) / len(action)
        return {
            "reward_alive": 0.0 if fell else self._alive_reward,
            "reward_upright": -self._upright_weight * tilt2,
            "reward_effort": -self._effort_weight * effort,
            "reward_fall": -self._fall_penalty if fell else 0.0,  # a divergence counts as one
            "reward_step": -self._step_cost if unprovoked_step else 0.0,
        }

    def _info(
        self, sample: dict[str, Any], diverged: bool, rewards: dict[str, float] | None
    ) -> dict[str, Any]:
        roll, pitch, roll_rate, pitch_rate = sample["truth"]
        imu = sample["imu"]
        info: dict[str, Any] = {
            "true_roll": roll,
            "true_pitch": pitch,
            "true_roll_rate": roll_rate,
            "true_pitch_rate": pitch_rate,
            "imu_counts": {"acc": imu.acc_counts.copy(), "gyro": imu.gyro_counts.copy()},
            "imu_dropped": imu.dropped,
            "disturbances": self.disturbances.events_so_far(),
            "fallen": self._fallen,
            "fall_time": self._fall_time if self._fallen else None,
            "fall_cause": self._fall_cause if self._fallen else None,
            "physics_diverged": diverged,
            "is_success": not (self._fallen or diverged),
            "motion": "lunge" if self.sim.engine.stepping else self.sim.engine.motion,
            "ik_clamped_steps": self.sim.engine.ik_clamped_steps,
            "gait_phase": self.sim.engine.phase,
            "time": float(self.data.time),
        }
        info.update(rewards or dict.fromkeys(REWARD_TERMS, 0.0))
        return info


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


_RESTING_ACC = np.array([0.0, 0.0, 9.81])  # what a diverged step feeds the sensor
_DIVERGENCE_WARNINGS = [
    int(mujoco.mjtWarning.mjWARN_BADQACC),
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
]


def _diverged(data: mujoco.MjData) -> bool:
    """MuJoCo flags NaN/inf state and bad accelerations itself (and then resets the state),
    so its warning counters are the complete test; ``reset`` clears them."""
    counts = data.warning.number
    return bool(counts[_DIVERGENCE_WARNINGS].any())
