"""The reflex's parameters for the kid-size robot, as plain data below ``envs/robots/``.

:class:`pushbench.baselines.reflex.ReflexParams` takes its defaults from here (its docstring
says what each field means). A robot module scales them without importing ``baselines``
(``froude_scale(..., reflex_defaults=REFLEX_DEFAULTS)``, :mod:`pushbench.envs.robots.scaling`);
a ``Robot.reflex`` dict holds the values of a robot that differ from these.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

REFLEX_DEFAULTS: Mapping[str, Any] = MappingProxyType(
    {
        "pendulum_height": 0.27,  # m, CoM height of the pendulum model (at ``home``)
        "step_gain": 0.15,  # x capture-point offset
        "min_step": 0.03,  # m, never a step smaller than this once triggered
        "neutral_time_constant": 0.5,  # s, running mean of the held posture
        "min_lateral": 0.015,  # m, capture point's sideways excursion: a sideways request
        "trigger_scale": 0.9,  # step when the detector's score exceeds this (1: its alarm)
        "latency_s": 0.0,  # s, capture point predicted this far ahead
        "continue_offset": 0.02,  # m, keep requesting while stepping and ξ is this far out
        "tilt_source": "filter",  # "filter": angle - its running mean; "gyro": leaky ∫rate
        "capture_trigger": 0.1,  # m, also step when the capture point is this far out (kick)
        "walk_capture_trigger": 0.063,  # m, the same while walking, at zero commanded speed
        "capture_trigger_per_speed": 0.28,  # m per m/s of the walking command's speed
        "stand_capture_trigger": 0.06,  # m, the same while the env's motion is standing
    }
)
"""``ReflexParams`` field -> its default (read-only), in the fields' order."""

__all__ = ["REFLEX_DEFAULTS"]
