"""The learned detector: its logistic regression against independent references, its file
format, and that a detector trained on synthetic falls alarms on a fall and not on calm."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import check_grad
from scipy.special import expit

from pushbench.baselines.learned_detector import (
    DetectorEpisode,
    LearnedDetector,
    episode_features,
    fit_logistic,
    log_loss,
    n_features,
    neutral_deviation,
    train_detector,
)
from pushbench.baselines.policies import check_policy_name, make_policy
from pushbench.baselines.policy_api import Detector, DetectorOutput, PolicyContext

SHIPPED = (
    Path(__file__).resolve().parents[1] / "baselines" / "checkpoints" / "learned_detector_v0.npz"
)
DT = 0.01


def _problem(n: int, d: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, d))
    w_true = rng.normal(size=d)
    b_true = 0.3
    y = (rng.random(n) < expit(x @ w_true + b_true)).astype(float)
    return x, y, w_true, b_true


# ----------------------------------------------------------------------------- the model
def test_gradient_matches_finite_differences() -> None:
    x, y, _, _ = _problem(300, 4, 0)
    sw = np.random.default_rng(1).uniform(0.2, 3.0, len(y))
    for l2 in (0.0, 0.05):
        for p0 in np.random.default_rng(2).normal(size=(3, 5)):
            err = check_grad(
                lambda p, l2=l2: log_loss(p, x, y, sw, l2)[0],
                lambda p, l2=l2: log_loss(p, x, y, sw, l2)[1],
                p0,
            )
            assert err < 1e-6


def _newton(x: np.ndarray, y: np.ndarray, sw: np.ndarray, l2: float) -> np.ndarray:
    """Independent reference: Newton's method on the same objective with the exact Hessian."""
    xa = np.hstack([x, np.ones((len(x), 1))])
    s = sw / sw.sum()
    reg = np.full(xa.shape[1], l2)
    reg[-1] = 0.0
    p = np.zeros(xa.shape[1])
    for _ in range(50):
        mu = expit(xa @ p)
        g = xa.T @ (s * (mu - y)) + reg * p
        h = (xa * (s * mu * (1 - mu))[:, None]).T @ xa + np.diag(reg)
        step = np.linalg.solve(h, g)
        p -= step
        if np.max(np.abs(step)) < 1e-13:
            break
    return p


def test_fit_matches_newton_reference() -> None:
    x, y, _, _ = _problem(400, 3, 3)
    sw = np.random.default_rng(4).uniform(0.5, 2.0, len(y))
    for l2 in (1e-3, 0.1):
        w, b, res = fit_logistic(x, y, sw, l2=l2)
        ref = _newton(x, y, sw, l2)
        np.testing.assert_allclose(np.append(w, b), ref, atol=1e-5)
        assert res.success


def test_fit_matches_brute_force_grid() -> None:
    """One feature and a bias: the loss on a fine (w, b) grid has its minimum at the fit."""
    x, y, _, _ = _problem(200, 1, 5)
    sw = np.ones(len(y))
    w, b, _ = fit_logistic(x, y, sw, l2=0.01)
    ws = np.linspace(w[0] - 0.5, w[0] + 0.5, 201)
    bs = np.linspace(b - 0.5, b + 0.5, 201)
    grid = np.array([[log_loss(np.array([wi, bi]), x, y, sw, 0.01)[0] for bi in bs] for wi in ws])
    i, j = np.unravel_index(np.argmin(grid), grid.shape)
    assert abs(ws[i] - w[0]) <= 0.005 + 1e-12 and abs(bs[j] - b) <= 0.005 + 1e-12
    assert grid.min() >= log_loss(np.array([w[0], b]), x, y, sw, 0.01)[0] - 1e-12


def test_fit_recovers_known_weights() -> None:
    x, y, w_true, b_true = _problem(60_000, 3, 6)
    w, b, _ = fit_logistic(x, y, l2=0.0)
    # ~ 1/sqrt(n) standard errors: 0.01-0.02; 0.06 is > 3 sigma
    np.testing.assert_allclose(w, w_true, atol=0.06)
    assert abs(b - b_true) < 0.06


def test_fit_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="0/1"):
        fit_logistic(np.zeros((3, 1)), np.array([0.0, 0.5, 1.0]))
    with pytest.raises(ValueError, match="l2"):
        fit_logistic(np.zeros((2, 1)), np.array([0.0, 1.0]), l2=-1.0)


# ----------------------------------------------------------------------------- features
def test_neutral_is_the_streaming_recursion() -> None:
    obs = np.random.default_rng(7).normal(size=(50, 4))
    a = 0.01
    n = obs[0].copy()
    ref = [obs[0] - n]
    for row in obs[1:]:
        n = a * row + (1.0 - a) * n
        ref.append(row - n)
    np.testing.assert_allclose(neutral_deviation(obs, a), np.array(ref), rtol=0, atol=1e-15)


def _detector(window: int = 4, seed: int = 0, threshold: float = 0.5) -> LearnedDetector:
    rng = np.random.default_rng(seed)
    f = n_features(window)
    return LearnedDetector(
        weights=rng.normal(size=f),
        bias=-1.0,
        mean=rng.normal(size=f) * 0.01,
        scale=rng.uniform(0.01, 0.1, f),
        threshold=threshold,
        window=window,
        neutral_time_constant=0.5,
        metadata={"command": "test", "seed": seed},
    )


def test_per_step_update_equals_batch() -> None:
    det = _detector()
    obs = np.cumsum(np.random.default_rng(8).normal(scale=0.01, size=(120, 4)), axis=0)
    batch = det.episode_probabilities(obs)
    det.reset()
    step = [det.update(*row).intensity for row in obs.tolist()]
    np.testing.assert_allclose(step, batch, rtol=0, atol=1e-12)
    assert episode_features(obs, 4, det.alpha).shape == (120, n_features(4))


# ----------------------------------------------------------------------------- files
def test_save_load_round_trip_bit_for_bit(tmp_path: Path) -> None:
    det = _detector(window=6, seed=3, threshold=0.37)
    path = det.save(tmp_path / "d.npz")
    back = LearnedDetector.load(path)
    for name in ("weights", "mean", "scale"):
        assert getattr(back, name).tobytes() == getattr(det, name).tobytes()
    for name in ("bias", "threshold", "window", "neutral_time_constant", "dt", "horizon_s"):
        assert getattr(back, name) == getattr(det, name)
        assert type(getattr(back, name)) is type(getattr(det, name))
    assert back.metadata == det.metadata
    obs = np.random.default_rng(9).normal(scale=0.05, size=(60, 4)).tolist()
    det.reset()
    assert [det.update(*r) for r in obs] == [back.update(*r) for r in obs]


def test_bad_files_are_rejected_naming_the_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.npz"
    with pytest.raises(ValueError, match=r"nope\.npz"):
        LearnedDetector.load(missing)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"this is not a zip file at all")
    with pytest.raises(ValueError, match=r"garbage\.npz"):
        LearnedDetector.load(garbage)
    truncated = tmp_path / "truncated.npz"
    good = _detector().save(tmp_path / "good.npz").read_bytes()
    truncated.write_bytes(good[: len(good) // 2])
    with pytest.raises(ValueError, match=r"truncated\.npz"):
        LearnedDetector.load(truncated)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, weights=np.zeros(3))
    with pytest.raises(ValueError, match=r"foreign\.npz.*lacks"):
        LearnedDetector.load(foreign)
    # right keys, wrong shape: every array is validated, not only present
    z = dict(np.load(tmp_path / "good.npz"))
    z["weights"] = np.zeros(5)
    np.savez(tmp_path / "shape.npz", **z)
    with pytest.raises(ValueError, match=r"shape\.npz.*weights must have shape"):
        LearnedDetector.load(tmp_path / "shape.npz")
    z = dict(np.load(tmp_path / "good.npz"))
    z["threshold"] = np.array(float("nan"))
    np.savez(tmp_path / "nan.npz", **z)
    with pytest.raises(ValueError, match=r"nan\.npz.*threshold"):
        LearnedDetector.load(tmp_path / "nan.npz")
    # the policy registry passes the message through
    for bad in (missing, garbage):
        with pytest.raises(ValueError, match=re.escape(bad.name)):
            check_policy_name(f"learned-detector:{bad}")
    with pytest.raises(ValueError, match="names no file"):
        check_policy_name("learned-detector:")


# ----------------------------------------------------------------------------- training
def _fall_episode(rng: np.random.Generator, direction_deg: float, n: int = 300) -> DetectorEpisode:
    """A calm start, a push at 1 s, then a tilt growing like an inverted pendulum's."""
    t = DT * np.arange(1, n + 1)
    obs = rng.normal(scale=[0.004, 0.004, 0.02, 0.02], size=(n, 4)) + [0.0, 0.05, 0.0, 0.0]
    push = 1.0
    growth = np.where(t > push, 0.02 * np.expm1((t - push) / 0.2), 0.0)
    tilt = np.minimum(growth, 0.9)
    rate = np.gradient(tilt, DT)
    c, s = math.cos(math.radians(direction_deg)), math.sin(math.radians(direction_deg))
    # forward = +pitch, left = -roll (the classifier's frame)
    obs[:, 0] += -s * tilt
    obs[:, 1] += c * tilt
    obs[:, 2] += -s * rate
    obs[:, 3] += c * rate
    fall = float(t[np.argmax(tilt >= 0.9)])
    keep = t <= fall
    return DetectorEpisode(obs[keep], t[keep], fall, (push,), False)


def _calm_episode(rng: np.random.Generator, n: int = 600) -> DetectorEpisode:
    t = DT * np.arange(1, n + 1)
    obs = rng.normal(scale=[0.004, 0.004, 0.02, 0.02], size=(n, 4)) + [0.0, 0.05, 0.0, 0.0]
    obs[:, :2] += 0.02 * np.sin(2 * np.pi * t / 0.8)[:, None]  # a gait-like sway
    return DetectorEpisode(obs, t, math.nan, (), True)


def test_trained_on_synthetic_falls_alarms_on_a_fall_not_on_calm() -> None:
    rng = np.random.default_rng(10)
    eps = [_fall_episode(rng, d) for d in range(0, 360, 30)] + [
        _calm_episode(rng) for _ in range(8)
    ]
    det, report = train_detector(eps, horizon_s=0.4, window=5, neutral_time_constant=1.0)
    assert report.feasible and report.tpr == 1.0
    assert 0.0 < det.threshold < 1.0
    test_rng = np.random.default_rng(11)
    for direction in (15.0, 100.0, 200.0, 290.0):
        fall = _fall_episode(test_rng, direction)
        det.reset()
        outs = [det.update(*row) for row in fall.obs.tolist()]
        alarms = [k for k, o in enumerate(outs) if o.unstable]
        assert alarms, f"no alarm on a fall towards {direction}"
        first = fall.t[alarms[0]]
        assert 1.0 <= first < fall.fall_time  # after the push, before the fall
        seen = outs[-1].direction_deg  # once the fall is under way (the reflex re-aims)
        assert abs((seen - direction + 180.0) % 360.0 - 180.0) < 20.0
    calm = _calm_episode(test_rng, 2000)
    det.reset()
    assert not any(det.update(*row).unstable for row in calm.obs.tolist())
    flat = np.zeros((500, 4))
    det.reset()
    assert not any(det.update(*row).unstable for row in flat.tolist())


def test_training_rejects_data_without_falls() -> None:
    rng = np.random.default_rng(12)
    with pytest.raises(ValueError, match="falls and non-falls"):
        train_detector([_calm_episode(rng) for _ in range(2)])


# ----------------------------------------------------------------------------- shipped
def test_shipped_detector_loads_and_drives_the_reflex() -> None:
    from pushbench.envs.suites import content_hash, load_suite

    det = LearnedDetector.load(SHIPPED)
    meta = det.metadata
    assert meta["command"].startswith("pushbench train-detector")
    # trained on the training split, exactly as published
    assert meta["training_split"] == {
        name: content_hash(load_suite(name)) for name in ("train-push-v0", "train-undisturbed-v0")
    }
    assert meta["train_figures"]["false_alarms_per_min"] < 0.2
    ctx = PolicyContext(
        observation_structure={
            "roll": 1, "pitch": 1, "roll_rate": 1, "pitch_rate": 1,
            "gait_phase": 2, "command": 3, "lunge_active": 1,
        },
        action_mode="step",
        action_shape=(3,),
    )  # fmt: skip
    policy = make_policy(f"learned-detector:{SHIPPED}", ctx)
    calm = np.zeros(10, dtype=np.float32)
    for k in range(100):
        action, _ = policy.predict(calm, episode_start=np.array([k == 0]))
    assert policy.detection is not None and not policy.detection.unstable
    assert float(action[0]) == 0.0
    fall = calm.copy()
    for k in range(40):  # tipping forward faster and faster
        fall[1], fall[3] = 0.01 * 1.1**k, 0.1 * 1.1**k
        action, _ = policy.predict(fall)
    assert policy.detection.unstable and float(action[0]) == 1.0 and float(action[1]) > 0.0


def test_every_shipped_detector_is_a_detector() -> None:
    """If this fails, a detector the reflex drives lost the ``Detector`` interface
    (``reset`` / ``update(roll, pitch, roll_rate, pitch_rate) -> DetectorOutput``), so the
    reflex or a user's code written against the protocol would break on it."""
    from pushbench.baselines.classifier import ClassifierParams, InstabilityClassifier
    from pushbench.baselines.threshold_detector import ThresholdDetector, ThresholdParams

    for det in (
        InstabilityClassifier(ClassifierParams(), DT),
        ThresholdDetector(ThresholdParams(), DT),
        LearnedDetector.load(SHIPPED),
    ):
        assert isinstance(det, Detector), type(det).__name__
        det.reset()
        quiet, tipping = det.update(0.0, 0.0, 0.0, 0.0), det.update(0.0, 1.2, 0.0, 3.0)
        assert isinstance(quiet, DetectorOutput) and not quiet.unstable, type(det).__name__
        assert isinstance(tipping, DetectorOutput) and tipping.score > quiet.score
