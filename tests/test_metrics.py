"""Benchmark metrics on hand-made episode records (no simulation)."""

from __future__ import annotations

import itertools
from typing import Any

import pytest

from pushbench.baselines.evaluation import metrics


def rec(
    fell: bool = False,
    fall_time: float | None = None,
    duration: float = 6.0,
    push: float | None = 2.0,
    onsets: tuple[float, ...] = (),
    excursions: tuple[tuple[float, float, float, float], ...] = (),
    direction: float | None = None,
    impulse: float | None = None,
    detector: bool = True,
    **extra: Any,
) -> dict[str, Any]:
    r = {
        "fell": fell,
        "fall_time": fall_time,
        "physics_diverged": False,
        "duration_s": fall_time if fell else duration,
        "mechanical_disturbances": 0 if push is None else 1,
        "push_start_time": push,
        "has_detector": detector,
        "alarm_onsets": list(onsets),
        "excursions": [list(e) for e in excursions],
        "lunges": 0,
        "resumed_motion": not fell,
        "effort": 1.0,
        "tags": {"direction_deg": direction, "impulse": impulse},
    }
    r.update(extra)
    return r


def test_tpr_counts_only_alarms_between_push_and_fall() -> None:
    """If this fails, an alarm raised before the push (or a fall without any alarm) is
    credited as a detection, inflating the headline TPR of trigger-happy detectors."""
    records = [
        rec(fell=True, fall_time=2.5, onsets=(2.1,)),  # detected
        rec(fell=True, fall_time=2.5, onsets=(1.0,)),  # alarm before the push only
        rec(fell=True, fall_time=2.5),  # missed
        rec(fell=False, onsets=(2.2,)),  # survived: not a fall
    ]
    assert metrics.tpr(records) == pytest.approx(1 / 3)
    assert metrics.falls(records) == 3
    assert metrics.survival_rate(records) == pytest.approx(0.25)


def test_detection_metrics_are_none_without_a_detector() -> None:
    """If this fails, a policy with no detector (no-reflex, SB3) reports TPR 0 and zero
    false alarms, which reads as a perfect-precision detector in comparison tables."""
    records = [rec(fell=True, fall_time=2.5, detector=False), rec(push=None, detector=False)]
    assert metrics.tpr(records) is None
    assert metrics.false_alarms_per_min(records) is None
    assert metrics.lead_time_median_s(records) is None
    assert metrics.roc(records) == []
    summary = metrics.summarize(records)
    for key in ("episodes", "falls", "survival_rate", "tpr", "false_alarms_per_min"):
        assert key in summary
    assert "lead_time_median_s" in summary and "max_impulse_by_direction" in summary


def test_lead_time_and_latency() -> None:
    """If this fails, lead time is not fall − first alarm in the window, or latency is not
    first alarm − push start, so the paper's "how early" claims are measured wrongly."""
    records = [
        rec(fell=True, fall_time=2.6, onsets=(1.0, 2.1, 2.3)),  # lead 0.5, latency 0.1
        rec(fell=True, fall_time=3.0, onsets=(2.2,)),  # lead 0.8, latency 0.2
        rec(fell=True, fall_time=3.0, onsets=(2.3,)),  # lead 0.7, latency 0.3
        rec(fell=False, onsets=(2.4,)),  # latency 0.4 (survived, still a reaction)
    ]
    assert metrics.lead_times(records) == pytest.approx([0.5, 0.7, 0.8])
    assert metrics.lead_time_median_s(records) == pytest.approx(0.7)
    assert metrics.latencies(records) == pytest.approx([0.1, 0.2, 0.3, 0.4])


def test_false_alarms_per_minute_on_undisturbed_motion() -> None:
    """If this fails, false alarms are divided by the wrong time or include pushed / fallen
    episodes, so detectors are ranked on the wrong precision."""
    records = [
        rec(push=None, duration=20.0, onsets=(3.0, 9.0)),
        rec(push=None, duration=40.0, onsets=(5.0,)),
        rec(push=None, fell=True, fall_time=4.0, onsets=(3.9,)),  # fell: excluded
        rec(push=2.0, onsets=(1.0, 2.1)),  # pushed: only its pre-push second counts there
    ]
    assert metrics.false_alarms_per_min(records) == pytest.approx(3.0)  # 3 in 1 minute
    assert metrics.false_alarms_per_min_pre_push(records) == pytest.approx(30.0)  # 1 in 2 s
    assert metrics.false_alarms_per_min_survived(records) == pytest.approx(20.0)  # 2 in 6 s
    assert metrics.false_alarms_per_min([rec(push=2.0)]) is None


def test_roc_is_monotone_and_uses_excursion_peaks() -> None:
    """If this fails, the ROC is not non-increasing in the bound scale, or an excursion is
    not counted as one alarm at every scale below its peak (the documented approximation)."""
    records = [
        rec(fell=True, fall_time=3.0, excursions=((2.1, 2.9, 3.0, 2.8),)),
        rec(fell=True, fall_time=3.0, excursions=((2.1, 2.9, 1.2, 2.5),)),
        rec(fell=True, fall_time=3.0, excursions=((0.5, 0.6, 5.0, 0.55),)),  # before push
        rec(push=None, duration=60.0, excursions=((1, 2, 0.6, 1.5), (10, 11, 1.5, 10.5))),
    ]
    points = metrics.roc(records)
    assert [p["scale"] for p in points] == sorted(metrics.ROC_SCALES)
    tprs = [p["tpr"] for p in points]
    fas = [p["false_alarms_per_min"] for p in points]
    assert all(a >= b for a, b in itertools.pairwise(tprs))
    assert all(a >= b for a, b in itertools.pairwise(fas))
    at = {p["scale"]: p for p in points}
    assert at[0.5]["tpr"] == pytest.approx(2 / 3) and at[0.5]["false_alarms_per_min"] == 2.0
    assert at[1.0]["tpr"] == pytest.approx(2 / 3) and at[1.0]["false_alarms_per_min"] == 1.0
    assert at[2.0]["tpr"] == pytest.approx(1 / 3) and at[2.0]["false_alarms_per_min"] == 0.0
    assert at[4.0]["tpr"] == 0.0
    # the third episode's excursion peaks before its push (2 s): a pre-push false alarm
    assert at[4.0]["false_alarms_per_min_pre_push"] == pytest.approx(60.0 / 6.0)


def test_max_impulse_by_direction_needs_every_smaller_impulse_to_survive() -> None:
    """If this fails, a lucky survival above a failed impulse (or one failing seed) raises
    the reported limit, overstating robustness in the published polar plot."""
    records = []
    for imp, ok_seeds in ((0.5, (1, 1)), (1.0, (1, 1)), (2.0, (1, 0)), (4.0, (1, 1))):
        records += [rec(fell=not ok, fall_time=3.0, direction=0.0, impulse=imp) for ok in ok_seeds]
    records += [rec(fell=True, fall_time=3.0, direction=90.0, impulse=0.5)]
    records += [rec(fell=False, direction=90.0, impulse=1.0)]
    records += [rec(fell=False, direction=22.5, impulse=3.0)]
    records += [rec(push=None)]  # no grid tags: ignored
    assert metrics.max_impulse_by_direction(records) == {"0": 1.0, "22.5": 3.0, "90": 0.0}
    cells = {(c["direction_deg"], c["impulse"]): c for c in metrics.survival_by_cell(records)}
    assert cells[(0.0, 2.0)]["survival_rate"] == 0.5 and cells[(0.0, 2.0)]["episodes"] == 2


def test_diverged_physics_is_not_survival() -> None:
    """If this fails, an episode whose simulation blew up counts as a recovery."""
    r = rec(fell=False, direction=0.0, impulse=1.0, physics_diverged=True)
    assert metrics.survival_rate([r]) == 0.0
    assert metrics.max_impulse_by_direction([r]) == {"0": 0.0}


def test_resume_rate_and_effort() -> None:
    """If this fails, resume rate counts falls (which never resume) or effort is not
    normalised by simulated time (so short falling episodes look cheap)."""
    records = [
        rec(resumed_motion=True, effort=6.0, duration=6.0),
        rec(resumed_motion=False, effort=12.0, duration=6.0),
        rec(fell=True, fall_time=3.0, effort=3.0),
    ]
    assert metrics.resume_rate(records) == 0.5
    assert metrics.mean_effort(records) == pytest.approx((1.0 + 2.0 + 1.0) / 3)


# The column list summary.md / summary.csv / comparison.md had before the metric table: the
# table must keep producing it (results folders and comparisons read these columns).
COLUMNS = (
    "policy", "suite", "track", "episodes", "falls", "survival_rate", "tpr",
    "false_alarms_per_min", "false_alarms_per_min_pre_push", "lead_time_median_s",
    "latency_median_s", "resume_rate", "lunges_per_episode", "lunges_per_min_undisturbed",
    "max_impulse_bisection_mean", "mean_effort_per_s", "physics_diverged",
)  # fmt: skip


def _values(records: list[dict[str, Any]]) -> dict[str, Any]:
    """A summary.json as the runner writes it, without a bisection."""
    from pushbench.baselines.evaluation import report

    return {
        "policy": "p", "suite": "s", "track": "recovery", **metrics.summarize(records),
        **report.interval_values(records), "max_impulse_bisection_mean": None,
    }  # fmt: skip


def test_every_summary_key_is_one_table_entry_and_every_column_a_summary_key() -> None:
    """If this fails, the metric table and what is written disagree: a figure summarised
    but missing from the table (so it can have no column), a column naming a key no summary
    has (an always-empty column, e.g. a typo), a column lost or moved in summary.csv, or
    ``SCALAR_COLUMNS`` stale against the table."""
    from pushbench.baselines.evaluation import report

    records = [rec(fell=True, fall_time=2.5, onsets=(2.1,)), rec(push=None)]
    summary = metrics.summarize(records)
    assert list(summary) == [m.key for m in metrics.METRICS if m.compute is not None]
    assert len({m.key for m in metrics.METRICS}) == len(metrics.METRICS)
    columns = report.scalar_columns()
    assert report.SCALAR_COLUMNS == columns
    assert tuple(k for k, _ in columns) == COLUMNS
    values = _values(records)
    assert set(COLUMNS) <= set(values)
    labelled = {m.key: m.label for m in metrics.METRICS if m.label is not None}
    assert dict(columns[len(report.IDENTITY_COLUMNS) :]) == labelled
    markdown = report.summary_markdown(values)
    for label in labelled.values():
        assert f"| {label} |" in markdown
    assert list(report.table_row(values))[: len(COLUMNS)] == list(COLUMNS)


def test_a_new_metric_is_one_table_entry(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    """If this fails, adding a metric takes more than its table entry: the new figure is
    missing from summary.json, from summary.md's table or from summary.csv's row, or its
    column is not where the table puts it (before the diverged count, which closes the row)."""
    from pushbench.baselines.evaluation import report

    entry = metrics.Metric(
        "max_tilt_deg", lambda rs: max(r["max_tilt_deg"] for r in rs), "max tilt (deg)"
    )
    monkeypatch.setattr(metrics, "METRICS", (*metrics.METRICS, entry))
    records = [rec(max_tilt_deg=12.5), rec(push=None, max_tilt_deg=3.0)]
    values = _values(records)
    assert values["max_tilt_deg"] == 12.5
    keys = [k for k, _ in report.scalar_columns()]
    assert keys[-2:] == ["max_tilt_deg", "physics_diverged"]
    report.write_summary_files(tmp_path, values)
    assert '"max_tilt_deg": 12.5' in (tmp_path / "summary.json").read_text(encoding="utf-8")
    assert "| max tilt (deg) | 12.5 | – |" in (tmp_path / "summary.md").read_text(encoding="utf-8")
    header, row = (tmp_path / "summary.csv").read_text(encoding="utf-8").splitlines()
    assert dict(zip(header.split(","), row.split(","), strict=True))["max_tilt_deg"] == "12.5"
