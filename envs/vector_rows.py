"""The end of the native vector env's step for all robots at once: fall checks, rewards,
observations and infos as arrays, and the per-robot info dicts built only when read.

The single env's step end (``StepPhases.end``, ``envs/step_phases.py``) builds an
observation and an info dict per robot, and the vector env would then stack the info dicts
into arrays again. Here one loop over the robots calls the parts of that step end which
compute something (``StepPhases.outcome``: the fall check, the events, the reward terms of
``rewards.reward_terms``; ``StepPhases.observation_head``) and reads what only each robot
has (its fallen state, its engine's phase); the observations and info columns are then
assembled as arrays, so each row equals what the single env returns
(``tests/test_vector_env.py`` compares every key).
:class:`InfoRows` holds the columns and gives sub-env ``i``'s info dict, with the single
env's Python types, when someone asks for it (the SB3 adapter, ``reset``).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pushbench.envs.push_env import PushRecoveryEnv
from pushbench.envs.rewards import REWARD_TERMS

# The single env's info keys in its order, and how each is stacked (see vector_env).
_FLOAT_KEYS = ("true_roll", "true_pitch", "true_roll_rate", "true_pitch_rate")
_KEY_ORDER = (
    *_FLOAT_KEYS,
    "imu_counts",
    "imu_dropped",
    "disturbances",
    "fallen",
    "fall_time",
    "fall_cause",
    "physics_diverged",
    "is_success",
    "motion",
    "ik_clamped_steps",
    "gait_phase",
    "time",
    *REWARD_TERMS,
)


@dataclass
class Sensed:
    """The sensing of the active robots (row ``k``: robot ``active[k]``)."""

    samples: list[Any]  # each robot's ImuSample (after its sensor latency)
    acc_counts: np.ndarray  # (m, 3) int32: the samples' counts
    gyro_counts: np.ndarray  # (m, 3) int32
    angle: list[list[float]]  # the filter's (roll, pitch), rad
    rate: list[list[float]]  # the filter's rates, rad/s
    truth: list[tuple[float, float, float, float]]  # ground-truth roll, pitch and rates


def finish_rows(
    envs: Sequence[PushRecoveryEnv],
    active: list[int],
    values: list[list[float]],
    diverged: list[bool],
    sensed: Sensed,
    obs: np.ndarray,
    rewards: np.ndarray,
    terminated: np.ndarray,
) -> dict[str, Any]:
    """``StepPhases.end`` of the ``active`` robots after the batched sensing: writes their
    rows of ``obs``, ``rewards`` and ``terminated`` and returns the info columns over all
    ``len(envs)`` rows (other rows zero/None: the caller fills them). Each robot's
    ``StepPhases.outcome`` gives its termination, events and reward terms (and records its
    fall) and its ``observation_head`` and ``joint_state`` its observation, as in the single
    env's step."""
    n, m = len(envs), len(active)
    proprio = envs[0].phases.obs_mode == "proprio"
    terms: list[tuple[float, ...]] = []
    term: list[bool] = []
    events: list[Any] = []
    fallen: list[bool] = []
    fall_time: list[float | None] = []
    fall_cause: list[str | None] = []
    motion: list[str] = []
    ik_steps: list[int] = []
    phase: list[float] = []
    times: list[float] = []
    obs_rows: list[list[float]] = []
    for k, i in enumerate(active):
        env = envs[i]
        phases = env.phases
        d = diverged[k]
        t, ev, r = phases.outcome(values[i], d, sensed.truth[k])
        term.append(t)
        events.append(ev)
        terms.append(r)
        f = phases.fallen
        fallen.append(f)
        fall_time.append(phases.fall_time if f else None)
        fall_cause.append(phases.fall_cause if f else None)
        engine = env.sim.engine
        motion.append("lunge" if engine.stepping else engine.motion)
        ik_steps.append(engine.ik_clamped_steps)
        phase.append(engine.phase)
        times.append(float(env.data.time))
        if not d:
            obs_rows.append(phases.observation_head(sensed.angle[k], sensed.rate[k]))
    div = np.array(diverged, dtype=bool)
    rows = np.asarray(active, dtype=np.intp)
    ok = rows[~div]
    if obs_rows:
        head = np.array(obs_rows, dtype=np.float32)
        width = head.shape[1]
        obs[ok, :width] = head
        if proprio:
            for i in ok.tolist():
                qpos, qvel = envs[i].phases.joint_state()
                obs[i, width : width + len(qpos)] = qpos
                obs[i, width + len(qpos) :] = qvel
    if div.any():
        obs[rows[div]] = 0.0
    rewards[rows] = [sum(r) for r in terms]  # the single env's reward: sum(terms)
    terminated[rows] = term
    # The info columns (vector_env's stacking: floats float64, bools, ints int64, objects).
    samples = sensed.samples
    truth = np.array(sensed.truth, dtype=np.float64).reshape(m, 4)
    cols: dict[str, Any] = {}
    for j, key in enumerate(_FLOAT_KEYS):
        cols[key] = _full(n, rows, truth[:, j], np.float64)
    acc = np.zeros((n, 3), dtype=np.int32)
    gyro = np.zeros((n, 3), dtype=np.int32)
    acc[rows], gyro[rows] = sensed.acc_counts, sensed.gyro_counts
    cols["imu_counts"] = {"acc": acc, "gyro": gyro}
    cols["imu_dropped"] = _full(n, rows, [s.dropped for s in samples], bool)
    cols["disturbances"] = _objects(n, rows, events)
    fallen_arr = np.array(fallen, dtype=bool)
    cols["fallen"] = _full(n, rows, fallen_arr, bool)
    cols["fall_time"] = _objects(n, rows, fall_time)
    cols["fall_cause"] = _objects(n, rows, fall_cause)
    cols["physics_diverged"] = _full(n, rows, div, bool)
    cols["is_success"] = _full(n, rows, ~(fallen_arr | div), bool)
    cols["motion"] = _objects(n, rows, motion)
    cols["ik_clamped_steps"] = _full(n, rows, ik_steps, np.int64)
    cols["gait_phase"] = _full(n, rows, phase, np.float64)
    cols["time"] = _full(n, rows, times, np.float64)
    reward_cols = np.array(terms, dtype=np.float64).reshape(m, len(REWARD_TERMS))
    for j, key in enumerate(REWARD_TERMS):
        cols[key] = _full(n, rows, reward_cols[:, j], np.float64)
    return cols


def _full(n: int, rows: np.ndarray, values: Any, dtype: Any) -> np.ndarray:
    col = np.zeros(n, dtype=dtype)
    col[rows] = values
    return col


def _objects(n: int, rows: np.ndarray, values: list[Any]) -> np.ndarray:
    col = np.full(n, None, dtype=object)
    for r, v in zip(rows.tolist(), values, strict=True):
        col[r] = v
    return col


class InfoRows(Sequence[dict[str, Any]]):
    """Sub-env ``i``'s info dict from the step's info columns, built when read (with the
    single env's types: Python floats, bools and ints, int32 count arrays, the objects as
    they are), or the dict set for row ``i`` (a reset's info). A read dict is kept: reading
    it again gives the same object, as a list of dicts would."""

    def __init__(self, cols: dict[str, Any], n: int) -> None:
        self._cols = cols
        self._n = n
        self._set: dict[int, dict[str, Any]] = {}
        self._read: dict[int, dict[str, Any]] = {}

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i: Any) -> Any:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self._n))]
        i = int(i)
        if not -self._n <= i < self._n:
            raise IndexError(f"info row {i} out of range for {self._n} sub-envs")
        i %= self._n
        if i in self._set:
            return self._set[i]
        if i not in self._read:
            self._read[i] = self._row(i)
        return self._read[i]

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return (self[i] for i in range(self._n))

    def __setitem__(self, i: int, info: dict[str, Any]) -> None:
        i = int(i) % self._n
        self._set[i] = info
        self._read.pop(i, None)

    def fork(self) -> InfoRows:
        """A copy whose rows can be set without changing this one (same columns)."""
        other = InfoRows(self._cols, self._n)
        other._set = dict(self._set)
        other._read = dict(self._read)
        return other

    def columns(self, mask: np.ndarray) -> dict[str, Any]:
        """The infos as ``vector_env._stack_infos`` stacks them: fresh arrays, the set rows'
        dicts written in, a ``_key`` mask (``mask``) per key."""
        out: dict[str, Any] = {}
        for key in _KEY_ORDER:
            col = self._cols[key]
            if isinstance(col, dict):
                sub = {s: c.copy() for s, c in col.items()}
                for s in col:
                    sub[f"_{s}"] = mask.copy()
                out[key] = sub
            else:
                out[key] = col.copy()
            out[f"_{key}"] = mask.copy()
        for i, info in self._set.items():
            for key, v in info.items():
                if isinstance(v, dict):
                    for s, x in v.items():
                        out[key][s][i] = x
                else:
                    out[key][i] = v
        return out

    def _row(self, i: int) -> dict[str, Any]:
        info: dict[str, Any] = {}
        for key in _KEY_ORDER:
            col = self._cols[key]
            if isinstance(col, dict):
                info[key] = {s: c[i].copy() for s, c in col.items()}
            elif col.dtype == object:
                info[key] = col[i]
            else:
                info[key] = col[i].item()
        return info
