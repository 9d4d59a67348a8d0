"""``PushRecoveryEnv``'s arguments, checked: :func:`check_env_arguments` and the
:class:`EnvArguments` it returns.

Every argument is checked here, by name (``envs/validation.py``), so that a bad one fails at
make and never inside reset or step; the robot's defaults fill the Nones. What needs the
built simulation (the motion's reach through the leg IK, the lunge's phases) the env
checks after building it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pushbench.envs import validation
from pushbench.envs.disturbances.events import DomainRandomization, RandomPushes
from pushbench.envs.disturbances.manager import check_random_horizon
from pushbench.envs.episode_options import checked_command, parse_disturbances
from pushbench.envs.rewards import MAX_REWARD_WEIGHT, RewardWeights
from pushbench.envs.robot.falls import FallCriteria
from pushbench.envs.robot.motion_config import (
    STEP_EXECUTORS,
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.motion_engine import KICK_LEGS, MOTIONS
from pushbench.envs.robot.simulation import ResetNoise
from pushbench.envs.robot.spec import RobotSpec
from pushbench.envs.robots import Robot, resolve_robot
from pushbench.envs.sensing.imu import ImuParams

IMU_FILTERS: tuple[str, ...] = ("fixed_point", "fixed_point_bias", "float", "none")
OBS_MODES: tuple[str, ...] = ("minimal", "proprio")
ACTION_MODES: tuple[str, ...] = ("step", "joint_residual")
RENDER_MODES: tuple[str, ...] = ("rgb_array", "human")
MAX_STEP_OFFSET = 1.0  # m: four times the leg's reach; LungeConfig.max_offset caps it anyway


@dataclass(frozen=True)
class EnvArguments:
    """The env's arguments after checking (``PushRecoveryEnv``'s docstring says what each
    means): the Nones filled from the robot's entry, ``disturbances`` parsed."""

    robot: Robot
    motion: str
    command: tuple[float, float, float]
    kick_leg: str
    imu_filter: str
    obs_mode: str
    action_mode: str
    step_executor: str
    render_mode: str | None
    max_step_offset: float
    residual_scale: float
    episode_horizon_s: float
    weights: RewardWeights
    width: int
    height: int
    walk_config: WalkConfig
    kick_config: KickConfig
    lunge_config: LungeConfig
    capture_config: CaptureStepConfig
    fall_criteria: FallCriteria
    imu_params: ImuParams
    reset_noise: ResetNoise
    domain_randomization: DomainRandomization | None
    schedule: RandomPushes | list[Any]


def check_env_arguments(
    *, motion: Any, command: Any, kick_leg: Any, imu_filter: Any, obs_mode: Any,
    action_mode: Any, disturbances: Any, domain_randomization: Any, imu_params: Any,
    reset_noise: Any, fall_criteria: Any, max_step_offset: Any, residual_scale: Any,
    alive_reward: Any, upright_weight: Any, effort_weight: Any, fall_penalty: Any,
    step_cost: Any, episode_horizon_s: Any, render_mode: Any, width: Any, height: Any,
    robot: str | RobotSpec | Robot, walk_config: Any, kick_config: Any, lunge_config: Any,
    step_executor: Any, capture_config: Any,
) -> EnvArguments:  # fmt: skip
    """``PushRecoveryEnv``'s arguments checked (a ``TypeError`` or ``ValueError`` naming
    the first bad one, in this order) and completed from the robot's entry."""
    entry: Robot = resolve_robot(robot, "robot")  # its defaults fill the Nones below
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
    weights = RewardWeights(
        **{
            name: validation.real(name, value, 0.0, MAX_REWARD_WEIGHT)
            for name, value in (
                ("alive_reward", alive_reward),
                ("upright_weight", upright_weight),
                ("effort_weight", effort_weight),
                ("fall_penalty", fall_penalty),
                ("step_cost", step_cost),
            )
        }
    )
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
    return EnvArguments(
        robot=entry,
        motion=motion,
        command=command,
        kick_leg=kick_leg,
        imu_filter=imu_filter,
        obs_mode=obs_mode,
        action_mode=action_mode,
        step_executor=step_executor,
        render_mode=render_mode,
        max_step_offset=max_step_offset,
        residual_scale=residual_scale,
        episode_horizon_s=episode_horizon_s,
        weights=weights,
        width=width,
        height=height,
        walk_config=walk_config,
        kick_config=kick_config,
        lunge_config=lunge_config,
        capture_config=capture_config,
        fall_criteria=fall_criteria,
        imu_params=imu_params,
        reset_noise=reset_noise,
        domain_randomization=domain_randomization,
        schedule=schedule,
    )
