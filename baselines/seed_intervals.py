"""Learning curves over training seeds, the rliable way (Agarwal et al., NeurIPS 2021).

A learned agent is a training procedure, not one checkpoint: its curve is the mean over the
seeds it was trained with, with a stratified-bootstrap band, as :mod:`rliable` draws its
sample-efficiency curves. (Final scores over seeds: the IQM with its stratified interval,
:func:`pushbench.baselines.comparison.iqm_over_seeds`; :func:`rliable_iqm` is rliable's own
IQM, its independent check.)
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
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


def rliable_iqm(scores: Any, reps: int = BOOTSTRAP_REPS) -> tuple[float, float, float]:
    """rliable's IQM of ``(n_seeds, n_tasks)`` scores and its stratified-bootstrap 95 %
    percentile interval: (iqm, low, high)."""
    _, metrics = _rliable()
    arr = np.asarray(scores, dtype=np.float64)
    if arr.ndim != 2 or not np.all(np.isfinite(arr)):
        raise ValueError(f"scores must be a finite (n_seeds, n_tasks) matrix, got {arr.shape}")
    point, ci = _estimates({"a": arr}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps)
    lo, hi = np.asarray(ci["a"]).reshape(2)
    return float(np.asarray(point["a"]).reshape(-1)[0]), float(lo), float(hi)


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


__all__ = ["curve_band", "rliable_iqm"]
