"""The paper's instability classifier (§3, §5.2) and the threshold baseline."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from pushbench.baselines.classifier import (
    ClassifierParams,
    InstabilityClassifier,
    fall_direction_deg,
)
from pushbench.baselines.policy_api import PolicyContext
from pushbench.baselines.threshold_detector import ThresholdDetector, ThresholdParams

DT = 0.01


def _feed(clf: InstabilityClassifier, rows) -> list:
    return [clf.update(*row) for row in rows]


def _angle_diff(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def test_neutral_is_the_ema_with_zero_start() -> None:
    """The neutral must be N_i = (1-β)N_{i-1} + βL_i with N_0 = 0 and L = α_Φ·Φ + α_ω·ω per
    axis; a mismatch with this independent lfilter reference means the recursion, its start
    value or the weights are wrong (and Fig. 3/4 would show something else than the paper)."""
    rng = np.random.default_rng(1)
    n = 300
    phi = np.cumsum(rng.normal(0, 0.01, (n, 2)), axis=0)
    om = rng.normal(0, 0.5, (n, 2))
    p = ClassifierParams(alpha_phi=(1.0, 0.8), alpha_omega=(0.15, 0.25), beta=0.07)
    clf = InstabilityClassifier(p, DT)
    got_l, got_n, got_d = [], [], []
    for k in range(n):
        clf.update(phi[k, 0], phi[k, 1], om[k, 0], om[k, 1])
        got_l.append(clf.L)
        got_n.append(clf.neutral)
        got_d.append(clf.deviation)
    lref = np.array(p.alpha_phi) * phi + np.array(p.alpha_omega) * om
    nref = lfilter([p.beta], [1.0, p.beta - 1.0], lref, axis=0)
    np.testing.assert_allclose(np.array(got_l), lref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.array(got_n), nref, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(np.array(got_d), lref - nref, rtol=1e-10, atol=1e-14)
    clf.reset()
    assert clf.neutral == (0.0, 0.0) and clf.L == (0.0, 0.0)


def test_constant_offset_is_absorbed_in_half_a_second() -> None:
    """Fig. 3: a miscalibrated accelerometer's constant offset must be taken as the new
    neutral after about 0.5 s (deviation < 10 % of the offset), but not at once (β = 1 would
    blind the classifier); failing means the default β no longer matches the paper."""
    offset = 0.05
    clf = InstabilityClassifier(ClassifierParams(), DT)
    dev = [clf.update(0.0, offset, 0.0, 0.0) and clf.deviation[1] for _ in range(100)]
    dev = np.array(dev) / offset
    assert dev[49] < 0.1  # 0.5 s
    assert dev[29] > 0.1  # not yet after 0.3 s
    settle = (np.argmax(dev < 0.1) + 1) * DT
    assert 0.35 <= settle <= 0.55


def test_fast_change_alarms_slow_tilt_does_not() -> None:
    """The same 0.5 rad forward tilt must alarm when it happens in 0.2 s (a push) and not
    over 10 s (a held lean, the walking posture): otherwise the adaptive neutral or the rate
    term does not work as the paper's Fig. 4 describes."""
    size = 0.5

    def run(duration: float) -> bool:
        clf = InstabilityClassifier(ClassifierParams(), DT)
        n = round(duration / DT)
        rate = size / duration
        alarms = [clf.update(0.0, size * (k + 1) / n, 0.0, rate).unstable for k in range(n)]
        alarms += [clf.update(0.0, size, 0.0, 0.0).unstable for _ in range(100)]
        return any(alarms)

    assert run(0.2)
    assert not run(10.0)


def test_bound_is_higher_sideways() -> None:
    """A deviation of the same size must alarm forward (and backward) but not sideways
    (§3.3: "a higher bound for the measure L_roll"); failing means the direction-dependent
    bound is missing or its axes are swapped."""
    p = ClassifierParams()
    assert p.lateral_bound > max(p.forward_bound, p.backward_bound)
    mag = 0.5 * (p.lateral_bound + max(p.forward_bound, p.backward_bound))
    step = mag / (1.0 - p.beta)  # one step from rest: deviation = (1 - β)·L

    def first(roll: float, pitch: float) -> object:
        return InstabilityClassifier(p, DT).update(roll, pitch, 0.0, 0.0)

    assert first(0.0, step).unstable  # forward
    assert first(0.0, -step).unstable  # backward
    assert not first(step, 0.0).unstable  # right
    assert not first(-step, 0.0).unstable  # left
    # The bound varies smoothly with the angle, from the sagittal to the lateral semi-axis.
    angles = np.radians(np.arange(0, 91, 5))
    bounds = [p.vector_bound(math.sin(a), math.cos(a)) for a in angles]
    assert np.all(np.diff(bounds) >= 0)
    assert bounds[0] == pytest.approx(p.forward_bound) and bounds[-1] == pytest.approx(
        p.lateral_bound
    )


def test_scaling_the_bounds_is_the_score_threshold() -> None:
    """``score > s`` must equal alarming with every bound times s (the ROC relies on it)."""
    rng = np.random.default_rng(3)
    rows = rng.normal(0, [0.05, 0.05, 0.6, 0.6], (200, 4))
    base = _feed(InstabilityClassifier(ClassifierParams(), DT), rows)
    scaled = _feed(InstabilityClassifier(ClassifierParams().scaled(1.7), DT), rows)
    np.testing.assert_allclose([o.score / 1.7 for o in base], [o.score for o in scaled])


def test_direction_convention() -> None:
    """Heading frame (0 forward, 90 left): pitch > 0 (nose down) falls forward, roll < 0
    (left side down) falls left; a sign slip here sends the lunge the wrong way."""
    assert fall_direction_deg(0.0, 1.0) == pytest.approx(0.0)
    assert fall_direction_deg(-1.0, 0.0) == pytest.approx(90.0)
    assert fall_direction_deg(0.0, -1.0) == pytest.approx(180.0)
    assert fall_direction_deg(1.0, 0.0) == pytest.approx(270.0)
    assert math.isnan(fall_direction_deg(0.0, 0.0))


@pytest.mark.parametrize("direction", [0.0, 90.0, 180.0, 270.0])
def test_pushes_in_the_env_point_where_the_robot_falls(direction: float) -> None:
    """A push on the standing robot (no reaction) must give an alarm whose direction_deg is
    the push direction within ±45°, for the classifier and the threshold baseline: failing
    means the sign convention disagrees with the env's IMU frame (or the env's push frame)."""
    from pushbench.envs.disturbances.events import Push
    from pushbench.envs.push_env import PushRecoveryEnv

    env = PushRecoveryEnv(
        motion="stand",
        action_mode="step",
        disturbances=[Push(force=40.0, duration=0.1, direction_deg=direction, start_time=0.8)],
    )
    ctx = PolicyContext.from_env(env)
    sl = ctx.slices()
    obs, _ = env.reset(seed=0)
    clf, thr = InstabilityClassifier(ClassifierParams(), DT), ThresholdDetector()
    first_clf = first_thr = None
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    for _ in range(200):
        obs, _, terminated, _, info = env.step(zero)
        c, t = clf.from_observation(obs, sl), thr.from_observation(obs, sl)
        if info["time"] > 0.8:
            first_clf = first_clf or (c if c.unstable else None)
            first_thr = first_thr or (t if t.unstable else None)
        if terminated:
            break
    env.close()
    assert info["fallen"], "the test push must topple the standing robot"
    assert first_clf is not None and first_thr is not None
    assert _angle_diff(first_clf.direction_deg, direction) <= 45.0
    assert _angle_diff(first_thr.direction_deg, direction) <= 45.0
    assert first_clf.intensity > 1.0 and first_clf.score >= first_clf.intensity


def test_memory_raises_a_sustained_deviation_and_is_off_by_default() -> None:
    """§5.2: with the memory a deviation just under the bound that lasts must score more the
    longer it lasts (and finally alarm); by default the memory is off and the score is the
    plain bound ratio. Failing means the option leaks into the default or does nothing."""
    assert ClassifierParams().memory is False

    def run(params: ClassifierParams, rate: float, n: int = 150) -> list:
        clf = InstabilityClassifier(params, DT)
        return [clf.update(0.0, rate * DT * (k + 1), 0.0, rate) for k in range(n)]

    plain = ClassifierParams()
    # A constant pitch rate keeps the deviation from the (lagging) neutral constant.
    probe = run(plain, 0.1)[-1].score
    rate = 0.1 * 0.8 / probe  # steady ratio 0.8: under the bound
    off = run(plain, rate)
    on = run(ClassifierParams(memory=True), rate)
    assert max(o.score for o in off) < 1.0 and not any(o.unstable for o in off)
    assert off[-1].score == pytest.approx(0.8, rel=0.02)
    assert on[-1].score > off[-1].score + 0.1
    assert on[100].score > on[50].score > on[20].score  # the longer, the more critical
    assert any(o.unstable for o in on)
    assert all(o.score == pytest.approx(o.intensity) for o in off)


def test_threshold_detector_formula() -> None:
    """Per axis |Φ|/Φ_th + |ω|/ω_th, score = the larger sum, alarm above 1, direction from the
    signs: a wrong formula makes the baseline comparison meaningless."""
    p = ThresholdParams(roll_angle=0.4, roll_rate=2.5, pitch_angle=0.3, pitch_rate=1.5)
    det = ThresholdDetector(p)
    rng = np.random.default_rng(0)
    for r, pi, rr, pr in rng.normal(0, [0.2, 0.2, 1.0, 1.0], (200, 4)):
        out = det.update(r, pi, rr, pr)
        expect = max(abs(r) / 0.4 + abs(rr) / 2.5, abs(pi) / 0.3 + abs(pr) / 1.5)
        assert out.score == pytest.approx(expect)
        assert out.unstable == (expect > 1.0)
    assert det.update(0.0, 0.2, 0.0, 1.0).direction_deg == pytest.approx(0.0)  # forward
    assert det.update(-0.3, 0.0, -1.0, 0.0).direction_deg == pytest.approx(90.0)  # left
    assert det.update(0.0, -0.2, 0.0, -1.0).direction_deg == pytest.approx(180.0)
    assert det.update(0.3, 0.0, 1.0, 0.0).direction_deg == pytest.approx(270.0)
    # No neutral: a held offset above the threshold keeps it alarmed.
    assert all(det.update(0.0, 0.31, 0.0, 0.0).unstable for _ in range(300))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"beta": 1.5}, r"beta must be a number in \[0, 1\], got 1.5"),
        ({"beta": -0.1}, r"beta .* got -0.1"),
        ({"lateral_bound": -1.0}, r"lateral_bound must be a finite number > 0, got -1.0"),
        ({"forward_bound": math.inf}, r"forward_bound .* got inf"),
        ({"alpha_omega": (0.1,)}, r"alpha_omega must be a \(roll, pitch\) pair"),
        ({"alpha_phi": (1.0, -1.0)}, r"alpha_phi .* got \(1.0, -1.0\)"),
        ({"roll_bound": 0.0}, r"roll_bound must be a number in \(0, inf\], got 0.0"),
        ({"pitch_bounds": (0.1, -2.0)}, r"pitch_bounds"),
        ({"memory": "yes"}, r"memory must be True or False, got 'yes'"),
        ({"memory_fraction": 1.0}, r"memory_fraction must be a number in \[0, 1\), got 1.0"),
        ({"memory_gain": math.nan}, r"memory_gain"),
        ({"memory_time_constant_s": 0.0}, r"memory_time_constant_s"),
    ],
)
def test_classifier_params_validation(kwargs: dict, match: str) -> None:
    """Bad parameters must fail at construction with the field, the value and what is
    allowed, not later as a silent NaN score inside a rollout."""
    with pytest.raises(ValueError, match=match):
        ClassifierParams(**kwargs)


def test_threshold_params_and_dt_validation() -> None:
    """The baseline's thresholds and the classifier's dt are checked the same way."""
    with pytest.raises(ValueError, match=r"ThresholdParams.roll_rate must be .* got 0"):
        ThresholdParams(roll_rate=0)
    with pytest.raises(ValueError, match=r"pitch_angle .* got nan"):
        ThresholdParams(pitch_angle=math.nan)
    with pytest.raises(ValueError, match=r"dt must be a finite number > 0 s, got 0"):
        InstabilityClassifier(ClassifierParams(), dt=0)
    with pytest.raises(ValueError, match=r"scaled\(s\)"):
        ClassifierParams().scaled(0.0)


def test_nan_input_gives_no_alarm() -> None:
    """A diverged episode feeds zeros or NaN; the detector must not raise or alarm forever."""
    clf = InstabilityClassifier(ClassifierParams(), DT)
    out = clf.update(math.nan, 0.0, 0.0, 0.0)
    assert not out.unstable and out.score == 0.0
    out = clf.update(0.0, 0.01, 0.0, 0.0)
    assert math.isfinite(out.score) and math.isfinite(clf.neutral[1])
