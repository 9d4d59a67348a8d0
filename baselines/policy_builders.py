"""The builders of the built-in policies that read no training record (``no-reflex``, the
reflex with a built-in or a fitted detector, the paper's lunge), and the checkpoint file
helpers the SB3 builders of :mod:`pushbench.baselines.policies` use: the file SB3 reads and
its load, once per process and file version. Heavy modules (the reflex, SB3) are imported
only when a policy of theirs is built.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pushbench.baselines.extras import install_hint
from pushbench.baselines.policy_api import Detector, NoReflexPolicy, Policy, PolicyContext
from pushbench.baselines.policy_spec import PolicySpec


def _build_no_reflex(spec: PolicySpec, context: PolicyContext) -> Policy:
    return NoReflexPolicy(context)


def _build_reflex(spec: PolicySpec, context: PolicyContext) -> Policy:
    """The reflex with its built-in detector and the robot's reflex parameters."""
    from pushbench.baselines.reflex import ReflexPolicy

    assert spec.detector is not None
    return ReflexPolicy(context, detector=spec.detector)


def _build_paper_lunge(spec: PolicySpec, context: PolicyContext) -> Policy:
    """The paper's literal one-shot lunge: its parameters, on the lunge executor."""
    from pushbench.baselines.reflex import PAPER_LUNGE_PARAMS, ReflexPolicy

    if context.step_executor != "lunge":
        raise ValueError(
            f"policy {spec.name!r} needs the env's step_executor='lunge', got "
            f"{context.step_executor!r} (the runner sets it; see policy_env_kwargs)"
        )
    assert spec.detector is not None
    return ReflexPolicy(context, detector=spec.detector, params=PAPER_LUNGE_PARAMS)


def _build_learned_detector(spec: PolicySpec, context: PolicyContext) -> Policy:
    from pushbench.baselines.reflex import ReflexPolicy

    return ReflexPolicy(context, detector=_learned_detector(spec))


def _learned_detector(spec: PolicySpec) -> Detector:
    """The paper's lunge reflex driven by a learned detector: a fresh one from the file
    (missing or corrupt: ValueError naming it; the file is parsed once per process)."""
    path = spec.path
    assert path
    from pushbench.baselines.learned_detector import LearnedDetector

    return LearnedDetector.load(path)


def _checkpoint(name: str, path: Path) -> Path:
    """The file SB3 will read (it appends ``.zip`` itself), or a ValueError naming it."""
    for candidate in (path, path.with_name(path.name + ".zip")):
        if candidate.is_file():
            return candidate
    raise ValueError(f"policy {name!r}: checkpoint file {str(path)!r} does not exist")


def _load_file(algo: str, file: Path) -> Any:
    stat = file.stat()
    return _load_sb3(algo, os.fspath(file.resolve()), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=8)
def _load_sb3(algo: str, path: str, _mtime_ns: int, _size: int) -> Any:
    """Load once per process and file version (an evaluation builds a policy per episode;
    mtime and size in the key make an overwritten checkpoint load afresh)."""
    try:
        import stable_baselines3
    except ImportError:
        raise ValueError(
            f"policy '{algo}:{path}' needs stable-baselines3: {install_hint('rl')}"
        ) from None
    cls: Callable[..., Any] = getattr(stable_baselines3, algo.upper())
    try:
        return cls.load(path, device="cpu")
    except Exception as exc:  # SB3 raises zipfile, pickle, KeyError ... for a bad file
        raise ValueError(
            f"could not load a {algo.upper()} model from {path!r}: {type(exc).__name__}: {exc}"
        ) from None
