"""One scoring rule: the benchmark, the tuning command and the learned detector agree.

The same per-step scores are scored three ways: as the runner's records by
``evaluation.metrics`` (what the benchmark reports), by ``tune-classifier``'s vectorised sweep and
by the learned detector's threshold figures. The episodes are built to hit every clause of
the rule: an alarm before the push (not a detection), a fall without a push (window from
0), an undisturbed fall (its alarms are not false alarms), a survived push with alarms (not
false alarms), and a genuine false alarm.

The rule is a leaf module (``pushbench.baselines.detection_scoring``): the learned detector
imports it without loading the runner, checked in a fresh interpreter.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pushbench
from pushbench.baselines import detection_rollouts
from pushbench.baselines.evaluation import detection_scoring, metrics
from pushbench.baselines.learned_detector import DetectorEpisode, detection_figures

DT = 0.01


def _episodes() -> list[dict]:
    """(score per step, fall time or nan, push starts, undisturbed) per episode."""
    out = []

    def ep(n, spikes, fall=math.nan, pushes=(), undisturbed=False):
        t = DT * np.arange(1, n + 1)
        score = np.full(n, 0.2)
        for a, b in spikes:
            score[(t >= a - 1e-9) & (t < b - 1e-9)] = 1.5
        out.append({"t": t, "score": score, "fall": fall, "pushes": tuple(pushes),
                    "undisturbed": undisturbed})  # fmt: skip

    ep(300, [(0.5, 0.6), (1.4, 1.6)], fall=3.0, pushes=[1.0])  # pre-push alarm, lead 1.6 s
    ep(300, [(0.5, 0.7)], fall=3.0, pushes=[1.0])  # only a pre-push alarm: missed
    ep(250, [(2.2, 2.5)], fall=2.5, undisturbed=True)  # undisturbed fall: window [0, fall)
    ep(400, [(2.0, 2.2)], pushes=[1.5])  # survived push: alarms not false
    ep(600, [(1.0, 1.1), (4.0, 4.1)], undisturbed=True)  # two false alarms in 6 s
    ep(600, [], undisturbed=True)
    return out


def _records(eps: list[dict]) -> list[dict]:
    recs = []
    for e in eps:
        on = e["score"] > 1.0
        prev = np.concatenate([[False], on[:-1]])
        onsets = [float(x) for x in e["t"][on & ~prev]]
        fell = math.isfinite(e["fall"])
        recs.append(
            {
                "fell": fell,
                "fall_time": e["fall"] if fell else None,
                "physics_diverged": False,
                "duration_s": float(len(e["t"]) * DT),
                "mechanical_disturbances": len(e["pushes"]),
                "push_start_time": min(e["pushes"]) if e["pushes"] else None,
                "has_detector": True,
                "alarm_onsets": onsets,
                "excursions": [],
                "tags": {},
            }
        )
    return recs


def test_benchmark_tuning_and_learned_detector_score_alike() -> None:
    """If this fails, a detector is tuned (or its threshold chosen) on a rule the benchmark
    does not score: the three scorers must give the same TPR, median lead and false-alarm
    rate on the same scores."""
    eps = _episodes()
    recs = _records(eps)
    bench = {
        "tpr": metrics.tpr(recs),
        "lead": metrics.lead_time_median_s(recs),
        "fa": metrics.false_alarms_per_min(recs),
    }
    # by hand from the rule: falls 0 (lead 3.0 - 1.4) and 2 (lead 2.5 - 2.2) detected, 1 not
    assert bench["tpr"] == pytest.approx(2 / 3)
    assert bench["lead"] == pytest.approx(np.median([1.6, 0.3]))
    assert bench["fa"] == pytest.approx(2 / (12.0 / 60.0))  # 2 onsets in 6 s + 6 s

    lengths = np.array([len(e["t"]) for e in eps])
    stop = np.cumsum(lengths)
    data = detection_rollouts.Data(
        obs=np.zeros((int(stop[-1]), 4)),
        t=np.concatenate([e["t"] for e in eps]),
        start=stop - lengths,
        stop=stop,
        undisturbed=np.array([e["undisturbed"] for e in eps]),
        fall_time=np.array([e["fall"] for e in eps]),
        pushes=[list(e["pushes"]) for e in eps],
        ids=[str(i) for i in range(len(eps))],
        motions=["walk"] * len(eps),
    )
    score = np.concatenate([e["score"] for e in eps])
    tuned = detection_rollouts.evaluate_scores(
        score, data, detection_rollouts.windows(data), np.array([1.0])
    )
    learned = detection_figures(
        [e["score"] for e in eps],
        [
            DetectorEpisode(
                np.zeros((len(e["t"]), 4)), e["t"], e["fall"], e["pushes"], e["undisturbed"]
            )
            for e in eps
        ],
        np.array([1.0]),
    )
    for figures in (tuned, learned):
        got = {k: float(figures[k][0]) for k in ("tpr", "lead", "fa")}
        assert got == pytest.approx(bench)
    # the survived push's alarms are reported apart, not as false alarms
    assert tuned["near"][0] > 0


def test_window_and_false_alarm_clauses() -> None:
    """If this fails, the rule's clauses changed: the window starts at the first push (0
    without one) and ends at the fall; only undisturbed episodes that stayed up count for
    false alarms."""
    assert detection_scoring.alarm_window(1.2, 3.0, 8.0) == (1.2, 3.0)
    assert detection_scoring.alarm_window(None, None, 8.0) == (0.0, 8.0)
    assert detection_scoring.counts_for_false_alarms(True, False)
    assert not detection_scoring.counts_for_false_alarms(True, True)
    assert not detection_scoring.counts_for_false_alarms(False, False)


def _modules_after_import(module: str) -> dict:
    """``sys.modules`` of a fresh interpreter after ``import module``, and the ``pushbench``
    it imported (this process's: its folder's parent goes first on ``PYTHONPATH``)."""
    code = (
        f"import json, sys, pushbench, {module}; "
        "print(json.dumps({'file': pushbench.__file__, 'modules': sorted(sys.modules)}))"
    )
    root = str(Path(pushbench.__file__).parent.parent)
    path = os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": path},
    )
    assert out.returncode == 0, out.stderr
    found = json.loads(out.stdout.strip().splitlines()[-1])
    assert Path(found["file"]) == Path(pushbench.__file__), found["file"]
    return found


def test_the_learned_detector_does_not_load_the_runner() -> None:
    """If this fails, importing the learned detector (which only needs the scoring rule)
    loads the evaluation package's runner again, and with it the policies, the backends and
    the rest of the benchmark: an import arrow from the detector up into the code that
    evaluates it, a cycle waiting to happen (the runner builds learned detectors), and a
    slow, heavy import for the tuning and training code that only scores."""
    modules = _modules_after_import("pushbench.baselines.learned_detector")["modules"]
    assert "pushbench.baselines.detection_scoring" in modules
    assert "pushbench.baselines.evaluation.runner" not in modules
    assert "pushbench.baselines.evaluation" not in modules


def test_the_scoring_rule_is_a_leaf() -> None:
    """If this fails, ``pushbench.baselines.detection_scoring`` imports another part of
    ``pushbench.baselines``: the one scoring rule then drags in code that may come to import
    it back, and every user of the rule (benchmark, tuning, learned detector) pays for it."""
    modules = _modules_after_import("pushbench.baselines.detection_scoring")["modules"]
    assert [m for m in modules if m.startswith("pushbench.baselines.")] == [
        "pushbench.baselines.detection_scoring"
    ]


def test_the_evaluation_name_is_the_same_rule() -> None:
    """If this fails, ``pushbench.baselines.evaluation.detection_scoring`` (the name older
    code imports) is no longer the leaf module's functions: two copies of the rule that could
    drift apart."""
    from pushbench.baselines import detection_scoring as leaf

    for name in leaf.__all__:
        assert getattr(detection_scoring, name) is getattr(leaf, name), name
    assert sorted(detection_scoring.__all__) == sorted(leaf.__all__)


def _one_episode(n: int, push: float, fall: float, undisturbed: bool = False):
    """Step times as a run accumulates them (sums of ``DT``, so off the decimal grid by a few
    ulp), and the rule's windows of one episode pushed at ``push`` that falls at ``fall``."""
    t = np.cumsum(np.full(n, DT))
    w = detection_scoring.windows(
        t, np.array([0]), np.array([n]), np.array([fall]), [[push]], np.array([undisturbed]), DT
    )
    return t, w


def test_the_window_starts_at_the_push_step_and_stops_before_the_fall_step() -> None:
    """If this fails, an onset on the very step of the push is not counted (or one a step
    before it is), or one on the step of the fall is: step times are sums of substeps, so
    the window's ends are found with a small tolerance below each time, not above it."""
    t, w = _one_episode(300, push=0.5, fall=2.0)
    assert list(w.fall_eps) == [0]
    assert t[w.w_start[0]] == pytest.approx(0.5) and t[w.w_stop[0]] == pytest.approx(2.0)
    assert w.w_start[0] == int(np.argmin(abs(t - 0.5)))
    assert w.w_stop[0] == int(np.argmin(abs(t - 2.0)))


def test_a_fall_with_an_empty_window_is_not_a_fall_to_detect() -> None:
    """If this fails, a fall at the instant of its push (no step in which to alarm) counts
    as a missed detection, lowering every detector's TPR alike."""
    _, w = _one_episode(300, push=1.0, fall=1.0)
    assert len(w.fall_eps) == 0 and len(w.w_start) == len(w.w_stop) == 0


def test_windows_refuse_episode_bounds_of_different_lengths() -> None:
    """If this fails, episodes given more starts than stops (or fewer) are scored on the
    shorter list without a word, dropping the episodes past its end."""
    t = np.cumsum(np.full(20, DT))
    with pytest.raises(ValueError):
        detection_scoring.windows(
            t, np.array([0, 10]), np.array([10]), np.array([np.nan, np.nan]), [[], []],
            np.array([True, True]), DT,
        )  # fmt: skip


def test_windows_are_frozen() -> None:
    """If this fails, a sweep's windows can be changed after they are laid (a shared
    ``Windows`` edited by one threshold sweep would change the next one's figures)."""
    import dataclasses

    _, w = _one_episode(50, push=0.1, fall=0.3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        w.fa_minutes = 1.0  # type: ignore[misc]


def test_an_alarm_on_an_episodes_first_step_is_an_onset() -> None:
    """If this fails, the detector no longer starts stable: an episode whose score is above
    the threshold from its first step (or one right after another episode's high last
    step) has no onset, so its false alarm or its detection goes uncounted."""
    score = np.array([0.2, 1.5, 1.5, 1.5, 0.2])
    start = np.array([0, 2])
    assert list(detection_scoring.previous_scores(score, start)) == [
        -np.inf, 0.2, -np.inf, 1.5, 1.5,
    ]  # fmt: skip
    mask = np.ones(5, dtype=bool)
    assert list(detection_scoring.onset_counts(score, mask, start, np.array([1.0]))) == [2]


def test_a_threshold_equal_to_a_score_alarms_only_above_it() -> None:
    """If this fails, the sweep's per-fall onsets no longer mean ``score > t`` against a
    stable ``score <= t`` the step before: at a threshold equal to the high score nothing
    alarms, at one equal to the low score the rise alarms (and ``onset_counts`` agrees); the
    sweep also reports how many falls it scored."""
    t, w = _one_episode(100, push=0.1, fall=0.8)
    score = np.where((t > 0.4 - 1e-9) & (t < 0.6), 1.5, 0.2)
    figures = detection_scoring.threshold_sweep(score, t, w, np.array([0.2, 1.0, 1.5]))
    assert list(figures["tpr"]) == [1.0, 1.0, 0.0]
    assert list(figures["falls"]) == [1, 1, 1]  # the falls with a window, at every threshold
    assert figures["lead"][:2] == pytest.approx([0.4, 0.4])
    mask = np.ones(len(t), dtype=bool)
    counts = detection_scoring.onset_counts(score, mask, w.start, np.array([0.2, 1.0, 1.5]))
    assert list(counts) == [1, 1, 0]


def test_false_alarms_are_per_minute_even_under_a_minute_of_episodes() -> None:
    """If this fails, the sweep's false-alarm rate is wrong for undisturbed episodes that
    add up to less than a minute (it must be the onsets per minute of them), so a short
    tuning split would look free of false alarms, or it is not 0 without any."""
    n = 3000  # 30 s
    t = np.cumsum(np.full(n, DT))
    w = detection_scoring.windows(
        t, np.array([0]), np.array([n]), np.array([np.nan]), [[]], np.array([True]), DT
    )
    assert w.fa_minutes == pytest.approx(0.5)
    score = np.where((t > 10.0) & (t < 10.5), 1.5, 0.2)
    figures = detection_scoring.threshold_sweep(score, t, w, np.array([1.0, 2.0]))
    assert figures["fa"] == pytest.approx([2.0, 0.0])
    pushed = detection_scoring.windows(
        t, np.array([0]), np.array([n]), np.array([np.nan]), [[5.0]], np.array([False]), DT
    )
    assert pushed.fa_minutes == 0.0  # no undisturbed episode: no rate, not a division by 0
    none = detection_scoring.threshold_sweep(score, t, pushed, np.array([1.0, 2.0]))
    assert list(none["fa"]) == [0.0, 0.0]
