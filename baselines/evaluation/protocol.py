"""The protocol: what one suite episode is, and the env it runs in.

Every suite episode is ``gym.make(ENV_IDS[motion], command=…, kick_leg=…, disturbances=<the
episode's events>, max_episode_steps=round(duration / CONTROL_DT))`` then
``reset(seed=episode.seed)`` and the policy stepped to the end. :data:`IDENTITY_KEYS` say
what makes two records part of the same experiment.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from pushbench.baselines.policies import (
    PolicySpec,
    checkpoint_env_kwargs,
    parse_policy,
    policy_env_kwargs,
)
from pushbench.envs.disturbances.events import event_from_dict
from pushbench.envs.registration import ENV_IDS
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.envs.suites import TRACKS, Suite

RECORD_VERSION = 2
"""What an episode or bisection record means. 2: records carry ``lunge_onsets``; a
bisection record is one (direction, gait phase, seed) sample bisected to a relative
resolution. A folder of another version is refused, not mixed."""
IDENTITY_KEYS: tuple[str, ...] = (
    "record_version",
    "suite",
    "suite_hash",
    "env_ids",
    "policy",
    "policy_sha256",
    "track",
    "env_kwargs",
    "pushbench_version",
)
"""What makes two records part of the same experiment (resume refuses anything else): a
results folder of another pushbench version is refused, not silently extended."""
TIMING_KEYS: frozenset[str] = frozenset({"wall_time_s"})
"""Record fields that depend on the machine, not on the experiment."""
_RESERVED_ENV_KWARGS = frozenset({"motion", "command", "kick_leg", "disturbances"})


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything a worker needs to run one episode (plain data: it crosses processes).

    ``policy`` is a :class:`~pushbench.baselines.policies.PolicySpec`; a name given here is
    parsed once, at construction, so the worker never parses it again."""

    motion: str
    command: tuple[float, float, float]
    kick_leg: str | None
    seed: int
    events: tuple[dict[str, Any], ...]
    duration_s: float
    policy: PolicySpec
    detection: bool = False
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.policy, PolicySpec):
            object.__setattr__(self, "policy", parse_policy(self.policy))

    @classmethod
    def from_suite(
        cls,
        suite: Suite,
        index: int,
        policy: str | PolicySpec,
        detection: bool = False,
        env_kwargs: Mapping[str, Any] | None = None,
    ) -> EpisodeSpec:
        """Episode ``index`` of ``suite``, run by ``policy``, as the protocol fixes it."""
        ep = suite.episodes[index]
        return cls(
            motion=ep.motion,
            command=ep.command,
            kick_leg=ep.kick_leg,
            seed=ep.seed,
            events=tuple(ep.to_dict()["disturbances"]),
            duration_s=suite.episode_duration_s,
            policy=policy,
            detection=detection,
            env_kwargs={**suite.env_kwargs, **dict(env_kwargs or {})},  # the suite's robot
        )


def make_env(spec: EpisodeSpec) -> gym.Env:
    """The env of one episode exactly as the protocol fixes it."""
    kwargs: dict[str, Any] = policy_env_kwargs(spec.policy, dict(spec.env_kwargs))
    kwargs["command"] = tuple(spec.command)
    if spec.kick_leg is not None:
        kwargs["kick_leg"] = spec.kick_leg
    kwargs["disturbances"] = [event_from_dict(e) for e in spec.events]
    return gym.make(
        ENV_IDS[spec.motion],
        max_episode_steps=round(spec.duration_s / CONTROL_DT),
        disable_env_checker=True,
        **kwargs,
    )


@dataclass(frozen=True)
class EpisodeTask:
    """One suite episode to run, with the identity its record carries."""

    index: int
    episode_id: str
    tags: Mapping[str, Any]
    identity: Mapping[str, Any]
    spec: EpisodeSpec


def canonical_env_kwargs(env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    """``env_kwargs`` as the JSON data a record carries; the suite's own keys are refused."""
    kwargs = dict(env_kwargs or {})
    bad = sorted(_RESERVED_ENV_KWARGS & set(kwargs))
    if bad:
        raise ValueError(f"env_kwargs may not set {bad}: the suite fixes them per episode")
    try:
        return json.loads(json.dumps(kwargs, sort_keys=True))
    except TypeError as exc:
        raise ValueError(
            f"env_kwargs must be JSON data (it is recorded with the results): {exc}"
        ) from None


def resolve_env_kwargs(
    policy: str | PolicySpec, env_kwargs: Mapping[str, Any] | None
) -> dict[str, Any]:
    """The env kwargs a run uses: the checkpoint's training record (the ``.json`` beside an
    SB3 ``.zip``, or the run's ``config.yml``) names the env it was trained in, less what
    the suite fixes per episode (its training pushes, command); explicit ``env_kwargs``
    override it key by key."""
    trained = {
        k: v for k, v in checkpoint_env_kwargs(policy).items() if k not in _RESERVED_ENV_KWARGS
    }
    return {**trained, **dict(env_kwargs or {})}


def strip_timing(record: Mapping[str, Any]) -> dict[str, Any]:
    """A record without the machine-dependent fields (for comparing runs)."""
    return {k: v for k, v in record.items() if k not in TIMING_KEYS}


__all__ = [
    "CONTROL_DT",
    "ENV_IDS",
    "IDENTITY_KEYS",
    "RECORD_VERSION",
    "TIMING_KEYS",
    "TRACKS",
    "EpisodeSpec",
    "EpisodeTask",
    "canonical_env_kwargs",
    "make_env",
    "resolve_env_kwargs",
    "strip_timing",
]


def with_suite_robot(suite: Suite, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``env_kwargs`` with the suite's robot (``robot=`` may repeat it, not change it)."""
    fixed = suite.env_kwargs
    if "robot" in env_kwargs and env_kwargs["robot"] != fixed.get("robot", "kidsize"):
        raise ValueError(
            f"env_kwargs robot={env_kwargs['robot']!r}: suite {suite.name!r} runs on robot "
            f"{suite.robot!r}"
        )
    return {**dict(env_kwargs), **fixed}
