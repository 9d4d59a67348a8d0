"""The paper's reference policy: instability classifier (§3) + lunge-step reflex (§4).

Each step the detector reads the filtered IMU part of the observation. On an alarm the reflex
computes a new foot position from the attitude and its rate (the paper: "by means of the
calculated attitude and velocity of the robot, a new foot position for the swing leg is
computed") and asks for a lunge: in ``step`` mode through the env's step request (the env's
lunge executor moves the foot along a lift-move-place trajectory by leg IK), in
``joint_residual`` mode by running the same executor itself and sending the joint offsets.

Foot placement: a pendulum of height ``h`` tilted by ``θ`` moving at ``θ̇`` is caught by a step
to its capture point ``h·(θ + θ̇/ω₀)``, ``ω₀ = √(g/h)`` — the same attitude-plus-rate
combination as the paper's instability measure L. Angles are taken relative to a slow
running mean (the posture the motion holds, e.g. the walking lean), like the classifier's
adaptive neutral, so a miscalibrated accelerometer does not bias the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pushbench.baselines.policy_api import DetectorOutput, PolicyContext

G = 9.81


@dataclass(frozen=True)
class ReflexParams:
    """Trigger and foot placement of the lunge (the paper's §4).

    ``trigger_scale`` and ``step_gain`` were **tuned on the training split only** with
    ``pushbench tune-reflex --trigger-scales 0.6 0.8 0.9 1.0`` (closed loop on the 255
    walking episodes of ``train-push-v0`` and the 68 of ``train-undisturbed-v0``; 18 min on 2
    cores): survival 0.314 against 0.294 without a reflex, where the plain alarm with the full
    capture-point step (1.0, 1.0) reached 0.271. A full capture-point step makes the walking
    lunge a velocity burst the gait cannot carry; earlier triggers (0.6, 0.8) survive about as
    often but step 17 and 0.7 times a minute while nothing pushes the robot (and at 0.6 made
    it fall), so the search admits only candidates with no undisturbed fall and at most 0.2
    steps per minute. The detection track still reports the alarm at score 1.
    """

    pendulum_height: float = 0.30  # m, trunk IMU / CoM height of the pendulum model
    step_gain: float = 0.15  # x capture-point offset
    min_step: float = 0.03  # m, never a step smaller than this once triggered
    neutral_time_constant: float = 0.5  # s, running mean of the held posture
    min_lateral: float = 0.015  # m, lateral part that picks the stepping leg
    trigger_scale: float = 0.9  # step when the detector's score exceeds this (1: its alarm)

    def __post_init__(self) -> None:
        for name in ("pendulum_height", "step_gain", "neutral_time_constant", "trigger_scale"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"ReflexParams.{name} must be > 0, got {v!r}")
        for name in ("min_step", "min_lateral"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"ReflexParams.{name} must be >= 0, got {v!r}")


DETECTORS = ("paper", "threshold")


def make_detector(kind: str, dt: float) -> Any:
    """The paper's classifier or the threshold baseline, with their tuned defaults."""
    if kind == "paper":
        from pushbench.baselines.classifier import ClassifierParams, InstabilityClassifier

        return InstabilityClassifier(ClassifierParams(), dt)
    if kind == "threshold":
        from pushbench.baselines.threshold_detector import ThresholdDetector, ThresholdParams

        return ThresholdDetector(ThresholdParams(), dt)
    raise ValueError(f"detector must be one of {DETECTORS}, got {kind!r}")


class ReflexPolicy:
    """Detector + lunge reflex behind the common ``predict`` interface.

    ``detector`` is ``"paper"`` (the §3 classifier) or ``"threshold"`` (a RoboCup-style
    fall checker without the adaptive neutral), or any object with ``reset()`` and
    ``update(roll, pitch, roll_rate, pitch_rate) -> DetectorOutput``. ``react=False`` keeps
    the detector running but never steps (the detection track).
    """

    def __init__(
        self,
        context: PolicyContext,
        detector: str | Any = "paper",
        params: ReflexParams | None = None,
        react: bool = True,
    ) -> None:
        if context.action_mode not in ("step", "joint_residual"):
            raise ValueError(f"unsupported action_mode {context.action_mode!r}")
        self.context = context
        self.params = params or ReflexParams()
        self.detector = (
            make_detector(detector, context.control_dt) if isinstance(detector, str) else detector
        )
        self.name = f"{detector}-reflex" if isinstance(detector, str) else "custom-reflex"
        self.react = react
        self._slices = context.slices()
        for key in ("roll", "pitch", "roll_rate", "pitch_rate", "lunge_active"):
            if key not in self._slices:
                raise ValueError(f"the observation has no {key!r}: {list(self._slices)}")
        self._residual = None
        if context.action_mode == "joint_residual":
            from pushbench.baselines.residual_lunge import ResidualLunge

            self._residual = ResidualLunge(context)
        self.reset()

    def reset(self) -> None:
        self.detector.reset()
        self._neutral = [0.0, 0.0]
        self._started = False
        self.detection: DetectorOutput | None = None
        self.last_step: tuple[float, float] | None = None
        if self._residual is not None:
            self._residual.reset()

    def step_offset(
        self, roll: float, pitch: float, roll_rate: float, pitch_rate: float
    ) -> tuple[float, float]:
        """Capture-point step (dx forward, dy left) in m, before the executor's reach cap."""
        p = self.params
        h = p.pendulum_height
        w0 = math.sqrt(G / h)
        # Pitch > 0 is nose down (falling forward: step +x); roll > 0 lifts the left side
        # (falling right: step -y).
        dx = p.step_gain * h * ((pitch - self._neutral[1]) + pitch_rate / w0)
        dy = -p.step_gain * h * ((roll - self._neutral[0]) + roll_rate / w0)
        norm = math.hypot(dx, dy)
        if 0.0 < norm < p.min_step:
            dx, dy = dx * p.min_step / norm, dy * p.min_step / norm
        if abs(dy) < p.min_lateral:
            dy = 0.0  # sagittal: let the executor pick the leg
        return dx, dy

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | bool | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()
        obs = np.asarray(observation, dtype=np.float64).reshape(-1)
        s = self._slices
        roll, pitch = float(obs[s["roll"]][0]), float(obs[s["pitch"]][0])
        roll_rate, pitch_rate = float(obs[s["roll_rate"]][0]), float(obs[s["pitch_rate"]][0])
        if self._residual is None:
            lunging = float(obs[s["lunge_active"]][0]) > 0.5
        else:  # the env's own engine never lunges in this mode: the reflex's copy does
            lunging = self._residual.actual.motion == "lunge"
        if not self._started:
            self._neutral, self._started = [roll, pitch], True
        else:
            a = self.context.control_dt / self.params.neutral_time_constant
            if not lunging:
                self._neutral = [
                    n + a * (v - n) for n, v in zip(self._neutral, (roll, pitch), strict=True)
                ]
        self.detection = self.detector.update(roll, pitch, roll_rate, pitch_rate)
        # While the lunge foot is in the air keep re-aiming it as the fall develops.
        stepping = self.detection.score > self.params.trigger_scale
        trigger = self.react and (stepping or lunging)
        dx = dy = 0.0
        if trigger:
            dx, dy = self.step_offset(roll, pitch, roll_rate, pitch_rate)
            self.last_step = (dx, dy)
        if self._residual is not None:
            return self._residual.action(trigger, dx, dy, (roll, pitch)), state
        action = np.zeros(self.context.action_shape, dtype=np.float32)
        if trigger:
            m = self.context.max_step_offset
            action[:] = (1.0, max(-1.0, min(1.0, dx / m)), max(-1.0, min(1.0, dy / m)))
        return action, state
