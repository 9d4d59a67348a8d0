"""Confidence intervals and paired comparisons for benchmark figures (95 %, seeded).

Every interval comes from a library routine, never a hand-written resampler:

* proportions (survival, TPR): the Wilson score interval (``scipy.stats.binomtest``);
* event rates (false alarms per minute): the exact Poisson (Garwood) interval on the count,
  divided by the minutes observed (``scipy.stats.chi2`` quantiles);
* means and medians of samples (bisection impulses, lead times): the percentile bootstrap of
  ``scipy.stats.bootstrap``. A mean over strata (the 8 push directions) is bootstrapped
  *stratified*: each stratum is resampled on its own (scipy's multi-sample bootstrap), so
  every resample still has every direction;
* paired differences (policy B against policy A on the same episodes, seeds and gait
  phases): the bootstrap of the per-pair differences, stratified where the figure is a mean
  over strata. A difference is called ``better`` or ``worse`` when its interval excludes 0,
  else ``no detectable difference``;
* learned agents over training seeds: the interquartile mean (IQM) with a stratified
  bootstrap interval in the manner of rliable (Agarwal et al., NeurIPS 2021): the runs of
  each task are resampled independently.

The bootstrap's generator is seeded (``SEED``), so a summary recomputed from the same
records has the same intervals, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
N_RESAMPLES = 4000
SEED = 0
VERDICTS: tuple[str, str, str] = ("better", "worse", "no detectable difference")

Interval = list[float]


def _interval(low: float, high: float) -> Interval:
    return [float(low), float(high)]


def _check_confidence(confidence: float) -> None:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")


def proportion_ci(successes: int, trials: int, confidence: float = CONFIDENCE) -> Interval | None:
    """Wilson score interval of ``successes / trials`` (None for no trials)."""
    _check_confidence(confidence)
    if trials == 0:
        return None
    if not 0 <= successes <= trials:
        raise ValueError(f"successes must be in [0, trials={trials}], got {successes!r}")
    ci = stats.binomtest(int(successes), int(trials)).proportion_ci(confidence, method="wilson")
    return _interval(ci.low, ci.high)


def poisson_rate_ci(count: int, exposure: float, confidence: float = CONFIDENCE) -> Interval | None:
    """Exact (Garwood) interval of the rate ``count / exposure`` of a Poisson count (None
    without exposure): the chi-square quantiles of 2k and 2k + 2 degrees of freedom."""
    _check_confidence(confidence)
    if not exposure > 0.0:
        return None
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count!r}")
    alpha = 1.0 - confidence
    low = 0.0 if count == 0 else stats.chi2.ppf(alpha / 2.0, 2 * count) / 2.0
    high = stats.chi2.ppf(1.0 - alpha / 2.0, 2 * count + 2) / 2.0
    return _interval(low / exposure, high / exposure)


def _bootstrap(samples: Sequence[np.ndarray], statistic: Any, confidence: float) -> Interval:
    """Percentile bootstrap of ``statistic(*samples, axis=-1)``, each sample resampled on its
    own. A statistic that cannot vary (every sample constant) gets its point as interval:
    the bootstrap distribution is degenerate and scipy would warn."""
    point = float(statistic(*samples, axis=-1))
    if all(np.all(s == s[0]) for s in samples):
        return _interval(point, point)
    res = stats.bootstrap(
        tuple(samples),
        statistic,
        n_resamples=N_RESAMPLES,
        vectorized=True,
        confidence_level=confidence,
        method="percentile",
        rng=np.random.default_rng(SEED),
    )
    return _interval(res.confidence_interval.low, res.confidence_interval.high)


def _as_sample(values: Sequence[float], name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64).ravel()
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite numbers, got {values!r}")
    return arr


def _statistic_ci(values: Sequence[float], statistic: Any, confidence: float) -> Interval | None:
    _check_confidence(confidence)
    x = _as_sample(values, "values")
    if len(x) < 2:  # nothing to resample
        return None
    return _bootstrap([x], lambda a, axis: statistic(a, axis=axis), confidence)


def mean_ci(values: Sequence[float], confidence: float = CONFIDENCE) -> Interval | None:
    """Bootstrap interval of the mean (None for fewer than 2 values: nothing to resample)."""
    return _statistic_ci(values, np.mean, confidence)


def median_ci(values: Sequence[float], confidence: float = CONFIDENCE) -> Interval | None:
    """Bootstrap interval of the median (None for fewer than 2 values)."""
    return _statistic_ci(values, np.median, confidence)


def _strata(strata: Mapping[str, Sequence[float]]) -> list[np.ndarray]:
    out = [_as_sample(v, f"stratum {k!r}") for k, v in strata.items()]
    if any(len(s) == 0 for s in out):
        raise ValueError(f"every stratum needs a value, got sizes {[len(s) for s in out]}")
    return out


def _mean_of_means(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean([np.mean(s, axis=axis) for s in samples], axis=0)


def stratified_mean(strata: Mapping[str, Sequence[float]]) -> float | None:
    """Mean over strata of each stratum's mean (None without strata)."""
    if not strata:
        return None
    return float(_mean_of_means(*_strata(strata)))


def stratified_mean_ci(
    strata: Mapping[str, Sequence[float]], confidence: float = CONFIDENCE
) -> Interval | None:
    """Interval of :func:`stratified_mean` by the stratified bootstrap (None unless every
    stratum has at least 2 values: a single value per stratum cannot be resampled)."""
    _check_confidence(confidence)
    if not strata:
        return None
    samples = _strata(strata)
    if min(len(s) for s in samples) < 2:
        return None
    return _bootstrap(samples, _mean_of_means, confidence)


def verdict(ci: Interval | None, higher_is_better: bool = True) -> str | None:
    """``better`` / ``worse`` when the interval of B − A excludes 0, else ``no detectable
    difference`` (None without an interval)."""
    if ci is None:
        return None
    low, high = ci
    if low > 0.0 or high < 0.0:
        return VERDICTS[0] if (low > 0.0) == higher_is_better else VERDICTS[1]
    return VERDICTS[2]


def paired_difference(
    a: Mapping[str, Sequence[float]],
    b: Mapping[str, Sequence[float]],
    confidence: float = CONFIDENCE,
    higher_is_better: bool = True,
) -> dict[str, Any]:
    """B − A on paired observations, grouped in strata (``{stratum: [values in pair
    order]}``, the same keys and lengths in both): the difference of :func:`stratified_mean`,
    its stratified bootstrap interval over the per-pair differences, and the verdict.

    One stratum holding every pair is the plain paired bootstrap (e.g. survival per episode).
    """
    if set(a) != set(b):
        raise ValueError(f"paired strata differ: {sorted(a)} vs {sorted(b)}")
    diffs = {}
    for k in a:
        xa, xb = _as_sample(a[k], f"a[{k!r}]"), _as_sample(b[k], f"b[{k!r}]")
        if len(xa) != len(xb):
            raise ValueError(f"stratum {k!r} has {len(xa)} values in A but {len(xb)} in B")
        diffs[k] = xb - xa
    samples = _strata(diffs) if diffs else []
    diff = float(_mean_of_means(*samples)) if samples else None
    ci = None
    if samples and min(len(s) for s in samples) >= 2:
        _check_confidence(confidence)
        ci = _bootstrap(samples, _mean_of_means, confidence)
    return {
        "difference": diff,
        "ci95": ci,
        "pairs": int(sum(len(s) for s in samples)),
        "verdict": verdict(ci, higher_is_better),
    }


def mcnemar_p(a: Sequence[bool], b: Sequence[bool]) -> float | None:
    """Exact McNemar test of paired outcomes (two-sided binomial on the discordant pairs):
    the chance of a split at least this uneven if A and B were equally good (None, 1 pair
    or none discordant: nothing to test)."""
    if len(a) != len(b):
        raise ValueError(f"paired outcomes differ in length: {len(a)} vs {len(b)}")
    only_a = sum(1 for x, y in zip(a, b, strict=True) if x and not y)
    only_b = sum(1 for x, y in zip(a, b, strict=True) if y and not x)
    if only_a + only_b == 0:
        return None
    return float(stats.binomtest(only_b, only_a + only_b, 0.5).pvalue)


def iqm(scores: Sequence[float] | np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50 % of all scores (rliable's IQM)."""
    x = np.asarray(scores, dtype=np.float64).ravel()
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ValueError(f"iqm needs finite scores, got {scores!r}")
    return float(stats.trim_mean(x, 0.25))


def iqm_ci(scores: np.ndarray | Sequence[Sequence[float]], confidence: float = CONFIDENCE) -> dict:
    """IQM of a ``(runs, tasks)`` score matrix (runs: training seeds; tasks: suites or
    directions) with its stratified bootstrap interval: each task's runs are resampled on
    their own, as rliable's ``StratifiedBootstrap`` does. Needs at least 2 runs."""
    _check_confidence(confidence)
    m = np.asarray(scores, dtype=np.float64)
    if m.ndim == 1:
        m = m[:, None]
    if m.ndim != 2 or m.shape[0] < 2 or not np.all(np.isfinite(m)):
        raise ValueError(f"scores must be a finite (runs >= 2, tasks) matrix, got shape {m.shape}")

    def stat(*cols: np.ndarray, axis: int = -1) -> np.ndarray:
        return stats.trim_mean(np.concatenate(cols, axis=axis), 0.25, axis=axis)

    cols = [m[:, j] for j in range(m.shape[1])]
    return {"iqm": iqm(m), "ci95": _bootstrap(cols, stat, confidence), "runs": int(m.shape[0])}


def fmt_ci(value: float | None, ci: Interval | None, digits: int = 2, signed: bool = False) -> str:
    """``1.13 [1.05, 1.21]`` (``–`` for no value; the interval left off when there is none)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    f = f"{{:{'+' if signed else ''}.{digits}f}}"
    text = f.format(value)
    if ci is not None:
        text += f" [{f.format(ci[0])}, {f.format(ci[1])}]"
    return text


__all__ = [
    "CONFIDENCE",
    "VERDICTS",
    "fmt_ci",
    "iqm",
    "iqm_ci",
    "mcnemar_p",
    "mean_ci",
    "median_ci",
    "paired_difference",
    "poisson_rate_ci",
    "proportion_ci",
    "stratified_mean",
    "stratified_mean_ci",
    "verdict",
]
