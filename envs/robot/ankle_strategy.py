"""The ankle strategy of a recovery: the feet on the floor pitch against the trunk's tilt.

Pressing the toes down when the trunk pitches forward (the heels when it pitches back)
moves the centre of pressure under the falling side of the support, which slows the fall
before a step lands.
"""

from __future__ import annotations

from pushbench.envs.robot.attitude_reference import Attitude
from pushbench.envs.robot.motion_config import CaptureStepConfig


def ankle_pitch(config: CaptureStepConfig, error: Attitude | None) -> float:
    """Rad of pitch added to a foot on the floor (in the trunk frame): ``ankle_gain`` times
    the trunk's pitch ``error`` away from its held posture (0 without an estimate)."""
    g = config.ankle_gain
    if g == 0.0 or error is None:
        return 0.0
    return g * error[1]
