"""The kid-size humanoid shipped with pushbench (``assets/kidsize``): names and constants."""

from __future__ import annotations

from pushbench.envs.robot.entry import Robot
from pushbench.envs.robot.spec import LEG_JOINT_ROLES, LegSpec, RobotSpec, asset_path

SCENE_XML = asset_path("kidsize", "scene.xml")
TRUNK_BODY = "trunk"
IMU_SITE = "imu"
ACCELEROMETER = "imu_acc"
GYRO = "imu_gyro"
HOME_KEY = "home"
TRACKING_CAMERA = "track"

LEFT_LEG = tuple(f"left_{role}" for role in LEG_JOINT_ROLES)
RIGHT_LEG = tuple(f"right_{role}" for role in LEG_JOINT_ROLES)
ARM_JOINTS = {
    side: (f"{side}_shoulder_pitch", f"{side}_shoulder_roll", f"{side}_elbow")
    for side in ("left", "right")
}
HEAD_JOINTS = ("head_yaw", "head_pitch")

# Arms hang slightly forward and out so they clear the hips while the trunk sways.
NOMINAL_ARMS = {
    "left_shoulder_pitch": 0.1,
    "left_shoulder_roll": 0.15,
    "left_elbow": -0.2,
    "right_shoulder_pitch": 0.1,
    "right_shoulder_roll": -0.15,
    "right_elbow": -0.2,
    "head_yaw": 0.0,
    "head_pitch": 0.0,
}

SPEC = RobotSpec(
    name="kidsize",
    scene_xml=SCENE_XML,
    trunk_body=TRUNK_BODY,
    legs={
        "left": LegSpec(joints=LEFT_LEG, sole_site="left_sole", foot_geom="left_foot"),
        "right": LegSpec(joints=RIGHT_LEG, sole_site="right_sole", foot_geom="right_foot"),
    },
    arm_joints=ARM_JOINTS,
    head_joints=HEAD_JOINTS,
    imu_site=IMU_SITE,
    accelerometer=ACCELEROMETER,
    gyro=GYRO,
    nominal_posture=NOMINAL_ARMS,
    home_key=HOME_KEY,
)

# The motion configs' class defaults are the kid-size numbers (how they were chosen:
# docs/tuning.md).
ROBOT = Robot(spec=SPEC, tracking_camera=TRACKING_CAMERA)
