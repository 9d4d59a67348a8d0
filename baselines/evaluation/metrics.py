"""Benchmark metrics: pure functions of the per-episode records an evaluation run writes.

Nothing here runs a simulation or knows a policy: every number in a ``summary.json`` is
recomputable from ``episodes.jsonl`` alone, so a published result can be checked (or
re-summarised with a fixed metric) without re-running anything.

## The record (one JSON object per episode)

Fields the metrics read (the runner, :mod:`pushbench.baselines.evaluation`, writes more):

| field | meaning |
|---|---|
| ``fell`` | the env reported a fall (``info["fallen"]``) |
| ``fall_time`` | s of simulated time at the fall, else None |
| ``physics_diverged`` | the physics blew up (counted as *not* survived) |
| ``duration_s`` | simulated seconds of the episode (to the fall or the time limit) |
| ``mechanical_disturbances`` | pushes + collisions in the episode's schedule |
| ``push_start_time`` | s, start of the first push/collision that happened, else None |
| ``has_detector`` | the policy exposed a ``detection`` (else detection metrics are None) |
| ``alarm_onsets`` | s, rising edges of the detector's ``unstable`` flag |
| ``excursions`` | ``[start, end, peak, peak_time]`` runs of ``score > EXCURSION_FLOOR`` |
| ``lunges`` | rising edges of ``info["motion"] == "lunge"`` |
| ``lunge_onsets`` | s, the times of those rising edges |
| ``resumed_motion`` | the episode ended upright in its own motion, else False (None: n/a) |
| ``effort`` | Σ actuator_force² · dt over the episode (N²·m²·s) |
| ``tags`` | the suite's grid labels (``direction_deg``, ``impulse``, ``phase`` …) |

## Definitions

The detection rule (alarm window, what counts as a false alarm) is
:mod:`pushbench.baselines.detection_scoring`, shared with the tuning commands and the
learned detector; the definitions below restate it for the records.

* **survived**: not fallen and the physics did not diverge.
* **alarm window**: ``[push_start_time, fall_time)`` in an episode with a push or collision
  (an alarm before the push cannot have predicted it), ``[0, fall_time)`` without one.
* **TPR**: falling episodes with an alarm onset in the alarm window / falling episodes.
* **lead time**: ``fall_time`` − first alarm onset in the window (only detected falls).
* **latency after push**: first alarm onset at or after the push start − push start, over
  every pushed episode that alarmed (fallen or not): how fast the detector reacts.
* **false alarms per minute** (``false_alarms_per_min``): alarm onsets per minute over the
  episodes without pushes or collisions that did not fall ("undisturbed
  motion"; sensor faults count as undisturbed — their alarms are false by construction).
  Two side rates are reported: ``false_alarms_per_min_pre_push`` (onsets per minute in
  ``[0, push start)`` of pushed episodes) and ``false_alarms_per_min_survived`` (onsets per
  minute of pushed episodes the robot survived, i.e. alarms that did not precede a fall).
* **ROC**: scaling all the detector's bounds by ``s`` equals alarming when ``score > s``
  (:class:`~pushbench.baselines.policy_api.DetectorOutput`); the curve sweeps ``s`` over
  ``ROC_SCALES``. The record keeps the score's *excursions*, maximal runs of
  ``score > EXCURSION_FLOOR`` (the grid's smallest scale), with their peaks; at scale ``s``
  every excursion whose peak exceeds ``s`` is one alarm, and a fall is detected at ``s``
  when such a peak lies in its alarm window. This is exactly a detector with hysteresis
  (fires when the score crosses ``s``, re-arms only once it drops below the floor) and an
  *approximation* of the raw ``score > s`` detector, whose rising edges it undercounts when
  the score dips between the floor and ``s`` and climbs again (it is exact at the floor and
  whenever an excursion is single-peaked). The hysteresis is what makes the curve monotone
  (TPR and false alarms non-increasing in ``s``), which raw rising-edge counts are not. The
  headline ``tpr`` and ``false_alarms_per_min`` use the detector's own ``unstable`` onsets
  (``alarm_onsets``), so they need not equal the ROC point at ``s = 1``.
* **lunges per minute undisturbed** (``lunges_per_min_undisturbed``): lunge onsets per
  minute of motion no push or collision had yet disturbed: whole undisturbed episodes
  (fallen or not) plus ``[0, push start)`` of pushed ones. A lunge there is a reflex fired
  for nothing (the recovery track's false alarm).
* **max impulse by direction**: from the suite's grid (tags ``direction_deg``, ``impulse``):
  the largest impulse such that it *and every smaller impulse* in that direction survived in
  all seeds and phases; 0.0 when the smallest tested impulse already fails. It is a grid
  value (a lower bound of the true limit, to the grid's resolution); the bisection in the
  runner refines it.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pushbench.baselines import detection_scoring

Record = Mapping[str, Any]

ROC_SCALES: tuple[float, ...] = tuple(round(2.0 ** (k / 4.0), 6) for k in range(-8, 9))
"""Bound scales ``s`` of the ROC: 0.25 … 4 in quarter octaves (1.0 is the detector as set)."""
EXCURSION_FLOOR: float = ROC_SCALES[0]
"""Score level above which the runner records excursions (the ROC's smallest scale)."""


# ----------------------------------------------------------------------- per episode
def survived(record: Record) -> bool:
    """Upright at the end; a diverged simulation proves nothing, so it does not survive."""
    return not record["fell"] and not record.get("physics_diverged", False)


def is_pushed(record: Record) -> bool:
    """The episode's schedule holds a push or a collision."""
    return int(record.get("mechanical_disturbances", 0)) > 0


def alarm_window(record: Record) -> tuple[float, float]:
    """``[start, end)`` in which an alarm counts as predicting this episode's fall (the rule
    of :mod:`~pushbench.baselines.detection_scoring`)."""
    fall = record["fall_time"] if record["fell"] else None
    return detection_scoring.alarm_window(
        record.get("push_start_time"), fall, float(record["duration_s"])
    )


def first_alarm_in_window(record: Record) -> float | None:
    """The first alarm onset in :func:`alarm_window`, or None."""
    start, end = alarm_window(record)
    for t in record.get("alarm_onsets", ()):
        if start <= t < end:
            return float(t)
    return None


def alarms_at_scale(record: Record, scale: float) -> int:
    """Alarms over the episode at bound scale ``scale``: excursions peaking above it."""
    return sum(1 for ex in record.get("excursions", ()) if ex[2] > scale)


def detected_at_scale(record: Record, scale: float) -> bool:
    """An excursion peaking above ``scale`` inside the alarm window (see the ROC)."""
    start, end = alarm_window(record)
    return any(
        peak > scale and start <= peak_t < end
        for _s, _e, peak, peak_t in record.get("excursions", ())
    )


# ----------------------------------------------------------------------- counts
def episodes(records: Sequence[Record]) -> int:
    return len(records)


def falls(records: Sequence[Record]) -> int:
    return sum(1 for r in records if r["fell"])


def survival_rate(records: Sequence[Record]) -> float | None:
    """Fraction of episodes survived (None for no episodes)."""
    return _ratio(sum(1 for r in records if survived(r)), len(records))


def _ratio(num: float, den: float) -> float | None:
    return None if den == 0 else num / den


def _median(values: Sequence[float]) -> float | None:
    return None if not values else float(statistics.median(values))


def _detecting(records: Sequence[Record]) -> list[Record]:
    return [r for r in records if r.get("has_detector")]


# ----------------------------------------------------------------------- detection
def tpr(records: Sequence[Record]) -> float | None:
    """Falls with an alarm in their window / falls (None without a detector or falls)."""
    return _ratio(*detected_falls(records))


def lead_times(records: Sequence[Record]) -> list[float]:
    """Seconds from the first alarm in the window to the fall, per detected fall (sorted)."""
    out = []
    for r in _detecting(records):
        if r["fell"]:
            t = first_alarm_in_window(r)
            if t is not None:
                out.append(float(r["fall_time"]) - t)
    return sorted(out)


def lead_time_median_s(records: Sequence[Record]) -> float | None:
    return _median(lead_times(records))


def latencies(records: Sequence[Record]) -> list[float]:
    """Seconds from the push start to the first alarm at or after it (pushed episodes)."""
    out = []
    for r in _detecting(records):
        start = r.get("push_start_time")
        if start is None:
            continue
        end = r["fall_time"] if r["fell"] else r["duration_s"]
        after = [t for t in r.get("alarm_onsets", ()) if start <= t < end]
        if after:
            out.append(after[0] - float(start))
    return sorted(out)


def latency_median_s(records: Sequence[Record]) -> float | None:
    return _median(latencies(records))


def _undisturbed(records: Sequence[Record]) -> list[Record]:
    return [
        r
        for r in _detecting(records)
        if detection_scoring.counts_for_false_alarms(not is_pushed(r), r["fell"])
    ]


def _per_min(count: float, seconds: float) -> float | None:
    return None if seconds <= 0.0 else 60.0 * count / seconds


def false_alarm_count(records: Sequence[Record]) -> tuple[int, float]:
    """(alarm onsets, seconds) over the undisturbed motion :func:`false_alarms_per_min` uses."""
    und = _undisturbed(records)
    return sum(len(r.get("alarm_onsets", ())) for r in und), sum(r["duration_s"] for r in und)


def false_alarms_per_min(records: Sequence[Record]) -> float | None:
    """Alarm onsets per minute of undisturbed motion (None when there is none)."""
    return _per_min(*false_alarm_count(records))


def detected_falls(records: Sequence[Record]) -> tuple[int, int]:
    """(falls with an alarm in their window, falls) of a detecting policy: :func:`tpr`'s ratio."""
    fallen = [r for r in _detecting(records) if r["fell"]]
    return sum(1 for r in fallen if first_alarm_in_window(r) is not None), len(fallen)


def undisturbed_lunges(records: Sequence[Record]) -> tuple[int, float]:
    """(lunge onsets, seconds) before any push or collision: undisturbed episodes whole,
    pushed ones up to their push start (records without ``lunge_onsets``: not counted)."""
    count, seconds = 0, 0.0
    for r in records:
        if "lunge_onsets" not in r:
            continue
        start = r.get("push_start_time")
        end = float(r["duration_s"]) if start is None else float(start)
        count += sum(1 for t in r["lunge_onsets"] if t < end)
        seconds += end
    return count, seconds


def lunges_per_min_undisturbed(records: Sequence[Record]) -> float | None:
    """Lunge onsets per minute of not-yet-disturbed motion (None without any)."""
    return _per_min(*undisturbed_lunges(records))


def false_alarms_per_min_pre_push(records: Sequence[Record]) -> float | None:
    """Alarm onsets per minute before the push, in pushed episodes."""
    count, seconds = 0, 0.0
    for r in _detecting(records):
        start = r.get("push_start_time")
        if start is None:
            continue
        count += sum(1 for t in r.get("alarm_onsets", ()) if t < start)
        seconds += float(start)
    return _per_min(count, seconds)


def false_alarms_per_min_survived(records: Sequence[Record]) -> float | None:
    """Alarm onsets per minute of pushed episodes that were survived (no fall followed)."""
    kept = [r for r in _detecting(records) if is_pushed(r) and survived(r)]
    return _per_min(
        sum(len(r.get("alarm_onsets", ())) for r in kept), sum(r["duration_s"] for r in kept)
    )


def roc(records: Sequence[Record], scales: Iterable[float] = ROC_SCALES) -> list[dict[str, Any]]:
    """``[{scale, tpr, false_alarms_per_min, false_alarms_per_min_pre_push}]`` over the
    bound scales (see module doc). The pre-push rate counts excursions peaking before the
    push in pushed episodes, so a push-only suite still has a false-alarm axis.

    Empty without a detector; a coordinate is None where its denominator is empty (no falls,
    no undisturbed motion, no pushes).
    """
    det = _detecting(records)
    if not det:
        return []
    fallen = [r for r in det if r["fell"]]
    und = _undisturbed(det)
    seconds = sum(r["duration_s"] for r in und)
    pushed = [r for r in det if r.get("push_start_time") is not None]
    pre_seconds = sum(float(r["push_start_time"]) for r in pushed)
    points = []
    for s in sorted(scales):
        hits = sum(1 for r in fallen if detected_at_scale(r, s))
        alarms = sum(alarms_at_scale(r, s) for r in und)
        pre = sum(
            1
            for r in pushed
            for ex in r.get("excursions", ())
            if ex[2] > s and ex[3] < r["push_start_time"]
        )
        points.append(
            {
                "scale": float(s),
                "tpr": _ratio(hits, len(fallen)),
                "false_alarms_per_min": _per_min(alarms, seconds),
                "false_alarms_per_min_pre_push": _per_min(pre, pre_seconds),
            }
        )
    return points


# ----------------------------------------------------------------------- recovery
def direction_key(direction_deg: float) -> str:
    """JSON key of a direction: ``0``, ``45``, ``22.5`` (degrees, heading frame)."""
    return f"{float(direction_deg) % 360.0:g}"


def _grid(records: Sequence[Record]) -> dict[tuple[float, float], list[bool]]:
    cells: dict[tuple[float, float], list[bool]] = defaultdict(list)
    for r in records:
        tags = r.get("tags") or {}
        d, imp = tags.get("direction_deg"), tags.get("impulse")
        if _number(d) and _number(imp):
            cells[(float(d) % 360.0, float(imp))].append(survived(r))
    return cells


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def survival_by_cell(records: Sequence[Record]) -> list[dict[str, Any]]:
    """Survival per (direction, impulse) grid cell, sorted by direction then impulse."""
    return [
        {
            "direction_deg": d,
            "impulse": imp,
            "episodes": len(ok),
            "survived": sum(ok),
            "survival_rate": sum(ok) / len(ok),
        }
        for (d, imp), ok in sorted(_grid(records).items())
    ]


def max_impulse_by_direction(records: Sequence[Record]) -> dict[str, float]:
    """Direction (deg, as :func:`direction_key`) → largest impulse survived with every
    smaller one (N·s, grid value; 0.0 if the smallest fails). Empty without a grid."""
    by_dir: dict[float, list[tuple[float, bool]]] = defaultdict(list)
    for (d, imp), ok in _grid(records).items():
        by_dir[d].append((imp, all(ok)))
    out = {}
    for d in sorted(by_dir):
        best = 0.0
        for imp, ok in sorted(by_dir[d]):
            if not ok:
                break
            best = imp
        out[direction_key(d)] = best
    return out


def resume_rate(records: Sequence[Record]) -> float | None:
    """Of the survived episodes, the fraction that ended back in their own motion."""
    vals = [
        bool(r["resumed_motion"])
        for r in records
        if survived(r) and r.get("resumed_motion") is not None
    ]
    return _ratio(sum(vals), len(vals))


def mean_effort(records: Sequence[Record]) -> float | None:
    """Mean Σ actuator_force² · dt per second simulated (N²·m²), so falls don't look cheap."""
    rates = [r["effort"] / r["duration_s"] for r in records if r["duration_s"] > 0]
    return None if not rates else float(statistics.fmean(rates))


# ----------------------------------------------------------------------- summary
def diverged_episodes(records: Sequence[Record]) -> int:
    """Episodes whose physics blew up."""
    return sum(1 for r in records if r.get("physics_diverged"))


def has_detector(records: Sequence[Record]) -> bool:
    """Some episode's policy exposed a detector (else the detection figures are None)."""
    return bool(_detecting(records))


def undisturbed_minutes(records: Sequence[Record]) -> float:
    """Minutes of the undisturbed motion :func:`false_alarms_per_min` counts over."""
    return sum(r["duration_s"] for r in _undisturbed(records)) / 60.0


def lunges_per_episode(records: Sequence[Record]) -> float | None:
    return _ratio(sum(r.get("lunges", 0) for r in records), len(records))


def simulated_s(records: Sequence[Record]) -> float:
    """Seconds simulated over all episodes."""
    return sum(r["duration_s"] for r in records)


@dataclass(frozen=True)
class Metric:
    """One figure of ``summary.json``: its ``key``, the function of the records that
    computes it (None: a figure of the bisection, :mod:`~pushbench.baselines.evaluation.bisection`,
    listed for its column) and, when it is a column of ``summary.md``, ``summary.csv`` and
    ``comparison.md``, its ``label`` there. Columns follow this table's order, except that
    those marked ``column_last`` close the row."""

    key: str
    compute: Callable[[Sequence[Record]], Any] | None
    label: str | None = None
    column_last: bool = False


METRICS: tuple[Metric, ...] = (
    Metric("episodes", episodes, "episodes"),
    Metric("falls", falls, "falls"),
    Metric("survival_rate", survival_rate, "survival"),
    Metric("physics_diverged", diverged_episodes, "diverged", column_last=True),
    Metric("has_detector", has_detector),
    Metric("tpr", tpr, "TPR"),
    Metric("false_alarms_per_min", false_alarms_per_min, "false alarms/min"),
    Metric(
        "false_alarms_per_min_pre_push", false_alarms_per_min_pre_push,
        "false alarms/min (pre-push)",
    ),
    Metric("false_alarms_per_min_survived", false_alarms_per_min_survived),
    Metric("undisturbed_minutes", undisturbed_minutes),
    Metric("lead_time_median_s", lead_time_median_s, "lead time median (s)"),
    Metric("lead_time_s", lead_times),
    Metric("latency_median_s", latency_median_s, "latency after push median (s)"),
    Metric("latency_s", latencies),
    Metric("roc", roc),
    Metric("max_impulse_by_direction", max_impulse_by_direction),
    Metric("survival_by_cell", survival_by_cell),
    Metric("resume_rate", resume_rate, "resume rate"),
    Metric("lunges_per_episode", lunges_per_episode, "lunges/episode"),
    Metric("lunges_per_min_undisturbed", lunges_per_min_undisturbed, "lunges/min undisturbed"),
    Metric("max_impulse_bisection_mean", None, "max impulse, bisection mean (N·s)"),
    Metric("mean_effort_per_s", mean_effort, "effort (N²m²)/s"),
    Metric("simulated_s", simulated_s),
)  # fmt: skip
"""Every figure :func:`summarize` computes, in ``summary.json``'s order, and the report's
columns (:func:`pushbench.baselines.evaluation.report.scalar_columns`): adding a metric is
its function and one entry here (and the record's field in
:mod:`~pushbench.baselines.evaluation.episode` when it needs new data)."""


def summarize(records: Sequence[Record]) -> dict[str, Any]:
    """Every metric of :data:`METRICS` over ``records`` (JSON-ready; None where undefined).

    The Public-names keys (``episodes``, ``falls``, ``survival_rate``, ``tpr``,
    ``false_alarms_per_min``, ``lead_time_median_s``, ``max_impulse_by_direction``) are
    always present.
    """
    return {m.key: m.compute(records) for m in METRICS if m.compute is not None}


__all__ = [
    "EXCURSION_FLOOR",
    "METRICS",
    "ROC_SCALES",
    "Metric",
    "alarm_window",
    "alarms_at_scale",
    "detected_at_scale",
    "detected_falls",
    "direction_key",
    "diverged_episodes",
    "episodes",
    "falls",
    "false_alarm_count",
    "false_alarms_per_min",
    "false_alarms_per_min_pre_push",
    "false_alarms_per_min_survived",
    "first_alarm_in_window",
    "has_detector",
    "latencies",
    "latency_median_s",
    "lead_time_median_s",
    "lead_times",
    "lunges_per_episode",
    "lunges_per_min_undisturbed",
    "max_impulse_by_direction",
    "mean_effort",
    "resume_rate",
    "roc",
    "simulated_s",
    "summarize",
    "survival_by_cell",
    "survival_rate",
    "survived",
    "tpr",
    "undisturbed_lunges",
    "undisturbed_minutes",
]
