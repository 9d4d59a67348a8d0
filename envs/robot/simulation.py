"""The simulated robot: MuJoCo model and data, the motion engine, reset noise and fall checks.

This is the layer the Gymnasium env and the benchmark scripts share; it knows nothing of
observations, rewards or policies.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.robot.entry import Robot
from pushbench.envs.robot.falls import FallCriteria, FallDetector
from pushbench.envs.robot.motion_config import (
    CONTROL_DT,
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robot.spec import heading
from pushbench.envs.validation import check_fields


@dataclass(frozen=True)
class ResetNoise:
    """Small perturbation of the ``home`` keyframe at reset (uniform, in joint units).

    At most 0.5 rad and 10 rad/s: beyond that it is no longer a perturbation of the home
    posture but a throw of the robot, and joints start far outside their ranges.
    """

    joint_position: float = 0.01  # rad, on every actuated joint
    joint_velocity: float = 0.02  # rad/s

    def __post_init__(self) -> None:
        check_fields(self)
        for name, high, unit in (("joint_position", 0.5, "rad"), ("joint_velocity", 10.0, "rad/s")):
            if not 0.0 <= getattr(self, name) <= high:
                raise ValueError(
                    f"ResetNoise.{name} must be in [0, {high}] {unit}, got {getattr(self, name)!r}"
                )


class HumanoidSim:
    """A humanoid in its scene, stepped at the control period with the motion engine."""

    def __init__(
        self,
        robot: Robot,
        walk: WalkConfig | None = None,
        kick: KickConfig | None = None,
        falls: FallCriteria | None = None,
        control_dt: float = CONTROL_DT,
        lunge: LungeConfig | None = None,
        model: mujoco.MjModel | None = None,
        capture: CaptureStepConfig | None = None,
        step_executor: str = "capture",
    ) -> None:
        """``robot``: the robot's entry, as the caller resolved it; a config or the fall
        criteria left None are the robot's own. ``model`` overrides the spec's scene (e.g.
        one with a projectile added); it must still hold everything the spec names."""
        spec = robot.spec
        self.robot = robot
        self.spec = spec
        self.model = spec.load_model() if model is None else model
        self.data = mujoco.MjData(self.model)
        self.engine = MotionEngine(
            self.model,
            spec,
            walk=walk or robot.walk,
            kick=kick or robot.kick,
            dt=control_dt,
            lunge=lunge or robot.lunge,
            capture=capture or robot.capture,
            step_executor=step_executor,
        )
        if falls is None:
            falls = robot.falls  # the robot's own fall height
        self.fall_detector = FallDetector(self.model, spec, falls)
        self.n_substeps = self.engine.n_substeps
        self.control_dt = control_dt
        self._key = self.model.key(spec.home_key).id
        self._trunk = self.model.body(spec.trunk_body).id
        joint_ids = [self.model.joint(j).id for j in spec.all_joints()]
        self._qpos_adr = self.model.jnt_qposadr[joint_ids]
        self._dof_adr = self.model.jnt_dofadr[joint_ids]

    @property
    def time(self) -> float:
        return float(self.data.time)

    def reset(
        self,
        rng: np.random.Generator,
        motion: str = "stand",
        command: tuple[float, float, float] = (0.0, 0.0, 0.0),
        kick_leg: str = "left",
        noise: ResetNoise | None = None,
    ) -> None:
        """Home keyframe plus ``noise`` drawn from ``rng``, engine started on ``motion``."""
        noise = noise or ResetNoise()
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._key)
        n = len(self._qpos_adr)
        self.data.qpos[self._qpos_adr] += rng.uniform(-1, 1, n) * noise.joint_position
        self.data.qvel[self._dof_adr] += rng.uniform(-1, 1, n) * noise.joint_velocity
        self.engine.reset(motion, command=command, kick_leg=kick_leg)
        self.data.ctrl[:] = self.engine.home_ctrl
        mujoco.mj_forward(self.model, self.data)

    def step(self, ctrl: np.ndarray | None = None) -> None:
        """One control period: engine targets (or ``ctrl``), then the physics substeps."""
        self.data.ctrl[:] = self.engine.step() if ctrl is None else ctrl
        mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)

    def fall_cause(self) -> str | None:
        """Why the robot counts as fallen now, or None."""
        return self.fall_detector.check(self.data)

    def trunk_heading(self) -> float:
        """Trunk yaw (rad): the heading frame's angle in the world."""
        return heading(self.data.xmat[self._trunk])

    def trunk_heading_velocity(self) -> tuple[float, float, float]:
        """Trunk velocity in its heading frame (forward, left, m/s) and yaw rate (rad/s)."""
        r = self.data.xmat[self._trunk].reshape(3, 3)
        yaw = self.trunk_heading()
        c, s = np.cos(yaw), np.sin(yaw)
        v = self.data.qvel[:3]  # freejoint linear velocity, world frame
        w = self.data.qvel[3:6]  # freejoint angular velocity, body frame
        return float(c * v[0] + s * v[1]), float(-s * v[0] + c * v[1]), float((r @ w)[2])
