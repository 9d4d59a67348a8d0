"""Recording the training episodes for ``pushbench tune-filter`` and digitising them.

Open-loop episodes (zero actions, no reaction) of the training suites, each step MuJoCo's
IMU-site specific force and body rates (SI, before the ADC) and the true attitude, cached as
one ``.npz``; then the counts of a fresh IMU unit per episode (seeded from the episode's seed)
as the filter sees them, with the scored samples and the push windows. The evaluation suites
are never run.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from pushbench.envs.disturbances.events import is_mechanical
from pushbench.envs.sensing.imu import ImuModel, ImuParams
from pushbench.envs.sensing.imu_calibration import ImuCalibration, tilt_and_rate_counts
from pushbench.envs.sensing.kalman_gain import DEFAULT_DT

GROUPS: tuple[str, ...] = ("walk", "stand", "kick", "push")
UNDISTURBED_SUITE = "train-undisturbed-v0"
PUSH_SUITE = "train-push-v0"
MAX_ANGLE_RAD = math.radians(20.0)  # the paper: only [-20°, 20°] matters for detection
SKIP_S = 0.5  # the first half second is the filter's start from 0, not its accuracy
PUSH_WINDOW_S = 0.5  # rate lag: from each push's start for this long
MAX_LAG_STEPS = 10


# ----------------------------------------------------------------------------- recording
@dataclass(frozen=True)
class Episode:
    """One recorded episode: SI sensor values (T, 3), truth (T, 4), times (T,)."""

    id: str
    group: str
    seed: int
    t: NDArray[np.float64]
    acc_si: NDArray[np.float64]
    gyro_si: NDArray[np.float64]
    truth: NDArray[np.float64]  # roll, pitch (rad), roll rate, pitch rate (rad/s)
    fall_time: float  # nan: no fall
    pushes: tuple[float, ...]  # start times (s)


def select_jobs(walk: int, stand: int, kick: int, push: int) -> list[tuple[str, int, str]]:
    """The first ``walk``/``stand``/``kick`` undisturbed and ``push`` pushed training episodes,
    in suite order: (suite, index, group)."""
    from pushbench.envs.suites import load_suite

    for name, n in (("walk", walk), ("stand", stand), ("kick", kick), ("push", push)):
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"{name}={n!r} must be an integer >= 0 (episodes of that group)")
    want = {"walk": walk, "stand": stand, "kick": kick}
    jobs: list[tuple[str, int, str]] = []
    for i, ep in enumerate(load_suite(UNDISTURBED_SUITE).episodes):
        if want.get(ep.motion, 0) > 0:
            want[ep.motion] -= 1
            jobs.append((UNDISTURBED_SUITE, i, ep.motion))
    pushed = load_suite(PUSH_SUITE).episodes
    jobs += [(PUSH_SUITE, i, "push") for i in range(min(push, len(pushed)))]
    return jobs


def record_episode(job: tuple[str, int, str]) -> Episode:
    """Simulate one training episode open loop and keep the SI sensor values and the truth."""
    from pushbench.baselines.evaluation import EpisodeSpec, make_env
    from pushbench.envs.sensing.imu import MujocoImuReader
    from pushbench.envs.suites import load_suite

    suite_name, index, group = job
    suite = load_suite(suite_name)
    ep = suite.episodes[index]
    # The protocol's env of that episode, open loop (the runner's own construction).
    env = make_env(EpisodeSpec.from_suite(suite, index, "no-reflex")).unwrapped
    reader = MujocoImuReader.from_spec(env.model, env.sim.spec)
    _, info = env.reset(seed=ep.seed)
    reader.start_period(env.data)  # in step with the env's own reader
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    t, acc, gyro, truth = [], [], [], []
    for _ in range(round(suite.episode_duration_s / env.control_dt)):
        _, _, terminated, truncated, info = env.step(zero)
        if info["physics_diverged"]:
            break
        a, w = reader.read_period_mean(env.data, env.control_dt)  # what the env's IMU read
        t.append(info["time"])
        acc.append(a)
        gyro.append(w)
        truth.append(
            [info["true_roll"], info["true_pitch"], info["true_roll_rate"], info["true_pitch_rate"]]
        )
        if terminated or truncated:
            break
    env.close()
    pushes = tuple(float(d["start_time"]) for d in info["disturbances"] if is_mechanical(d["type"]))
    return Episode(
        id=ep.id,
        group=group,
        seed=int(ep.seed),
        t=np.asarray(t),
        acc_si=np.asarray(acc),
        gyro_si=np.asarray(gyro),
        truth=np.asarray(truth),
        fall_time=float(info["fall_time"]) if info["fallen"] else math.nan,
        pushes=pushes,
    )


def _cache_path(cache_dir: Path, jobs: list[tuple[str, int, str]]) -> Path:
    from pushbench.envs.suites import content_hash, load_suite

    suites = (UNDISTURBED_SUITE, PUSH_SUITE)
    # The recording holds the period-mean accelerometer (ImuParams.acc_period_mean).
    key = json.dumps([[content_hash(load_suite(s)) for s in suites], jobs, "period-mean"])
    return cache_dir / f"filter_truth_{hashlib.sha256(key.encode()).hexdigest()[:12]}.npz"


def record(
    jobs: list[tuple[str, int, str]], cache_dir: Path, workers: int = 1
) -> tuple[list[Episode], bool]:
    """The episodes from the cache, or simulated and cached (the sensor values do not depend
    on the filter: the motions are open loop)."""
    path = _cache_path(cache_dir, jobs)
    if path.exists():
        return load_episodes(path), True
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as pool:
            episodes = list(pool.map(record_episode, jobs))
    else:
        episodes = [record_episode(j) for j in jobs]
    save_episodes(path, episodes)
    return episodes, False


def save_episodes(path: Path, episodes: Sequence[Episode]) -> None:
    """One compressed ``.npz`` (written to a temporary name, then moved: never half a file)."""
    arrays: dict[str, NDArray] = {}
    meta = []
    for i, e in enumerate(episodes):
        for name in ("t", "acc_si", "gyro_si", "truth"):
            arrays[f"{i}_{name}"] = getattr(e, name)
        meta.append([e.id, e.group, e.seed, e.fall_time, list(e.pushes)])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **arrays)
    os.replace(tmp, path)


def load_episodes(path: Path) -> list[Episode]:
    z = np.load(path, allow_pickle=False)
    out = []
    for i, (eid, group, seed, fall, pushes) in enumerate(json.loads(str(z["meta"]))):
        out.append(
            Episode(
                eid,
                group,
                int(seed),
                *(z[f"{i}_{n}"] for n in ("t", "acc_si", "gyro_si", "truth")),
                fall_time=float(fall),
                pushes=tuple(pushes),
            )
        )
    return out


# ----------------------------------------------------------------------------- measurements
@dataclass(frozen=True)
class Measured:
    """One episode as the filter sees it: linearised accelerometer angle and gyro rate (T, 2),
    per axis, decoded from the counts with the nominal calibration; the truth; the scored
    samples; the push windows."""

    group: str
    z_angle: NDArray[np.float64]
    z_rate: NDArray[np.float64]
    acc_counts: NDArray[np.int32]
    gyro_counts: NDArray[np.int32]
    truth: NDArray[np.float64]
    scored: NDArray[np.bool_]
    push_windows: tuple[tuple[int, int], ...]


def digitise(
    episodes: Sequence[Episode],
    imu: ImuParams | None = None,
    calibration: ImuCalibration | None = None,
) -> list[Measured]:
    """Counts of each episode from a fresh IMU unit seeded with the episode's seed."""
    imu = imu or ImuParams()
    cal = calibration or imu.nominal_calibration()
    out = []
    for e in episodes:
        seq = ImuModel(imu, np.random.default_rng(e.seed)).sample_sequence(e.acc_si, e.gyro_si)
        tilt, rate = tilt_and_rate_counts(cal, seq.acc_counts, seq.gyro_counts, len(e.t))
        alive = np.ones(len(e.t), dtype=bool)
        if math.isfinite(e.fall_time):
            alive = e.t < e.fall_time
        # Once the trunk has passed 20° the sample stays out (a fall in progress).
        upright = np.cumprod(np.all(np.abs(e.truth[:, :2]) <= MAX_ANGLE_RAD, axis=1)) > 0
        scored = alive & upright & (e.t >= SKIP_S)
        dt = float(e.t[1] - e.t[0]) if len(e.t) > 1 else DEFAULT_DT
        windows = []
        for p in e.pushes:
            lo = int(np.searchsorted(e.t, p))
            hi = int(np.searchsorted(e.t, p + PUSH_WINDOW_S))
            hi = min(hi, int(np.sum(alive & upright)))
            if hi - lo > 2 * MAX_LAG_STEPS:
                windows.append((lo, hi))
        del dt
        out.append(
            Measured(
                e.group,
                tilt / cal.f_a,
                rate / cal.f_omega,
                seq.acc_counts,
                seq.gyro_counts,
                e.truth,
                scored,
                tuple(windows),
            )
        )
    return out
