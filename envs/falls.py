"""Ground-truth fall labels from the simulator: trunk tilt, trunk height, non-foot contact."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.robot_spec import SIDES, RobotSpec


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
        if not 0.0 < self.max_tilt < math.pi:
            raise ValueError(f"FallCriteria.max_tilt must be in (0, pi) rad, got {self.max_tilt}")
        if not self.min_trunk_height >= 0.0:
            raise ValueError(
                f"FallCriteria.min_trunk_height must be >= 0 m, got {self.min_trunk_height}"
            )


class FallDetector:
    """Checks :class:`FallCriteria` on MuJoCo's state; ``check`` returns the cause or None."""

    def __init__(
        self, model: mujoco.MjModel, spec: RobotSpec, criteria: FallCriteria | None = None
    ) -> None:
        self.criteria = criteria or FallCriteria()
        self._trunk = model.body(spec.trunk_body).id
        self._cos_max_tilt = math.cos(self.criteria.max_tilt)
        ground = np.flatnonzero(model.geom_bodyid == 0)
        robot_bodies = _subtree(model, self._trunk)
        robot = np.flatnonzero(np.isin(model.geom_bodyid, robot_bodies))
        feet = {model.geom(spec.legs[s].foot_geom).id for s in SIDES}
        self._ground = np.zeros(model.ngeom, dtype=bool)
        self._ground[ground] = True
        self._non_foot = np.zeros(model.ngeom, dtype=bool)
        self._non_foot[[g for g in robot if g not in feet]] = True
        self._model = model

    def check(self, data: mujoco.MjData) -> str | None:
        """``"tilt"``, ``"height"``, ``"contact:<geom name>"`` or None if still up."""
        if data.xmat[self._trunk, 8] < self._cos_max_tilt:  # R[2, 2] = cos(tilt)
            return "tilt"
        if data.xpos[self._trunk, 2] < self.criteria.min_trunk_height:
            return "height"
        if self.criteria.non_foot_contact and data.ncon:
            g1 = data.contact.geom1[: data.ncon]
            g2 = data.contact.geom2[: data.ncon]
            hit = (self._ground[g1] & self._non_foot[g2]) | (self._ground[g2] & self._non_foot[g1])
            if hit.any():
                k = int(np.flatnonzero(hit)[0])
                g = g2[k] if self._ground[g1[k]] else g1[k]
                return f"contact:{self._model.geom(int(g)).name}"
        return None


def _subtree(model: mujoco.MjModel, root: int) -> list[int]:
    """Body ids of ``root`` and all its descendants (parents precede children in MuJoCo)."""
    inside = {root}
    for b in range(root + 1, model.nbody):
        if model.body_parentid[b] in inside:
            inside.add(b)
    return sorted(inside)
