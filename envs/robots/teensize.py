"""The teen-size humanoid shipped with pushbench (``assets/teensize``): names, constants and
its motion parameters.

0.95 m, 8.45 kg, 22 position servos (4 per arm). Its configs started from the kid-size ones
under Froude scaling (lengths x 1.85, the ratio of the straight legs, 0.51 / 0.275 m; times x
sqrt(1.85) = 1.36; velocities x 1.36; angles and accelerations unchanged) and were then tuned
on it (see each config's comment).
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

# Froude-scaled first, then tuned: ``pushbench tune-motion --robot teensize --trials 30
# --workers 2`` (TPE over +-20 % of the seven gait fields, seed 1000, 20 s per run of
# bench-motion's walking scenarios; stopped after 16 trials): trial 14, the best admissible,
# no fall and at most 17 % velocity error (the Froude-scaled start: 2 falls at vx 0.27 m/s).
# bench-motion then still saw 2 of 10 seeds fall within 60 s at 0.27 m/s and none at 0.24
# (10 x 60 s, bench-motion's seeds 0-9), so the forward range ends at 0.24.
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
    vx_range=(-0.2, 0.24),  # 0.27 (Froude-scaled): 2 of 10 fell within 60 s in bench-motion
    vy_range=(-0.11, 0.11),
    yaw_rate_range=(-0.6, 0.6),
    combined_limit=1.5,
)

# (duration s, trunk shift m, kick foot x m, lift m, foot pitch rad, support roll rad):
# the kid-size kick Froude-scaled, trunk shift to over the wider-set support foot; not
# searched further (bench-motion --robot teensize: 200 kicks, no fall).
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

# Lunge and capture steps: the kid-size configs Froude-scaled (level_gain, sweep, cadence,
# retarget_until kept). The trigger search below held level_gain at 0.5; the rest of these
# fields is not searched.
CAPTURE = CaptureStepConfig(
    max_offset=0.185,
    min_width=0.15,  # the soles are 0.14 m wide
    release_time=0.41,
    refractory_time=0.41,
    settle_time=0.8,
    min_lateral=0.0185,
    level_time_constant=0.68,
    # Walking recovery steps keep the first request's direction here: steering them all
    # (``pushbench tune-reflex --robot teensize --sampler grid --episodes 40 --trigger-scales
    # 0.9 --step-gains 0.15 --capture-triggers 0.185 --capture-trigger-slopes 0
    # --level-gains 0.5 --walk-steer-steps 0 8``) survived 0.550 against 0.475 but made one
    # undisturbed episode fall, which rejects it. The walking hip strategy is the kid-size
    # default: ``--walk-steer-steps 0 --walk-hip-gains 0 0.25`` survived 0.500 with it
    # against 0.475 without (0.07 steps a minute undisturbed, no fall, either way).
    walk_steer_steps=0,
    # The trigger search held the pitch's levelling at 0.5 too, as roll's (kid-size: 0.75).
    level_pitch_gain=0.5,
    # The ankle strategy is the kid-size default (0.5): ``--ankle-gains 0 0.5`` survived
    # 0.602 / 0.677 of 161 standing episodes (``--motion stand --capture-triggers 0.14``, no
    # reflex 0.522) and 0.451 / 0.478 of 255 walking ones (``--capture-triggers 0.185
    # --capture-trigger-slopes 0``, no reflex 0.396), no undisturbed fall either way.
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
    # ReflexParams scaled like the configs (lengths x 1.85, times x 1.36); the CoM stands
    # 0.465 m high at home. The triggers were then searched on its training split only:
    # ``pushbench tune-reflex --robot teensize --sampler grid --episodes 40 --trigger-scales 0.9
    # --step-gains 0.15 0.25 --capture-triggers 0.185 0.25 --level-gains 0.5`` kept the scaled
    # walking ones (survival 0.500 against 0.375-0.450 and 0.350 without a reflex, 0.07 steps
    # a minute undisturbed); ``--motion stand --step-gains 0.15 --capture-triggers 0.08 0.11
    # 0.14`` chose 0.14 m standing (0.525 against 0.500 / 0.475 and 0.475 without: 2 of 40
    # episodes, no step undisturbed).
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
