"""The common RoboCup fall checker: fixed thresholds on the filtered angle and rate.

Per axis it alarms when ``|Φ|/Φ_th + |ω|/ω_th > 1`` on the raw filtered values, with no
adaptive neutral: the baseline the paper's classifier (:mod:`pushbench.baselines.classifier`)
is compared against. Without a neutral it cannot tell a held lean (walking's supine posture,
a miscalibrated accelerometer) from a fall, which is exactly what the comparison shows.
Signs as in the classifier: roll > 0 = left side up = falling right, pitch > 0 = nose down =
falling forward; directions in the heading frame (0 forward, 90 left).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

from pushbench.baselines.policy_api import DetectorOutput


@dataclass(frozen=True)
class ThresholdParams:
    """Thresholds of :class:`ThresholdDetector` (rad, rad/s), each a finite number > 0.

    The defaults come from the same command, data and rule as
    :class:`~pushbench.baselines.classifier.ClassifierParams`' bounds (``pushbench
    tune-classifier`` on the training split only; the figures: ``docs/tuning.md``).
    """

    roll_angle: float = 0.4607
    """Φ_th for roll, rad."""
    roll_rate: float = 1.8428
    """ω_th for roll, rad/s."""
    pitch_angle: float = 0.4607
    """Φ_th for pitch, rad."""
    pitch_rate: float = 3.6857
    """ω_th for pitch, rad/s."""

    def __post_init__(self) -> None:
        """Every threshold must be a finite number > 0 (the message names field and value)."""
        for f in fields(self):
            v = getattr(self, f.name)
            if not (
                isinstance(v, int | float)
                and not isinstance(v, bool)
                and math.isfinite(v)
                and v > 0
            ):
                raise ValueError(f"ThresholdParams.{f.name} must be a finite number > 0, got {v!r}")
            object.__setattr__(self, f.name, float(v))

    def scaled(self, s: float) -> ThresholdParams:
        """Every threshold times ``s`` (> 0): the same as alarming at ``score > s``."""
        if not (isinstance(s, int | float) and math.isfinite(s) and s > 0):
            raise ValueError(f"scaled(s): s must be a finite number > 0, got {s!r}")
        return ThresholdParams(**{f.name: getattr(self, f.name) * s for f in fields(self)})


class ThresholdDetector:
    """Stateless per step; ``score = max(roll sum, pitch sum)``, ``unstable = score > 1``.

    ``direction_deg`` comes from the axis signs: each axis points to the side of its larger
    term (angle or rate), weighted by its sum, so a pure forward tip reads 0°, a pure left
    tip 90°, and both at once the diagonal in between. ``intensity`` equals ``score``.
    """

    def __init__(self, params: ThresholdParams | None = None, dt: float = 0.01) -> None:
        self.params = params or ThresholdParams()
        self.dt = float(dt)
        p = self.params
        self._inv = (1.0 / p.roll_angle, 1.0 / p.roll_rate, 1.0 / p.pitch_angle, 1.0 / p.pitch_rate)
        self.reset()

    def reset(self) -> None:
        """No state to clear; kept for the detector interface."""
        self.sums: tuple[float, float] = (0.0, 0.0)
        self.last = DetectorOutput(False, 0.0)

    def update(
        self, roll: float, pitch: float, roll_rate: float, pitch_rate: float
    ) -> DetectorOutput:
        """One step with the filtered attitude (rad) and rates (rad/s)."""
        ia_r, iw_r, ia_p, iw_p = self._inv
        ar, wr = abs(roll) * ia_r, abs(roll_rate) * iw_r
        ap, wp = abs(pitch) * ia_p, abs(pitch_rate) * iw_p
        s_roll, s_pitch = ar + wr, ap + wp
        score = max(s_roll, s_pitch)
        if not math.isfinite(score):
            score, s_roll, s_pitch = 0.0, 0.0, 0.0
        self.sums = (s_roll, s_pitch)
        sign_r = math.copysign(1.0, roll if ar >= wr else roll_rate)
        sign_p = math.copysign(1.0, pitch if ap >= wp else pitch_rate)
        left, forward = -sign_r * s_roll, sign_p * s_pitch
        direction = math.degrees(math.atan2(left, forward)) % 360.0 if score > 0 else math.nan
        self.last = DetectorOutput(score > 1.0, score, direction, score)
        return self.last

    def from_observation(self, obs: Sequence[float], slices: Mapping[str, slice]) -> DetectorOutput:
        """:meth:`update` with the values read from a flat env observation."""
        names = ("roll", "pitch", "roll_rate", "pitch_rate")
        return self.update(*(float(obs[slices[n].start]) for n in names))
