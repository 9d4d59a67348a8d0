"""The leg IK of the native vector env's robots at once: :class:`EngineRows`."""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence

import numpy as np

from pushbench.envs.robot.foot_target import FootTarget
from pushbench.envs.robot.leg_ik import solve_leg_ik_rows
from pushbench.envs.robot.leg_pose import leg_pose
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robot.spec import SIDES

_FOOT_FIELDS = operator.attrgetter("x", "y", "z", "yaw", "pitch", "roll")


class EngineRows:
    """:meth:`MotionEngine.ctrl_from_feet` of many engines at once (the native vector env's
    robots), bit for bit: each engine's targets, lean and clamp flag as it returned them
    from :meth:`MotionEngine.advance`, both legs of every engine through one
    :func:`solve_leg_ik_rows`, the foot poses as arrays (:func:`leg_pose`'s operations; a
    rotated foot, rare, through :func:`leg_pose` itself). A leg the scalar IK would refuse
    sends its engine through :meth:`MotionEngine.ctrl_from_feet`, which raises the same
    error.

    The engines' actuator-target buffers become the rows of one array here, so the IK's
    angles reach all of them in one assignment (each engine still reads and writes its
    own row); the engines must drive the same robot (one actuator layout).
    """

    def __init__(self, engines: Sequence[MotionEngine]) -> None:
        self.engines = list(engines)
        if not self.engines:
            raise ValueError("engines must hold at least one MotionEngine, got none")
        first = self.engines[0]
        for k, e in enumerate(self.engines):
            if e._ctrl.shape != first._ctrl.shape or not np.array_equal(
                e._both_legs_act, first._both_legs_act
            ):
                raise ValueError(
                    f"engines[{k}] drives another actuator layout than engines[0]; "
                    "EngineRows needs engines of one robot"
                )
        legs = [e.legs[side] for e in self.engines for side in SIDES]
        self._a = np.array([g.thigh for g in legs])
        self._b = np.array([g.shin for g in legs])
        self._h = np.array([g.sole_offset for g in legs])
        self._lower = np.array([g.lower for g in legs]).reshape(len(legs), 6)
        self._upper = np.array([g.upper for g in legs]).reshape(len(legs), 6)
        self._hip = np.array([g.hip_point for g in legs]).reshape(len(legs), 3)
        self._act = first._both_legs_act
        self._all = np.stack([e._ctrl for e in self.engines])
        for k, e in enumerate(self.engines):
            e._ctrl = self._all[k]

    def ctrl(
        self, rows: Sequence[int], targets: Sequence[tuple[dict[str, FootTarget], float, bool]]
    ) -> np.ndarray:
        """Actuator targets (len(rows), nu) of engines ``rows``, one ``advance`` result
        each (what ``engines[i].ctrl_from_feet(*targets[k])`` returns, row ``k``)."""
        m = len(rows)
        if m == 0:
            return np.empty((0, self._all.shape[1]))
        vals: list[float] = []
        leans: list[float] = []
        clamps: list[bool] = []
        pose_of = _FOOT_FIELDS
        for feet, lean, clamp in targets:
            for side in SIDES:
                vals.extend(pose_of(feet[side]))
            leans.append(lean)
            clamps.append(clamp)
        f = np.array(vals).reshape(2 * m, 6)
        rows_arr = np.asarray(rows)
        legs_of = np.repeat(2 * rows_arr, 2)
        legs_of[1::2] += 1
        cl = np.repeat(np.array(list(map(math.cos, leans))), 2)
        sl = np.repeat(np.array(list(map(math.sin, leans))), 2)
        hip = self._hip[legs_of]
        fx, fz = f[:, 0], f[:, 2]
        p = np.empty((2 * m, 3))
        p[:, 0] = cl * fx - sl * fz - hip[:, 0]
        p[:, 1] = f[:, 1] - hip[:, 1]
        p[:, 2] = sl * fx + cl * fz - hip[:, 2]
        r = np.zeros((2 * m, 9))  # Ry(lean)^T: the common case of an unrotated foot
        r[:, 0], r[:, 2], r[:, 4], r[:, 6], r[:, 8] = cl, -sl, 1.0, sl, cl
        rotated = np.flatnonzero((f[:, 3:] != 0.0).any(axis=1))
        for j in rotated.tolist():  # yaw, pitch or roll: leg_pose's general case
            engine, side = self.engines[rows[j // 2]], SIDES[j % 2]
            sole, r_t = leg_pose(
                engine.legs[side], targets[j // 2][0][side], cl[j].item(), sl[j].item()
            )
            p[j], r[j] = sole, [v for row in r_t for v in row]
        q, clamped, failed = solve_leg_ik_rows(
            self._a[legs_of],
            self._b[legs_of],
            self._h[legs_of],
            self._lower[legs_of],
            self._upper[legs_of],
            p,
            r,
            np.repeat(np.array(clamps, dtype=bool), 2),
        )
        failed_any = failed[0::2] | failed[1::2]
        ok = ~failed_any
        self._all[rows_arr[ok, None], self._act] = q.reshape(m, 12)[ok]
        out = self._all[rows_arr]
        for k in np.flatnonzero(clamped[0::2] | clamped[1::2]).tolist():
            self.engines[rows[k]].ik_clamped_steps += 1
        for k in np.flatnonzero(failed_any).tolist():  # the scalar IK raises (or copes)
            feet, lean, clamp = targets[k]
            out[k] = self.engines[rows[k]].ctrl_from_feet(feet, lean, clamp=clamp)
        return out
