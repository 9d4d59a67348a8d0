"""The teen-size humanoid shipped with pushbench (``assets/teensize``): names, constants and
its motion parameters.

0.95 m, 8.45 kg, 22 position servos (4 per arm). Its configs are the kid-size ones under
Froude scaling (lengths x 1.85, the ratio of the straight legs, 0.51 / 0.275 m; times x
sqrt(1.85) = 1.36; velocities x 1.36; angles and accelerations unchanged) except the fields
chosen on it: the gait, the forward speed limit, the kick's trunk shift, the capture steps'
steering and pitch levelling, the sitting height of its fall criteria, the pendulum height
and the walking and standing triggers; ``push_off_depth`` and ``attitude_lead_s`` are the
kid-size values, unscaled (``tests/test_robot_scaling.py`` lists every such field). How each
was chosen, with the commands and the figures: ``docs/tuning.md``.
"""

from __future__ import annotations

import math

from pushbench.envs.robot.entry import Robot
from pushbench.envs.robot.falls import FallCriteria
from pushbench.envs.robot.motion_config import (
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.spec import LEG_JOINT_ROLES, LegSpec, RobotSpec, asset_path

SCENE_XML = asset_path("teensize", "scene.xml")
TRACKING_CAMERA = "follow"

NOMINAL_ARMS = {
    "l_shoulder_pitch": 0.1,
    "l_shoulder_roll": 0.15,
    "l_shoulder_yaw": 0.0,
    "l_elbow": -0.3,
    "r_shoulder_pitch": 0.1,
    "r_shoulder_roll": -0.15,
    "r_shoulder_yaw": 0.0,
    "r_elbow": -0.3,
    "head_yaw": 0.0,
    "head_pitch": 0.0,
}

SPEC = RobotSpec(
    name="teensize",
    scene_xml=SCENE_XML,
    trunk_body="base",
    legs={
        side: LegSpec(
            joints=tuple(f"{side[0]}_{role}" for role in LEG_JOINT_ROLES),
            sole_site=f"{side[0]}_sole",
            foot_geom=f"{side[0]}_foot",
        )
        for side in ("left", "right")
    },
    arm_joints={
        side: tuple(
            f"{side[0]}_{j}" for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow")
        )
        for side in ("left", "right")
    },
    head_joints=("head_yaw", "head_pitch"),
    imu_site="hip_imu",
    accelerometer="hip_imu_accel",
    gyro="hip_imu_gyro",
    nominal_posture=NOMINAL_ARMS,
)

LEG_HEIGHT = 0.46  # m, hip point to sole at home and while walking (knees bent)

# The gait fields are ``pushbench tune-motion --robot teensize``'s (docs/tuning.md), the
# rest Froude-scaled; the forward range ends at 0.24 m/s, below the Froude-scaled 0.27.
WALK = WalkConfig(
    step_frequency=1.7535,
    swing_fraction=0.2983,
    foot_lift=0.0695,
    swing_ground_margin=0.085,
    lateral_sway=0.00715,
    foot_spread=0.0343,
    leg_height=LEG_HEIGHT,
    trunk_lean=0.0822,
    lean_per_vx=0.0881,
    start_cycles=1.0,
    accel_limit=(0.4, 0.3, 0.8),
    vx_range=(-0.2, 0.24),  # m/s (the Froude-scaled end would be 0.27)
    vy_range=(-0.11, 0.11),
    yaw_rate_range=(-0.6, 0.6),
    combined_limit=1.5,
)

# (duration s, trunk shift m, kick foot x m, lift m, foot pitch rad, support roll rad):
# the kid-size kick Froude-scaled, the trunk shifted to over the wider-set support foot.
KICK = KickConfig(
    leg_height=LEG_HEIGHT,
    keyframes=(
        (1.2, 0.075, 0.0, 0.0, 0.0, 0.0),
        (0.55, 0.095, 0.0, 0.074, 0.0, 0.04),
        (0.4, 0.095, -0.074, 0.083, 0.15, 0.04),
        (0.2, 0.095, 0.166, 0.083, -0.1, 0.04),
        (0.55, 0.095, 0.0, 0.074, 0.0, 0.04),
        (0.55, 0.075, 0.0, 0.0, 0.0, 0.0),
        (1.6, 0.0, 0.0, 0.0, 0.0, 0.0),
    ),
)

LUNGE = LungeConfig(
    shift_time=0.054,
    shift=0.037,
    swing_time=0.22,
    lift=0.055,
    hold_time=0.68,
    return_time=0.34,
    settle_time=0.41,
    refractory_time=0.41,
    walk_window=0.41,
    max_offset=0.185,
)

# Lunge (above) and capture steps: the lengths and times given are the kid-size ones
# Froude-scaled; a field not given keeps the kid-size default (the gains and fractions are
# scale-free; push_off_depth and attitude_lead_s are left unscaled). The last two fields were
# chosen on this robot (docs/tuning.md).
CAPTURE = CaptureStepConfig(
    max_offset=0.185,
    min_width=0.15,  # the soles are 0.14 m wide
    release_time=0.41,
    refractory_time=0.41,
    settle_time=0.8,
    min_lateral=0.0185,
    level_time_constant=0.68,
    # Walking recovery steps keep the first request's direction (kid-size: 8 steered).
    walk_steer_steps=0,
    level_pitch_gain=0.5,  # the swing foot's pitch levelled as its roll (kid-size: 0.75)
)

ROBOT = Robot(
    spec=SPEC,
    tracking_camera=TRACKING_CAMERA,
    walk=WALK,
    kick=KICK,
    lunge=LUNGE,
    capture=CAPTURE,
    # The trunk origin stands 0.52 m high at home: below 0.32 m (the kid-size 0.18 of 0.29)
    # it is sitting or on its knees.
    falls=FallCriteria(max_tilt=math.radians(50.0), min_trunk_height=0.32),
    max_step_offset=0.185,
    walk_command=(0.14, 0.0, 0.0),
    push_height=0.15,
    seed_block=1,
    # ReflexParams: the kid-size lengths and times Froude-scaled (lengths x 1.85, times x
    # 1.36), the CoM's 0.465 m at home as the pendulum height, and the triggers of its own
    # training-split search: 0.185 m walking as kicking, without a speed term, 0.14 m standing.
    reflex={
        "pendulum_height": 0.465,
        "min_step": 0.055,
        "min_lateral": 0.028,
        "neutral_time_constant": 0.68,
        "continue_offset": 0.037,
        "capture_trigger": 0.185,
        "walk_capture_trigger": 0.185,
        "capture_trigger_per_speed": 0.0,
        "stand_capture_trigger": 0.14,
    },
)
