"""The built-in policies are one registry (``baselines/policies.py:BUILTIN_POLICIES``): the
public tables are derived from it, and a new entry is listed, parsed, described and built
without being spelled anywhere else."""

from __future__ import annotations

import contextlib
import io

import pytest

from pushbench.baselines import policies
from pushbench.baselines.policy_api import NoReflexPolicy, PolicyContext
from pushbench.scripts import list_policies


@pytest.fixture
def context() -> PolicyContext:
    import gymnasium as gym

    env = gym.make("pushbench/Stand-v1")
    ctx = PolicyContext.from_env(env)
    env.close()
    return ctx


def _listed() -> str:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert list_policies.main([]) == 0
    return out.getvalue()


def test_the_public_tables_are_the_registry() -> None:
    """If this fails, a table that callers import (``POLICY_NAMES`` in ``evaluate --help``,
    the descriptions of ``pushbench policies``, the env settings the runner adds) says
    something the registry does not: a name listed but not built, described or given its
    env, or the other way round."""
    reg = policies.BUILTIN_POLICIES
    assert policies.POLICY_NAMES == tuple(p.name for p in reg)
    assert len(set(policies.POLICY_NAMES)) == len(reg)
    assert policies.POLICY_DESCRIPTIONS == {p.name: p.description for p in reg}
    assert list(policies.POLICY_DESCRIPTIONS) == list(policies.POLICY_NAMES)
    assert policies.POLICY_ENV_KWARGS == {"paper-lunge": {"step_executor": "lunge"}}
    assert policies.SB3_ALGOS == ("ppo", "sac", "td3")
    assert policies.POLICY_NAMES == (
        "no-reflex", "threshold", "paper-reflex", "early-reflex", "paper-lunge", "ppo:PATH",
        "sac:PATH", "td3:PATH", "residual-reflex:PATH", "learned-detector:PATH",
    )  # fmt: skip
    for p in reg:
        assert p.kind in policies.POLICY_KINDS
        assert f"| {p.name} | pushbench | {p.description} |" in _listed()
        if not p.takes_path:
            spec = policies.parse_policy(p.name)
            assert (spec.kind, spec.detector) == (p.kind, p.detector)
            assert policies.policy_env_kwargs(p.name) == dict(p.env_kwargs)


def test_a_new_entry_is_listed_described_parsed_and_built(
    monkeypatch: pytest.MonkeyPatch, context: PolicyContext
) -> None:
    """If this fails, adding a built-in policy takes more than its registry entry: the new
    name is missing from ``pushbench policies`` or the error's list of names, is refused as
    unknown, does not get the env settings it declares, or is built by another entry's
    builder."""
    built = []

    def build(spec: policies.PolicySpec, ctx: PolicyContext) -> NoReflexPolicy:
        built.append((spec, ctx.step_executor))
        return NoReflexPolicy(ctx)

    entry = policies.BuiltinPolicy(
        "throwaway-reflex", "a test entry", "reflex", build, detector="paper",
        env_kwargs={"step_executor": "capture"},
    )  # fmt: skip
    monkeypatch.setattr(policies, "BUILTIN_POLICIES", (*policies.BUILTIN_POLICIES, entry))
    assert "| throwaway-reflex | pushbench | a test entry |" in _listed()
    spec = policies.check_policy_name("throwaway-reflex")
    assert spec == policies.PolicySpec("throwaway-reflex", "reflex", detector="paper")
    assert policies.policy_env_kwargs(spec) == {"step_executor": "capture"}
    with pytest.raises(ValueError, match="step_executor='capture'"):
        policies.policy_env_kwargs(spec, {"step_executor": "lunge"})
    assert isinstance(policies.make_policy(spec, context), NoReflexPolicy)
    assert built == [(spec, context.step_executor)]
    with pytest.raises(ValueError, match="throwaway-reflex"):
        policies.parse_policy("throwaway_reflex")  # the error lists the new name
    monkeypatch.undo()
    with pytest.raises(ValueError, match="unknown policy 'throwaway-reflex'"):
        policies.parse_policy("throwaway-reflex")


def test_a_malformed_entry_is_refused() -> None:
    """If this fails, an entry whose kind cannot be parsed back from its name (a checkpoint
    kind without ``:PATH``, a reflex without its detector) is accepted and then fails in an
    episode instead of at import."""
    with pytest.raises(ValueError, match="kind must be one of"):
        policies.BuiltinPolicy("mine", "x", "sb3", lambda s, c: None)
    with pytest.raises(ValueError, match="kind must be one of"):
        policies.BuiltinPolicy("mine:PATH", "x", "reflex", lambda s, c: None, detector="paper")
    with pytest.raises(ValueError, match="names a detector"):
        policies.BuiltinPolicy("mine", "x", "reflex", lambda s, c: None)
