"""The paper's reference policy: instability classifier (§3) + the step reflex (§4).

Each step the detector reads the filtered IMU part of the observation. On an alarm (or once
the capture point is far out, which a slow tip-over reaches before the classifier's adaptive
neutral lets it alarm) the reflex computes a new foot position from the attitude and its
rate (the paper: "by means of the calculated attitude and velocity of the robot, a new foot
position for the swing leg is computed") and requests the step every period while it is
needed: in ``step`` mode through the env's step action, in ``joint_residual`` mode by
running the same motion-engine executor itself and sending the joint offsets. The env's
``step_executor`` carries it out: capture steps (``paper-reflex``) or the paper's literal
one-shot lunge (``paper-lunge``, :data:`PAPER_LUNGE_PARAMS`).

Foot placement: a pendulum of height ``h`` tilted by ``θ`` moving at ``θ̇`` is caught by a step
to its capture point ``h·(θ + θ̇/ω₀)``, ``ω₀ = √(g/h)`` — the same attitude-plus-rate
combination as the paper's instability measure L. Angles are taken relative to a slow
running mean (the posture the motion holds, e.g. the walking lean), like the classifier's
adaptive neutral, so a miscalibrated accelerometer does not bias the step.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pushbench.baselines.policy_api import DetectorOutput, PolicyContext
from pushbench.envs.robot.reflex_defaults import REFLEX_DEFAULTS as _DEFAULTS

G = 9.81


@dataclass(frozen=True)
class ReflexParams:
    """Trigger and foot placement of the recovery step.

    The step goes to the capture point: ``step_gain`` x ``h·(θ + θ̇/ω₀)`` (angles from the
    held posture: the filtered angle minus its running mean over ``neutral_time_constant``,
    or with ``tilt_source="gyro"`` the filtered rate integrated with that leak), predicted
    ``latency_s`` ahead along the pendulum's divergence ``e^(ω₀·t)``. It is requested once
    the detector's score exceeds ``trigger_scale`` or the capture point is far out (the
    classifier's adaptive neutral absorbs a slow tip-over that the capture point still sees):
    ``stand_capture_trigger`` m standing, ``capture_trigger`` kicking, and walking
    ``walk_capture_trigger + capture_trigger_per_speed x hypot(vx, vy)`` of the command the
    gait follows (the observation's ``command``): walking sways the capture-point estimate
    the more the faster the gait, and the walking trigger rides above that sway
    (``pushbench trigger-envelope`` measures it). While the robot is stepping the step is
    requested for as long as the capture point is ``continue_offset`` m or more out (the step
    controller releases the recovery when requests stop).

    Fields (unit; allowed values):

    * ``pendulum_height`` (m; finite, > 0): ``h``, the CoM height of the pendulum model (at
      the robot's ``home``); ``ω₀ = √(g/h)``.
    * ``step_gain`` (x the capture-point offset; finite, > 0): the step requested.
    * ``min_step`` (m; finite, >= 0): a step requested is never shorter than this.
    * ``neutral_time_constant`` (s; finite, > 0): the running mean of the held posture (and
      the leak of the gyro tilt).
    * ``min_lateral`` (m; finite, >= 0): a capture point less far out sideways than this makes
      a sagittal request (the executor picks the leg).
    * ``trigger_scale`` (x the detector's score; finite, > 0): step when the score exceeds it
      (1: the detector's own alarm).
    * ``latency_s`` (s; finite, >= 0): how far ahead the capture point is predicted.
    * ``continue_offset`` (m; finite, >= 0): while stepping, keep requesting while the capture
      point is this far out.
    * ``tilt_source`` (``"filter"`` or ``"gyro"``): the tilt the capture point is computed
      from: the filtered angle minus its running mean, or the leaky integral of the rate.
    * ``capture_trigger`` (m; > 0, ``inf``: off): also step when the capture point is this
      far out, kicking.
    * ``walk_capture_trigger`` (m; > 0, ``inf``: off): the same while walking, at zero
      commanded speed.
    * ``capture_trigger_per_speed`` (m per m/s; finite, >= 0): what the walking trigger adds
      per m/s of the walking command's speed.
    * ``stand_capture_trigger`` (m; > 0, ``inf``: off): the same while the env's motion is
      standing.

    The defaults are the kid-size robot's, kept as plain data in
    :data:`pushbench.envs.robot.reflex_defaults.REFLEX_DEFAULTS` so that a robot module can
    scale them without importing ``baselines``. How they were chosen, on the training split
    only (the commands, the episodes and the figures): ``docs/tuning.md``.
    """

    pendulum_height: float = _DEFAULTS["pendulum_height"]
    step_gain: float = _DEFAULTS["step_gain"]
    min_step: float = _DEFAULTS["min_step"]
    neutral_time_constant: float = _DEFAULTS["neutral_time_constant"]
    min_lateral: float = _DEFAULTS["min_lateral"]
    trigger_scale: float = _DEFAULTS["trigger_scale"]
    latency_s: float = _DEFAULTS["latency_s"]
    continue_offset: float = _DEFAULTS["continue_offset"]
    tilt_source: str = _DEFAULTS["tilt_source"]
    capture_trigger: float = _DEFAULTS["capture_trigger"]
    walk_capture_trigger: float = _DEFAULTS["walk_capture_trigger"]
    capture_trigger_per_speed: float = _DEFAULTS["capture_trigger_per_speed"]
    stand_capture_trigger: float = _DEFAULTS["stand_capture_trigger"]

    def __post_init__(self) -> None:
        for name in ("pendulum_height", "step_gain", "neutral_time_constant", "trigger_scale"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"ReflexParams.{name} must be > 0, got {v!r}")
        if self.tilt_source not in ("filter", "gyro"):
            raise ValueError(
                f"ReflexParams.tilt_source must be 'filter' or 'gyro', got {self.tilt_source!r}"
            )
        for name in ("capture_trigger", "walk_capture_trigger", "stand_capture_trigger"):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"ReflexParams.{name} must be > 0 m (inf: off), got {v!r}")
        for name in (
            "min_step", "min_lateral", "latency_s", "continue_offset", "capture_trigger_per_speed"
        ):  # fmt: skip
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"ReflexParams.{name} must be >= 0, got {v!r}")


PAPER_LUNGE_PARAMS = ReflexParams(
    pendulum_height=0.30,
    step_gain=0.15,
    trigger_scale=0.9,
    latency_s=0.0,
    continue_offset=0.0,
    capture_trigger=math.inf,
    walk_capture_trigger=math.inf,
    capture_trigger_per_speed=0.0,
    stand_capture_trigger=math.inf,
)
"""The paper's literal one-shot lunge (``paper-lunge``, the env's ``step_executor="lunge"``):
trigger 0.9 x the alarm and 0.15 x the capture point, no capture-point trigger (where these
values come from: ``docs/tuning.md``)."""


def robot_reflex_params(robot: Any = "kidsize", **overrides: Any) -> ReflexParams:
    """The reflex's defaults for a robot (a registered name or its ``Robot`` entry):
    ``ReflexParams()`` with the entries of its ``Robot.reflex`` (pendulum height, trigger
    distances ...), then ``overrides``."""
    from pushbench.envs.robots import Robot, get_robot

    entry = robot if isinstance(robot, Robot) else get_robot(robot)
    return dataclasses.replace(ReflexParams(), **{**entry.reflex, **overrides})


DETECTORS = ("paper", "threshold", "early")


def make_detector(kind: str, dt: float) -> Any:
    """The paper's classifier or the threshold baseline, with their tuned defaults, or the
    paper's classifier with its early-warning preset (``"early"``,
    :data:`~pushbench.baselines.classifier.EARLY_WARNING_PARAMS`)."""
    if kind in ("paper", "early"):
        from pushbench.baselines.classifier import (
            EARLY_WARNING_PARAMS,
            ClassifierParams,
            InstabilityClassifier,
        )

        return InstabilityClassifier(
            EARLY_WARNING_PARAMS if kind == "early" else ClassifierParams(), dt
        )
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
        self.params = params or robot_reflex_params(context.robot_entry or context.robot)
        self.detector = (
            make_detector(detector, context.control_dt) if isinstance(detector, str) else detector
        )
        self.name = f"{detector}-reflex" if isinstance(detector, str) else "custom-reflex"
        self.react = react
        self._slices = context.slices()
        for key in ("roll", "pitch", "roll_rate", "pitch_rate", "lunge_active"):
            if key not in self._slices:
                raise ValueError(f"the observation has no {key!r}: {list(self._slices)}")
        # Standing, the capture point is quiet (no gait sway): it can trigger sooner.
        # Walking, the gait sways it the more the faster it walks: see capture_threshold.
        p = self.params
        self._capture_trigger = {
            "stand": p.stand_capture_trigger,
            "walk": p.walk_capture_trigger,
        }.get(context.motion, p.capture_trigger)
        self._per_speed = p.capture_trigger_per_speed if context.motion == "walk" else 0.0
        if self._per_speed > 0.0 and "command" not in self._slices:
            raise ValueError(
                "ReflexParams.capture_trigger_per_speed > 0 reads the walking command: the "
                f"observation has no 'command': {list(self._slices)}"
            )
        self._residual = None
        if context.action_mode == "joint_residual":
            from pushbench.baselines.residual_lunge import ResidualLunge

            self._residual = ResidualLunge(context)
        self.reset()

    def reset(self) -> None:
        self.detector.reset()
        self._neutral = [0.0, 0.0]
        self._gyro_tilt = [0.0, 0.0]
        self._started = False
        self.detection: DetectorOutput | None = None
        self.last_step: tuple[float, float] | None = None
        self.proposed_step = (0.0, 0.0)  # the capture-point step of the last period
        self.capture_offset = 0.0
        self.capture_threshold = self._capture_trigger  # m, the capture trigger of the period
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
        # (falling right: step -y). The capture point runs away as e^(w0 t) ahead.
        k = h * math.exp(w0 * p.latency_s)
        if p.tilt_source == "gyro":
            d_roll, d_pitch = self._gyro_tilt
        else:
            d_roll, d_pitch = roll - self._neutral[0], pitch - self._neutral[1]
        xi_x = k * (d_pitch + pitch_rate / w0)
        xi_y = -k * (d_roll + roll_rate / w0)
        self.capture_offset = math.hypot(xi_x, xi_y)  # m, the capture point's excursion
        dx, dy = p.step_gain * xi_x, p.step_gain * xi_y
        norm = math.hypot(dx, dy)
        if 0.0 < norm < p.min_step:
            dx, dy = dx * p.min_step / norm, dy * p.min_step / norm
        if abs(xi_y) < p.min_lateral:
            # Sagittal: let the executor pick the leg. The test is on the capture point's
            # own sideways excursion, not on the step_gain-scaled step: a capture point
            # out past a foot's outer edge (8 cm) makes only 1.2 cm of step at gain 0.15,
            # and treated as sagittal it took the unloaded leg, which cannot reach it.
            dy = 0.0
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
            lunging = self._residual.actual.stepping
        dt = self.context.control_dt
        leak = dt / self.params.neutral_time_constant
        g = self._gyro_tilt  # the filtered rates integrated, leaking to 0: no angle lag
        g[0] += roll_rate * dt - leak * g[0]
        g[1] += pitch_rate * dt - leak * g[1]
        if not self._started:
            self._neutral, self._started = [roll, pitch], True
        else:
            a = leak
            if not lunging:
                self._neutral = [
                    n + a * (v - n) for n, v in zip(self._neutral, (roll, pitch), strict=True)
                ]
        self.detection = self.detector.update(roll, pitch, roll_rate, pitch_rate)
        # While stepping keep re-aiming the step as the fall develops (the lunge's foot in
        # the air; the capture steps for as long as the capture point is still out).
        dx, dy = self.step_offset(roll, pitch, roll_rate, pitch_rate)
        self.proposed_step = (dx, dy)  # requested or not (the residual reflex reads it)
        alarm = self.detection.score > self.params.trigger_scale
        if self._per_speed > 0.0:
            # The gait's own capture-point sway grows with its speed (at 0.2 m/s it reaches
            # 0.1 m undisturbed): the trigger rides that far above it.
            cmd = obs[s["command"]]
            speed = math.hypot(float(cmd[0]), float(cmd[1]))
            self.capture_threshold = self._capture_trigger + self._per_speed * speed
        alarm = alarm or self.capture_offset > self.capture_threshold
        trigger = False
        if self.react and (alarm or lunging):
            if self.context.step_executor == "lunge":
                trigger = True
            else:
                trigger = alarm or self.capture_offset >= self.params.continue_offset
        if trigger:
            self.last_step = (dx, dy)
        else:
            dx = dy = 0.0
        if self._residual is not None:
            rates = (roll_rate, pitch_rate)
            return self._residual.action(trigger, dx, dy, (roll, pitch), rates), state
        if trigger:
            return self.context.step_action(dx, dy), state
        return np.zeros(self.context.action_shape, dtype=np.float32), state
