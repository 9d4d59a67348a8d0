"""IMU model: MuJoCo sensor values → integer ADC counts, plus attitude ground truth.

The paper's robot (Radkhah et al., CLAWAR 2010, §2) reads a two-axis gyroscope and a
two-axis accelerometer at the trunk through a 10-bit ADC every δt = 10 ms and runs an
*integer* Kalman filter on the raw counts. To reproduce that pipeline the benchmark cannot
hand the filter MuJoCo's exact floats: it needs the counts a real board would produce, with
the defects the paper's filter and classifier exist to survive (gyro drift, accelerometer
miscalibration as in Fig. 3, noise, saturation, quantization, dropped samples).

Sensor convention (shared with ``envs/sensing/imu_calibration.py``, which the filters decode with)::

    count = round(zero + sensitivity * ((1 + scale_error) * value + offset + bias + noise))

saturated to ``[0, adc_max]``, returned as int32. ``value`` is MuJoCo's ``accelerometer``
(specific force in the site frame, (0, 0, +g) at rest upright) — by default its mean over the
sample period, as a board that averages its oversampled ADC reports it
(:meth:`MujocoImuReader.read_period_mean`, ``ImuParams.acc_period_mean``) — or ``gyro`` (body
rates in the site frame). With the ZYX (yaw-pitch-roll) convention used by
:func:`attitude_ground_truth`, a static tilt gives ``f_x = -g sin(pitch)`` and
``f_y = g cos(pitch) sin(roll)`` (so ``f_y = g sin(roll)`` for a pure roll), which is the
paper's ``Φ_x = arcsin(g_y / g)``, ``Φ_y = arcsin(g_x / g)`` up to the sign of the pitch axis.

Faults (kinds named in ``envs/sensing/fault_kinds.py``, scheduled by the disturbance manager):
:meth:`ImuModel.set_fault` switches on an accelerometer offset, extra gyro bias, a noise factor
or sample dropout mid-episode and :meth:`ImuModel.clear_fault` switches it off. They change
only the arithmetic on the draws, never the number of draws, so a faulty run and a healthy run
share their noise.

Randomness: every draw comes from the ``numpy.random.Generator`` handed to
:class:`ImuModel`, in a fixed order and a fixed number per sample regardless of which
effects are enabled, so the same seed gives the same counts bit for bit and a faulty and a
healthy sensor built from the same seed see the same noise (common random numbers).

Split into one module per concept, all re-exported here (the public names stay importable
from this module): :mod:`~pushbench.envs.sensing.imu_params` (:class:`ImuParams`, the
board's configuration), :mod:`~pushbench.envs.sensing.imu_model` (:class:`ImuModel`, the
digitising, and its samples), :mod:`~pushbench.envs.sensing.imu_rows` (:class:`ImuRows`,
:func:`sample_units`: many units as arrays), :mod:`~pushbench.envs.sensing.imu_reader`
(:class:`MujocoImuReader`) and :mod:`~pushbench.envs.sensing.attitude_truth` (the ground
truth).
"""

from __future__ import annotations

from pushbench.envs.sensing.attitude_truth import (
    attitude_from_site,
    attitude_ground_truth,
    euler_rates,
)
from pushbench.envs.sensing.imu_model import FAULT_KINDS, ImuModel, ImuSample, ImuSequence
from pushbench.envs.sensing.imu_params import ImuParams
from pushbench.envs.sensing.imu_params import Vec3 as Vec3
from pushbench.envs.sensing.imu_reader import MujocoImuReader
from pushbench.envs.sensing.imu_rows import ImuRows, sample_units

__all__ = [
    "FAULT_KINDS",
    "ImuModel",
    "ImuParams",
    "ImuRows",
    "ImuSample",
    "ImuSequence",
    "MujocoImuReader",
    "attitude_from_site",
    "attitude_ground_truth",
    "euler_rates",
    "sample_units",
]
