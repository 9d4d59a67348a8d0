"""Learnable step actions on the capture-step controller: the residual reflex and its kin.

A learned agent in ``step`` mode that writes the env's raw step request (trigger, offset)
starts far from anything sensible: a random policy steps half the time to random places.
These wrappers give it an action in which doing nothing, or one small move, is already
sensible. Each control period the reference reflex (:class:`~pushbench.baselines.reflex.
ReflexPolicy`, the paper's classifier) reads the observation and proposes its step request;
the agent's action is read relative to it:

| index | ``mode="residual"`` (``residual-reflex:PATH``) | ``mode="capture"`` | \
``mode="capture_point"`` |
|---|---|---|---|
| 0 | timing: the reference's thresholds x ``2^(-timing_range·a0)`` | step if ``a0 > 0.5`` | \
timing: the capture-point threshold alone x ``2^(-timing_range·a0)`` |
| 1 | forward placement: reference dx + ``a1·placement_range`` m | the same | the same |
| 2 | lateral placement: reference dy + ``a2·placement_range`` m | the same | the same |

Every action entry is in [-1, 1]. In ``residual`` mode the action 0 *is* the reference, bit
for bit (the same comparisons as the reflex's own trigger): ``a0 > 0`` steps earlier (lower
thresholds on the classifier's score and the capture point's excursion), ``a0 < 0`` later;
while a recovery runs the reference's request to continue is kept (the agent may only add
to it). In ``capture`` mode the agent decides when to step (above :data:`CAPTURE_TRIGGER`,
so that a policy starting near 0 rarely steps), and 0 is the undisturbed gait. In
``capture_point`` mode the paper's classifier has no say: the agent starts at a capture-point
threshold reflex (the step when the capture point leaves its band, continued while it is
out) and learns when, relative to that threshold, and where to step;
where it steps is the reflex's capture-point target (the step it would request now) plus a
bounded correction. The placement is capped to the env's ``max_step_offset`` like the
reflex's.

The agent observes the env's observation followed by :data:`FEATURES` (what the reference
would do now), so it can learn what to add to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from pushbench.baselines.policy_api import PolicyContext

MODES: tuple[str, ...] = ("residual", "capture", "capture_point")
FEATURES: tuple[str, ...] = (
    "reference_trigger",  # 1 when the reference requests a step this period, else 0
    "reference_dx",  # the reference's step forward / max_step_offset (requested or not)
    "reference_dy",  # the same, left
    "reference_margin",  # max(score / trigger_scale, excursion / capture trigger), <= 10
    "capture_offset",  # m, the capture point's excursion from the held posture
)
MAX_MARGIN = 10.0  # the margin feature saturates here (the trigger is at 1)
CAPTURE_TRIGGER = 0.5  # capture mode: a0 above this requests a step


@dataclass(frozen=True)
class ResidualReflexParams:
    """How far the agent may move the reference: ``timing_range`` octaves of the trigger
    thresholds at ``|a0| = 1``, ``placement_range`` m of step offset at ``|a1|, |a2| = 1``."""

    mode: str = "residual"
    timing_range: float = 1.0
    placement_range: float = 0.03
    detector: str = "paper"
    earlier_only: bool = False
    """``residual`` mode: a0 < 0 reads as 0, so the agent may bring the reference's step
    earlier but never remove or delay it (the reference's decision is a floor)."""

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"ResidualReflexParams.mode must be one of {MODES}, got {self.mode!r}")
        if not isinstance(self.earlier_only, bool):
            raise ValueError(
                f"ResidualReflexParams.earlier_only must be True or False, got "
                f"{self.earlier_only!r}"
            )
        if self.earlier_only and self.mode != "residual":
            raise ValueError(
                f"ResidualReflexParams.earlier_only bounds the residual mode's timing, got "
                f"mode={self.mode!r}"
            )
        for name, high in (("timing_range", 4.0), ("placement_range", 0.2)):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and 0.0 <= v <= high):
                raise ValueError(f"ResidualReflexParams.{name} must be in [0, {high}], got {v!r}")
        if self.detector not in ("paper", "threshold"):
            raise ValueError(
                f"ResidualReflexParams.detector must be 'paper' or 'threshold', got "
                f"{self.detector!r}"
            )


class ReflexResidual:
    """The reference reflex plus an agent's correction, one env at a time.

    Call :meth:`features` once per observation (it advances the reflex's filters), then
    :meth:`env_action` with the agent's action for that observation.
    """

    def __init__(self, context: PolicyContext, params: ResidualReflexParams | None = None):
        from pushbench.baselines.reflex import ReflexPolicy

        if context.action_mode != "step":
            raise ValueError(
                f"the residual reflex acts through the step request: it needs the env's "
                f"action_mode='step', got {context.action_mode!r}"
            )
        self.context = context
        self.params = params or ResidualReflexParams()
        self.reflex = ReflexPolicy(context, detector=self.params.detector)
        self._slices = context.slices()
        self._lunge = self._slices["lunge_active"]
        self.reset()

    def reset(self) -> None:
        self.reflex.reset()
        self._episode_start = True
        self._ref: tuple[bool, float, float, float, float, bool] | None = None
        self.requested_steps = 0  # periods with a step request (the combined one)
        self.reference_steps = 0  # periods the reference alone would have requested

    def features(self, observation: np.ndarray) -> np.ndarray:
        """:data:`FEATURES` for this observation (the reflex steps once on it)."""
        obs = np.asarray(observation, dtype=np.float64).reshape(-1)
        action, _ = self.reflex.predict(obs, episode_start=self._episode_start)
        self._episode_start = False
        # The placement the reflex computed in predict: the capture-point step, also when it
        # did not request it.
        dx, dy = self.reflex.proposed_step
        det = self.reflex.detection
        score = det.score if det is not None else 0.0
        margin = max(score / self.reflex.params.trigger_scale, self.reflex.capture_offset /
                     self.reflex.capture_threshold)  # fmt: skip
        trigger = bool(action[0] > 0.0)
        lunging = float(obs[self._lunge][0]) > 0.5
        self._ref = (trigger, dx, dy, score, self.reflex.capture_offset, lunging)
        self.reference_steps += trigger
        placement = self.context.step_action(dx, dy)[1:]
        return np.array(
            [float(trigger), *placement, min(margin, MAX_MARGIN), self.reflex.capture_offset],
            dtype=np.float32,
        )

    def env_action(self, agent_action: Any) -> np.ndarray:
        """The env's step action for the agent's action on the last :meth:`features`."""
        if self._ref is None:
            raise ValueError("env_action needs features() of the current observation first")
        a = np.asarray(agent_action, dtype=np.float64).reshape(-1)
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise ValueError(f"agent action must be 3 finite numbers, got {agent_action!r}")
        a = np.clip(a, -1.0, 1.0)  # SB3 clips Gaussian samples to the space the same way
        ref_trigger, dx, dy, score, offset, lunging = self._ref
        self._ref = None
        p = self.params
        if p.earlier_only and a[0] < 0.0:
            a[0] = 0.0
        if p.mode == "capture":
            trigger = bool(a[0] > CAPTURE_TRIGGER)
        elif p.mode == "capture_point":
            # The capture point alone decides (no classifier): a0 moves its threshold.
            scale = 2.0 ** (-p.timing_range * float(a[0]))
            alarm = offset > self.reflex.capture_threshold * scale
            trigger = alarm or (lunging and offset >= self.reflex.params.continue_offset)
        elif a[0] == 0.0:
            trigger = ref_trigger
        else:
            scale = 2.0 ** (-p.timing_range * float(a[0]))
            rp = self.reflex.params
            threshold = self.reflex.capture_threshold
            alarm = score > rp.trigger_scale * scale or offset > threshold * scale
            trigger = alarm or (lunging and ref_trigger)
        if not trigger:
            return np.zeros(3, dtype=np.float32)
        self.requested_steps += 1
        dx += float(a[1]) * p.placement_range
        dy += float(a[2]) * p.placement_range
        return self.context.step_action(dx, dy)


class ResidualReflexWrapper(gym.Wrapper):
    """The env as the agent sees it: :data:`FEATURES` appended to the observation, the
    action read by :class:`ReflexResidual`. Use it as rl-baselines3-zoo's ``env_wrapper``
    (``pushbench.baselines.residual_reflex.ResidualReflexWrapper`` with these kwargs)."""

    def __init__(
        self,
        env: gym.Env,
        mode: str = "residual",
        timing_range: float = 1.0,
        placement_range: float = 0.03,
        detector: str = "paper",
        earlier_only: bool = False,
    ) -> None:
        super().__init__(env)
        params = ResidualReflexParams(mode, timing_range, placement_range, detector, earlier_only)
        self.core = ReflexResidual(PolicyContext.from_env(env), params)
        inner = env.observation_space
        n = inner.shape[0] + len(FEATURES)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (n,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)

    def _obs(self, obs: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(obs, dtype=np.float32), self.core.features(obs)])

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.core.reset()
        return self._obs(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(self.core.env_action(action))
        info["requested_steps"] = self.core.requested_steps
        info["reference_steps"] = self.core.reference_steps
        return self._obs(obs), reward, terminated, truncated, info


class ResidualReflexPolicy:
    """A trained residual agent behind the benchmark's ``predict`` (``residual-reflex:PATH``):
    the wrapper's observation, normalised with the run's VecNormalize statistics when it has
    them, to the SB3 model, its action through :class:`ReflexResidual`."""

    detection = None

    def __init__(
        self,
        model: Any,
        context: PolicyContext,
        params: ResidualReflexParams,
        obs_normalizer: Any = None,
        name: str = "residual-reflex",
    ) -> None:
        n_obs = sum(context.observation_structure.values()) + len(FEATURES)
        if tuple(model.observation_space.shape) != (n_obs,):
            raise ValueError(
                f"policy {name!r} was trained on observations of shape "
                f"{tuple(model.observation_space.shape)}; the residual reflex in this env gives "
                f"{(n_obs,)} ({dict(context.observation_structure)} + {len(FEATURES)} features)"
            )
        if tuple(model.action_space.shape) != (3,):
            raise ValueError(
                f"policy {name!r} acts with shape {tuple(model.action_space.shape)}; "
                "the residual reflex takes 3 numbers"
            )
        self.core = ReflexResidual(context, params)
        self.model, self.context, self.name = model, context, name
        self.obs_normalizer = obs_normalizer

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | bool | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        if episode_start is not None and bool(np.any(episode_start)):
            self.core.reset()
        obs = np.asarray(observation, dtype=np.float32).reshape(-1)
        x = np.concatenate([obs, self.core.features(obs)])
        if self.obs_normalizer is not None:
            x = self.obs_normalizer.normalize_obs(x).astype(np.float32)
        a, state = self.model.predict(x, state=state, deterministic=deterministic)
        return self.core.env_action(a), state


__all__ = [
    "FEATURES",
    "MODES",
    "ReflexResidual",
    "ResidualReflexParams",
    "ResidualReflexPolicy",
    "ResidualReflexWrapper",
]
