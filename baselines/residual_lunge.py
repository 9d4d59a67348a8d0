"""The recovery step in ``joint_residual`` mode: the reflex runs the motion engine itself.

The env adds the policy's offsets to its open-loop motion's joint targets. To step, the
reflex keeps two copies of that open-loop engine in lockstep with the env's (same robot,
same configuration, reset with the same motion and command, stepped once per action):
``nominal`` mirrors what the env's engine commands, ``actual`` is the motion wanted, with
the recovery steps in it, asked for through the same
:class:`~pushbench.envs.robot.step_controller.StepController` and carried out by the same executor
(``context.step_executor``) as the env's step action. The action is
``(actual - nominal) / residual_scale``; offsets beyond the residual range are clipped by
the action space and counted in ``clipped_steps``, so a run says when ``residual_scale``
was too small to express the step.
"""

from __future__ import annotations

import numpy as np

from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robot.spec import RobotSpec
from pushbench.envs.robot.step_controller import StepController
from pushbench.envs.robots import get_robot


class ResidualLunge:
    def __init__(self, context: PolicyContext, spec: RobotSpec | None = None) -> None:
        """``spec`` defaults to the spec of the robot ``context`` names; the engines run with
        that robot's default configs, as the env's engine does."""
        entry = context.robot_entry or get_robot(context.robot, "context.robot")
        if spec is None:
            spec = entry.spec
        if context.action_shape != (len(spec.all_joints()),):
            raise ValueError(
                f"joint_residual action shape {context.action_shape} does not match the "
                f"{len(spec.all_joints())} joints of robot {spec.name!r}"
            )
        self.context = context
        model = spec.load_model()
        kw = {
            "walk": entry.walk,
            "kick": entry.kick,
            "lunge": entry.lunge,
            "capture": entry.capture,
            "dt": context.control_dt,
            "step_executor": context.step_executor,
        }
        self.nominal = MotionEngine(model, spec, **kw)
        self.actual = MotionEngine(model, spec, **kw)
        self.steps = StepController(self.actual, context.max_step_offset)
        self.reset()

    def reset(self) -> None:
        c = self.context
        for engine in (self.nominal, self.actual):
            engine.reset(c.motion, command=c.command, kick_leg=c.kick_leg)
        self.clipped_steps = 0

    def action(
        self,
        trigger: bool,
        dx: float,
        dy: float,
        attitude: tuple[float, float] | None = None,
        rate: tuple[float, float] | None = None,
    ) -> np.ndarray:
        """Offsets for the env's next step; starts a lunge in ``actual`` on ``trigger``.

        ``attitude`` and ``rate`` are the filtered (roll, pitch) and their rates of the
        observation: the same onboard estimate the env hands its own step executor (flying
        foot level, first leg, hip strategy), predicted ahead by the same controller.
        """
        self.steps.request(trigger, dx, dy, attitude=attitude, rate=rate)
        offset = self.steps.ctrl(attitude, rate) - self.nominal.step()
        offset = offset / self.context.residual_scale
        if np.any(np.abs(offset) > 1.0):
            self.clipped_steps += 1
        return np.clip(offset, -1.0, 1.0).astype(np.float32)
