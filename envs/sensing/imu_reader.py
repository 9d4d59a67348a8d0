"""Reading a compiled MuJoCo model's IMU sensors (:class:`MujocoImuReader`).

The accelerometer and gyro of one site, instantaneous or (the accelerometer) averaged over
the sample period.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["MujocoImuReader"]


class MujocoImuReader:
    """Reads one accelerometer and one gyro sensor of a compiled MuJoCo model.

    Addresses are resolved once, so :meth:`read` is two slices (it runs every 10 ms step).
    Names come from the robot spec, never from here, so any MJCF humanoid plugs in.
    Note that MuJoCo's own sensor ``noise`` attribute is ignored by the simulator and a
    sensor ``cutoff`` clips the value before this model sees it; leave both unset and let
    :class:`ImuParams` own noise and saturation.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        accelerometer: str,
        gyro: str,
        site: str | None = None,
    ) -> None:
        self._acc_adr = self._resolve(model, accelerometer, mujoco.mjtSensor.mjSENS_ACCELEROMETER)
        self._gyro_adr = self._resolve(model, gyro, mujoco.mjtSensor.mjSENS_GYRO)
        acc_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, accelerometer)
        gyro_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, gyro)
        acc_site = int(model.sensor_objid[acc_id])
        gyro_site = int(model.sensor_objid[gyro_id])
        if site is None:
            site_id = acc_site
        else:
            site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
            if site_id < 0:
                names = _names(model, mujoco.mjtObj.mjOBJ_SITE, model.nsite)
                raise ValueError(f"site {site!r} not in the model; available sites: {names}")
        # The filter's accelerometer/gyro relations hold in one frame only.
        if acc_site != site_id or gyro_site != site_id:
            site_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, site_id)
            raise ValueError(
                f"accelerometer {accelerometer!r} and gyro {gyro!r} must both sit on site "
                f"{site_name!r}; they are on "
                f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, acc_site)!r} and "
                f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, gyro_site)!r}"
            )
        self.site_id: int = int(site_id)
        self.site_name: str = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, site_id)
        self._model = model
        self._gravity: tuple[float, float, float] = tuple(model.opt.gravity.tolist())
        self._vel6 = np.empty(6)
        # (site velocity (3), row-major orientation (9)) opening the averaging window, as
        # Python floats: the period mean runs every 10 ms on 3-vectors, where numpy's
        # per-call cost is most of the time.
        self._window_start: tuple[list[float], list[float]] | None = None

    @classmethod
    def from_spec(cls, model: mujoco.MjModel, spec: Any) -> MujocoImuReader:
        """Reader for a robot spec with ``accelerometer``, ``gyro`` and ``imu_site`` names."""
        return cls(model, accelerometer=spec.accelerometer, gyro=spec.gyro, site=spec.imu_site)

    @staticmethod
    def _resolve(model: mujoco.MjModel, name: str, kind: mujoco.mjtSensor) -> int:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        same_kind = [
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, i)
            for i in range(model.nsensor)
            if model.sensor_type[i] == kind
        ]
        if sid < 0:
            raise ValueError(
                f"sensor {name!r} not in the model; available {kind.name} sensors: {same_kind}; "
                f"all sensors: {_names(model, mujoco.mjtObj.mjOBJ_SENSOR, model.nsensor)}"
            )
        if model.sensor_type[sid] != kind:
            actual = mujoco.mjtSensor(int(model.sensor_type[sid])).name
            raise ValueError(
                f"sensor {name!r} is {actual}, expected {kind.name}; "
                f"available {kind.name} sensors: {same_kind}"
            )
        if model.sensor_objtype[sid] != mujoco.mjtObj.mjOBJ_SITE or model.sensor_dim[sid] != 3:
            raise ValueError(f"sensor {name!r} must be a 3-axis sensor attached to a site")
        return int(model.sensor_adr[sid])

    def _site_state(self, data: mujoco.MjData) -> tuple[list[float], list[float]]:
        """World linear velocity of the site and its orientation (row-major 9), as floats;
        after ``mj_step`` both describe the start of the last substep, like the sensors, so
        successive windows are exactly one control period long."""
        mujoco.mj_objectVelocity(
            self._model, data, mujoco.mjtObj.mjOBJ_SITE, self.site_id, self._vel6, 0
        )
        return self._vel6[3:].tolist(), data.site_xmat[self.site_id].tolist()

    @property
    def window_start(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """(site velocity (3,), orientation (3, 3)) opening the current averaging window, or
        None."""
        if self._window_start is None:
            return None
        v, r = self._window_start
        return np.array(v), np.array(r).reshape(3, 3)

    @property
    def gyro_adr(self) -> int:
        """Address of the gyro's three values in ``data.sensordata``."""
        return self._gyro_adr

    def start_period(self, data: mujoco.MjData) -> None:
        """Open the first averaging window of :meth:`read_period_mean` (call after reset)."""
        self._window_start = self._site_state(data)

    def read_period_mean(
        self, data: mujoco.MjData, period: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(specific force averaged over the last ``period`` s, gyro now), site frame.

        A board that oversamples its ADC and averages (or an integrating sensor) reports the
        *mean* specific force of the sample period, not its value at one instant. MuJoCo's
        ``accelerometer`` is instantaneous: a foot impact spread over one 2 ms substep reads
        as several g in that substep and nothing in the next, so sampling it once per 10 ms
        keeps or misses the impact by chance of phase — and the gait's phase is locked to
        the control step, so the misses do not average out: on the walking kid-size robot the
        instantaneous reading's accelerometer pitch is +0.5° off the truth on average, the
        period mean −0.17° (the part that is physics: trunk acceleration correlated with
        tilt). The mean world acceleration over the window is exactly the change of the
        site's velocity divided by the period; it is rotated into the site frame with the
        mean of the window's start and end orientations (the trunk turns ≲ 1° in 10 ms).
        The gyro is MuJoCo's instantaneous reading (its period mean differs by < 0.01 °/s on
        average while walking). Call :meth:`start_period` at reset, then this once per
        control period.
        """
        acc, gyro = self.read_period_mean_values(data, period)
        return np.array(acc), np.array(gyro)

    def read_period_mean_values(
        self, data: mujoco.MjData, period: float
    ) -> tuple[list[float], list[float]]:
        """:meth:`read_period_mean` as Python floats (the env's every-10-ms path).

        The rotation ``acc = (0.5 (R0 + R1))^T f`` is written out term by term, each sum
        from left to right (what numpy's 3x3 matmul computes; no fused multiply-add), so
        :class:`~pushbench.envs.vector_env.PushVectorEnv`'s array version, written the same
        way, gives the same bits on every machine."""
        if self._window_start is None:
            raise ValueError("read_period_mean needs start_period(data) after each reset")
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise ValueError(f"period={period!r} must be a finite number of seconds > 0")
        v0, r0 = self._window_start
        v1, r1 = self._window_start = self._site_state(data)
        g = self._gravity
        f0 = (v1[0] - v0[0]) / period - g[0]
        f1 = (v1[1] - v0[1]) / period - g[1]
        f2 = (v1[2] - v0[2]) / period - g[2]
        m = [0.5 * (a + b) for a, b in zip(r0, r1, strict=True)]  # row-major 0.5 (R0 + R1)
        acc = [m[i] * f0 + m[3 + i] * f1 + m[6 + i] * f2 for i in range(3)]
        a = self._gyro_adr
        return acc, data.sensordata[a : a + 3].tolist()

    def read(self, data: mujoco.MjData) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(specific force m/s², body rates rad/s), both in the site frame, as copies.

        Copies, because ``data.sensordata`` is overwritten by the next step. After
        ``mj_step`` (Euler or implicit integrator) the values belong to the state at the
        *start* of that step, as do
        ``site_xmat`` and ``cvel``, so :func:`attitude_ground_truth` on the same ``data``
        describes the same instant.
        """
        sd = data.sensordata
        a, g = self._acc_adr, self._gyro_adr
        return sd[a : a + 3].copy(), sd[g : g + 3].copy()


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, n: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or f"<unnamed {i}>" for i in range(n)]
