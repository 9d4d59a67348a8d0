"""The detection track's scoring rule, the one place it is written down.

The benchmark (:mod:`pushbench.baselines.evaluation.metrics`, from episode records), the
tuning commands (``pushbench tune-classifier``) and the learned detector's threshold choice
(:mod:`pushbench.baselines.learned_detector`) all score with these functions, so a detector
is tuned on exactly the rule it is scored by.

The rule:

* an **alarm** is an *onset*, a rising edge of the detector's ``unstable`` flag (at a bound
  scale ``s``: of ``score > s``); the detector starts stable, so an alarm on the first step
  is an onset;
* the **alarm window** of an episode is ``[first push start, fall)`` when a push or collision
  happened (an alarm before the push cannot have predicted it), ``[0, fall)`` without one;
* a fall is **detected** when an onset lies in its window; its **lead time** is the fall
  time minus the first onset in the window;
* **false alarms** are all onsets of the *undisturbed* episodes (no push or collision
  scheduled) that did not fall, per minute of those episodes. Alarms after a push that the
  robot survived are not false alarms (that push may well have needed a reaction); they
  are reported apart, for information.

Two views of the same rule: :func:`alarm_window` / :func:`counts_for_false_alarms` on one
episode's facts (the benchmark's records), and :func:`windows` / :func:`threshold_sweep` on
per-step score arrays, vectorised over many thresholds at once (tuning sweeps hundreds).

A leaf: it imports numpy and nothing of ``pushbench``, so the tuning code and the learned
detector use it without loading the runner; ``pushbench.baselines.evaluation.detection_scoring``
is the same functions under the evaluation package's name.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

_EPS = 1e-9  # times are sums of 2 ms substeps: compare with a tolerance far below a step


def alarm_window(push_start: float | None, fall_time: float | None, end: float) -> tuple:
    """``[start, end)`` in which an onset counts as predicting the fall: from the first push
    or collision (0 without one) to the fall (``end``, the episode's end, without one)."""
    start = 0.0 if push_start is None else float(push_start)
    return start, float(end if fall_time is None else fall_time)


def counts_for_false_alarms(undisturbed: bool, fell: bool) -> bool:
    """Whether an episode's onsets are false alarms: undisturbed and not fallen."""
    return bool(undisturbed) and not bool(fell)


@dataclass(frozen=True)
class Windows:
    """The rule laid over concatenated per-step arrays (``start[i]:stop[i]`` is episode i)."""

    start: np.ndarray  # first step of each episode
    fall_eps: np.ndarray  # indices of the falling episodes with a non-empty window
    w_start: np.ndarray  # global step index, inclusive
    w_stop: np.ndarray  # exclusive: the step at the fall time is not in it
    fall_time: np.ndarray  # of each falling episode in fall_eps
    fa_mask: np.ndarray  # bool per step: its onsets are false alarms
    fa_minutes: float


def windows(
    t: np.ndarray,
    start: np.ndarray,
    stop: np.ndarray,
    fall_time: np.ndarray,
    push_starts: Sequence[Sequence[float]],
    undisturbed: np.ndarray,
    dt: float,
) -> Windows:
    """The alarm windows and false-alarm steps of episodes recorded step by step.

    ``t``: time of each step's observation; ``fall_time``: NaN for no fall; ``push_starts``:
    start times of the pushes and collisions that happened, per episode; ``undisturbed``:
    the episode's schedule holds none; ``dt``: seconds per step.
    """
    fall_eps, w_start, w_stop, ft = [], [], [], []
    fa_mask = np.zeros(len(t), dtype=bool)
    for i, (a, b) in enumerate(zip(start, stop, strict=True)):
        f = float(fall_time[i])
        fell = math.isfinite(f)
        if fell:
            ts = t[a:b]
            first = min(push_starts[i]) if len(push_starts[i]) else None
            lo_t, hi_t = alarm_window(first, f, f)
            lo = a + int(np.searchsorted(ts, lo_t - _EPS))
            hi = a + int(np.searchsorted(ts, hi_t - _EPS))
            if hi > lo:
                fall_eps.append(i)
                w_start.append(lo)
                w_stop.append(hi)
                ft.append(f)
        if counts_for_false_alarms(bool(undisturbed[i]), fell):
            fa_mask[a:b] = True
    return Windows(
        np.asarray(start, dtype=int),
        np.array(fall_eps, dtype=int),
        np.array(w_start, dtype=int),
        np.array(w_stop, dtype=int),
        np.array(ft, dtype=np.float64),
        fa_mask,
        float(fa_mask.sum()) * dt / 60.0,
    )


def previous_scores(score: np.ndarray, start: np.ndarray) -> np.ndarray:
    """The score one step earlier, ``-inf`` on each episode's first step (starts stable)."""
    prev = np.empty_like(score, dtype=np.float64)
    prev[1:] = score[:-1]
    prev[np.asarray(start, dtype=int)] = -np.inf
    return prev


def onset_counts(
    score: np.ndarray, mask: np.ndarray, start: np.ndarray, thresholds: np.ndarray
) -> np.ndarray:
    """Onsets of ``score > t`` on the masked steps, for each threshold ``t``.

    An onset at step k for threshold t is ``prev[k] <= t < score[k]``: the interval
    ``[prev[k], score[k])`` of thresholds, so counting the intervals that contain each t
    (two sorted searches) sweeps every threshold at once."""
    prev = previous_scores(score, start)
    lo, hi = prev[mask], score[mask]
    sel = hi > lo
    lo_s, hi_s = np.sort(lo[sel]), np.sort(hi[sel])
    ts = np.asarray(thresholds, dtype=np.float64)
    return np.searchsorted(lo_s, ts, side="right") - np.searchsorted(hi_s, ts, side="right")


def threshold_sweep(
    score: np.ndarray, t: np.ndarray, w: Windows, thresholds: np.ndarray
) -> dict[str, np.ndarray]:
    """TPR, median lead time (s; NaN where nothing is detected) and false alarms per minute
    of alarming at ``score > t``, for each threshold ``t`` (the module's rule)."""
    ts = np.asarray(thresholds, dtype=np.float64)
    fa = onset_counts(score, w.fa_mask, w.start, ts)
    prev = previous_scores(score, w.start)
    lead = np.full((len(w.fall_eps), len(ts)), np.nan)
    for j, (lo, hi, f) in enumerate(zip(w.w_start, w.w_stop, w.fall_time, strict=True)):
        a, b = prev[lo:hi, None], score[lo:hi, None]
        onset = (a <= ts[None, :]) & (ts[None, :] < b)  # (steps, thresholds)
        hit = onset.any(axis=0)
        first = onset.argmax(axis=0)
        lead[j, hit] = f - t[lo + first[hit]]
    detected = np.isfinite(lead)
    med = np.full(len(ts), np.nan)
    cols = detected.any(axis=0)
    if cols.any():  # the median over the detected falls (NaN: not detected)
        med[cols] = np.nanmedian(lead[:, cols], axis=0)
    return {
        "tpr": detected.mean(axis=0) if len(lead) else np.zeros(len(ts)),
        "lead": med,
        "fa": fa / w.fa_minutes if w.fa_minutes > 0 else np.zeros(len(ts)),
        "falls": np.full(len(ts), len(w.fall_eps)),
    }


__all__ = [
    "Windows",
    "alarm_window",
    "counts_for_false_alarms",
    "onset_counts",
    "previous_scores",
    "threshold_sweep",
    "windows",
]
