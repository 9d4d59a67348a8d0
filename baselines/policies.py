"""Policies by name: the one place that turns ``--policy NAME`` into a :class:`Policy`.

Names are a public contract (the README's policy list): ``no-reflex``, ``threshold``,
``paper-reflex`` (the paper's classifier driving the capture-step controller), ``paper-lunge``
(the paper's literal one-shot lunge), and ``ppo:PATH`` / ``sac:PATH`` / ``td3:PATH`` for
Stable-Baselines3 checkpoints. Heavy or
optional modules (the reflex, SB3 and torch) are imported only when their name is asked for,
so ``pushbench evaluate --policy no-reflex`` never pays for torch and a machine without the
``rl`` extra can still run the hand-made baselines. The registry's plain data is
:mod:`~pushbench.baselines.policy_spec`, the builders that read no training record
:mod:`~pushbench.baselines.policy_builders` (both re-exported here).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pushbench.baselines.extras import install_hint
from pushbench.baselines.policy_api import Policy, PolicyContext
from pushbench.baselines.policy_builders import (
    _build_learned_detector,
    _build_no_reflex,
    _build_paper_lunge,
    _build_reflex,
    _checkpoint,
    _learned_detector,
    _load_file,
    _load_sb3,  # noqa: F401  (re-exported: defined here before; tests clear its cache)
)
from pushbench.baselines.policy_spec import (  # noqa: F401  (re-exported)
    _NAME_KINDS,
    _PATH_KINDS,
    POLICY_KINDS,
    BuiltinPolicy,
    PolicyBuilder,
    PolicySpec,
)
from pushbench.baselines.user_policies import (
    UserPolicySpec,
    entry_point_names,
    load_factory,
    make_user_policy,
    parse_user_policy,
    user_policy_env_kwargs,
)
from pushbench.envs.registration import ENV_IDS


def _build_sb3(spec: PolicySpec, context: PolicyContext) -> Policy:
    assert spec.algo is not None and spec.path is not None
    file = _checkpoint(spec.name, Path(spec.path))
    normalizer = _obs_normalizer(file)
    model = _load_file(spec.algo, file)
    return SB3Policy(model, context, name=spec.name, obs_normalizer=normalizer)


def _build_residual_reflex(spec: PolicySpec, context: PolicyContext) -> Policy:
    assert spec.algo is not None and spec.path is not None
    file = _checkpoint(spec.name, Path(spec.path))
    normalizer = _obs_normalizer(file)
    from pushbench.baselines.residual_reflex import ResidualReflexParams, ResidualReflexPolicy

    params = ResidualReflexParams(**_residual_kwargs(spec))
    model = _load_file(_record_algo(spec), file)
    return ResidualReflexPolicy(model, context, params, normalizer, name=spec.name)


BUILTIN_POLICIES: tuple[BuiltinPolicy, ...] = (
    BuiltinPolicy(
        "no-reflex", "does nothing: the motion engine alone (the floor)", "no-reflex",
        _build_no_reflex,
    ),
    BuiltinPolicy(
        "threshold", "a RoboCup-style threshold detector driving the capture-step controller",
        "reflex", _build_reflex, detector="threshold",
    ),
    BuiltinPolicy(
        "paper-reflex",
        "the paper's classifier driving the capture-step controller (the reference)",
        "reflex", _build_reflex, detector="paper",
    ),
    BuiltinPolicy(
        "early-reflex",
        "the paper's classifier with its early-warning preset driving the capture-step "
        "controller", "reflex", _build_reflex, detector="early",
    ),
    BuiltinPolicy(
        "paper-lunge", "the paper's literal one-shot lunge (env step_executor='lunge')",
        "reflex", _build_paper_lunge, detector="paper", env_kwargs={"step_executor": "lunge"},
    ),
    BuiltinPolicy(
        "ppo:PATH", "an SB3 PPO checkpoint (.zip; its VecNormalize statistics load)", "sb3",
        _build_sb3,
    ),
    BuiltinPolicy("sac:PATH", "an SB3 SAC checkpoint", "sb3", _build_sb3),
    BuiltinPolicy("td3:PATH", "an SB3 TD3 checkpoint", "sb3", _build_sb3),
    BuiltinPolicy(
        "residual-reflex:PATH", "a PPO correction to the paper reflex's step request",
        "residual-reflex", _build_residual_reflex,
    ),
    BuiltinPolicy(
        "learned-detector:PATH", "a fitted detector (.npz) driving the capture-step controller",
        "learned-detector", _build_learned_detector,
    ),
)  # fmt: skip
"""The built-in policies, in the order ``pushbench policies`` lists them: adding one is one
entry here (and its builder when it is made in a new way). ``PATH``: an SB3 ``.zip``
checkpoint, or for ``learned-detector`` a :mod:`~pushbench.baselines.learned_detector`
``.npz``. ``residual-reflex:PATH`` is a PPO model trained on
:class:`~pushbench.baselines.residual_reflex.ResidualReflexWrapper` (the reference reflex plus
its correction, or in its ``capture`` mode the capture-step action; the mode comes from the
run's record). SB3 checkpoints load their VecNormalize statistics when the run has them
(:func:`pushbench.baselines.zoo.find_vecnormalize`). An ``sb3`` entry's prefix is its
Stable-Baselines3 class (``ppo`` -> ``stable_baselines3.PPO``). The tables below are derived
from it; the functions of this module read it when called."""


def _names() -> tuple[str, ...]:
    return tuple(p.name for p in BUILTIN_POLICIES)


def _sb3_algos() -> tuple[str, ...]:
    return tuple(p.name.partition(":")[0] for p in BUILTIN_POLICIES if p.kind == "sb3")


POLICY_NAMES: tuple[str, ...] = _names()
"""What ``make_policy`` accepts besides a user's own policy (derived from
:data:`BUILTIN_POLICIES`, as the three tables below)."""
POLICY_DESCRIPTIONS: dict[str, str] = {p.name: p.description for p in BUILTIN_POLICIES}
"""One line per built-in name, for ``pushbench policies``."""
POLICY_ENV_KWARGS: dict[str, dict[str, Any]] = {
    p.name: dict(p.env_kwargs) for p in BUILTIN_POLICIES if p.env_kwargs
}
"""Env settings a policy needs: ``paper-lunge`` is the paper's one-shot lunge executor."""
SB3_ALGOS: tuple[str, ...] = _sb3_algos()
"""The Stable-Baselines3 algorithms a checkpoint name may start with."""
LEARNED_DETECTOR_PREFIX = "learned-detector:"
RESIDUAL_REFLEX_PREFIX = "residual-reflex:"


def _builtin(name: str) -> BuiltinPolicy | None:
    """The registry entry listed as ``name`` (a ``…:PATH`` form by that literal name)."""
    return next((p for p in BUILTIN_POLICIES if p.name == name), None)


def _entry_of(spec: PolicySpec) -> BuiltinPolicy:
    """The registry entry a built-in spec was parsed from."""
    if spec.kind in ("no-reflex", "reflex"):
        listed = spec.name
    else:
        listed = f"{spec.algo if spec.kind == 'sb3' else spec.kind}:PATH"
    entry = _builtin(listed)
    if entry is None or entry.kind != spec.kind:
        raise _unknown(spec.name)
    return entry


def _parse(name: str) -> PolicySpec | None:
    """The spec of ``name``, None for an unknown name; a known form that is broken (a
    checkpoint name without its path, bad factory arguments) is a ValueError naming it."""
    entry = _builtin(name)
    if entry is not None and not entry.takes_path:
        return PolicySpec(name, entry.kind, detector=entry.detector)
    if name.startswith(LEARNED_DETECTOR_PREFIX):
        path = name[len(LEARNED_DETECTOR_PREFIX) :]
        if not path:
            raise ValueError(
                f"policy {name!r} names no file; use learned-detector:PATH/TO/file.npz"
            )
        return PolicySpec(name, "learned-detector", path=path)
    if name == RESIDUAL_REFLEX_PREFIX[:-1]:
        raise ValueError(f"policy {name!r} names no checkpoint; use {name}:PATH/TO/model.zip")
    sb3 = _split_sb3(name)
    if sb3 is not None:
        kind = "residual-reflex" if name.startswith(RESIDUAL_REFLEX_PREFIX) else "sb3"
        return PolicySpec(name, kind, algo=sb3[0], path=name.partition(":")[2])
    user = parse_user_policy(name)
    return None if user is None else PolicySpec(name, "user", user=user)


def parse_policy(policy: str | PolicySpec, argument: str | None = None) -> PolicySpec:
    """``policy`` parsed into a :class:`PolicySpec` (a spec is returned as it is), checking
    its form only: no file is opened and nothing is imported (:func:`check_policy_name`
    does that). An unknown or broken name is a one-line ``ValueError`` naming the value and
    the allowed names, prefixed by ``argument`` (the option or parameter it came from,
    e.g. ``--policy``) when given."""
    if isinstance(policy, PolicySpec):
        return policy
    if not isinstance(policy, str):
        where = f"{argument}: " if argument else ""
        raise ValueError(
            f"{where}a policy is a name (str) or a PolicySpec, got {type(policy).__name__} "
            f"{policy!r}; choose from {list(_names())}"
        )
    try:
        spec = _parse(policy)
        if spec is None:
            raise _unknown(policy)
    except ValueError as exc:
        if argument is None:
            raise
        raise ValueError(f"{argument}: {exc}") from None
    return spec


def _known(policy: str | PolicySpec) -> PolicySpec | None:
    """The spec of ``policy``, None for an unknown name (callers that tolerate one)."""
    return policy if isinstance(policy, PolicySpec) else _parse(policy)


def policy_env_kwargs(
    policy: str | PolicySpec, env_kwargs: dict[str, Any] | None = None
) -> dict[str, Any]:
    """``env_kwargs`` with what ``policy`` needs (``POLICY_ENV_KWARGS``, a user factory's
    declared env kwargs) added; a contradicting setting is a ``ValueError`` naming both."""
    spec = _known(policy)
    name = policy if spec is None else spec.name
    out = dict(env_kwargs or {})
    entry = _builtin(str(name))
    needs = dict(entry.env_kwargs) if entry is not None else {}
    if not needs and spec is not None and spec.user is not None:
        needs = user_policy_env_kwargs(spec.user)
    for key, value in needs.items():
        if key in out and out[key] != value:
            raise ValueError(
                f"policy {name!r} needs env kwarg {key}={value!r}, got {key}={out[key]!r}"
            )
        out[key] = value
    return out


def user_policy_spec(policy: str | PolicySpec) -> UserPolicySpec | None:
    """The user policy ``policy`` stands for (``file.py:factory``, ``module:factory``, an
    installed entry point), or None for a built-in or SB3 name and for an unknown one."""
    if isinstance(policy, PolicySpec):
        return policy.user
    if policy in _names() or policy.startswith(LEARNED_DETECTOR_PREFIX) or _split_sb3(policy):
        return None
    return parse_user_policy(policy)


def _unknown(name: str) -> ValueError:
    named = entry_point_names()
    return ValueError(
        f"unknown policy {name!r}; choose from {list(_names())}"
        + (f", the installed {list(named)}" if named else "")
        + ", or your own as path/to/file.py:factory or package.module:factory"
    )


def _split_sb3(name: str) -> tuple[str, Path] | None:
    """(algo, path) of an SB3 checkpoint policy (``residual-reflex`` counts as one)."""
    algo, sep, path = name.partition(":")
    if not sep or (algo.lower() not in _sb3_algos() and f"{algo}:" != RESIDUAL_REFLEX_PREFIX):
        return None
    if not path:
        raise ValueError(f"policy {name!r} names no checkpoint; use {algo}:PATH/TO/model.zip")
    return algo.lower(), Path(path)


def _sb3_of(policy: str | PolicySpec) -> tuple[str, str, Path] | None:
    """(name, algo, path) of an SB3 checkpoint policy (``residual-reflex`` counts as one)."""
    if isinstance(policy, PolicySpec):
        if policy.kind not in ("sb3", "residual-reflex"):
            return None
        assert policy.algo is not None and policy.path is not None
        return policy.name, policy.algo, Path(policy.path)
    sb3 = _split_sb3(policy)
    return None if sb3 is None else (policy, *sb3)


def training_record(policy: str | PolicySpec) -> tuple[Path, dict[str, Any]] | None:
    """The training record of an SB3 checkpoint policy: the ``.json`` beside the ``.zip``
    (shipped checkpoints), the rl-baselines3-zoo run's ``<env>/config.yml`` and ``args.yml``
    (:func:`pushbench.baselines.zoo.run_record`), or an older run folder's ``config.yml``;
    None for other policies, a missing checkpoint or no record. A record that cannot be
    read is a ValueError naming it."""
    sb3 = _sb3_of(policy)
    if sb3 is None:
        return None
    name = sb3[0]
    try:
        file = _checkpoint(name, sb3[2])
    except ValueError:
        return None  # make_policy reports the missing file by name
    if not file.with_suffix(".json").is_file():
        zoo_rec = _zoo_record(file)
        if zoo_rec is not None:
            return zoo_rec
    for rec in (file.with_suffix(".json"), file.parent / "config.yml"):
        if not rec.is_file():
            continue
        text = rec.read_text(encoding="utf-8")
        load: Callable[[str], Any] = json.loads
        if rec.suffix != ".json":
            try:
                import yaml
            except ImportError:
                raise ValueError(f"reading {rec} needs PyYAML: {install_hint('rl')}") from None
            load = yaml.safe_load
        try:
            data = load(text)
        except Exception as exc:  # json and yaml raise their own error types
            raise ValueError(
                f"policy {name!r}: training record {rec} is unreadable: {exc}"
            ) from None
        if not isinstance(data, dict):
            raise ValueError(f"policy {name!r}: training record {rec} is not a mapping")
        return rec, data
    return None


def _zoo_record(file: Path) -> tuple[Path, dict[str, Any]] | None:
    try:
        from pushbench.baselines import zoo
    except ImportError:  # PyYAML missing: no zoo run can be read
        return None
    rec = zoo.run_record(file)
    if rec is None:
        return None
    pdir = zoo.params_dir(file)
    assert pdir is not None
    return pdir / "config.yml", rec


def checkpoint_env_kwargs(policy: str | PolicySpec) -> dict[str, Any]:
    """The env kwargs an SB3 checkpoint was trained with (its :func:`training_record`'s
    ``env_kwargs``; ``{}`` without one), the default env of its evaluation."""
    found = training_record(policy)
    if found is None:
        return {}
    name = str(policy)
    rec, data = found
    kwargs = data.get("env_kwargs") or {}
    if not isinstance(kwargs, dict):
        raise ValueError(f"policy {name!r}: {rec} env_kwargs must be a mapping, got {kwargs!r}")
    return dict(kwargs)


def checkpoint_env_id(policy: str | PolicySpec) -> str | None:
    """The Gymnasium id an SB3 checkpoint was trained in: its ``.json`` record's ``env_id``
    or the zoo run's ``args.yml`` ``env``; None for other policies or a record without it."""
    found = training_record(policy)
    if found is None:
        return None
    _rec, data = found
    env_id = data.get("env_id") or (data.get("args") or {}).get("env")
    return env_id if isinstance(env_id, str) else None


def training_env_values(policy: str | PolicySpec, env_ids: Sequence[str]) -> dict[str, Any]:
    """``trained_env_id`` (None when the policy has no training env) and
    ``trained_env_mismatch``: True when that id's version (``-vN``) is not the version of
    every id in ``env_ids`` (what the run was evaluated in). An env's id is bumped when its
    behaviour changes, so an agent trained in another version was trained on other physics,
    sensors or rewards than it is evaluated on; None without a training env."""
    from gymnasium.envs.registration import parse_env_id

    trained = checkpoint_env_id(policy)
    if trained is None:
        return {"trained_env_id": None, "trained_env_mismatch": None}
    version = parse_env_id(trained)[2]
    mismatch = any(parse_env_id(e)[2] != version for e in env_ids)
    return {"trained_env_id": trained, "trained_env_mismatch": mismatch}


def check_policy_name(policy: str | PolicySpec, argument: str | None = None) -> PolicySpec:
    """Validate a policy without building it (the CLI calls this before any work) and return
    its :class:`PolicySpec`, to pass on instead of the name.

    Raises ``ValueError`` (prefixed by ``argument`` when given, see :func:`parse_policy`)
    for unknown names, checkpoint or detector files that are not there and user factories
    that cannot be loaded.
    """
    spec = parse_policy(policy, argument)
    try:
        if spec.kind == "learned-detector":
            _learned_detector(spec)
        elif spec.kind == "user":
            assert spec.user is not None
            load_factory(spec.user)
        elif spec.kind in ("sb3", "residual-reflex"):
            assert spec.path is not None
            _checkpoint(spec.name, Path(spec.path))
    except ValueError as exc:
        if argument is None:
            raise
        raise ValueError(f"{argument}: {exc}") from None
    return spec


def make_policy(policy: str | PolicySpec, context: PolicyContext) -> Policy:
    """A fresh policy (its own state) for one episode in the env ``context`` describes
    (``policy``: a name, parsed here, or the :class:`PolicySpec` the runner carries)."""
    spec = parse_policy(policy)
    if spec.kind == "user":
        assert spec.user is not None
        return make_user_policy(spec.user, context)
    return _entry_of(spec).build(spec, context)


def _record_algo(spec: PolicySpec) -> str:
    """The algorithm of a residual-reflex checkpoint: its record's ``algo`` (PPO without)."""
    name = spec.name
    found = training_record(spec)
    data = found[1] if found is not None else {}
    algo = data.get("algo") or (data.get("args") or {}).get("algo") or "ppo"
    algos = _sb3_algos()
    if algo not in algos:
        raise ValueError(f"policy {name!r}: its record names algo {algo!r}, not one of {algos}")
    return algo


def _residual_kwargs(spec: PolicySpec) -> dict[str, Any]:
    """ResidualReflexWrapper kwargs of a residual-reflex checkpoint: the zoo run's
    ``env_wrapper`` entry, or the shipped ``.json``'s ``residual_reflex``; a record without
    either is a ValueError (the action's meaning would be guessed)."""
    name = spec.name
    found = training_record(spec)
    if found is None:
        raise ValueError(
            f"policy {name!r} has no training record (a zoo run's <env>/config.yml or a .json "
            "beside the .zip) naming its ResidualReflexWrapper settings"
        )
    rec, data = found
    if "residual_reflex" in data:
        return dict(data["residual_reflex"])
    from pushbench.baselines import zoo

    kwargs = zoo.wrapper_kwargs(data, "ResidualReflexWrapper")
    if kwargs is None:
        raise ValueError(
            f"policy {name!r}: its record {rec} was not trained with ResidualReflexWrapper"
        )
    return kwargs


def _obs_normalizer(file: Path) -> Any:
    """VecNormalize statistics of the checkpoint's run, or None when it had none."""
    try:
        from pushbench.baselines import zoo
    except ImportError:
        return None
    path = zoo.find_vecnormalize(file)
    return None if path is None else zoo.load_obs_normalizer(path)


def _fitting_kwargs(name: str, obs_shape: tuple, act_shape: tuple) -> str:
    """Which env kwargs would fit a checkpoint: its training record's, else the
    ``obs_mode`` / ``action_mode`` pairs whose spaces have its shapes (tried on the env)."""
    try:
        kwargs = checkpoint_env_kwargs(name)
    except ValueError:
        kwargs = {}
    if kwargs:
        pairs = " ".join(f"{k}={v}" for k, v in kwargs.items())
        return f"its training record names --env-kwargs {pairs}"
    import gymnasium as gym

    from pushbench.envs.push_env import ACTION_MODES, OBS_MODES

    fits = []
    for obs_mode in OBS_MODES:
        for action_mode in ACTION_MODES:
            env = gym.make(ENV_IDS["stand"], obs_mode=obs_mode, action_mode=action_mode)
            try:
                shapes = (env.observation_space.shape, env.action_space.shape)
            finally:
                env.close()
            if shapes == (obs_shape, act_shape):
                fits.append(f"--env-kwargs obs_mode={obs_mode} action_mode={action_mode}")
    return "it would fit " + " or ".join(fits) if fits else "no obs_mode/action_mode fits it"


class SB3Policy:
    """An SB3 model behind the benchmark's ``predict`` (clipped to the action space).

    The shapes are checked here because a checkpoint trained for another observation or
    action mode would otherwise fail deep inside torch, or worse, run on a wrong layout.
    """

    detection = None  # SB3 agents act; they expose no detector

    def __init__(
        self, model: Any, context: PolicyContext, name: str = "sb3", obs_normalizer: Any = None
    ) -> None:
        n_obs = sum(context.observation_structure.values())
        obs_shape = tuple(model.observation_space.shape)
        act_shape = tuple(model.action_space.shape)
        if obs_shape != (n_obs,):
            raise ValueError(
                f"policy {name!r} was trained on observations of shape {obs_shape}; this env "
                f"gives {(n_obs,)} ({dict(context.observation_structure)}); "
                + _fitting_kwargs(name, obs_shape, act_shape)
            )
        if act_shape != tuple(context.action_shape):
            raise ValueError(
                f"policy {name!r} was trained for actions of shape {act_shape}; this env "
                f"takes {tuple(context.action_shape)} (action_mode {context.action_mode!r}); "
                + _fitting_kwargs(name, obs_shape, act_shape)
            )
        self.model, self.context, self.name = model, context, name
        self.obs_normalizer = obs_normalizer  # VecNormalize of the run (None: raw obs)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | bool | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        if episode_start is not None and not isinstance(episode_start, np.ndarray):
            episode_start = np.array([bool(episode_start)])
        if self.obs_normalizer is not None:
            observation = self.obs_normalizer.normalize_obs(
                np.asarray(observation, dtype=np.float32)
            ).astype(np.float32)
        action, state = self.model.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        action = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
        return action.reshape(self.context.action_shape), state


__all__ = [
    "BUILTIN_POLICIES",
    "POLICY_DESCRIPTIONS",
    "POLICY_ENV_KWARGS",
    "POLICY_KINDS",
    "POLICY_NAMES",
    "SB3_ALGOS",
    "BuiltinPolicy",
    "PolicyBuilder",
    "PolicySpec",
    "SB3Policy",
    "check_policy_name",
    "checkpoint_env_id",
    "checkpoint_env_kwargs",
    "make_policy",
    "parse_policy",
    "policy_env_kwargs",
    "training_env_values",
    "training_record",
]
