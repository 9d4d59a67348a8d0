"""``pushbench tune-classifier``'s rules and options (the study machinery: test_tuning_study)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushbench.baselines.classifier import ClassifierParams
from pushbench.baselines.detection_rollouts import cache_path, check_env_kwargs, rollout_jobs
from pushbench.scripts import tune_classifier as tc

# Four candidate scales of one shape: detection rate, median lead (s), false alarms / min.
SWEEP = {
    "tpr": np.array([1.00, 0.97, 0.96, 0.90]),
    "lead": np.array([0.40, 0.30, 0.25, 0.20]),
    "fa": np.array([0.30, 0.05, 0.00, 0.00]),
}


def test_the_lead_rule_takes_the_longest_lead_that_keeps_the_detection_rate() -> None:
    """Scale 0 warns earliest but alarms too often, scale 3 detects too few: the lead rule
    must take scale 1 (the longest lead among the admissible), the default rule scale 1 too
    but for its detection rate; with a stricter rate only scale 0 would qualify, which the
    false alarms rule out, so nothing is admissible."""
    lead = tc.Rule(fa_max=0.1, objective="lead", tpr_min=0.95)
    assert tc._pick_scale(SWEEP, lead) == (1, True)
    out = tc._outcome(SWEEP, 1, True, lead, True, {})
    assert out.value == pytest.approx(0.30) and out.tiebreak == (0.97, -0.05)
    detection = tc.Rule(fa_max=0.1)
    assert tc._pick_scale(SWEEP, detection) == (1, True)
    assert tc._outcome(SWEEP, 1, True, detection, True, {}).value == pytest.approx(0.97)
    strict = tc.Rule(fa_max=0.1, objective="lead", tpr_min=0.99)
    assert tc._pick_scale(SWEEP, strict)[1] is False


def test_the_lead_rule_reports_how_far_it_misses() -> None:
    """The violations steer TPE to the admissible region: the detection-rate shortfall under
    the lead rule, the lead shortfall under the default one."""
    lead = tc.Rule(fa_max=0.1, objective="lead", tpr_min=0.95)
    assert lead.violations(0.90, 0.3, 0.2) == pytest.approx((0.1, 0.05))
    assert tc.Rule(fa_max=0.1).violations(0.90, 0.1, 0.2) == pytest.approx((0.1, 0.05))


def test_a_searched_beta_reaches_the_classifier_and_the_default_one_stays() -> None:
    shape = {"tau_roll": 0.3, "tau_pitch": 0.2, "lateral_ratio": 1.5, "backward_ratio": 1.25}
    assert tc.classifier_params(shape, 0.2).beta == ClassifierParams().beta
    assert tc.classifier_params({**shape, "beta": 0.01}, 0.2).beta == 0.01
    assert {p.name for p in tc.EARLY_CLASSIFIER_SPACE} >= {"beta", "tau_roll", "tau_pitch"}


def test_env_kwargs_are_part_of_the_rollouts_cache_key() -> None:
    """Rollouts through another filter are other data: they must not be read from the paper
    filter's cache, and the caches written before the option existed keep their names."""
    jobs = rollout_jobs(1)
    plain = cache_path(Path("c"), jobs)
    assert cache_path(Path("c"), jobs, {}) == plain
    bias = cache_path(Path("c"), jobs, {"imu_filter": "fixed_point_bias"})
    assert bias != plain
    assert bias != cache_path(Path("c"), jobs, {"imu_filter": "float"})


def test_bad_env_kwargs_are_one_line_before_any_rollout(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(ValueError, match="imu_filter must be one of"):
        check_env_kwargs({"imu_filter": "kalman"})
    assert tc.main(["--env-kwargs", "imu_filtr=float", "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pushbench tune-classifier: --env-kwargs {'imu_filtr': 'float'}")
    assert "unexpected keyword argument 'imu_filtr'" in err and "\n" not in err


def test_tpr_min_out_of_range_is_refused(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exc:
        tc.main(["--objective", "lead", "--tpr-min", "1.5"])
    assert exc.value.code == 2
    assert "--tpr-min must be in (0, 1], got 1.5" in capsys.readouterr().err
