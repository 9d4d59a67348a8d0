"""rl-baselines3-zoo ``env_wrapper`` values (a dotted class name, ``{name: kwargs}``, or a
list of those) read and applied without importing the zoo: importing rl_zoo3 patches
gymnasium's TimeLimit for the whole process, so every later env of it would differ."""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym


def _dotted_entries(env_wrapper: Any) -> list[tuple[str, dict[str, Any]]]:
    """``(dotted class name, kwargs)`` of each entry of a zoo ``env_wrapper`` value (a dotted
    name, ``{name: kwargs}``, or a list of those), in order."""
    entries = env_wrapper or []
    if not isinstance(entries, list):
        entries = [entries]
    out: list[tuple[str, dict[str, Any]]] = []
    for entry in entries:
        if isinstance(entry, str):
            out.append((entry, {}))
        elif isinstance(entry, dict) and len(entry) == 1:
            (name, kwargs), = entry.items()  # fmt: skip
            out.append((str(name), dict(kwargs or {})))
        else:
            raise ValueError(
                f"env_wrapper entries must be a dotted name or {{name: kwargs}}, got {entry!r}"
            )
    return out


def wrapper_entries(env_wrapper: Any) -> list[tuple[str, dict[str, Any]]]:
    """``(class name, kwargs)`` of each entry of a zoo ``env_wrapper`` value (a dotted name,
    ``{name: kwargs}``, or a list of those), in order; the name without its module."""
    return [(name.rsplit(".", 1)[-1], kwargs) for name, kwargs in _dotted_entries(env_wrapper)]


def apply_env_wrappers(env: gym.Env, env_wrapper: Any) -> gym.Env:
    """``env`` wrapped by a zoo ``env_wrapper`` value, innermost first, as rl-baselines3-zoo's
    ``get_wrapper_class`` applies it (see the module docstring)."""
    for name, kwargs in _dotted_entries(env_wrapper):
        module, _, cls = name.rpartition(".")
        if not module:
            raise ValueError(f"env_wrapper entries must be dotted class names, got {name!r}")
        env = getattr(importlib.import_module(module), cls)(env, **kwargs)
    return env


__all__ = ["apply_env_wrappers", "wrapper_entries"]
