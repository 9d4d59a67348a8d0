"""``pushbench trigger-envelope``: the undisturbed gait's trigger signals against its speed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from pushbench.scripts import trigger_envelope
from pushbench.scripts.trigger_envelope import fit_envelope


def test_envelope_line_is_least_squares_and_its_bound_covers_every_peak() -> None:
    """The line is the least-squares fit (scipy's linregress as the reference) and the bound
    lies on or above every peak, touching the highest one. If this fails the slope given to
    ``capture_trigger_per_speed`` is not the gait's, or a training episode crosses the bound."""
    rng = np.random.default_rng(3)
    speeds = rng.uniform(0.0, 0.2, 40)
    peaks = 0.04 + 0.28 * speeds + rng.normal(0.0, 0.007, 40)
    env = fit_envelope(speeds, peaks)
    ref = stats.linregress(speeds, peaks)
    assert env.slope == pytest.approx(ref.slope, rel=1e-9)
    assert env.intercept == pytest.approx(ref.intercept, rel=1e-9)
    bounds = np.array([env.bound(v) for v in speeds])
    assert np.all(bounds >= peaks - 1e-12)
    assert np.min(bounds - peaks) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    ("speeds", "peaks", "message"),
    [
        ([0.1], [0.05], "two distinct speeds"),
        ([0.1, 0.1], [0.05, 0.06], "two distinct speeds"),
        ([0.0, 0.1], [0.05], "one length"),
        ([0.0, np.nan], [0.05, 0.06], "finite"),
    ],
)
def test_envelope_refuses_what_no_line_fits(speeds, peaks, message) -> None:
    with pytest.raises(ValueError, match=message):
        fit_envelope(np.array(speeds), np.array(peaks))


def test_trigger_envelope_measures_training_episodes_without_stepping(capsys) -> None:
    """Two undisturbed walking episodes of the training split: one table row each, the
    reflex watching (no episode falls: it never steps), and the two fitted lines. If this
    fails the command behind ``capture_trigger_per_speed`` cannot be rerun."""
    assert trigger_envelope.main(["--episodes", "2", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("train-undisturbed-v0: 2 walk episodes")
    rows = [line for line in out.splitlines() if line.startswith("| train-undisturbed-v0/")]
    assert len(rows) == 2 and not any("fell" in r for r in rows)
    # The gait's own capture-point sway is centimetres, not zero and not a fall's decimetres.
    offsets = [float(r.strip("|").split("|")[-1]) for r in rows]
    assert all(0.01 < o < 0.15 for o in offsets)
    assert sum(line.startswith(("capture offset m:", "score:")) for line in out.splitlines()) == 2


@pytest.mark.parametrize(
    ("argv", "message"), [(["--workers", "0"], "--workers"), (["--episodes", "1"], "--episodes")]
)
def test_trigger_envelope_rejects_bad_arguments(argv, message, capsys) -> None:
    with pytest.raises(SystemExit):
        trigger_envelope.main(argv)
    assert message in capsys.readouterr().err
