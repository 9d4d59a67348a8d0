"""The one interface every policy and detector of the benchmark shares (SB3-style).

A policy answers ``predict(obs, state=None, episode_start=None, deterministic=True)`` with
``(action, state)`` like a Stable-Baselines3 model, so the runner evaluates the paper's
reflex, no reflex, learned detectors and SB3 agents the same way. Policies that also detect
instabilities expose their last :class:`DetectorOutput` as ``detection``, which the
detection track reads (with the reaction disabled).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from pushbench.envs.robot.motion_config import CONTROL_DT


@dataclass(frozen=True)
class PolicyContext:
    """What a policy may know about the env it acts in (never the simulator's state)."""

    observation_structure: Mapping[str, int]
    action_mode: str  # "step" or "joint_residual"
    action_shape: tuple[int, ...]
    control_dt: float = CONTROL_DT
    max_step_offset: float = 0.1  # m at action +-1 (step mode)
    residual_scale: float = 0.15  # rad at action +-1 (joint_residual mode)
    # The motion the env was asked for (its configuration, not its state): a policy that
    # acts in joint_residual mode replays the open-loop motion engine to know the targets.
    motion: str = "walk"
    command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    kick_leg: str = "left"
    step_executor: str = "capture"  # how the env carries out a step request (step mode)
    robot: str = "kidsize"  # the registered robot the env simulates (pushbench.envs.robots)
    # Its Robot entry (None: look ``robot`` up by name): an env made with an unregistered
    # Robot object hands its policies the entry itself.
    robot_entry: Any = field(default=None, compare=False, repr=False)

    @classmethod
    def from_env(cls, env: Any) -> PolicyContext:
        u = env.unwrapped
        return cls(
            observation_structure=dict(u.observation_structure),
            action_mode=u.action_mode,
            action_shape=tuple(env.action_space.shape),
            control_dt=float(u.control_dt),
            max_step_offset=float(u.max_step_offset),
            residual_scale=float(u.residual_scale),
            motion=u.motion,
            command=tuple(u.command),
            kick_leg=u.kick_leg,
            step_executor=getattr(u, "step_executor", "capture"),
            robot=getattr(u, "robot", "kidsize"),
            robot_entry=getattr(u, "robot_entry", None),
        )

    def step_action(self, dx: float, dy: float) -> np.ndarray:
        """The ``step`` mode action that requests a step of (``dx``, ``dy``) m: (1, dx, dy)
        over ``max_step_offset``, each clipped to [-1, 1] (the env caps the length again)."""
        m = self.max_step_offset
        return np.array(
            (1.0, max(-1.0, min(1.0, dx / m)), max(-1.0, min(1.0, dy / m))), dtype=np.float32
        )

    def slices(self) -> dict[str, slice]:
        """Observation name -> slice into the flat observation."""
        out, start = {}, 0
        for name, size in self.observation_structure.items():
            out[name] = slice(start, start + size)
            start += size
        return out


@dataclass(frozen=True)
class DetectorOutput:
    """One step of an instability detector.

    ``score`` is the detector's normalised instability: it alarms when ``score > 1``, and
    scaling all its bounds by ``s`` is the same as alarming when ``score > s`` (the ROC
    sweeps ``s``). ``direction_deg`` is where the robot is falling towards in its heading
    frame (0 forward, 90 left), ``intensity`` how strongly (detector units).
    """

    unstable: bool
    score: float
    direction_deg: float = math.nan
    intensity: float = 0.0


@runtime_checkable
class Detector(Protocol):
    """An instability detector the reflex can drive (the paper's classifier, the threshold
    baseline, the learned detector, or a user's): one ``update`` per control period with
    the filtered attitude (rad) and rates (rad/s)."""

    def reset(self) -> None:
        """Forget the episode (a fresh detector's state)."""
        ...

    def update(
        self, roll: float, pitch: float, roll_rate: float, pitch_rate: float
    ) -> DetectorOutput:
        """This period's verdict."""
        ...


@runtime_checkable
class Policy(Protocol):
    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | bool | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


class NoReflexPolicy:
    """Does nothing: the motion engine alone (the benchmark's floor)."""

    name = "no-reflex"

    def __init__(self, context: PolicyContext) -> None:
        self.context = context
        self.detection: DetectorOutput | None = None

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | bool | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        return np.zeros(self.context.action_shape, dtype=np.float32), state
