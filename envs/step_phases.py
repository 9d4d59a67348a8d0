"""One control period of a :class:`~pushbench.envs.push_env.PushRecoveryEnv`, in phases: the
one step path of the single env and of the native vector env.

``PushRecoveryEnv.step`` is ``phases.begin``, ``phases.physics`` and ``phases.end`` of its
:class:`StepPhases` (``env.phases``). The native vector env (``envs/vector_env.py``) calls the
same objects per robot and batches only what lies between them: the physics over threads,
the leg IK (between :meth:`StepPhases.request` and :meth:`StepPhases.set_ctrl`), the IMU
readout and the integer filter (around :meth:`SensorChain.delayed` and
:meth:`SensorChain.set_estimate`), and the assembly of observations and infos as arrays
(from :meth:`StepPhases.outcome`, :meth:`StepPhases.observation_head` and
:meth:`StepPhases.joint_state`). Every number either env returns comes out of these
methods, so the two agree bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from pushbench.envs import validation
from pushbench.envs.disturbances.manager import DisturbanceManager
from pushbench.envs.domain_randomization import LatencyBuffer
from pushbench.envs.rewards import REWARD_TERMS, RewardWeights, reward_terms
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robot.spec import RobotSpec
from pushbench.envs.robot.step_controller import StepController
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter
from pushbench.envs.sensing.fixed_point_filter import AttitudeFilter, FixedPointKalmanFilter
from pushbench.envs.sensing.imu import (
    ImuModel,
    ImuParams,
    ImuSample,
    MujocoImuReader,
    attitude_from_site,
)
from pushbench.envs.sensing.reference_filters import AccelerometerEstimator, FloatKalmanFilter

INTEGER_FILTERS = ("fixed_point", "fixed_point_bias")  # the filters that offer update_one
RESTING_ACC = np.array([0.0, 0.0, 9.81])  # what a diverged step feeds the sensor
_DIVERGENCE_WARNINGS = [
    int(mujoco.mjtWarning.mjWARN_BADQACC),
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
]

Outcome = tuple[bool, list[dict[str, Any]], tuple[float, float, float, float, float]]


class SensorChain:
    """A robot's IMU chain as the env runs it each control period: the MuJoCo readout
    (``reader``: the period-mean accelerometer or an instantaneous one, as ``params`` says),
    the board (``board``: noise, ADC counts, faults), the sensor latency (``delay``, None:
    none) and the onboard filter (``filter``, ``filter_name`` one of ``IMU_FILTERS``), whose
    estimate the step controller reads (``attitude``, ``rate``: never ground truth).

    The native vector env reads the readouts of all robots and runs the integer filters
    as arrays; it calls :meth:`delayed` and :meth:`set_estimate` of each robot's chain
    around them, and takes each chain's ``filter.raw_state`` and ``reader.window_start``
    over at reset.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        robot: RobotSpec,
        params: ImuParams,
        filter_name: str,
        period: float,
    ) -> None:
        self.data = data
        self.params = params
        self.filter_name = filter_name
        self.period = period  # s: the averaging window of the period-mean accelerometer
        self.imu_site: int = model.site(robot.imu_site).id  # ground truth is read here
        self.reader = MujocoImuReader.from_spec(model, robot)
        with validation.argument("imu_params"):  # the filters' own limits on the ADC range
            self.calibration = params.nominal_calibration()  # what the filter believes
            self.board = ImuModel(params, np.random.default_rng(0))
            self.filter = self.make_filter()
        self.delay: LatencyBuffer | None = None
        self.attitude: tuple[float, float] = (0.0, 0.0)  # the filter's roll, pitch (rad)
        self.rate: tuple[float, float] = (0.0, 0.0)  # and its roll, pitch rates (rad/s)

    def make_filter(self) -> AttitudeFilter:
        """A fresh filter of ``filter_name`` (one robot) on the nominal calibration."""
        cal = self.calibration
        if self.filter_name == "fixed_point":
            return FixedPointKalmanFilter(1, calibration=cal, dt=CONTROL_DT)
        if self.filter_name == "fixed_point_bias":
            return FixedPointBiasKalmanFilter(1, calibration=cal, dt=CONTROL_DT)
        if self.filter_name == "float":
            return FloatKalmanFilter(1, calibration=cal, dt=CONTROL_DT)
        return AccelerometerEstimator(1, calibration=cal, dt=CONTROL_DT, rate_source="gyro")

    def start(self, rng: np.random.Generator) -> None:
        """An episode's start: the board's noise stream from ``rng``, the averaging window
        from the robot's reset state."""
        self.board.reset(rng)
        self.reader.start_period(self.data)

    def restart_filter(self, sensor_latency: int) -> None:
        """An episode's fresh filter and sensor latency (control periods, 0: none)."""
        self.filter = self.make_filter()
        self.delay = LatencyBuffer(sensor_latency, None) if sensor_latency else None

    def read(self) -> tuple[list[float], list[float]]:
        """The sensor values the board digitises this step (period mean or instantaneous),
        as Python floats."""
        if self.params.acc_period_mean:
            return self.reader.read_period_mean_values(self.data, self.period)
        acc, gyro = self.reader.read(self.data)
        return acc.tolist(), gyro.tolist()

    def sense(self, diverged: bool = False) -> dict[str, Any]:
        """IMU sample (counts), the filter's estimate and MuJoCo's ground truth, this step."""
        if diverged:  # NaN physics: the step reports it; feed the sensor a resting reading
            acc_si, gyro_si = RESTING_ACC.tolist(), [0.0, 0.0, 0.0]
        else:
            acc_si, gyro_si = self.read()
        sample = self.delayed(self.board.sample_values(acc_si + gyro_si))
        if self.filter_name in INTEGER_FILTERS:
            angle, rate = self.filter.update_one(
                sample.acc_counts.tolist(), sample.gyro_counts.tolist()
            )
        else:
            est = self.filter.update(sample.acc_counts[None, :], sample.gyro_counts[None, :])
            angle, rate = est.angle[0].tolist(), est.rate[0].tolist()
        self.set_estimate(angle, rate)
        truth = self.truth(gyro_si)
        return {"imu": sample, "angle": angle, "rate": rate, "truth": truth}

    def delayed(self, sample: ImuSample) -> ImuSample:
        """``sample`` through the sensor latency (itself without one)."""
        if self.delay is not None:
            sample = self.delay.push(sample) or sample
        return sample

    def set_estimate(self, angle: Sequence[float], rate: Sequence[float]) -> None:
        """The filter's output this step: what the step controller reads next period."""
        self.attitude = (angle[0], angle[1])
        self.rate = (rate[0], rate[1])

    def truth(self, gyro_si: Sequence[float]) -> tuple[float, float, float, float]:
        """Ground-truth (roll, pitch, roll rate, pitch rate) at the IMU site; ``gyro_si`` the
        noise-free gyro reading of this step."""
        return attitude_from_site(self.data.site_xmat[self.imu_site], gyro_si)


class StepPhases:
    """A :class:`~pushbench.envs.push_env.PushRecoveryEnv`'s control period in phases, and
    the per-episode state they carry (``fallen``, ``fall_time``, ``fall_cause``, the action
    latency ``action_delay``, the ``sensors``' estimate).

    ``step(action)`` is :meth:`begin`, :meth:`physics`, :meth:`end`; :meth:`begin` is
    :meth:`request`, ``steps.ctrl`` and :meth:`set_ctrl`, and :meth:`end` is
    ``sensors.sense``, :meth:`outcome` (fall check, events, reward terms),
    :meth:`observation` and :meth:`info`. ``action`` is always the checked action as
    Python floats.
    """

    def __init__(
        self,
        sim: HumanoidSim,
        steps: StepController,
        disturbances: DisturbanceManager,
        sensors: SensorChain,
        *,
        action_mode: str,
        obs_mode: str,
        residual_scale: float,
        weights: RewardWeights,
        joint_ids: Sequence[int],
        obs_size: int,
    ) -> None:
        self.sim, self.model, self.data = sim, sim.model, sim.data
        self.steps = steps
        self.disturbances = disturbances
        self.sensors = sensors
        self.action_mode = action_mode
        self.obs_mode = obs_mode
        self.residual_scale = residual_scale
        self.weights = weights
        self.qpos_adr = self.model.jnt_qposadr[joint_ids]  # the proprio joints' addresses
        self.dof_adr = self.model.jnt_dofadr[joint_ids]
        self.obs_size = obs_size
        self.action_delay = LatencyBuffer(0, np.zeros(self.model.nu))
        self.fallen = False
        self.fall_time = 0.0  # s; read only once fallen
        self.fall_cause: str | None = None

    def reset(self, action_latency: int, sensor_latency: int) -> None:
        """An episode's start, after the robot's and the disturbances' reset: fresh filter,
        latencies (control periods) and fall state."""
        self.sensors.restart_filter(sensor_latency)
        self.action_delay = LatencyBuffer(action_latency, self.sim.engine.home_ctrl.copy())
        self.fallen = False

    # -------------------------------------------------------------- before the physics
    def begin(self, action: list[float]) -> None:
        """Everything before the physics: step request, disturbances, engine, ctrl."""
        self.set_ctrl(action, self.steps.ctrl(self.request(action)))

    def request(self, action: list[float]) -> tuple[float, float]:
        """The period's step request and disturbances; the attitude the engine gets (the
        step controller already predicted it: pass it to ``steps.ctrl`` or
        ``steps.advance`` without a rate)."""
        engine = self.sim.engine
        sensors = self.sensors
        attitude, rate = sensors.attitude, sensors.rate  # the onboard filter's estimate
        if self.action_mode == "step":
            self.steps.request(*self.steps.decode(action), attitude=attitude, rate=rate)
        self.disturbances.apply(self.data.time, engine.phase if engine.motion == "walk" else None)
        # The engine gets the estimate predicted ahead along its rate (the filter's lag).
        return self.steps.predicted(attitude, rate)

    def set_ctrl(self, action: list[float], ctrl: np.ndarray) -> None:
        """The engine's actuator targets (plus the residual) through the action latency."""
        if self.action_mode == "joint_residual":
            ctrl = ctrl + np.asarray(action) * self.residual_scale
        self.data.ctrl[:] = self.action_delay.push(ctrl)

    # -------------------------------------------------------------- the physics
    def physics(self) -> bool:
        """The control period's substeps; whether the physics diverged (thread-safe: MuJoCo
        releases the GIL in ``mj_step`` and touches only this robot's model and data)."""
        t_before = self.data.time
        try:
            mujoco.mj_step(self.model, self.data, nstep=self.sim.n_substeps)
            # On NaN/inf state or a bad acceleration MuJoCo warns and resets the data, so
            # time going backwards is the cheap test; the warning counters confirm it.
            return bool(self.data.time <= t_before and physics_diverged(self.data))
        except mujoco.FatalError:
            return True

    # -------------------------------------------------------------- after the physics
    def end(
        self, action: list[float], diverged: bool
    ) -> tuple[np.ndarray, float, bool, dict[str, Any]]:
        """Everything after the physics: sensing, fall check, rewards, observation, info."""
        sample = self.sensors.sense(diverged)
        terminated, events, terms = self.outcome(action, diverged, sample["truth"])
        obs = self.observation(sample, diverged)
        info = self.info(sample, diverged, events, terms)
        return obs, sum(terms), terminated, info

    def outcome(self, action: list[float], diverged: bool, truth: Sequence[float]) -> Outcome:
        """The step's end for this robot: ``(terminated, events so far, reward terms)``
        (:func:`~pushbench.envs.rewards.reward_terms`; the reward is their sum). Records
        the episode's fall the first time (:meth:`check_fall`)."""
        cause = self.check_fall(diverged)
        terminated = diverged or cause is not None
        events = self.disturbances.events_so_far()
        unprovoked = self.action_mode == "step" and action[0] > 0.0 and not events
        terms = reward_terms(self.weights, truth[0], truth[1], action, terminated, unprovoked)
        return terminated, events, terms

    def check_fall(self, diverged: bool) -> str | None:
        """This step's fall cause (None: standing, or the physics diverged), recorded as the
        episode's fall the first time."""
        cause = None if diverged else self.sim.fall_cause()
        if cause is not None and not self.fallen:
            self.fallen, self.fall_time, self.fall_cause = True, float(self.data.time), cause
        return cause

    def observation_head(self, angle: Sequence[float], rate: Sequence[float]) -> list[float]:
        """The observation's ``minimal`` part (``observation_structure``'s first seven
        names) from the filter's estimate, as Python floats."""
        engine = self.sim.engine
        if engine.motion == "walk":
            phase = 2.0 * math.pi * engine.phase
            gait = [math.sin(phase), math.cos(phase)]
        else:
            gait = [0.0, 0.0]
        values = [angle[0], angle[1], rate[0], rate[1], *gait, *engine.command]
        values.append(1.0 if engine.stepping else 0.0)
        return values

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The ``proprio`` observation's joint angles and velocities, float32."""
        data = self.data
        return data.qpos[self.qpos_adr].astype(np.float32), data.qvel[self.dof_adr].astype(
            np.float32
        )

    def observation(self, sample: dict[str, Any], diverged: bool = False) -> np.ndarray:
        """The observation (zeros after a divergence)."""
        if diverged:
            return np.zeros((self.obs_size,), dtype=np.float32)
        head = np.array(self.observation_head(sample["angle"], sample["rate"]), dtype=np.float32)
        if self.obs_mode == "minimal":
            return head
        return np.concatenate([head, *self.joint_state()])

    def info(
        self,
        sample: dict[str, Any],
        diverged: bool,
        events: list[dict[str, Any]],
        terms: Sequence[float] | None,
    ) -> dict[str, Any]:
        """The step's ``info`` (``terms`` None: a reset's, every reward term 0)."""
        roll, pitch, roll_rate, pitch_rate = sample["truth"]
        imu = sample["imu"]
        engine = self.sim.engine
        info: dict[str, Any] = {
            "true_roll": roll,
            "true_pitch": pitch,
            "true_roll_rate": roll_rate,
            "true_pitch_rate": pitch_rate,
            "imu_counts": {"acc": imu.acc_counts.copy(), "gyro": imu.gyro_counts.copy()},
            "imu_dropped": imu.dropped,
            "disturbances": events,
            "fallen": self.fallen,
            "fall_time": self.fall_time if self.fallen else None,
            "fall_cause": self.fall_cause if self.fallen else None,
            "physics_diverged": diverged,
            "is_success": not (self.fallen or diverged),
            "motion": "lunge" if engine.stepping else engine.motion,
            "ik_clamped_steps": engine.ik_clamped_steps,
            "gait_phase": engine.phase,
            "time": float(self.data.time),
        }
        info.update(zip(REWARD_TERMS, terms or (0.0,) * len(REWARD_TERMS), strict=True))
        return info


def physics_diverged(data: mujoco.MjData) -> bool:
    """MuJoCo flags NaN/inf state and bad accelerations itself (and then resets the state),
    so its warning counters are the complete test; ``reset`` clears them."""
    counts = data.warning.number
    return bool(counts[_DIVERGENCE_WARNINGS].any())
