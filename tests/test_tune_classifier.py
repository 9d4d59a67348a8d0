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
    assert out.value == pytest.approx(0.30 / lead.lead_norm_s) and out.tiebreak == (0.97, -0.05)
    assert out.info["lead"] == pytest.approx(0.30)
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


def test_the_pushed_episodes_bound_the_lead() -> None:
    """The study's value must stay in [0, 1] for any lead the rollouts allow."""
    from pushbench.envs.suites import load_suite

    assert load_suite("train-push-v0").episode_duration_s == tc.PUSHED_EPISODE_S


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


def test_the_extra_walks_are_the_benchmark_commands_on_training_seeds() -> None:
    """--walk-commands adds undisturbed walking at walk-undisturbed-v0's seven commands (the
    0.2 m/s gait train-undisturbed-v0 lacks), on training seeds: an evaluation seed here
    would tune the detector on the suite it is judged on."""
    from pushbench.baselines import detection_rollouts as dr
    from pushbench.baselines.zoo import UNDISTURBED_WALK_COMMANDS
    from pushbench.envs.suites import TRAIN_SEED_START, load_suite

    jobs = dr.walk_command_jobs(2)
    specs = [dr._episode_spec(name, i, {"imu_filter": "float"}) for name, i in jobs]
    assert len(specs) == 14
    assert {s.command for s in specs} == set(UNDISTURBED_WALK_COMMANDS)
    assert all(s.motion == "walk" and s.events == () and s.duration_s == 20.0 for s in specs)
    assert all(s.env_kwargs == {"imu_filter": "float"} for s in specs)
    seeds = [s.seed for s in specs]
    assert len(set(seeds)) == 14 and min(seeds) >= TRAIN_SEED_START
    assert not set(seeds) & {e.seed for e in load_suite("walk-undisturbed-v0").episodes}
    assert cache_path(Path("c"), jobs) != cache_path(Path("c"), rollout_jobs(None))


def test_concatenated_rollouts_keep_each_episode_s_rows() -> None:
    from pushbench.baselines.detection_rollouts import Data, _concat

    def data(n: list[int], tag: str, undisturbed: bool) -> Data:
        stop = np.cumsum(n)
        rows = np.arange(stop[-1] * 4, dtype=float).reshape(-1, 4)
        k = len(n)
        ids = [f"{tag}{i}" for i in range(k)]
        flags, falls = np.array([undisturbed] * k), np.full(k, np.nan)
        t = np.arange(stop[-1]) * 0.01
        return Data(rows, t, stop - n, stop, flags, falls, [[]] * k, ids, ["walk"] * k)

    a, b = data([3, 2], "a", False), data([4], "b", True)
    c = _concat(a, b)
    assert c.ids == ["a0", "a1", "b0"] and c.undisturbed.tolist() == [False, False, True]
    np.testing.assert_array_equal(c.obs[c.start[2] : c.stop[2]], b.obs)
    np.testing.assert_array_equal(c.obs[c.start[1] : c.stop[1]], a.obs[3:5])
