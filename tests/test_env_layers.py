"""The native vector env steps its robots through the single env's public step phases.

``envs/vector_env.py``, ``envs/vector_rows.py`` and ``envs/engine_rows.py`` reach a
:class:`PushRecoveryEnv` only through public names (``env.phases``: ``StepPhases`` and its
``SensorChain``, ``envs/step_phases.py``; ``env.sim``, ``env.model``, ``env.data``, the spaces):
what the single env keeps private may change with it, and the vector env must not depend
on it, or a change to the single env's step would leave the vector env running other code.
"""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import pytest

import pushbench.envs
from pushbench.envs.push_env import PushRecoveryEnv
from pushbench.envs.rewards import MAX_REWARD_WEIGHT, REWARD_TERMS, RewardWeights, reward_terms

VECTOR_MODULES = ("vector_env.py", "vector_rows.py", "engine_rows.py")
ENVS_DIR = Path(next(iter(pushbench.envs.__path__)))


def _env_private_names() -> set[str]:
    """Every private (single-underscore) name a PushRecoveryEnv has: its class's and its
    bases' attributes and methods, and what its instances set (one built env's)."""
    env = PushRecoveryEnv(disturbances="none")
    names = set(dir(PushRecoveryEnv)) | set(vars(env))
    env.close()
    return {n for n in names if n.startswith("_") and not n.startswith("__")}


def _private_uses(path: Path, private: set[str]) -> list[str]:
    """``file:line: expr._name`` for each use of one of ``private`` on anything but
    ``self``, and each private name imported from ``push_env`` or ``step_phases``."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Attribute) and node.attr in private:
            if not (isinstance(node.value, ast.Name) and node.value.id == "self"):
                found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
        elif isinstance(node, ast.ImportFrom) and node.module in (
            "pushbench.envs.push_env",
            "pushbench.envs.step_phases",
        ):
            found.extend(
                f"{path.name}:{node.lineno}: import {a.name}"
                for a in node.names
                if a.name.startswith("_")
            )
    return found


def test_vector_env_uses_no_private_member_of_the_single_env() -> None:
    """No attribute of a PushRecoveryEnv that starts with ``_`` is read, written or called
    in the vector env's modules, and no private name is imported from the single env's
    modules. If this failed, the vector env would reach into the single env's internals
    again: a refactor of the single env could break it or, worse, leave it stepping robots
    through code the single env no longer runs (two step paths drifting apart); add a
    documented public name to ``StepPhases`` or ``SensorChain`` instead."""
    private = _env_private_names()
    assert "_check_action" in private  # (the collection sees the env's own methods)
    bad = [use for name in VECTOR_MODULES for use in _private_uses(ENVS_DIR / name, private)]
    assert not bad, bad


def test_reward_terms_follow_the_documented_table() -> None:
    """The one reward function gives each documented term (alive, upright, effort, fall,
    unprovoked step) in ``REWARD_TERMS`` order. If this failed, the reward the env's
    docstring documents and the one both envs pay would differ."""
    w = RewardWeights(
        alive_reward=1.0, upright_weight=2.0, effort_weight=0.5, fall_penalty=10.0, step_cost=3.0
    )
    up = reward_terms(w, 0.1, -0.2, [0.5, -1.0, 0.0], fell=False, unprovoked_step=True)
    assert len(up) == len(REWARD_TERMS)
    assert up[0] == 1.0 and up[3] == 0.0 and up[4] == -3.0
    assert up[1] == -2.0 * (0.1 * 0.1 + 0.2 * 0.2)
    assert up[2] == -0.5 * ((0.25 + 1.0 + 0.0) / 3)
    down = reward_terms(w, float("nan"), 0.0, [0.0], fell=True, unprovoked_step=False)
    assert down == (0.0, -0.0, -0.0, -10.0, 0.0)  # a diverged step: no tilt cost, a fall


def test_reward_weights_are_frozen_and_capped() -> None:
    """If this fails, a weight above ``MAX_REWARD_WEIGHT`` (1e6, the cap that keeps every
    term finite) is accepted, the cap no longer admits 1e6 itself, or an env's weights can
    be changed after the arguments were checked."""
    assert MAX_REWARD_WEIGHT == 1e6
    with pytest.raises(ValueError, match="fall_penalty"):
        PushRecoveryEnv(fall_penalty=1.5e6)
    env = PushRecoveryEnv(fall_penalty=1e6)
    env.close()
    with pytest.raises(dataclasses.FrozenInstanceError):
        RewardWeights().alive_reward = 2.0  # type: ignore[misc]


def test_reward_weights_default_to_the_envs_defaults() -> None:
    """If this fails, ``RewardWeights()`` (documented as the env arguments of the same names)
    no longer pays what a default env pays: a caller of :func:`reward_terms` with the
    default weights would compute another reward than the env's."""
    import inspect

    params = inspect.signature(PushRecoveryEnv.__init__).parameters
    assert dataclasses.asdict(RewardWeights()) == {
        f.name: params[f.name].default for f in dataclasses.fields(RewardWeights)
    }
