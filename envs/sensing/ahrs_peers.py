"""The float AHRS filters a robot team would compare the integer filters with (``ahrs`` package).

Mahony's (a PI complementary filter on SO(3): ``k_P`` pulls the estimate to the accelerometer,
``k_I`` integrates the same error into a gyro-bias estimate), Madgwick's (gradient descent,
step ``gain``) and the plain complementary filter (``gain`` the gyro's weight), each fed the
same raw counts as the integer filters, decoded with the calibration the robot believes,
at the same period and from the same start (upright, angle 0). ``ahrs`` is an optional
dependency (``pip install "pushbench[ahrs]"``); :func:`ahrs_angles` says so if it is missing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushbench.envs.sensing.imu_calibration import ImuCalibration
from pushbench.envs.sensing.kalman_gain import DEFAULT_DT

__all__ = [
    "AHRS_FILTERS",
    "PEER_GAINS",
    "ahrs_angles",
    "ahrs_available",
    "counts_to_si",
    "peer_angles",
    "quaternion_roll_pitch",
]

# The filters and the gains each takes (keyword names of the ahrs classes).
AHRS_FILTERS: dict[str, tuple[str, ...]] = {
    "mahony": ("k_P", "k_I"),
    "madgwick": ("gain",),
    "complementary": ("gain",),
}

# Each peer at its best gains on training seeds' sensor-report runs (default IMU units;
# walking at 0.1 and 0.2 m/s and standing 60 s, kicking 20 s, every run weighted alike; the
# grid and its figures are in docs/tuning.md).
PEER_GAINS: dict[str, dict[str, float]] = {
    "mahony": {"k_P": 0.5, "k_I": 1.0},
    "madgwick": {"gain": 0.3},
    "complementary": {"gain": 0.99},
}


def ahrs_available() -> bool:
    """Whether the optional ``ahrs`` package is installed."""
    try:
        import ahrs  # noqa: F401
    except ImportError:
        return False
    return True


def peer_angles(
    calibration: ImuCalibration, acc_counts: NDArray[Any], gyro_counts: NDArray[Any]
) -> dict[str, NDArray[np.float64]]:
    """Roll and pitch (T, 2) of every peer at :data:`PEER_GAINS` over one unit's counts."""
    return {
        f"{name} (ahrs, {', '.join(f'{k}={v:g}' for k, v in gains.items())})": ahrs_angles(
            name, calibration, acc_counts, gyro_counts, **gains
        )
        for name, gains in PEER_GAINS.items()
    }


def counts_to_si(
    calibration: ImuCalibration, acc_counts: NDArray[Any], gyro_counts: NDArray[Any]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(T, 3) counts → specific force (m/s²) and body rate (rad/s), believed calibration."""
    acc = np.asarray(acc_counts, dtype=np.float64) - calibration.acc_zero
    gyro = np.asarray(gyro_counts, dtype=np.float64) - calibration.gyro_zero
    return acc / calibration.acc_counts_per_mps2, gyro / calibration.gyro_counts_per_radps


def quaternion_roll_pitch(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, 4) unit quaternions (w, x, y, z) → (T, 2) roll and pitch (rad), ZYX Euler angles."""
    w, x, y, z = q.T
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return np.stack([roll, pitch], axis=1)


def ahrs_angles(
    name: str,
    calibration: ImuCalibration,
    acc_counts: NDArray[Any],
    gyro_counts: NDArray[Any],
    dt: float = DEFAULT_DT,
    **gains: float,
) -> NDArray[np.float64]:
    """Roll and pitch (T, 2, rad) of the ``ahrs`` filter ``name`` over one unit's counts."""
    if name not in AHRS_FILTERS:
        raise ValueError(f"name={name!r} is not one of the allowed filters {tuple(AHRS_FILTERS)}")
    unknown = set(gains) - set(AHRS_FILTERS[name])
    if unknown:
        raise ValueError(
            f"gains {sorted(unknown)} do not apply to {name!r}; it takes {AHRS_FILTERS[name]}"
        )
    try:
        from ahrs.filters import Complementary, Madgwick, Mahony
    except ImportError:  # pragma: no cover - depends on the install
        raise ImportError(
            "the AHRS peers need the optional dependency ahrs: pip install 'pushbench[ahrs]'"
        ) from None
    acc, gyro = counts_to_si(calibration, acc_counts, gyro_counts)
    cls = {"mahony": Mahony, "madgwick": Madgwick, "complementary": Complementary}[name]
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    est = cls(gyr=gyro, acc=acc, frequency=1.0 / dt, q0=q0, **gains)
    return quaternion_roll_pitch(np.asarray(est.Q, dtype=np.float64))
