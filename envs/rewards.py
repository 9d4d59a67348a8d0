"""The env's reward: one function, :func:`reward_terms`, for the single env and every robot of
the native vector env (``PushRecoveryEnv``'s docstring, section Rewards, says what each term
is; ``info`` carries the terms under :data:`REWARD_TERMS`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

REWARD_TERMS: tuple[str, ...] = (
    "reward_alive",
    "reward_upright",
    "reward_effort",
    "reward_fall",
    "reward_step",
)
MAX_REWARD_WEIGHT = 1e6  # keeps every reward term finite (tilt^2 <= pi^2, effort <= 1)


@dataclass(frozen=True)
class RewardWeights:
    """The reward's weights (the env arguments of the same names, each in
    ``[0, MAX_REWARD_WEIGHT]``, checked there)."""

    alive_reward: float = 1.0  # per step while up
    upright_weight: float = 1.0  # per rad² of true tilt
    effort_weight: float = 0.01  # per mean squared action
    fall_penalty: float = 10.0  # on the step the robot falls (or the physics diverges)
    step_cost: float = 0.0  # per period of an unprovoked step request


def reward_terms(
    weights: RewardWeights,
    roll: float,
    pitch: float,
    action: Sequence[float],
    fell: bool,
    unprovoked_step: bool,
) -> tuple[float, float, float, float, float]:
    """This step's reward terms, in :data:`REWARD_TERMS` order; the reward is their sum,
    ``sum(terms)`` (left to right from 0).

    ``roll`` and ``pitch`` are the true trunk attitude (rad; a non-finite one, a diverged
    step's, costs no tilt), ``action`` the step's action as Python floats, ``fell`` whether
    the step ends the episode (a fall or a divergence), ``unprovoked_step`` whether it
    requests a step before any disturbance. Python floats in, Python floats out: both envs
    call this very function, so their rewards agree bit for bit."""
    tilt2 = roll * roll + pitch * pitch if math.isfinite(roll + pitch) else 0.0
    effort = sum(a * a for a in action) / len(action)
    return (
        0.0 if fell else weights.alive_reward,
        -weights.upright_weight * tilt2,
        -weights.effort_weight * effort,
        -weights.fall_penalty if fell else 0.0,  # a divergence counts as a fall
        -weights.step_cost if unprovoked_step else 0.0,
    )
