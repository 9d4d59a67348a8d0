"""Where a step request meets the motion engine: the one path for every caller.

The env's ``step`` action mode and the reflex's ``joint_residual`` mode (which runs its own
copy of the open-loop engine, :mod:`pushbench.baselines.residual_lunge`) both ask for
recovery steps through a :class:`StepController`, so the step action means the same thing
in both and the trigger is decided in one place. The onboard attitude estimate the
executor levels the swing foot with is an argument of each call, never written into the
engine from outside; with its filtered rate, the controller hands the engine the estimate
predicted ``CaptureStepConfig.attitude_lead_s`` ahead (the filter's lag during a push).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from pushbench.envs.robot.motion_engine import FootTarget, MotionEngine

Attitude = tuple[float, float] | None
"""(roll, pitch) in rad from the robot's own IMU filter, or None (feet level with the trunk)."""
Rate = tuple[float, float] | None
"""(roll rate, pitch rate) in rad/s from the same filter, or None (no prediction)."""


class StepController:
    """Step requests and joint targets of one motion engine, one control period at a time.

    Each period: :meth:`request` (before the period's disturbances are applied: a recovery
    that starts from standing resets the gait phase they read), then :meth:`ctrl` for the
    servo targets. ``max_offset`` (m) is the step length at step action ±1.
    """

    def __init__(self, engine: MotionEngine, max_offset: float) -> None:
        if not (math.isfinite(max_offset) and max_offset > 0):
            raise ValueError(f"max_offset must be a finite number of m > 0, got {max_offset!r}")
        self.engine = engine
        self.max_offset = max_offset

    def decode(self, action: Sequence[float]) -> tuple[bool, float, float]:
        """The step action ``(trigger, dx, dy)`` as (step wanted, dx m, dy m): a step is
        wanted while ``trigger > 0``, to (dx, dy)·``max_offset`` in the heading frame."""
        m = self.max_offset
        return action[0] > 0.0, action[1] * m, action[2] * m

    def predicted(self, attitude: Attitude, rate: Rate) -> Attitude:
        """``attitude`` taken ``attitude_lead_s`` ahead along ``rate`` (as it is without a
        rate or a lead): the fixed-point filter's angle trails the trunk's by 30-40 ms
        while a push tips it, and the executor levels the swing foot and picks its first
        leg with the estimate."""
        lead = self.engine.capture_config.attitude_lead_s
        if attitude is None or rate is None or lead == 0.0:
            return attitude
        return attitude[0] + lead * rate[0], attitude[1] + lead * rate[1]

    def request(
        self, wanted: bool, dx: float, dy: float, attitude: Attitude, rate: Rate = None
    ) -> None:
        """Ask the engine's executor for a step to (dx, dy) m this period if ``wanted``
        (send it every period for as long as the step is wanted)."""
        if wanted:
            self.engine.request_step(dx, dy, attitude=self.predicted(attitude, rate))

    def ctrl(self, attitude: Attitude, rate: Rate = None) -> np.ndarray:
        """Advance the engine one period; the actuator targets."""
        return self.engine.step(self.predicted(attitude, rate))

    def advance(
        self, attitude: Attitude, rate: Rate = None
    ) -> tuple[dict[str, FootTarget], float, bool]:
        """:meth:`ctrl` up to the leg IK (``MotionEngine.advance``): the period's foot
        targets, lean and clamp flag, for a caller that runs the IK of many robots at once
        (``ctrl(a, r)`` is ``engine.ctrl_from_feet(*advance(a, r))``)."""
        return self.engine.advance(self.predicted(attitude, rate))
