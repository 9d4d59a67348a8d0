"""Users' own policies, evaluated without editing the package.

Three ways in, each a policy *name* that every command (``evaluate``, ``compare``'s runs,
``reference``, ``results``, ``seed-report``, the bisections, worker processes, Ray) accepts:

| name | what it loads |
|---|---|
| ``path/to/file.py:factory`` | ``factory`` from that file (relative to the working directory) |
| ``package.module:factory`` | ``factory`` from an importable module |
| ``NAME`` | an entry point of the group ``pushbench.policies`` of an installed package |

Any of them may end in literal keyword arguments for the factory:
``examples/my_reflex.py:make(gain=0.4)``. ``factory(context, **kwargs)`` gets the
:class:`~pushbench.baselines.policy_api.PolicyContext` of the episode's env and returns a
policy: an object with ``predict(obs, state=None, episode_start=None, deterministic=True)
-> (action, state)`` (SB3's signature); it is built fresh for every episode. For the
detection track it may expose its last :class:`~pushbench.baselines.policy_api.DetectorOutput`
as ``detection``. A factory that needs env settings says so with :func:`policy_factory`
(``env_kwargs={"step_executor": "lunge"}``), as ``paper-lunge`` does.

A user policy's results are pinned to what ran (:func:`user_policy_pin`): the sha256 of its
source file, or for an installed entry point the distribution's name and version with it;
the factory's arguments are part of the name. A results folder refuses a changed policy.
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import importlib.util
import re
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from pushbench.baselines.policy_api import PolicyContext

ENTRY_POINT_GROUP = "pushbench.policies"
_TARGET = re.compile(
    r"^(?P<target>[^:()\s]+):(?P<factory>[A-Za-z_]\w*)(?P<args>\(.*\))?$", re.DOTALL
)
_NAMED = re.compile(r"^(?P<name>[A-Za-z0-9][\w.-]*)(?P<args>\(.*\))?$", re.DOTALL)
_MODULE = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


@dataclass(frozen=True)
class UserPolicySpec:
    """A parsed user policy name (plain data: it crosses processes)."""

    name: str  # as the user wrote it (what results record)
    source: str  # "file", "module" or "entry-point"
    target: str  # the file's path, the module's name or the entry point's name
    factory: str  # the attribute (entry point: its "module:attr" value)
    kwargs: Mapping[str, Any] = field(default_factory=dict)


def policy_factory(
    description: str = "", env_kwargs: Mapping[str, Any] | None = None
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorate a factory with the line ``pushbench policies`` shows and the env kwargs its
    policy needs (the runner adds them; a contradicting ``--env-kwargs`` is refused)."""

    def mark(factory: Callable[..., Any]) -> Callable[..., Any]:
        factory.pushbench_description = description  # type: ignore[attr-defined]
        factory.pushbench_env_kwargs = dict(env_kwargs or {})  # type: ignore[attr-defined]
        return factory

    return mark


def _factory_kwargs(name: str, args: str | None) -> dict[str, Any]:
    """The literal keyword arguments of ``(k=v, ...)``; ValueError naming the policy."""
    if not args:
        return {}
    try:
        call = ast.parse(f"f{args}", mode="eval").body
    except SyntaxError:
        call = None
    if not isinstance(call, ast.Call) or call.args:
        raise ValueError(
            f"policy {name!r}: the factory's arguments must be keyword literals, "
            f"e.g. file.py:make(gain=0.4), got {args!r}"
        )
    out: dict[str, Any] = {}
    for kw in call.keywords:
        if kw.arg is None:
            raise ValueError(f"policy {name!r}: no **kwargs in a policy name, got {args!r}")
        try:
            out[kw.arg] = ast.literal_eval(kw.value)
        except ValueError:
            raise ValueError(
                f"policy {name!r}: argument {kw.arg} must be a literal "
                f"(number, string, tuple, list, dict, bool, None)"
            ) from None
    return out


@cache
def _entry_points() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def entry_point_names() -> tuple[str, ...]:
    """Names of the installed packages' policies (group ``pushbench.policies``)."""
    return tuple(sorted(_entry_points()))


def parse_user_policy(name: str) -> UserPolicySpec | None:
    """The spec of a user policy name, or None when ``name`` is not one (a built-in name
    is checked before this). A name of the right form that is broken is a ValueError."""
    m = _TARGET.match(name)
    if m is not None:
        target, factory = m["target"], m["factory"]
        if target.endswith(".py"):
            return UserPolicySpec(name, "file", target, factory, _factory_kwargs(name, m["args"]))
        if _MODULE.match(target):
            return UserPolicySpec(name, "module", target, factory, _factory_kwargs(name, m["args"]))
        return None
    m = _NAMED.match(name)
    if m is not None and m["name"] in _entry_points():
        ep = _entry_points()[m["name"]]
        return UserPolicySpec(
            name, "entry-point", m["name"], ep.value, _factory_kwargs(name, m["args"])
        )
    return None


def _module_of_file(spec: UserPolicySpec) -> Any:
    path = Path(spec.target)
    if not path.is_file():
        raise ValueError(f"policy {spec.name!r}: file {spec.target!r} does not exist")
    resolved = path.resolve()
    digest = hashlib.sha256(resolved.read_bytes()).hexdigest()[:12]
    module_name = f"pushbench_user_policy_{resolved.stem}_{digest}"
    if module_name in sys.modules:
        return sys.modules[module_name]
    loader_spec = importlib.util.spec_from_file_location(module_name, resolved)
    if loader_spec is None or loader_spec.loader is None:
        raise ValueError(f"policy {spec.name!r}: {spec.target!r} cannot be loaded as Python")
    module = importlib.util.module_from_spec(loader_spec)
    sys.modules[module_name] = module
    try:
        loader_spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[module_name]
        raise ValueError(
            f"policy {spec.name!r}: importing {spec.target} failed: {type(exc).__name__}: {exc}"
        ) from None
    return module


def load_factory(spec: UserPolicySpec) -> Callable[..., Any]:
    """The factory a spec names; ValueError (one line) when it cannot be had."""
    if spec.source == "entry-point":
        try:
            factory = _entry_points()[spec.target].load()
        except Exception as exc:
            raise ValueError(
                f"policy {spec.name!r}: loading entry point {spec.target} = {spec.factory} "
                f"failed: {type(exc).__name__}: {exc}"
            ) from None
    else:
        if spec.source == "file":
            module = _module_of_file(spec)
        else:
            try:
                module = importlib.import_module(spec.target)
            except Exception as exc:
                raise ValueError(
                    f"policy {spec.name!r}: importing module {spec.target} failed: "
                    f"{type(exc).__name__}: {exc}"
                ) from None
        factory = getattr(module, spec.factory, None)
        if factory is None:
            raise ValueError(f"policy {spec.name!r}: {spec.target} has no {spec.factory!r}")
    if not callable(factory):
        raise ValueError(f"policy {spec.name!r}: {spec.factory} is not callable")
    return factory


def user_policy_env_kwargs(spec: UserPolicySpec) -> dict[str, Any]:
    """The env kwargs the factory asks for (:func:`policy_factory`)."""
    return dict(getattr(load_factory(spec), "pushbench_env_kwargs", None) or {})


def user_policy_description(spec: UserPolicySpec) -> str:
    factory = load_factory(spec)
    text = getattr(factory, "pushbench_description", "") or (factory.__doc__ or "")
    return text.strip().splitlines()[0] if text.strip() else ""


class CheckedPolicy:
    """A user's policy with its actions checked: the wrong shape or a non-finite value is a
    ValueError naming the policy, not a silent broadcast or a NaN in the physics."""

    def __init__(self, inner: Any, name: str, action_shape: tuple[int, ...]) -> None:
        self._inner = inner
        self._name = name
        self._shape = tuple(action_shape)

    @property
    def detection(self) -> Any:
        return getattr(self._inner, "detection", None)

    def reset(self) -> None:
        if hasattr(self._inner, "reset"):
            self._inner.reset()

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        out = self._inner.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        if not (isinstance(out, tuple) and len(out) == 2):
            raise ValueError(
                f"policy {self._name!r}: predict must return (action, state), got {out!r:.80}"
            )
        action = np.asarray(out[0], dtype=np.float32)
        if action.shape != self._shape:
            raise ValueError(
                f"policy {self._name!r}: action of shape {action.shape}, the env takes "
                f"{self._shape}"
            )
        if not np.all(np.isfinite(action)):
            raise ValueError(f"policy {self._name!r}: non-finite action {action.tolist()}")
        return action, out[1]


def make_user_policy(spec: UserPolicySpec, context: PolicyContext) -> CheckedPolicy:
    """``factory(context, **kwargs)``, checked (one-line ValueErrors name the policy)."""
    factory = load_factory(spec)
    try:
        policy = factory(context, **spec.kwargs)
    except TypeError as exc:
        raise ValueError(f"policy {spec.name!r}: calling {spec.factory} failed: {exc}") from None
    if not callable(getattr(policy, "predict", None)):
        raise ValueError(
            f"policy {spec.name!r}: {spec.factory}(context) returned {type(policy).__name__}, "
            f"which has no predict(obs, state=None, episode_start=None, deterministic=True)"
        )
    return CheckedPolicy(policy, spec.name, context.action_shape)


def user_policy_pin(spec: UserPolicySpec) -> str:
    """What ran: ``sha256:<source file>`` (file or module), plus ``dist==version`` for an
    installed entry point. A changed file or release is another policy."""
    if spec.source == "entry-point":
        ep = _entry_points()[spec.target]
        dist = f"{ep.dist.name}=={ep.dist.version}" if ep.dist is not None else "unknown"
        module = importlib.import_module(ep.module)
        src = getattr(module, "__file__", None)
        digest = hashlib.sha256(Path(src).read_bytes()).hexdigest() if src else "none"
        return f"{dist} sha256:{digest}"
    if spec.source == "file":
        path = Path(spec.target)
        if not path.is_file():
            raise ValueError(f"policy {spec.name!r}: file {spec.target!r} does not exist")
        return "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
    found = importlib.util.find_spec(spec.target)
    if found is None or not found.origin or not Path(found.origin).is_file():
        raise ValueError(f"policy {spec.name!r}: module {spec.target} cannot be found")
    return "sha256:" + hashlib.sha256(Path(found.origin).read_bytes()).hexdigest()


__all__ = [
    "ENTRY_POINT_GROUP",
    "CheckedPolicy",
    "UserPolicySpec",
    "entry_point_names",
    "load_factory",
    "make_user_policy",
    "parse_user_policy",
    "policy_factory",
    "user_policy_description",
    "user_policy_env_kwargs",
    "user_policy_pin",
]
