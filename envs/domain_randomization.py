"""Domain randomization: model parameters drawn at reset, and latency buffers.

A policy trained on one exact model learns its quirks; drawing link masses, friction, servo
gains and latencies each episode (:class:`~pushbench.envs.disturbances.events.
DomainRandomization`) makes it survive a real robot's spread. :class:`DomainRandomizer`
edits the compiled ``MjModel`` in place and always starts from the nominal arrays it saved,
so episodes never compound each other's draws.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import mujoco
import numpy as np

from pushbench.envs.disturbances.events import DomainRandomization
from pushbench.envs.robot.spec import subtree_bodies

__all__ = ["DomainRandomizer", "LatencyBuffer"]

# Model arrays DomainRandomizer writes directly ...
_EDITED = ("body_mass", "body_inertia", "geom_friction", "actuator_gainprm", "actuator_biasprm")
# ... and those mj_setConst derives from them (restored from copies, never recomputed, so
# that apply(None) gives back the compiled model bit for bit).
_DERIVED = tuple(
    name
    for name in (
        "body_subtreemass",
        "body_invweight0",
        "dof_invweight0",
        "dof_M0",
        "tendon_invweight0",
        "tendon_length0",
        "actuator_acc0",
        "actuator_length0",
        "cam_pos0",
        "cam_poscom0",
        "cam_mat0",
        "light_pos0",
        "light_poscom0",
        "light_dir0",
    )
    if hasattr(mujoco.MjModel, name)
)


class DomainRandomizer:
    """Draws one :class:`DomainRandomization` realisation per episode into ``model``.

    What is drawn, in this order and always the same number of draws for a given model (so
    one seed gives one model whatever else changes):

    * a mass scale per robot body (``trunk_body`` and its descendants; world geoms and the
      collision ball are not the robot), applied to ``body_mass`` *and* ``body_inertia``
      (a uniformly denser or lighter link: the inertia scales with the mass, the centre of
      mass stays);
    * one friction scale on every coefficient of the floor (world-body geoms) and the foot
      geoms, so the contact's friction (MuJoCo takes the larger of the two geoms') scales by
      exactly that factor;
    * a gain scale per position servo (``gainprm[0] = kp``, ``biasprm[1] = -kp``, scaled
      together so the servo still holds its target); ``kv`` is left alone;
    * action and sensor latency in whole control periods (inclusive ranges).

    Masses change what the compiler derives from them (subtree masses, inverse weights that
    set contact softness), so :func:`mujoco.mj_setConst` recomputes those after a draw.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        trunk_body: str = "trunk",
        foot_geoms: tuple[str, ...] = ("left_foot", "right_foot"),
    ) -> None:
        self.model = model
        trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, trunk_body)
        if trunk < 0:
            raise ValueError(f"trunk_body {trunk_body!r} is not a body of the model")
        self._bodies = np.array(subtree_bodies(model, trunk))
        feet = []
        for name in foot_geoms:
            gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
            if gid < 0:
                raise ValueError(f"foot_geoms names {name!r}, which is not a geom of the model")
            feet.append(gid)
        floor = np.flatnonzero(model.geom_bodyid == 0)
        self._friction_geoms = np.unique(np.concatenate([floor, feet])).astype(int)
        self._servos = np.array(
            [
                a
                for a in range(model.nu)
                if model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
                and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
                and model.actuator_gainprm[a, 0] > 0
                and model.actuator_biasprm[a, 1] == -model.actuator_gainprm[a, 0]
            ],
            dtype=int,
        )
        self._nominal = {name: getattr(model, name).copy() for name in _EDITED + _DERIVED}
        self._scratch: mujoco.MjData | None = None

    @classmethod
    def from_spec(cls, model: mujoco.MjModel, spec: Any) -> DomainRandomizer:
        """For a :class:`~pushbench.envs.robot.spec.RobotSpec` (trunk body, foot geoms)."""
        feet = tuple(spec.legs[s].foot_geom for s in ("left", "right"))
        return cls(model, trunk_body=spec.trunk_body, foot_geoms=feet)

    @property
    def body_ids(self) -> np.ndarray:
        """The robot bodies whose masses are scaled."""
        return self._bodies.copy()

    @property
    def friction_geom_ids(self) -> np.ndarray:
        """Floor and foot geoms whose friction is scaled."""
        return self._friction_geoms.copy()

    @property
    def servo_ids(self) -> np.ndarray:
        """Position-servo actuators whose kp is scaled."""
        return self._servos.copy()

    def nominal(self, name: str) -> np.ndarray:
        """A copy of a saved nominal array (one of the arrays this class touches)."""
        if name not in self._nominal:
            raise ValueError(f"name must be one of {sorted(self._nominal)}, got {name!r}")
        return self._nominal[name].copy()

    def restore(self) -> None:
        """Put every array this class edits (and their derived arrays) back to nominal."""
        for name, value in self._nominal.items():
            getattr(self.model, name)[...] = value

    def apply(self, rng: np.random.Generator, dr: DomainRandomization | None) -> tuple[int, int]:
        """Restore nominal, then draw ``dr`` from ``rng``; returns (action, sensor) latency.

        ``dr=None``: nominal model, no draws, latencies (0, 0).
        """
        if dr is not None and not isinstance(dr, DomainRandomization):
            raise ValueError(f"dr must be a DomainRandomization or None, got {dr!r}")
        if dr is not None and not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng)!r}")
        self.restore()
        if dr is None:
            return 0, 0
        m, nom = self.model, self._nominal
        mass = rng.uniform(*dr.mass_scale, size=len(self._bodies))
        friction = rng.uniform(*dr.friction_scale)
        gain = rng.uniform(*dr.servo_gain_scale, size=len(self._servos))
        action = int(rng.integers(dr.action_latency_steps[0], dr.action_latency_steps[1] + 1))
        sensor = int(rng.integers(dr.sensor_latency_steps[0], dr.sensor_latency_steps[1] + 1))

        b = self._bodies
        m.body_mass[b] = nom["body_mass"][b] * mass
        m.body_inertia[b] = nom["body_inertia"][b] * mass[:, None]
        g = self._friction_geoms
        m.geom_friction[g] = nom["geom_friction"][g] * friction
        s = self._servos
        kp = nom["actuator_gainprm"][s, 0] * gain
        m.actuator_gainprm[s, 0] = kp
        m.actuator_biasprm[s, 1] = -kp
        if self._scratch is None:
            self._scratch = mujoco.MjData(m)
        mujoco.mj_setConst(m, self._scratch)
        return action, sensor


class LatencyBuffer:
    """FIFO that delays values by ``n_steps`` control periods.

    ``push(x)`` returns the value pushed ``n_steps`` calls earlier (``initial`` until that
    many have been pushed); ``n_steps = 0`` returns ``x`` itself. Arrays are copied in, so
    the caller may reuse its buffers.
    """

    def __init__(self, n_steps: int, initial: Any) -> None:
        if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 0:
            raise ValueError(f"n_steps must be an integer >= 0 control periods, got {n_steps!r}")
        self.n_steps = int(n_steps)
        self.reset(initial)

    @staticmethod
    def _copy(x: Any) -> Any:
        return x.copy() if isinstance(x, np.ndarray) else x

    def reset(self, initial: Any) -> None:
        """Refill with ``initial`` (e.g. the home posture or the first observation)."""
        self._queue: deque[Any] = deque(self._copy(initial) for _ in range(self.n_steps))

    def push(self, value: Any) -> Any:
        """Insert ``value``; return the one from ``n_steps`` pushes ago."""
        if self.n_steps == 0:
            return self._copy(value)
        self._queue.append(self._copy(value))
        return self._queue.popleft()
