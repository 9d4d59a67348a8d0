"""Ground-truth fall labels from the simulator: trunk tilt, trunk height, non-foot contact."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.robot.spec import SIDES, RobotSpec, subtree_bodies
from pushbench.envs.validation import check_fields


@dataclass(frozen=True)
class FallCriteria:
    """When the robot counts as fallen.

    ``max_tilt`` (rad) bounds the angle between the trunk's z axis and the vertical,
    ``min_trunk_height`` (m) the trunk origin's height above the floor; and any contact between
    the ground (geoms of the world body) and a robot geom other than the feet is a fall.
    """

    max_tilt: float = math.radians(50.0)
    min_trunk_height: float = 0.18
    non_foot_contact: bool = True

    def __post_init__(self) -> None:
        check_fields(self)
        if not 0.0 < self.max_tilt < math.pi:
            raise ValueError(f"FallCriteria.max_tilt must be in (0, pi) rad, got {self.max_tilt}")
        if not self.min_trunk_height >= 0.0:
            raise ValueError(
                f"FallCriteria.min_trunk_height must be >= 0 m, got {self.min_trunk_height}"
            )


GROUND_CONTACT_SENSOR = "fall_robot_ground_contacts"
FOOT_CONTACT_SENSORS = {side: f"fall_{side}_foot_ground_contacts" for side in SIDES}


def add_ground_contact_sensors(spec: mujoco.MjSpec, robot: RobotSpec) -> None:
    """Add MuJoCo ``contact`` sensors counting robot-ground and foot-ground contacts.

    With them the fall check is a subtraction of three numbers MuJoCo computes in C during
    the step, instead of a Python pass over the contact list every 10 ms.
    """

    # intprm = (data = "found", reduce = none, num = 1): the sensor reports the count found.
    def contact(name: str, objtype: mujoco.mjtObj, objname: str) -> None:
        sensor = spec.add_sensor(
            name=name,
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=objtype,
            objname=objname,
            reftype=mujoco.mjtObj.mjOBJ_BODY,
            refname="world",
        )
        sensor.intprm[:3] = [1, 0, 1]

    contact(GROUND_CONTACT_SENSOR, mujoco.mjtObj.mjOBJ_XBODY, robot.trunk_body)
    for side in SIDES:
        contact(FOOT_CONTACT_SENSORS[side], mujoco.mjtObj.mjOBJ_GEOM, robot.legs[side].foot_geom)


class FallDetector:
    """Checks :class:`FallCriteria` on MuJoCo's state; ``check`` returns the cause or None.

    If the model carries the sensors of :func:`add_ground_contact_sensors`, the contact test
    reads them and walks the contact list only to name the geom once a fall is found.
    """

    def __init__(
        self, model: mujoco.MjModel, spec: RobotSpec, criteria: FallCriteria | None = None
    ) -> None:
        self.criteria = criteria or FallCriteria()
        self._trunk = model.body(spec.trunk_body).id
        self._cos_max_tilt = math.cos(self.criteria.max_tilt)
        ground = np.flatnonzero(model.geom_bodyid == 0)
        robot = np.flatnonzero(np.isin(model.geom_bodyid, subtree_bodies(model, self._trunk)))
        feet = {model.geom(spec.legs[s].foot_geom).id for s in SIDES}
        ground_geom = np.zeros(model.ngeom, dtype=bool)
        ground_geom[ground] = True
        non_foot = np.zeros(model.ngeom, dtype=bool)
        non_foot[[g for g in robot if g not in feet]] = True
        # fall_pair[g1, g2]: a ground geom touching a non-foot robot geom, either order; one
        # fancy index over the contact list then answers the question every 10 ms.
        self._fall_pair = np.outer(ground_geom, non_foot) | np.outer(non_foot, ground_geom)
        self._ground = ground_geom
        self._model = model
        names = [GROUND_CONTACT_SENSOR, *FOOT_CONTACT_SENSORS.values()]
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, n) for n in names]
        self._sensor_adr = [int(model.sensor_adr[i]) for i in ids] if min(ids) >= 0 else None

    def check(self, data: mujoco.MjData) -> str | None:
        """``"tilt"``, ``"height"``, ``"contact:<geom name>"`` or None if still up."""
        trunk = self._trunk
        if data.xmat[trunk, 8] < self._cos_max_tilt:  # R[2, 2] = cos(tilt)
            return "tilt"
        if data.xpos[trunk, 2] < self.criteria.min_trunk_height:
            return "height"
        if self.criteria.non_foot_contact and data.ncon:
            if self._sensor_adr is not None:
                a, lf, rf = self._sensor_adr
                sd = data.sensordata
                if sd[a] - sd[lf] - sd[rf] <= 0.0:
                    return None
            pairs = data.contact.geom
            hit = self._fall_pair[pairs[:, 0], pairs[:, 1]]
            if hit.any():
                g1, g2 = pairs[int(np.argmax(hit))]
                g = g2 if self._ground[g1] else g1
                return f"contact:{self._model.geom(int(g)).name}"
        return None
