"""The integer classifier twin against the float classifier, geometry and its own proof.

The twin's constants are quantised (α, β to 2^-16, bounds through reciprocals), so it is
checked against independent references with tolerances derived from that quantisation: the
float :class:`InstabilityClassifier` on the same filter state, ``math.atan2`` for the
direction, the ellipse formula for the vector bound and the closed form of the EMA. If these
failed, the C export (which equals the twin bit for bit) would not be the paper's classifier.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushbench.baselines.classifier import ClassifierParams, InstabilityClassifier
from pushbench.baselines.imu_log import read_log, sample_log_path
from pushbench.baselines.integer_classifier import (
    NEUTRAL_BITS,
    OUTPUT_FIELDS,
    RATIO_ONE,
    IntegerDetector,
    IntegerInstabilityClassifier,
    cordic_direction_cdeg,
)

S = IntegerDetector().state_scale
BOUNDS = (2.0e6, 2.0e6)


def _angle_diff_deg(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("scale", [1, 7, 1000, 3_000_000])
def test_cordic_direction_matches_atan2(scale: int) -> None:
    rng = np.random.default_rng(scale)
    vecs = [(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (-1, -1), (1, -1), (-1, 1)]
    vecs += [tuple(v) for v in rng.integers(-scale, scale + 1, size=(300, 2))]
    for dr, dp in vecs:
        dr, dp = int(dr) * (scale if abs(dr) <= 1 else 1), int(dp) * (scale if abs(dp) <= 1 else 1)
        got = cordic_direction_cdeg(dr, dp)
        if dr == 0 and dp == 0:
            assert got == -1
            continue
        ref = math.degrees(math.atan2(-dr, dp)) % 360.0
        assert 0 <= got < 36000
        # half a centidegree of rounding plus the CORDIC residual (< 1e-3 deg)
        assert _angle_diff_deg(got / 100.0, ref) <= 0.006, (dr, dp, got, ref)


def test_vector_bound_is_the_ellipse() -> None:
    """β = 0 (neutral stays 0) and α_ω = 0: D = Φ. On the ellipse the intensity is 1."""
    p = ClassifierParams(alpha_omega=(0.0, 0.0), beta=0.0)
    clf = IntegerInstabilityClassifier(p, S, BOUNDS)
    for deg in range(0, 360, 15):
        th = math.radians(deg)
        sag = p.forward_bound if math.cos(th) >= 0 else p.backward_bound
        r = 1.0 / math.hypot(math.sin(th) / p.lateral_bound, math.cos(th) / sag)
        for factor, unstable in ((0.99, False), (1.01, True)):
            clf.reset()
            v = clf.update(
                [round(factor * r * math.sin(th) * S), round(factor * r * math.cos(th) * S)], [0, 0]
            )
            assert v.unstable is unstable, (deg, factor)
            assert abs(v.intensity / RATIO_ONE - factor) < 2e-4, (deg, v.intensity)


def test_neutral_follows_the_ema_closed_form() -> None:
    """Constant L: N_k = L·(1 − (1 − β)^k), to the quantisation of β and N."""
    p = ClassifierParams(alpha_omega=(0.0, 0.0), beta=0.05)
    clf = IntegerInstabilityClassifier(p, S, BOUNDS)
    L = 40_000
    for k in range(1, 200):
        v = clf.update([L, -L], [0, 0])
        ref = L * (1.0 - (1.0 - p.beta) ** k)
        # β is quantised to 3277/65536 (6e-5 relative) and every step rounds N to 2^-8.
        tol = 1.0 + L * k * abs(round(p.beta * 65536) / 65536 - p.beta)
        assert abs(v.neutral[0] / 2**NEUTRAL_BITS - ref) <= tol
        assert abs(v.neutral[1] / 2**NEUTRAL_BITS + ref) <= tol
        assert v.deviation[0] == L - math.floor(v.neutral[0] / 2**NEUTRAL_BITS + 0.5)  # half up


@pytest.mark.parametrize("memory", [False, True])
def test_twin_tracks_the_float_classifier_on_a_real_log(memory: bool) -> None:
    """Same integer filter state into both: L, D, score and intensity agree to the
    quantisation, the verdict wherever the float score is not within 0.2 % of 1."""
    p = ClassifierParams(memory=memory)
    det = IntegerDetector(p)
    ref = InstabilityClassifier(p)
    counts = read_log(sample_log_path()).counts
    out = det.replay(counts)
    col = {name: out[:, i] for i, name in enumerate(OUTPUT_FIELDS)}
    c = det.classifier
    # The quantisation of α: the rounding of L itself is half a state count on top.
    d_a_phi = [abs(c.a_phi[k] / 2**16 - p.alpha_phi[k]) for k in range(2)]
    d_a_om = [abs(c.a_omega[k] / 2**16 - p.alpha_omega[k]) for k in range(2)]
    d_beta = abs(c.beta_q / 2**16 - p.beta)
    checked, worst_L, max_L = 0, [0.0, 0.0], [0.0, 0.0]
    for i in range(len(out)):
        phi = (col["phi_roll"][i] / S, col["phi_pitch"][i] / S)
        om = (col["omega_roll"][i] / S, col["omega_pitch"][i] / S)
        f = ref.update(phi[0], phi[1], om[0], om[1])
        for k, ax in enumerate(("roll", "pitch")):
            tol_L = 0.5 / S + d_a_phi[k] * abs(phi[k]) + d_a_om[k] * abs(om[k]) + 1e-12
            assert abs(col[f"L_{ax}"][i] / S - ref.L[k]) <= tol_L
            # D = L − N: the EMA carries past L errors (≤ their max), N's roundings
            # (≤ ½ count per step, decaying with 1 − β: ≤ 1/(2β) counts of 2^-8) and β's.
            worst_L[k], max_L[k] = max(worst_L[k], tol_L), max(max_L[k], abs(ref.L[k]))
            tol_D = tol_L + worst_L[k] + (1.0 + 0.5 / (p.beta * 256)) / S
            tol_D += d_beta / p.beta * 2 * max_L[k]
            assert abs(col[f"D_{ax}"][i] / S - ref.deviation[k]) <= tol_D, (i, ax)
        score = col["score"][i] / RATIO_ONE
        assert abs(score - f.score) <= 2e-3 * max(1.0, f.score), (i, score, f.score)
        assert abs(col["intensity"][i] / RATIO_ONE - f.intensity) <= 2e-3 * max(1.0, f.intensity)
        if abs(f.score - 1.0) > 2e-3:
            assert bool(col["unstable"][i]) == f.unstable, i
            checked += 1
        if math.isfinite(f.direction_deg) and math.hypot(*ref.deviation) > 1e-3:
            assert _angle_diff_deg(col["direction_cdeg"][i] / 100.0, f.direction_deg) < 0.5
    assert checked > 0.9 * len(out)
    assert col["unstable"].any() and not col["unstable"].all()  # the log has a fall


def test_proven_bounds_hold_on_adversarial_counts() -> None:
    det = IntegerDetector()
    rng = np.random.default_rng(7)
    counts = np.vstack(
        [
            rng.integers(0, 1024, size=(4000, 6)),
            np.repeat(rng.integers(0, 2, (200, 6)) * 1023, 20, 0),
        ]
    )
    out = det.replay(counts)
    b = det.classifier.bounds
    col = {name: np.abs(out[:, i]) for i, name in enumerate(OUTPUT_FIELDS)}
    for ax in ("roll", "pitch"):
        assert col[f"L_{ax}"].max() <= b["L"]
        assert col[f"neutral_{ax}"].max() <= b["neutral"]
        assert col[f"D_{ax}"].max() <= b["deviation"]
    assert col["score"].max() <= b["score"] and col["intensity"].max() <= b["intensity"]
    assert max(b[k] for k in ("L", "neutral", "deviation")) <= 2**31 - 1


def test_refuses_what_could_overflow_and_bad_arguments() -> None:
    with pytest.raises(ValueError, match="exceeds int32"):
        IntegerInstabilityClassifier(ClassifierParams(alpha_omega=(2000.0, 0.1)), S, BOUNDS)
    with pytest.raises(ValueError, match="lateral_bound"):
        IntegerInstabilityClassifier(ClassifierParams(lateral_bound=1e6), S, BOUNDS)
    with pytest.raises(TypeError, match="ClassifierParams"):
        IntegerInstabilityClassifier({"beta": 0.1}, S, BOUNDS)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="state_scale"):
        IntegerInstabilityClassifier(None, -1.0, BOUNDS)
    with pytest.raises(ValueError, match="state_bounds"):
        IntegerInstabilityClassifier(None, S, (1.0,))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="gain="):
        IntegerDetector(gain="paper")
    with pytest.raises(ValueError, match="ADC range"):
        IntegerDetector().update([512, 512, 2000], [512, 512, 512])


def test_off_bounds_contribute_nothing() -> None:
    """``inf`` bounds are off, as in the float classifier: only the vector bound alarms."""
    p = ClassifierParams(alpha_omega=(0.0, 0.0), beta=0.0)
    clf = IntegerInstabilityClassifier(p, S, BOUNDS)
    assert clf.m_roll == clf.m_fwd == clf.m_back == 0
    v = clf.update([0, round(0.5 * p.forward_bound * S)], [0, 0])
    assert v.score == v.intensity and not v.unstable
