"""The classifier's early-warning preset (detector ``"early"``, policy ``early-reflex``)."""

from __future__ import annotations

import dataclasses

import numpy as np

from pushbench.baselines.classifier import (
    EARLY_WARNING_PARAMS,
    ClassifierParams,
    InstabilityClassifier,
)
from pushbench.baselines.policies import parse_policy
from pushbench.baselines.reflex import make_detector
from pushbench.envs.robot.falls import FallCriteria

DT = 0.01


def _first_alarm(params: ClassifierParams, rate: float, seconds: float) -> float | None:
    """The time of the first alarm in a steady forward tip-over at ``rate`` rad/s from
    upright (pitch = rate * t, pitch rate = rate), or None."""
    clf = InstabilityClassifier(params, DT)
    for k in range(round(seconds / DT)):
        t = (k + 1) * DT
        if clf.update(0.0, rate * t, 0.0, rate).unstable:
            return t
    return None


def test_a_slow_tip_over_the_paper_neutral_absorbs_alarms_early() -> None:
    """A tip-over at 0.3 rad/s: the paper's neutral (beta 0.05) trails a ramp by 0.19 s of
    it, a deviation of 0.06 rad, under its 0.24 rad bound, so it never alarms however far
    the robot leans (the slow tip-overs the issue names); the preset's eight times slower
    neutral lets the deviation reach its bound while the lean is under three quarters of
    the tilt at which the robot counts as fallen (FallCriteria.max_tilt, 50°). If the first
    half fails the paper's classifier changed; if the second, the preset lost what it is
    for."""
    assert _first_alarm(ClassifierParams(), 0.3, 3.0) is None
    t = _first_alarm(EARLY_WARNING_PARAMS, 0.3, 3.0)
    assert t is not None and 0.3 * t < 0.75 * FallCriteria().max_tilt, t
    # why: an EMA trails a ramp by (1 - beta) / beta steps of its slope, under the bound
    beta = ClassifierParams().beta
    assert (1 - beta) / beta * DT * 0.3 < ClassifierParams().forward_bound


def test_the_early_detector_is_the_preset_and_the_paper_one_the_defaults() -> None:
    early, paper = make_detector("early", DT), make_detector("paper", DT)
    assert early.params == EARLY_WARNING_PARAMS and paper.params == ClassifierParams()
    assert EARLY_WARNING_PARAMS != ClassifierParams()
    # only the look-ahead, the neutral and the bounds differ (no memory, no per-axis bounds)
    same = {"alpha_phi", "roll_bound", "pitch_bounds", "memory", "memory_fraction"}
    for f in dataclasses.fields(ClassifierParams):
        if f.name in same:
            assert getattr(EARLY_WARNING_PARAMS, f.name) == getattr(ClassifierParams(), f.name)
    # the paper's section 3.3 shape holds: wider sideways than forward and backward
    p = EARLY_WARNING_PARAMS
    assert p.lateral_bound > max(p.forward_bound, p.backward_bound)


def test_early_reflex_is_the_reflex_with_the_early_detector() -> None:
    spec = parse_policy("early-reflex")
    assert (spec.kind, spec.detector) == ("reflex", "early")


def test_the_preset_warns_earlier_on_every_steady_tip_over_rate() -> None:
    """Over the rates of a fall the reflex must still catch, the preset's first alarm is
    never later than the paper classifier's."""
    for rate in np.linspace(0.5, 3.0, 6):
        paper = _first_alarm(ClassifierParams(), float(rate), 2.0)
        early = _first_alarm(EARLY_WARNING_PARAMS, float(rate), 2.0)
        assert early is not None
        assert paper is None or early <= paper, (rate, early, paper)
