"""Confidence intervals and paired comparisons, against closed forms and known differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushbench.baselines import confidence as c


def test_wilson_interval_matches_its_closed_form() -> None:
    """If this fails, the survival / TPR intervals are not the Wilson score interval the
    README promises (checked against the textbook formula, z = 1.959964)."""
    k, n, z = 65, 192, 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert c.proportion_ci(k, n) == pytest.approx([centre - half, centre + half], abs=1e-12)
    assert c.proportion_ci(0, 0) is None
    with pytest.raises(ValueError, match="successes"):
        c.proportion_ci(5, 3)


def test_poisson_interval_is_exact() -> None:
    """If this fails, the false-alarm interval is not the exact (Garwood) one: with no
    alarm in T minutes the upper bound must be −ln(0.025) / T, and for k alarms the bounds
    must leave 2.5 % of the Poisson mass on each side."""
    from scipy.stats import poisson

    assert c.poisson_rate_ci(0, 10.0) == pytest.approx([0.0, -math.log(0.025) / 10.0])
    low, high = c.poisson_rate_ci(7, 4.0)
    assert poisson.sf(6, low * 4.0) == pytest.approx(0.025, rel=1e-9)  # P(X >= 7 | low)
    assert poisson.cdf(7, high * 4.0) == pytest.approx(0.025, rel=1e-9)  # P(X <= 7 | high)
    assert c.poisson_rate_ci(3, 0.0) is None


def test_the_bootstrap_over_directions_is_stratified() -> None:
    """If this fails, the bisection-mean interval resamples directions together (a resample
    could drop the weak direction): with every direction constant across its samples the
    mean over directions cannot vary, so a stratified interval is a point."""
    strata = {"0": [1.0, 1.0, 1.0], "90": [2.0, 2.0, 2.0], "180": [0.5, 0.5, 0.5]}
    assert c.stratified_mean(strata) == pytest.approx(3.5 / 3)
    assert c.stratified_mean_ci(strata) == pytest.approx([3.5 / 3, 3.5 / 3])
    rng = np.random.default_rng(3)
    noisy = {k: list(np.asarray(v) + rng.normal(0, 0.05, 3)) for k, v in strata.items()}
    low, high = c.stratified_mean_ci(noisy)
    assert low < c.stratified_mean(noisy) < high and high - low < 0.2
    assert c.stratified_mean_ci({"0": [1.0], "90": [2.0]}) is None  # one sample: no interval


def test_paired_comparison_calls_known_differences() -> None:
    """If this fails, `pushbench compare` mislabels a difference: a policy against itself
    must be 'no detectable difference', a policy that falls on every push against one that
    survives a third of them 'worse', and a consistent +0.05 N·s gain 'better'."""
    rng = np.random.default_rng(0)
    impulses = {str(d): list(rng.uniform(0.8, 2.2, 4)) for d in range(0, 360, 45)}
    same = c.paired_difference(impulses, impulses)
    assert same["difference"] == 0.0 and same["verdict"] == "no detectable difference"
    gain = {k: [v + 0.05 + rng.normal(0, 0.01) for v in vs] for k, vs in impulses.items()}
    better = c.paired_difference(impulses, gain)
    assert better["verdict"] == "better" and better["ci95"][0] > 0
    survives = {"episodes": [1.0] * 64 + [0.0] * 128}
    falls = {"episodes": [0.0] * 192}
    worse = c.paired_difference(survives, falls)
    assert worse["difference"] == pytest.approx(-1 / 3)
    assert worse["verdict"] == "worse" and worse["ci95"][1] < 0
    assert c.verdict([-0.1, 0.2]) == "no detectable difference"
    assert c.verdict([-0.3, -0.1], higher_is_better=False) == "better"
    with pytest.raises(ValueError, match="strata"):
        c.paired_difference({"a": [1.0, 2.0]}, {"b": [1.0, 2.0]})


def test_mcnemar_is_the_exact_binomial_on_discordant_pairs() -> None:
    """If this fails, the survival test counts concordant pairs or is not two-sided:
    10 episodes only A survived, none only B: p = 2 · 0.5^10."""
    a = [True] * 10 + [True] * 5 + [False] * 5
    b = [False] * 10 + [True] * 5 + [False] * 5
    assert c.mcnemar_p(a, b) == pytest.approx(2 * 0.5**10)
    assert c.mcnemar_p(a, a) is None


def test_iqm_and_its_stratified_interval() -> None:
    """If this fails, learned agents across seeds are not aggregated as rliable does: the
    IQM of 1..8 is the mean of 3..6 (4.5), and its interval must bracket it."""
    assert c.iqm(np.arange(1.0, 9.0)) == pytest.approx(4.5)
    scores = np.random.default_rng(1).normal(1.0, 0.2, size=(5, 3))  # 5 seeds x 3 tasks
    res = c.iqm_ci(scores)
    assert res["ci95"][0] <= res["iqm"] <= res["ci95"][1] and res["runs"] == 5
    with pytest.raises(ValueError, match="runs >= 2"):
        c.iqm_ci(np.ones((1, 3)))


def test_intervals_are_deterministic() -> None:
    """If this fails, a summary recomputed from the same records changes its intervals
    (the bootstrap is not seeded)."""
    x = list(np.random.default_rng(2).normal(size=40))
    assert c.mean_ci(x) == c.mean_ci(x) and c.median_ci(x) == c.median_ci(x)


@pytest.mark.parametrize(("name", "statistic"), [("mean", np.mean), ("median", np.median)])
def test_mean_and_median_intervals_are_scipys_percentile_bootstrap(name: str, statistic) -> None:
    """If this fails, ``mean_ci`` / ``median_ci`` (the lead-time and bisection intervals) are
    not what the module says: scipy's percentile bootstrap, seeded (``SEED``), of
    ``N_RESAMPLES`` resamples at the asked confidence; or they disagree with a resampler
    written here independently (other seed, more resamples), so the interval would measure
    something other than the spread of the statistic."""
    from scipy import stats

    ci = getattr(c, f"{name}_ci")
    x = np.random.default_rng(2).normal(size=40)
    for level in (0.95, 0.8):
        res = stats.bootstrap(
            (x,),
            statistic,
            n_resamples=c.N_RESAMPLES,
            confidence_level=level,
            method="percentile",
            rng=np.random.default_rng(c.SEED),
        )
        expected = [res.confidence_interval.low, res.confidence_interval.high]
        assert ci(list(x), level) == pytest.approx(expected, abs=1e-12), level
        # The confidence level is two-sided: the endpoints are the (1 - level) / 2 and
        # (1 + level) / 2 quantiles of the bootstrap distribution, not 0 / level or one tail.
        tails = np.percentile(res.bootstrap_distribution, [50 * (1 - level), 50 * (1 + level)])
        assert ci(list(x), level) == pytest.approx(tails, abs=1e-12), level
    # Independently: resample by hand (another seed, 20 000 resamples); the endpoints agree
    # to Monte Carlo error (about 0.007 for the mean here; the interval is about 0.6 wide).
    idx = np.random.default_rng(99).integers(0, len(x), size=(20_000, len(x)))
    by_hand = np.percentile(statistic(x[idx], axis=-1), [2.5, 97.5])
    assert ci(list(x)) == pytest.approx(by_hand, abs=0.03)


def test_mean_interval_matches_normal_theory_and_covers_at_its_level() -> None:
    """If this fails, the 95 % bootstrap interval of a mean is not a 95 % interval: for
    normal data it must be close to the textbook mean ± 1.96 · s / √n, and over 400
    independent samples it must contain the true mean about 95 % of the time (the percentile
    bootstrap covers a little less at n = 50, 0.93 measured; a 90 % or 99 % interval would
    land near 0.88 or 0.98 and fail)."""
    x = np.random.default_rng(5).normal(1.0, 2.0, size=200)
    half = 1.959963984540054 * x.std() / math.sqrt(len(x))
    low, high = c.mean_ci(list(x))
    assert low == pytest.approx(x.mean() - half, abs=0.1 * half)
    assert high == pytest.approx(x.mean() + half, abs=0.1 * half)

    rng = np.random.default_rng(7)
    covered = 0
    for _ in range(400):
        lo, hi = c.mean_ci(list(rng.normal(1.0, 1.0, size=50)))
        covered += lo <= 1.0 <= hi
    assert 0.91 <= covered / 400 <= 0.97, covered / 400
