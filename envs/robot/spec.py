"""The small description of a humanoid that the rest of pushbench works from.

Nothing outside a robot's own module names its joints, sites or sensors: the motion engine,
the leg IK, the IMU reader and the env take a :class:`RobotSpec`, so another MJCF humanoid
with the same leg structure (hip yaw-roll-pitch, knee pitch, ankle pitch-roll) plugs in by
writing one spec.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import mujoco

LEG_JOINT_ROLES: tuple[str, ...] = (
    "hip_yaw",
    "hip_roll",
    "hip_pitch",
    "knee",
    "ankle_pitch",
    "ankle_roll",
)
"""The order of the six joints of a leg, from the trunk to the foot, that the IK assumes."""

SIDES: tuple[str, ...] = ("left", "right")


@dataclass(frozen=True)
class LegSpec:
    """One leg: its six joint names in :data:`LEG_JOINT_ROLES` order, its sole site and geom."""

    joints: tuple[str, ...]
    sole_site: str
    foot_geom: str

    def __post_init__(self) -> None:
        if len(self.joints) != len(LEG_JOINT_ROLES):
            raise ValueError(
                f"LegSpec.joints has {len(self.joints)} names {self.joints!r}; "
                f"a leg needs exactly {len(LEG_JOINT_ROLES)}: {LEG_JOINT_ROLES}"
            )


@dataclass(frozen=True)
class RobotSpec:
    """What the code needs to know about a humanoid model.

    Attributes:
        name: short identifier of the robot.
        scene_xml: path of the scene MJCF (floor, light, robot); it must hold a ``home`` key.
        trunk_body: the floating base body (carries the freejoint and the IMU).
        legs: ``{"left": LegSpec, "right": LegSpec}``.
        arm_joints / head_joints: names of the remaining actuated joints, per side for arms.
        imu_site, accelerometer, gyro: the IMU site and its two MuJoCo sensors.
        nominal_posture: joint name -> angle (rad) of the standing posture, for joints the
            motion engine does not drive through the IK (arms, head). Legs come from the IK.
        max_step_length etc.: the motion engine's command limits live in its own config.
    """

    name: str
    scene_xml: Path
    trunk_body: str
    legs: Mapping[str, LegSpec]
    arm_joints: Mapping[str, tuple[str, ...]]
    head_joints: tuple[str, ...]
    imu_site: str
    accelerometer: str
    gyro: str
    nominal_posture: Mapping[str, float] = field(default_factory=dict)
    home_key: str = "home"

    def __post_init__(self) -> None:
        if set(self.legs) != set(SIDES):
            raise ValueError(f"RobotSpec.legs has sides {sorted(self.legs)}; expected {SIDES}")
        if not Path(self.scene_xml).is_file():
            raise ValueError(f"RobotSpec.scene_xml {str(self.scene_xml)!r} is not a file")
        names = self.all_joints()
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"RobotSpec names these joints twice: {dupes}")
        unknown = sorted(set(self.nominal_posture) - set(names))
        if unknown:
            raise ValueError(
                f"RobotSpec.nominal_posture names joints {unknown} that the spec does not list"
            )

    def leg_joints(self, side: str) -> tuple[str, ...]:
        """The six joint names of one leg, trunk to foot."""
        if side not in SIDES:
            raise ValueError(f"side must be one of {SIDES}, got {side!r}")
        return self.legs[side].joints

    def all_joints(self) -> list[str]:
        """Every actuated joint the spec declares: legs, arms, head."""
        out: list[str] = []
        for side in SIDES:
            out += list(self.legs[side].joints)
        for side in SIDES:
            out += list(self.arm_joints.get(side, ()))
        out += list(self.head_joints)
        return out

    def load_model(self) -> mujoco.MjModel:
        """Compile the scene and check that every name in the spec exists in it."""
        model = mujoco.MjModel.from_xml_path(str(self.scene_xml))
        self.validate_against(model)
        return model

    def validate_against(self, model: mujoco.MjModel) -> None:
        """Raise ``ValueError`` naming every spec entry the model lacks."""
        checks = [(mujoco.mjtObj.mjOBJ_BODY, self.trunk_body, "trunk_body")]
        checks += [(mujoco.mjtObj.mjOBJ_JOINT, j, "joint") for j in self.all_joints()]
        checks += [(mujoco.mjtObj.mjOBJ_SITE, self.imu_site, "imu_site")]
        checks += [(mujoco.mjtObj.mjOBJ_SENSOR, self.accelerometer, "accelerometer")]
        checks += [(mujoco.mjtObj.mjOBJ_SENSOR, self.gyro, "gyro")]
        for side in SIDES:
            checks.append((mujoco.mjtObj.mjOBJ_SITE, self.legs[side].sole_site, "sole_site"))
            checks.append((mujoco.mjtObj.mjOBJ_GEOM, self.legs[side].foot_geom, "foot_geom"))
        missing = [
            f"{what} {name!r}"
            for obj, name, what in checks
            if mujoco.mj_name2id(model, obj, name) < 0
        ]
        if missing:
            raise ValueError(f"robot spec {self.name!r} names things the MJCF lacks: {missing}")
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, self.home_key) < 0:
            raise ValueError(
                f"robot spec {self.name!r}: the MJCF has no keyframe {self.home_key!r}"
            )
        for j in self.all_joints():
            if actuator_for_joint(model, j) < 0:
                raise ValueError(f"robot spec {self.name!r}: joint {j!r} has no actuator")


def actuator_for_joint(model: mujoco.MjModel, joint: str) -> int:
    """Id of the actuator that drives ``joint``, or -1."""
    jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    for a in range(model.nu):
        if (
            model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
            and model.actuator_trnid[a, 0] == jid
        ):
            return a
    return -1


def subtree_bodies(model: mujoco.MjModel, root: int) -> list[int]:
    """Ids of body ``root`` and all its descendants (MuJoCo lists parents before children)."""
    out, inside = [root], {root}
    for b in range(root + 1, model.nbody):
        if int(model.body_parentid[b]) in inside:
            out.append(b)
            inside.add(b)
    return out


def heading(xmat: Sequence[float]) -> float:
    """Yaw (rad) of a body from its row-major ``xmat`` (9,): the heading frame's angle."""
    return math.atan2(float(xmat[3]), float(xmat[0]))


def asset_path(*parts: str) -> Path:
    """Path of a file shipped in ``pushbench.assets`` (works from a wheel and editable)."""
    return Path(str(resources.files("pushbench.assets").joinpath(*parts)))
