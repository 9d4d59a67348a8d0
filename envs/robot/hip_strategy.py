"""The hip strategy: the trunk bends at the hips against its pitch.

Leaning the upper body forward when the trunk pitches back (and back when it pitches
forward) moves its mass back over the feet; the step executors add it to the gait's lean.
"""

from __future__ import annotations

from pushbench.envs.robot.attitude_reference import Attitude
from pushbench.envs.robot.motion_config import CaptureStepConfig, LungeConfig


def walking_hip_lean(config: CaptureStepConfig, error: Attitude | None) -> float:
    """Rad of trunk lean a walking recovery takes off the gait's: ``walk_hip_gain`` times
    the trunk's pitch ``error`` away from its held posture, capped at ``max_walk_hip_lean``."""
    if config.walk_hip_gain == 0.0 or error is None:
        return 0.0
    lean = config.walk_hip_gain * error[1]
    return max(-config.max_walk_hip_lean, min(config.max_walk_hip_lean, lean))


def lunge_hip_lean(
    lean: float, config: LungeConfig, estimate: Attitude | None, at_start: Attitude | None
) -> float:
    """The lunge's trunk lean during its hold and step back: ``lean`` less ``hip_gain``
    times the pitch of the onboard ``estimate`` away from the one ``at_start`` of the lunge
    (capped at ``max_hip_lean``); ``lean`` itself without either estimate."""
    if estimate is None or at_start is None:
        return lean
    error = estimate[1] - at_start[1]
    return lean - max(-config.max_hip_lean, min(config.max_hip_lean, config.hip_gain * error))
