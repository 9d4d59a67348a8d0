"""The detection track's scoring rule under the evaluation package's name.

A re-export, the same objects: the rule lives in :mod:`pushbench.baselines.detection_scoring`,
a leaf module, so that the tuning code and the learned detector score with it without
importing this package (whose ``__init__`` loads the runner and the policies).
"""

from pushbench.baselines.detection_scoring import (
    Windows,
    alarm_window,
    counts_for_false_alarms,
    onset_counts,
    previous_scores,
    threshold_sweep,
    windows,
)

__all__ = [
    "Windows",
    "alarm_window",
    "counts_for_false_alarms",
    "onset_counts",
    "previous_scores",
    "threshold_sweep",
    "windows",
]
