"""Results over training seeds, the rliable way (Agarwal et al., NeurIPS 2021).

A learned agent is a training procedure, not one checkpoint: its figure is an aggregate over
the seeds it was trained with, with a *stratified* bootstrap interval (seeds resampled within
each task, here each push direction), as :mod:`rliable` computes it. The interquartile mean
(IQM, the mean of the middle 50 % of all seed x task scores) is robust to one odd seed and
less noisy than the median.

``scores`` are ``(n_seeds, n_tasks)`` arrays: the max impulse per push direction of each
seed's evaluation (``max_impulse_bisection_by_direction`` of its ``summary.json``), or the
survival rate (one task).
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pushbench.baselines.extras import install_hint

BOOTSTRAP_REPS = 2000
BOOTSTRAP_SEED = 0  # fixed: the same runs give the same interval


def _estimates(score_dict: dict[str, np.ndarray], func: Callable, reps: int) -> tuple[Any, Any]:
    library, _ = _rliable()
    with warnings.catch_warnings():  # arch's note on RandomState: the seed is ours on purpose
        warnings.simplefilter("ignore", FutureWarning)
        return library.get_interval_estimates(
            score_dict, func, reps=reps, random_state=np.random.RandomState(BOOTSTRAP_SEED)
        )


def _rliable() -> tuple[Any, Any]:
    try:
        from rliable import library, metrics
    except ImportError:
        raise ValueError(f"seed intervals use rliable: {install_hint('rl')}") from None
    return library, metrics


@dataclass(frozen=True)
class SeedInterval:
    """An aggregate over seeds with its stratified-bootstrap 95 % interval."""

    value: float
    low: float
    high: float
    n_seeds: int

    def to_dict(self) -> dict[str, Any]:
        return {"value": self.value, "ci95": [self.low, self.high], "n_seeds": self.n_seeds}


def _check(scores: Any) -> np.ndarray:
    arr = np.asarray(scores, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"scores must be (n_seeds, n_tasks) with both >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"scores must be finite, got {arr.tolist()!r}")
    return arr


def aggregate(scores: Any, kind: str = "iqm", reps: int = BOOTSTRAP_REPS) -> SeedInterval:
    """IQM (``kind="iqm"``) or mean (``"mean"``) of ``(n_seeds, n_tasks)`` scores with
    rliable's stratified-bootstrap percentile 95 % interval."""
    _, metrics = _rliable()
    funcs: dict[str, Callable[[np.ndarray], float]] = {
        "iqm": metrics.aggregate_iqm,
        "mean": metrics.aggregate_mean,
    }
    if kind not in funcs:
        raise ValueError(f"kind must be one of {sorted(funcs)}, got {kind!r}")
    arr = _check(scores)
    f = funcs[kind]
    point, ci = _estimates({"agent": arr}, lambda s: np.array([f(s)]), reps)
    lo, hi = (float(v) for v in np.asarray(ci["agent"]).reshape(2))
    return SeedInterval(float(np.asarray(point["agent"]).reshape(-1)[0]), lo, hi, arr.shape[0])


def curve_band(
    curves: np.ndarray, reps: int = BOOTSTRAP_REPS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over seeds of ``(n_seeds, n_points)`` learning curves and its stratified-
    bootstrap 95 % band (point by point), as rliable draws sample-efficiency curves."""
    _, metrics = _rliable()
    arr = np.asarray(curves, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] < 1 or not np.all(np.isfinite(arr)):
        raise ValueError(f"curves must be finite (n_seeds, n_points), got shape {arr.shape}")
    frames = arr[:, None, :]  # (runs, tasks=1, frames)
    point, ci = _estimates(
        {"agent": frames},
        lambda s: np.array([metrics.aggregate_mean(s[..., i]) for i in range(s.shape[-1])]),
        reps,
    )
    band = np.asarray(ci["agent"])
    return np.asarray(point["agent"]), band[0], band[1]


def summary_scores(paths: Sequence[Path]) -> dict[str, np.ndarray]:
    """Per-seed scores from evaluation folders (their ``summary.json``): ``max_impulse``
    (seeds x 8 directions, bisection) and ``survival`` (seeds x 1)."""
    impulses, survival = [], []
    for path in paths:
        file = Path(path) / "summary.json" if Path(path).is_dir() else Path(path)
        try:
            data = json.loads(file.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ValueError(f"{file}: not a readable summary.json: {exc}") from None
        by_dir = data.get("max_impulse_bisection_by_direction")
        if not isinstance(by_dir, dict) or not by_dir:
            raise ValueError(f"{file}: no bisection (evaluate with --bisect)")
        impulses.append([float(by_dir[k]) for k in sorted(by_dir, key=float)])
        s = data.get("survival_rate")
        survival.append([float(s) if s is not None else math.nan])
    if len({len(r) for r in impulses}) != 1:
        raise ValueError("the summaries bisected different sets of push directions")
    return {"max_impulse": np.array(impulses), "survival": np.array(survival)}


__all__ = ["SeedInterval", "aggregate", "curve_band", "summary_scores"]
