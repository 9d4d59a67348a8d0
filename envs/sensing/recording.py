"""Recorded IMU runs: the simulated robot read by one or more IMU units, with MuJoCo's truth.

:func:`record` simulates an open-loop motion on :class:`~pushbench.envs.robot.simulation.
HumanoidSim` and digitises the MuJoCo accelerometer and gyro with one
:class:`~pushbench.envs.sensing.imu.ImuModel` per unit every control step, beside
:func:`~pushbench.envs.sensing.imu.attitude_ground_truth`; :func:`run_estimator` and
:func:`run_all` feed a unit's counts to the attitude estimators of :data:`ESTIMATORS`
(decoding with the believed calibration), sample by sample, each from angle 0 and rate 0.
``pushbench sensor-report``, ``plot-fig2`` and ``tune-filter``'s check read the same runs.

Sample ``k`` is read after control step ``k + 1``; MuJoCo's sensors, ``site_xmat`` and the
site velocity then all describe the state at the start of the last physics substep, so
counts and truth belong to the same instant (see ``MujocoImuReader.read``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robots.kidsize import ROBOT as KIDSIZE
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter
from pushbench.envs.sensing.fixed_point_filter import FilterOutput, FixedPointKalmanFilter
from pushbench.envs.sensing.imu import ImuModel, ImuParams, MujocoImuReader, attitude_ground_truth
from pushbench.envs.sensing.imu_calibration import ImuCalibration
from pushbench.envs.sensing.reference_filters import (
    AccelerometerEstimator,
    FloatKalmanFilter,
    GyroIntegrator,
)

WALK_COMMAND = (0.1, 0.0, 0.0)
"""The walking command of the sensor report and of Fig. 2."""
AXES = ("roll", "pitch")

Estimator = Callable[[ImuCalibration], object]
INTEGER_PAPER = "integer, gain=paper"
INTEGER_INT = "integer, gain=integer"
FLOAT = "float64, exact arcsin"
ACC_ONLY = "accelerometer only"
GYRO_ONLY = "gyro only"
BIAS_PAPER = "integer with gyro bias, gain=paper"
BIAS_INT = "integer with gyro bias, gain=integer"
INTEGER_FILTERS = (INTEGER_PAPER, INTEGER_INT)
BIAS_FILTERS = (BIAS_PAPER, BIAS_INT)
ESTIMATORS: dict[str, Estimator] = {
    INTEGER_PAPER: lambda cal: FixedPointKalmanFilter(1, cal, gain="paper"),
    INTEGER_INT: lambda cal: FixedPointKalmanFilter(1, cal, gain="integer"),
    BIAS_PAPER: lambda cal: FixedPointBiasKalmanFilter(1, cal, gain="paper"),
    BIAS_INT: lambda cal: FixedPointBiasKalmanFilter(1, cal, gain="integer"),
    FLOAT: lambda cal: FloatKalmanFilter(1, cal),
    ACC_ONLY: lambda cal: AccelerometerEstimator(1, cal),
    GYRO_ONLY: lambda cal: GyroIntegrator(1, cal),
}


@dataclass(frozen=True)
class UnitCounts:
    """Counts of one simulated IMU unit (T, 3) int32, and its realised errors at reset."""

    acc: NDArray[np.int32]
    gyro: NDArray[np.int32]
    acc_offset_mps2: NDArray[np.float64]
    gyro_bias_radps: NDArray[np.float64]


@dataclass(frozen=True)
class Recording:
    """One simulated run: sample times, ground truth (T, 4) and the counts of each unit."""

    t: NDArray[np.float64]
    truth: NDArray[np.float64]  # roll, pitch (rad), roll rate, pitch rate (rad/s)
    truth_at_reset: tuple[float, float, float, float]
    units: list[UnitCounts]
    fell: tuple[float, str] | None


def record(
    duration: float,
    seed: int,
    motion: str,
    command: tuple[float, float, float] = (0.0, 0.0, 0.0),
    units: Sequence[ImuParams] = (ImuParams(),),
    stop_on_fall: bool = True,
) -> Recording:
    """Simulate ``duration`` s and digitise the sensors with one ImuModel per ``units`` entry.

    Every unit gets ``np.random.default_rng(seed)``: units that differ only by a fault see the
    same noise (common random numbers), so their difference is the fault alone. The physics
    (reset noise) uses a separate stream, ``default_rng([seed, 1])``; motions are open loop,
    so the trajectory does not depend on the IMU.
    """
    sim = HumanoidSim(KIDSIZE)
    sim.reset(np.random.default_rng([seed, 1]), motion=motion, command=command)
    reader = MujocoImuReader.from_spec(sim.model, sim.spec)
    reader.start_period(sim.data)
    imus = [ImuModel(p, np.random.default_rng(seed)) for p in units]
    realised = [(imu.acc_offset_error_mps2, imu.gyro_bias_radps) for imu in imus]
    truth0 = attitude_ground_truth(sim.model, sim.data, reader.site_id)
    n = round(duration / sim.control_dt)
    t = np.zeros(n)
    truth = np.zeros((n, 4))
    acc = np.zeros((len(imus), n, 3), dtype=np.int32)
    gyro = np.zeros((len(imus), n, 3), dtype=np.int32)
    substep = float(sim.model.opt.timestep)
    fell = None
    k = 0
    for k in range(n):
        sim.step()
        # Each unit reads as its board does (period mean or instantaneous accelerometer).
        a_mean, g_si = reader.read_period_mean(sim.data, sim.control_dt)
        a_now, _ = reader.read(sim.data)
        for j, imu in enumerate(imus):
            sample = imu.sample(a_mean if imu.params.acc_period_mean else a_now, g_si)
            acc[j, k], gyro[j, k] = sample.acc_counts, sample.gyro_counts
        truth[k] = attitude_ground_truth(sim.model, sim.data, reader.site_id)
        t[k] = sim.time - substep  # the instant the sensors describe
        cause = sim.fall_cause()
        if cause and fell is None:
            fell = (sim.time, cause)
            if stop_on_fall:
                break
    end = k + 1
    return Recording(
        t=t[:end],
        truth=truth[:end],
        truth_at_reset=truth0,
        units=[
            UnitCounts(acc[j, :end], gyro[j, :end], off, bias)
            for j, (off, bias) in enumerate(realised)
        ],
        fell=fell,
    )


def run_estimator(
    make: Estimator, calibration: ImuCalibration, unit: UnitCounts
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Angles and rates (T, 2) of one estimator fed a unit's counts sample by sample."""
    est = make(calibration)
    update: Callable[[NDArray[np.int32], NDArray[np.int32]], FilterOutput] = est.update  # type: ignore[attr-defined]
    angle = np.empty((len(unit.acc), 2))
    rate = np.empty((len(unit.acc), 2))
    for k in range(len(unit.acc)):
        out = update(unit.acc[k : k + 1], unit.gyro[k : k + 1])
        angle[k], rate[k] = out.angle[0], out.rate[0]
    return angle, rate


def run_all(
    rec: Recording, unit: int = 0, calibration: ImuCalibration | None = None
) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Every estimator of :data:`ESTIMATORS` on the same counts (believed calibration)."""
    cal = calibration or ImuParams().nominal_calibration()
    return {name: run_estimator(make, cal, rec.units[unit]) for name, make in ESTIMATORS.items()}


__all__ = [
    "ACC_ONLY",
    "AXES",
    "BIAS_FILTERS",
    "BIAS_INT",
    "BIAS_PAPER",
    "ESTIMATORS",
    "FLOAT",
    "GYRO_ONLY",
    "INTEGER_FILTERS",
    "INTEGER_INT",
    "INTEGER_PAPER",
    "WALK_COMMAND",
    "Estimator",
    "Recording",
    "UnitCounts",
    "record",
    "run_all",
    "run_estimator",
]
