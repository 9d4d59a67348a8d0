"""The checks of ``pushbench tune-filter`` beyond its objective: the default classifier's
detection on the recorded training episodes, and the held-out accuracy check (the integer
filter on fresh sensor-report runs, not used for tuning).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from pushbench.baselines.filter_tuning.data import Episode
from pushbench.baselines.filter_tuning.linear import Outputs, integer_filter
from pushbench.envs.sensing.imu import ImuParams
from pushbench.envs.sensing.kalman_gain import DEFAULT_DT


# ----------------------------------------------------------------------------- detection
def detection_figures(episodes: Sequence[Episode], outputs: Outputs) -> dict[str, float]:
    """The default classifier (paper §3) on filter outputs of the recorded training episodes,
    scored by ``tune-classifier``'s own rule: share of falls detected, median lead, false
    alarms per minute of undisturbed motion. The recording is open loop, so every filter
    sees the same falls; this tells whether the classifier's bounds still fit a new filter
    without looking at any evaluation suite."""
    from pushbench.baselines import detection_rollouts as tc
    from pushbench.baselines.classifier import ClassifierParams, InstabilityClassifier

    lengths = np.array([len(e.t) for e in episodes])
    stop = np.cumsum(lengths)
    data = tc.Data(
        obs=np.concatenate([np.hstack([a, r]) for a, r in outputs]),
        t=np.concatenate([e.t for e in episodes]),
        start=stop - lengths,
        stop=stop,
        undisturbed=np.array([e.group != "push" for e in episodes]),
        fall_time=np.array([e.fall_time for e in episodes]),
        pushes=[list(e.pushes) for e in episodes],
        ids=[e.id for e in episodes],
        motions=[e.group for e in episodes],
    )
    return tc.check_with_detector(
        lambda: InstabilityClassifier(ClassifierParams(), DEFAULT_DT), data, tc.windows(data)
    )


# ----------------------------------------------------------------------------- held-out check
CALIBRATED_IMU = ImuParams(
    acc_offset_error_std_mps2=0.0,
    acc_scale_error_std=0.0,
    gyro_bias_std_radps=0.0,
    gyro_scale_error_std=0.0,
)
CHECK_UNITS: tuple[tuple[str, ImuParams], ...] = (
    ("default IMU", ImuParams()),
    ("calibrated IMU", CALIBRATED_IMU),
    ("calibrated IMU, instantaneous acc", replace(CALIBRATED_IMU, acc_period_mean=False)),
)
# The defaults before this tuning existed (hand-picked), for the before/after figures.
HAND_PICKED: tuple[NDArray[np.float64], NDArray[np.float64]] = (
    np.diag([1.0e-5, 4.0e-2]),
    np.diag([2.5e-2, 4.0e-4]),
)
CHECK_RUNS: tuple[tuple[str, str, tuple[float, float, float]], ...] = (
    ("walk 0.1 m/s", "walk", (0.1, 0.0, 0.0)),
    ("walk 0.2 m/s", "walk", (0.2, 0.0, 0.0)),
    ("stand", "stand", (0.0, 0.0, 0.0)),
    ("kick", "kick", (0.0, 0.0, 0.0)),
)


def accuracy_check(
    candidates: dict[str, tuple[NDArray, NDArray]],
    seeds: Sequence[int],
    duration: float,
    skip_s: float = 2.0,
) -> list[dict]:
    """Not used for tuning: the integer filter (env's form) on fresh simulations (``seeds``,
    the sensor report's recording) read by the units of :data:`CHECK_UNITS` (calibrated:
    per-unit calibration residuals off, noise and drift on). Per row (run, seed, unit,
    candidate Q/R): RMSE of roll and pitch together and mean error per axis over
    ``t >= skip_s``, and the RMSE once the unit's accelerometer offset angle — a tilt no
    filter can tell from a real one — is taken off the error."""
    from pushbench.envs.sensing.recording import record as record_run

    cal = ImuParams().nominal_calibration()
    names, params = zip(*CHECK_UNITS, strict=True)
    rows = []
    for label, motion, command in CHECK_RUNS:
        for seed in seeds:
            rec = record_run(duration, seed, motion, command, units=params)
            keep = rec.t >= skip_s
            for unit_name, unit in zip(names, rec.units, strict=True):
                off = unit.acc_offset_mps2
                offset_deg = np.degrees([math.asin(off[1] / cal.g), -math.asin(off[0] / cal.g)])
                for name, (Q, R) in candidates.items():
                    f = integer_filter(cal, Q, R)
                    angle = np.array(
                        [
                            f.update_one(a, w)[0]
                            for a, w in zip(unit.acc.tolist(), unit.gyro.tolist(), strict=True)
                        ]
                    )
                    e = np.degrees(angle - rec.truth[:, :2])[keep]
                    rows.append(
                        {
                            "run": label,
                            "seed": seed,
                            "unit": unit_name,
                            "filter": name,
                            "rmse": float(np.sqrt(np.mean(e**2))),
                            "rmse_no_offset": float(np.sqrt(np.mean((e - offset_deg) ** 2))),
                            "mean": e.mean(axis=0).tolist(),
                            "fell": rec.fell is not None,
                        }
                    )
    return rows
