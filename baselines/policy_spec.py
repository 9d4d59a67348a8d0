"""The plain data of the policy registry: what a policy name parses into (:class:`PolicySpec`)
and what one built-in policy is (:class:`BuiltinPolicy`). The registry itself, the parsing and
``make_policy`` are :mod:`pushbench.baselines.policies` (which re-exports these names).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from pushbench.baselines.policy_api import Policy, PolicyContext
from pushbench.baselines.user_policies import UserPolicySpec

POLICY_KINDS: tuple[str, ...] = (
    "no-reflex",
    "reflex",
    "learned-detector",
    "sb3",
    "residual-reflex",
    "user",
)
"""What a :class:`PolicySpec` can be: the motion engine alone, the reflex with a built-in
detector (``threshold``, ``paper-reflex``, ``paper-lunge``), the reflex with a fitted
detector file, an SB3 checkpoint, a residual-reflex checkpoint, a user's own policy."""


@dataclass(frozen=True)
class PolicySpec:
    """A policy name parsed once (plain data: it crosses processes and Ray tasks).

    ``name`` is the string as the user wrote it: what results files, identities and labels
    record. :func:`parse_policy` makes one; everything below the command line and the
    public API entry points (the runner, the bisection, the episode, the store) takes it
    instead of reparsing the string. ``detector``: a ``reflex`` spec's built-in detector;
    ``algo`` and ``path``: a checkpoint's algorithm (``ppo`` …, or ``residual-reflex``) and
    file as written (``learned-detector``: the ``.npz``); ``user``: a ``user`` spec's
    parsed :class:`~pushbench.baselines.user_policies.UserPolicySpec`."""

    name: str
    kind: str
    detector: str | None = None
    algo: str | None = None
    path: str | None = None
    user: UserPolicySpec | None = None

    def __str__(self) -> str:
        return self.name


_NAME_KINDS: tuple[str, ...] = ("no-reflex", "reflex")
_PATH_KINDS: tuple[str, ...] = ("learned-detector", "sb3", "residual-reflex")
PolicyBuilder = Callable[[PolicySpec, PolicyContext], Policy]
"""How a built-in policy is made: its parsed spec and the episode's context -> a fresh policy."""


@dataclass(frozen=True)
class BuiltinPolicy:
    """Everything pushbench knows about one built-in policy name, in one place.

    ``name`` is what ``--policy`` takes (``…:PATH``: a form whose path the user writes);
    ``description`` its line in ``pushbench policies``; ``kind`` the :data:`POLICY_KINDS`
    member its :class:`PolicySpec` gets; ``build`` makes it for an episode; ``detector`` a
    ``reflex``'s built-in detector (:data:`pushbench.baselines.reflex.DETECTORS`);
    ``env_kwargs`` the env settings it needs (the runner adds them, a contradicting one is
    refused). A name without ``:PATH`` is a ``no-reflex`` or ``reflex`` policy."""

    name: str
    description: str
    kind: str
    build: PolicyBuilder
    detector: str | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        kinds = _PATH_KINDS if self.takes_path else _NAME_KINDS
        if self.kind not in kinds:
            raise ValueError(f"built-in policy {self.name!r}: kind must be one of {kinds}")
        if (self.kind == "reflex") != (self.detector is not None):
            raise ValueError(
                f"built-in policy {self.name!r}: a reflex, and only one, names a detector"
            )

    @property
    def takes_path(self) -> bool:
        """A ``prefix:PATH`` form (a checkpoint or detector file), not a name on its own."""
        return self.name.endswith(":PATH")


__all__ = ["POLICY_KINDS", "BuiltinPolicy", "PolicyBuilder", "PolicySpec"]
