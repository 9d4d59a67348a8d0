"""The library of ``pushbench tune-filter``: choose the Kalman filter's Q and R against
MuJoCo's ground truth, on the training split only.

* :mod:`.data`: record the training episodes open loop (cached) and digitise them with the
  benchmark's IMU, one unit per episode;
* :mod:`.linear`: the steady-state filter as IIR filters, its figures (``Score``), the
  integer filter's outputs on the same counts, and the (Q, R) search (``optimise``), Fig. 3's
  settling times;
* :mod:`.check`: the default classifier's detection on the recorded episodes and the held-out
  accuracy check on fresh sensor-report runs.

The command (``scripts/tune_filter.py``) parses the arguments and prints.
"""

from __future__ import annotations

from pushbench.baselines.filter_tuning.check import (
    CALIBRATED_IMU,
    CHECK_RUNS,
    CHECK_UNITS,
    HAND_PICKED,
    accuracy_check,
    detection_figures,
)
from pushbench.baselines.filter_tuning.data import (
    GROUPS,
    MAX_ANGLE_RAD,
    MAX_LAG_STEPS,
    PUSH_SUITE,
    PUSH_WINDOW_S,
    SKIP_S,
    UNDISTURBED_SUITE,
    Episode,
    Measured,
    digitise,
    load_episodes,
    record,
    record_episode,
    save_episodes,
    select_jobs,
)
from pushbench.baselines.filter_tuning.linear import (
    BIAS_LOG_BOUNDS,
    FILTERS,
    LOG_BOUNDS,
    Outputs,
    Score,
    bias_dare_gain,
    dare_gain,
    gain,
    integer_filter,
    integer_outputs,
    lag_ms,
    linear_filter,
    linear_outputs,
    neutral_settle_s,
    optimise,
    score,
    score_outputs,
    transfer_functions,
)

__all__ = [
    "BIAS_LOG_BOUNDS",
    "CALIBRATED_IMU",
    "CHECK_RUNS",
    "CHECK_UNITS",
    "FILTERS",
    "GROUPS",
    "HAND_PICKED",
    "LOG_BOUNDS",
    "MAX_ANGLE_RAD",
    "MAX_LAG_STEPS",
    "PUSH_SUITE",
    "PUSH_WINDOW_S",
    "SKIP_S",
    "UNDISTURBED_SUITE",
    "Episode",
    "Measured",
    "Outputs",
    "Score",
    "accuracy_check",
    "bias_dare_gain",
    "dare_gain",
    "detection_figures",
    "digitise",
    "gain",
    "integer_filter",
    "integer_outputs",
    "lag_ms",
    "linear_filter",
    "linear_outputs",
    "load_episodes",
    "neutral_settle_s",
    "optimise",
    "record",
    "record_episode",
    "save_episodes",
    "score",
    "score_outputs",
    "select_jobs",
    "transfer_functions",
]
