"""The native vector env: N robots in one process, each bit-identical to its own single env.

``gym.make_vec("pushbench/Walk-v1", num_envs=N, vectorization_mode="vector_entry_point",
**env_kwargs)`` (and ``Stand-v1``, ``Kick-v1``) returns a :class:`PushVectorEnv`. Each
sub-env is a :class:`~pushbench.envs.push_env.PushRecoveryEnv` built from the same kwargs
and stepped through the very same code as ``gym.make(...)``: its public step phases
(``env.phases``, ``envs/step_phases.py``: ``begin``, ``physics``, ``end`` and their parts),
so sub-env ``i`` reset with seed ``seed + i`` produces the
observations, rewards, terminations, truncations and infos of ``gym.make(id).reset(seed=seed +
i)`` stepped alone, bit for bit (a test checks it). What is batched:

* the physics of all robots between the per-robot parts: ``mj_step`` per robot, with
  ``num_threads > 1`` split into that many contiguous chunks run by a thread pool (MuJoCo
  releases the GIL in ``mj_step``);
* with the default IMU chain (``imu_filter="fixed_point"``, period-mean accelerometer), the
  accelerometer's period mean and the fixed-point filter, as arrays over the robots
  (``FixedPointKalmanFilter.update_rows``), and the IMU boards' arithmetic
  (``imu.ImuRows``: each board keeps its own noise stream, faults and latency);
* the leg IK of all robots' feet (``engine_rows.EngineRows``: numpy arithmetic, every
  transcendental through ``math`` per element, so the scalar IK's numbers); the motion
  engines up to the IK, the step requests and the disturbances run per robot (the gait
  as arrays measured no faster in a development benchmark);
* with the default IMU chain, the end of the step (``vector_rows.finish_rows``): one loop
  reads each robot's fall check, fall state, events and engine phase, and the rewards,
  observations and info columns are arrays; a sub-env's info dict (``step_infos[i]``,
  ``sub_infos[i]``) is built from the columns when read (``vector_rows.InfoRows``);
* action checking, time limits, autoreset and the assembly of observations, rewards,
  flags and infos as arrays.

The leg IK, the IMU chain and the step's end run as arrays from ``BATCHED_IK_MIN_ENVS`` and
``BATCHED_STEP_MIN_ENVS`` robots on (``batched=None``; ``True``/``False`` force one path):
with fewer, numpy's fixed cost per call outweighs the per-robot work it saves, and each
robot runs its own env's ``phases.begin`` and ``phases.end`` instead.

Why per-robot ``mj_step`` and not ``mujoco.rollout``: every part of a step after the physics
reads the ``MjData`` the single env reads (kinematics and contacts at the start of the last
substep, sensors, site velocities), and a push or ball launch writes the robot's
``MjData``/``MjModel`` before it. ``rollout`` returns states and sensor values only, so each
robot would need ``mj_setState`` and a final substep of its own on its ``MjData`` anyway;
``pushbench bench-env`` measures both on bare physics.

Autoreset follows Gymnasium's vector API (``gymnasium.vector.AutoresetMode``):
``"next_step"`` (default, ``AutoresetMode.NEXT_STEP``; the step after a sub-env ends resets
it, ignoring its action, reward 0, flags False, its info the reset's info), ``"same_step"``
(the ending step resets at once and returns the reset observation; ``info["final_obs"]`` and
``info["final_info"]`` hold the ending step's, masked by ``info["_final_obs"]``) and
``"disabled"`` (the caller resets with ``options={"reset_mask": mask}``). Reset seeds:
``None``, an int (sub-env ``i`` gets ``seed + i``) or a list of N ints/None, as
:class:`gymnasium.vector.SyncVectorEnv`.

``info`` is a dict of arrays over the N sub-envs with a ``_key`` mask per key (all True: every
sub-env reports every key): floats as float64, bools as bool, ints as int64, the IMU counts
as int32 ``(N, 3)`` under ``info["imu_counts"]["acc" | "gyro"]``, and the values that may be
None, strings or lists (``fall_time``, ``fall_cause``, ``motion``, ``disturbances``) as object
arrays holding exactly the single env's values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import mujoco
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from pushbench.envs.engine_rows import EngineRows
from pushbench.envs.env_ids import ENV_SPECS
from pushbench.envs.push_env import PushRecoveryEnv
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter
from pushbench.envs.sensing.fixed_point_filter import FixedPointKalmanFilter
from pushbench.envs.sensing.imu import ImuRows
from pushbench.envs.step_phases import RESTING_ACC
from pushbench.envs.vector_rows import InfoRows, Sensed, finish_rows

MAX_THREADS = 256
MAX_NUM_ENVS = 100_000
# From how many robots the array paths pay (``batched=None``): below, numpy's per-call cost
# outweighs what it saves, and each robot runs its own env's code (both paths give the
# same numbers). Measured with ``pushbench bench-env --batching 1,2,4,8,16,32``: the
# batched sensing and step end break even at about 8 robots, the batched leg IK at 16.
BATCHED_STEP_MIN_ENVS = 8
BATCHED_IK_MIN_ENVS = 16
# info keys whose values may be None, a string or a list: object arrays, values as they are.
_OBJECT_KEYS = frozenset({"fall_time", "fall_cause", "motion", "disturbances"})
# The integer filters whose batch rows (update_rows / reset_rows) serve the batched sensing.
_ROWS_FILTERS = {
    "fixed_point": FixedPointKalmanFilter,
    "fixed_point_bias": FixedPointBiasKalmanFilter,
}


class PushVectorEnv(VectorEnv):
    """N pushbench robots stepped together; see the module docstring.

    ``num_threads`` threads step the physics (1: the calling thread alone);
    ``max_episode_steps`` truncates each sub-env's episode as ``gym.make``'s ``TimeLimit``
    does (None: never); ``batched``: run the leg IK, the IMU chain and the step's end as
    arrays over the robots (True), each robot through its own env's code (False), or
    whichever is faster at ``num_envs`` (None: the arrays from
    ``BATCHED_STEP_MIN_ENVS`` / ``BATCHED_IK_MIN_ENVS`` robots on). The results are the
    same either way. Every other keyword goes to each sub-env's ``PushRecoveryEnv``.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012  (Gymnasium's convention: a class dict)
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
        *,
        num_threads: int = 1,
        max_episode_steps: int | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        batched: bool | None = None,
        **env_kwargs: Any,
    ) -> None:
        self.num_envs = _int_arg("num_envs", num_envs, 1, MAX_NUM_ENVS)
        if batched is not None and not isinstance(batched, bool):
            raise TypeError(f"batched must be True, False or None, got {batched!r}")
        self.num_threads = _int_arg("num_threads", num_threads, 1, MAX_THREADS)
        if max_episode_steps is not None:
            max_episode_steps = _int_arg("max_episode_steps", max_episode_steps, 1, None)
        self.max_episode_steps = max_episode_steps
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        if env_kwargs.get("render_mode") is not None:
            raise ValueError(
                f"render_mode={env_kwargs['render_mode']!r}: the native vector env does not "
                "render; use gym.make_vec(..., vectorization_mode='sync') to render sub-envs"
            )
        env_kwargs.pop("render_mode", None)
        self.envs = [PushRecoveryEnv(**env_kwargs) for _ in range(self.num_envs)]
        first = self.envs[0]
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = None
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_structure = first.observation_structure
        n = self.num_envs
        self._obs = np.zeros((n, *self.single_observation_space.shape), dtype=np.float32)
        self._elapsed = np.zeros(n, dtype=np.int64)
        self._needs_reset = np.zeros(n, dtype=bool)
        # Each sub-env's own info dict: after the last step (before a same-step reset) and now.
        # (An InfoRows after a batched step: the dicts are built from the columns when read.)
        self.step_infos: Any = [{} for _ in range(n)]
        self.sub_infos: Any = [{} for _ in range(n)]
        self._chunks = _chunks(n, self.num_threads)
        self._pool = (
            ThreadPoolExecutor(max_workers=self.num_threads - 1, thread_name_prefix="pushbench")
            if len(self._chunks) > 1
            else None
        )
        self._reset_once = False
        rows_ik = n >= BATCHED_IK_MIN_ENVS if batched is None else batched
        rows_step = n >= BATCHED_STEP_MIN_ENVS if batched is None else batched
        # The leg IK of all robots at once (None: each robot's own phases.begin).
        self._engines = EngineRows([env.sim.engine for env in self.envs]) if rows_ik else None
        # Batched sensing (the default IMU chain): the accelerometer's period mean and the
        # fixed-point filter for all robots at once; other chains run per robot.
        sensors = first.phases.sensors
        self._batched = (
            rows_step and sensors.filter_name in _ROWS_FILTERS and sensors.params.acc_period_mean
        )
        if self._batched:
            self._kf = _ROWS_FILTERS[sensors.filter_name](
                n, calibration=sensors.calibration, dt=first.control_dt
            )
            reader = sensors.reader
            self._site, self._gyro_adr = reader.site_id, reader.gyro_adr
            self._period = first.sim.control_dt
            self._gravity = np.array(first.model.opt.gravity, dtype=np.float64)
            self._v0 = np.zeros((n, 3))
            self._R0 = np.zeros((n, 3, 3))
            self._imu_rows = ImuRows([env.phases.sensors.board for env in self.envs])
            # Views into each robot's MjData (its buffers live as long as the data does).
            self._mjs = [(env.model, env.data) for env in self.envs]
            self._xmat_of = [env.data.site_xmat[self._site] for env in self.envs]
            g = self._gyro_adr
            self._gyro_of = [env.data.sensordata[g : g + 3] for env in self.envs]

    # ------------------------------------------------------------------ gym API
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        seeds = _seeds(seed, n)
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (n,)):
            raise ValueError(
                f"options['reset_mask'] must be a numpy bool array of shape ({n},), got {mask!r}"
            )
        elif not mask.any():
            raise ValueError("options['reset_mask'] must hold at least one True")
        elif not self._reset_once:
            raise ValueError("options['reset_mask'] needs a full reset() first")
        for i in np.flatnonzero(mask):
            self._reset_one(int(i), seeds[i], options or None)
        self._reset_once = True
        return self._obs.copy(), _stack_infos([self.sub_infos[i] for i in range(n)], mask)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        obs, rewards, terminated, truncated, final_obs = self.step_unstacked(actions)
        infos = _infos(self.sub_infos, np.ones(self.num_envs, dtype=bool))
        if final_obs is not None:  # the reset rows carry the reset info, the ends final_*
            ended = terminated | truncated
            ending = np.flatnonzero(ended)
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            final_infos = [self.step_infos[i] for i in ending]
            infos["final_info"] = _stack_infos(final_infos, ended, rows=ending)
            infos["_final_info"] = ended.copy()
        return obs, rewards, terminated, truncated, infos

    def step_unstacked(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """:meth:`step` without stacking the infos into arrays (for a caller that wants
        each sub-env's own dict: ``step_infos[i]`` after the step, ``sub_infos[i]`` after a
        same-step reset; the SB3 adapter). Returns ``(obs, rewards, terminated, truncated,
        final_obs)``: ``final_obs`` is, with ``autoreset_mode="same_step"`` and a sub-env
        ended, the object array of the ended rows' last observations (None elsewhere), else
        None."""
        if not self._reset_once:
            raise ValueError("step() before reset(): call reset() first")
        values = self._check_actions(actions)
        n = self.num_envs
        rewards = np.zeros(n, dtype=np.float64)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            resetting = self._needs_reset.copy()
            for i in np.flatnonzero(resetting):
                self._reset_one(int(i), None, None)
        elif self._needs_reset.any():
            bad = np.flatnonzero(self._needs_reset).tolist()
            raise ValueError(
                f"sub-envs {bad} ended and autoreset_mode is 'disabled': reset them with "
                "reset(options={'reset_mask': mask}) before stepping"
            )
        else:
            resetting = np.zeros(n, dtype=bool)
        active = [i for i in range(n) if not resetting[i]]
        envs = self.envs
        self._begin(active, values)
        diverged = self._physics(active)
        if self._batched and active:
            self._finish(active, values, diverged, resetting, rewards, terminated)
        else:
            for i, d in zip(active, diverged, strict=True):
                obs, reward, term, info = envs[i].phases.end(values[i], d)
                self._obs[i] = obs
                rewards[i] = reward
                terminated[i] = term
                self.sub_infos[i] = info
        self._elapsed[active] += 1
        if self.max_episode_steps is not None:
            truncated[active] = self._elapsed[active] >= self.max_episode_steps
        ended = terminated | truncated
        if isinstance(self.sub_infos, InfoRows):
            self.step_infos = self.sub_infos.fork()
        else:
            self.step_infos = list(self.sub_infos)
        final_obs = None
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            if ended.any():
                final_obs = np.full(n, None, dtype=object)
                for i in np.flatnonzero(ended):
                    final_obs[i] = self._obs[i].copy()
                    self._reset_one(int(i), None, None)
        else:
            self._needs_reset = ended
        return self._obs.copy(), rewards, terminated, truncated, final_obs

    def close_extras(self, **kwargs: Any) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ internals
    def _reset_one(self, i: int, seed: int | None, options: dict[str, Any] | None) -> None:
        obs, info = self.envs[i].reset(seed=seed, options=options)
        self._obs[i] = obs
        self.sub_infos[i] = info
        self._elapsed[i] = 0
        self._needs_reset[i] = False
        if self._batched:  # take over the robot's filter state and averaging window
            sensors = self.envs[i].phases.sensors
            self._kf.reset_rows([i], sensors.filter.raw_state)  # after the reset's first update
            v, R = sensors.reader.window_start
            self._v0[i], self._R0[i] = v, R

    def _check_actions(self, actions: Any) -> list[list[float]]:
        """Rows as Python floats (what each single env's step would make of them)."""
        shape = self.action_space.shape
        try:
            arr = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(
                f"actions must be an array of shape {shape} of real numbers in [-1, 1], "
                f"got {type(actions).__name__}"
            ) from None
        if arr.shape != shape:
            raise ValueError(f"actions must have shape {shape}, got {arr.shape}")
        finite = np.isfinite(arr)
        if not finite.all():
            row = int(np.argwhere(~finite)[0, 0])
            raise ValueError(f"actions[{row}] must be finite, got {arr[row].tolist()!r}")
        outside = np.abs(arr) > 1.0 + 1e-6
        if outside.any():
            row = int(np.argwhere(outside)[0, 0])
            raise ValueError(
                f"actions[{row}] must lie in [-1, 1] (the action space), got {arr[row].tolist()!r}"
            )
        return arr.tolist()

    def _sense(self, active: list[int], diverged: list[bool]) -> Sensed:
        """``SensorChain.sense`` for the active robots: the period-mean accelerometer
        (``MujocoImuReader.read_period_mean``) and the fixed-point filter as arrays, the
        per-robot IMU boards (own noise streams, faults, latency) in between; same
        operations in the same order, so the same numbers."""
        envs = self.envs
        m = len(active)
        acc_si = np.empty((m, 3))
        gyro_si = np.zeros((m, 3))
        ok_pos = [k for k, d in enumerate(diverged) if not d]
        truths: dict[int, tuple[float, float, float, float]] = {}
        if ok_pos:
            ok = active if len(ok_pos) == m else [active[k] for k in ok_pos]
            rows = np.array(ok)
            vel = np.empty((len(ok), 6))
            site, obj_velocity, kind = (
                self._site,
                mujoco.mj_objectVelocity,
                mujoco.mjtObj.mjOBJ_SITE,
            )
            for k, i in enumerate(ok):
                model, data = self._mjs[i]
                obj_velocity(model, data, kind, site, vel[k], 0)
            R1 = np.stack([self._xmat_of[i] for i in ok])  # (m, 9) row-major site_xmat
            gyro = np.stack([self._gyro_of[i] for i in ok])
            v1, R = vel[:, 3:], R1.reshape(len(ok), 3, 3)
            force = (v1 - self._v0[rows]) / self._period - self._gravity
            # (0.5 (R0 + R1))^T force, term by term as MujocoImuReader.read_period_mean_values.
            mean_r = 0.5 * (self._R0[rows] + R)
            acc = (
                mean_r[:, 0] * force[:, 0:1]
                + mean_r[:, 1] * force[:, 1:2]
                + mean_r[:, 2] * force[:, 2:3]
            )
            self._v0[rows], self._R0[rows] = v1, R
            acc_si[ok_pos], gyro_si[ok_pos] = acc, gyro
            # imu.attitude_from_site for these rows: atan2 and asin through math, the
            # clamp min(1.0, max(-1.0, r6)) as Python evaluates it.
            roll = map(math.atan2, R1[:, 7].tolist(), R1[:, 8].tolist())
            r6 = R1[:, 6]
            r6 = np.where(r6 > -1.0, r6, -1.0)
            r6 = np.where(r6 < 1.0, r6, 1.0)
            pitch = [-v for v in map(math.asin, r6.tolist())]
            truths = dict(
                zip(
                    ok_pos,
                    zip(roll, pitch, gyro[:, 0].tolist(), gyro[:, 1].tolist(), strict=True),
                    strict=True,
                )
            )
        if len(ok_pos) < m:
            acc_si[[k for k, d in enumerate(diverged) if d]] = RESTING_ACC
        boards, counts = self._imu_rows.sample(active, acc_si, gyro_si)
        chains = [envs[i].phases.sensors for i in active]
        if any(c.delay is not None for c in chains):
            samples = [c.delayed(b) for c, b in zip(chains, boards, strict=True)]
            acc_counts, gyro_counts = _counts(samples)
        else:
            samples, acc_counts, gyro_counts = boards, counts[:, :3], counts[:, 3:]
        est = self._kf.update_rows(active, acc_counts, gyro_counts)
        angles, rates = est.angle.tolist(), est.rate.tolist()
        for c, a, r in zip(chains, angles, rates, strict=True):
            c.set_estimate(a, r)
        for k in range(m):
            if k not in truths:  # a diverged robot: its data's own numbers
                truths[k] = chains[k].truth(gyro_si[k])
        truth = [truths[k] for k in range(m)]
        return Sensed(samples, acc_counts, gyro_counts, angles, rates, truth)

    def _finish(
        self,
        active: list[int],
        values: list[list[float]],
        diverged: list[bool],
        resetting: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
    ) -> None:
        """Sensing, fall checks, rewards, observations and infos of the active robots as
        arrays (``vector_rows.finish_rows``); the resetting rows keep their reset info."""
        sensed = self._sense(active, diverged)
        cols = finish_rows(
            self.envs, active, values, diverged, sensed, self._obs, rewards, terminated
        )
        rows = InfoRows(cols, self.num_envs)
        for i in np.flatnonzero(resetting).tolist():
            rows[i] = self.sub_infos[i]
        self.sub_infos = rows

    def _begin(self, active: list[int], values: list[list[float]]) -> None:
        """``StepPhases.begin`` for the active robots: each robot's step request,
        disturbances and motion engine up to the IK, then the leg IK of all of them at once
        (``EngineRows``: the scalar IK's numbers), then each robot's ctrl; below
        ``BATCHED_IK_MIN_ENVS`` robots (``batched=None``), each robot's own ``begin``."""
        phases = [self.envs[i].phases for i in active]
        if self._engines is None:
            for p, i in zip(phases, active, strict=True):
                p.begin(values[i])
            return
        # request hands back the attitude already predicted: advance gets no rate.
        targets = [
            p.steps.advance(p.request(values[i])) for p, i in zip(phases, active, strict=True)
        ]
        for p, i, ctrl in zip(phases, active, self._engines.ctrl(active, targets), strict=True):
            p.set_ctrl(values[i], ctrl)

    def _physics(self, active: list[int]) -> list[bool]:
        """``mj_step`` for the ``active`` robots, chunked over the threads; divergence flags."""
        envs = self.envs
        if self._pool is None or len(active) < 2:
            return [envs[i].phases.physics() for i in active]
        chunks = _chunks(len(active), self.num_threads)

        def run(lo: int, hi: int) -> list[bool]:
            return [envs[i].phases.physics() for i in active[lo:hi]]

        futures = [self._pool.submit(run, lo, hi) for lo, hi in chunks[1:]]
        out = run(*chunks[0])  # the calling thread takes the first chunk
        for f in futures:
            out.extend(f.result())
        return out


def make_vector_env(num_envs: int, **kwargs: Any) -> PushVectorEnv:
    """The ``vector_entry_point`` of every pushbench id (``gym.make_vec`` passes the id's
    kwargs and ``max_episode_steps``)."""
    return PushVectorEnv(num_envs, **kwargs)


def max_episode_steps(env_id: str) -> int:
    """The registered time limit of a pushbench id (what ``gym.make`` truncates at)."""
    if env_id not in ENV_SPECS:
        raise ValueError(f"env_id must be one of {sorted(ENV_SPECS)}, got {env_id!r}")
    return ENV_SPECS[env_id][1]


def _autoreset_mode(value: Any) -> AutoresetMode:
    """An AutoresetMode, its value (``"NextStep"``) or its name (``"next_step"``, any case)."""
    if isinstance(value, AutoresetMode):
        return value
    for mode in AutoresetMode:
        if isinstance(value, str) and value.lower() in (mode.value.lower(), mode.name.lower()):
            return mode
    allowed = [m.name.lower() for m in AutoresetMode]
    raise ValueError(f"autoreset_mode must be an AutoresetMode or one of {allowed}, got {value!r}")


def _counts(samples: list[Any]) -> tuple[np.ndarray, np.ndarray]:
    """(acc, gyro) counts of IMU samples as (N, 3) int32 arrays."""
    acc = np.array([s.acc_counts for s in samples], dtype=np.int32)
    gyro = np.array([s.gyro_counts for s in samples], dtype=np.int32)
    return acc, gyro


def _int_arg(name: str, value: Any, low: int, high: int | None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an int, got {value!r}")
    if value < low or (high is not None and value > high):
        span = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(f"{name} must be {span}, got {value!r}")
    return int(value)


def _seeds(seed: Any, n: int) -> list[int | None]:
    if seed is None:
        return [None] * n
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
        return [int(seed) + i for i in range(n)]
    if isinstance(seed, Sequence | np.ndarray) and not isinstance(seed, str):
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(f"seed as a list must hold num_envs={n} seeds, got {len(seeds)}")
        return seeds
    raise TypeError(f"seed must be None, an int or a list of {n} ints/None, got {seed!r}")


def _chunks(n: int, k: int) -> list[tuple[int, int]]:
    """``k`` contiguous, nearly equal (lo, hi) ranges over ``range(n)`` (fewer if n < k)."""
    k = max(1, min(k, n))
    bounds = [math.floor(j * n / k) for j in range(k + 1)]
    return [(bounds[j], bounds[j + 1]) for j in range(k)]


def _infos(infos: Any, mask: np.ndarray) -> dict[str, Any]:
    """The sub-envs' infos stacked (``InfoRows`` stacks its columns itself)."""
    if isinstance(infos, InfoRows):
        return infos.columns(mask)
    return _stack_infos(infos, mask)


def _stack_infos(
    infos: list[dict[str, Any]], mask: np.ndarray, rows: np.ndarray | None = None
) -> dict[str, Any]:
    """Per-sub-env info dicts as one dict of arrays of length ``len(mask)`` (see the module
    docstring); ``infos[j]`` goes to row ``rows[j]`` (default: the True rows of ``mask``)."""
    n = len(mask)
    rows = np.flatnonzero(mask) if rows is None else rows
    if len(infos) == n and rows.size < n:  # full list, only the masked rows count
        infos = [infos[i] for i in rows]
    out: dict[str, Any] = {}
    if not infos:
        return out
    for key, first in infos[0].items():
        values = [info[key] for info in infos]
        if isinstance(first, dict):
            arr: Any = {sub: _column([v[sub] for v in values], n, rows, sub) for sub in first}
            for sub in first:
                arr[f"_{sub}"] = mask.copy()
        else:
            arr = _column(values, n, rows, key)
        out[key], out[f"_{key}"] = arr, mask.copy()
    return out


def _column(values: list[Any], n: int, rows: np.ndarray, key: str) -> np.ndarray:
    first = values[0]
    if key in _OBJECT_KEYS or not isinstance(first, bool | int | float | np.ndarray):
        col = np.empty(n, dtype=object)  # (None in every row)
        for r, v in zip(rows.tolist(), values, strict=True):
            col[r] = v
        return col
    if isinstance(first, np.ndarray):
        dtype: Any = first.dtype
    else:
        dtype = bool if isinstance(first, bool) else (np.int64 if isinstance(first, int) else float)
    if rows.size == n:  # every row: one conversion (it runs ~20 times a step)
        return np.array(values, dtype=dtype)
    col = np.zeros((n, *np.shape(first)), dtype=dtype)
    col[rows] = values
    return col
