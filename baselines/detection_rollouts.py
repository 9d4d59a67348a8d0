"""Detection-track rollouts of the training split, recorded for tuning detectors.

Open loop (zero actions in ``action_mode="step"``, so no lunge ever starts) over
``train-push-v0`` and ``train-undisturbed-v0``, the training split; the evaluation suites are
never run here. Per step the filtered ``roll``, ``pitch``, ``roll_rate``, ``pitch_rate`` are
recorded with the env's fall label and the actual push start times, into a cache file so
reruns are fast. ``pushbench tune-classifier``, ``tune-filter`` and ``train-detector`` read
them; the scoring is the benchmark's own rule
(:mod:`pushbench.baselines.detection_scoring`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pushbench.baselines import detection_scoring
from pushbench.baselines.evaluation import EpisodeSpec, make_env
from pushbench.baselines.evaluation.backends import make_executor
from pushbench.baselines.policy_api import Detector
from pushbench.envs.disturbances.events import is_mechanical
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.envs.suites import content_hash, load_suite

SUITES: tuple[str, str] = ("train-push-v0", "train-undisturbed-v0")


def rollout(job: tuple[str, int], env_kwargs: Mapping[str, Any] | None = None) -> dict:
    """One open-loop episode: per-step filtered obs, times, pushes and the fall label
    (``env_kwargs``: over the suite's, e.g. ``{"imu_filter": "fixed_point_bias"}``)."""
    suite_name, index = job
    suite = load_suite(suite_name)
    ep = suite.episodes[index]
    # The protocol's env of that episode, open loop (the runner's own construction).
    spec = EpisodeSpec.from_suite(suite, index, "no-reflex", env_kwargs=env_kwargs)
    env = make_env(spec).unwrapped
    obs, info = env.reset(seed=ep.seed)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    n = round(suite.episode_duration_s / CONTROL_DT)
    rows, times = [], []
    for _ in range(n):
        obs, _, terminated, truncated, info = env.step(zero)
        rows.append(obs[:4].copy())
        times.append(info["time"])
        if terminated or truncated:
            break
    env.close()
    pushes = [d["start_time"] for d in info["disturbances"] if is_mechanical(d["type"])]
    return {
        "suite": suite_name,
        "id": ep.id,
        "motion": ep.motion,
        "obs": np.asarray(rows, dtype=np.float64),
        "t": np.asarray(times, dtype=np.float64),
        "fall_time": float(info["fall_time"]) if info["fallen"] else math.nan,
        "diverged": bool(info["physics_diverged"]),
        "pushes": pushes,
    }


def check_env_kwargs(env_kwargs: Mapping[str, Any]) -> None:
    """A ValueError naming the problem when the rollouts' env cannot be built with
    ``env_kwargs`` (an unknown key, a bad value), before any worker starts."""
    suite = load_suite(SUITES[0])
    try:
        make_env(EpisodeSpec.from_suite(suite, 0, "no-reflex", env_kwargs=env_kwargs)).close()
    except TypeError as exc:  # gymnasium's "unexpected keyword argument ..." (one line)
        why = str(exc).split(" was raised from the environment creator")[0]
        raise ValueError(f"--env-kwargs {dict(env_kwargs)}: {why}") from None
    except ValueError as exc:
        raise ValueError(f"--env-kwargs: {exc}") from None


@dataclass
class Data:
    """All recorded episodes, concatenated (``start[i]:stop[i]`` is episode ``i``)."""

    obs: np.ndarray  # (N, 4): roll, pitch, roll_rate, pitch_rate
    t: np.ndarray
    start: np.ndarray
    stop: np.ndarray
    undisturbed: np.ndarray  # bool per episode
    fall_time: np.ndarray  # nan = no fall
    pushes: list[list[float]]
    ids: list[str]
    motions: list[str]


def rollout_jobs(episodes: int | None) -> list[tuple[str, int]]:
    jobs = []
    for name in SUITES:
        n = len(load_suite(name))
        jobs += [(name, i) for i in range(n if episodes is None else min(n, episodes))]
    return jobs


def cache_path(
    cache_dir: Path, jobs: list[tuple[str, int]], env_kwargs: Mapping[str, Any] | None = None
) -> Path:
    from pushbench.envs.sensing.fixed_point_filter import gain_for
    from pushbench.envs.sensing.kalman_gain import DEFAULT_BIAS_Q, DEFAULT_BIAS_R

    # The cached observations are the filter's output: a new default Q/R is a new cache.
    gain = gain_for(CONTROL_DT, None, None).tolist()
    parts: list[Any] = [[content_hash(load_suite(s)) for s in SUITES], jobs, gain]
    if env_kwargs:  # (without, the key of the caches written before env kwargs existed)
        bias_qr = [np.asarray(DEFAULT_BIAS_Q).tolist(), np.asarray(DEFAULT_BIAS_R).tolist()]
        parts += [sorted((k, repr(v)) for k, v in env_kwargs.items()), bias_qr]
    key = json.dumps(parts)
    return cache_dir / f"rollouts_{hashlib.sha256(key.encode()).hexdigest()[:12]}.npz"


def record(
    episodes: int | None,
    workers: int,
    cache_dir: Path,
    backend: str = "process",
    address: str | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
) -> tuple[Data, float, bool]:
    """The rollouts from the cache, or simulated (``workers`` on ``backend``) and cached;
    ``env_kwargs`` go to every episode's env (over the suite's) and into the cache key."""
    jobs = rollout_jobs(episodes)
    path = cache_path(cache_dir, jobs, env_kwargs)
    t0 = time.perf_counter()
    if path.exists():
        z = np.load(path, allow_pickle=False)
        meta = json.loads(str(z["meta"]))
        data = Data(
            z["obs"],
            z["t"],
            z["start"],
            z["stop"],
            z["undisturbed"],
            z["fall_time"],
            meta["pushes"],
            meta["ids"],
            meta["motions"],
        )
        return data, time.perf_counter() - t0, True
    with make_executor(backend, workers, address) as executor:
        task = functools.partial(rollout, env_kwargs=dict(env_kwargs)) if env_kwargs else rollout
        results = executor.map(task, jobs)
    lengths = np.array([len(r["t"]) for r in results])
    stop = np.cumsum(lengths)
    data = Data(
        obs=np.concatenate([r["obs"] for r in results]),
        t=np.concatenate([r["t"] for r in results]),
        start=stop - lengths,
        stop=stop,
        undisturbed=np.array([r["suite"] == SUITES[1] for r in results]),
        fall_time=np.array([r["fall_time"] for r in results]),
        pushes=[r["pushes"] for r in results],
        ids=[r["id"] for r in results],
        motions=[r["motion"] for r in results],
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    meta = json.dumps({"pushes": data.pushes, "ids": data.ids, "motions": data.motions})
    np.savez_compressed(
        tmp,
        obs=data.obs,
        t=data.t,
        start=data.start,
        stop=data.stop,
        undisturbed=data.undisturbed,
        fall_time=data.fall_time,
        meta=np.array(meta),
    )
    os.replace(tmp, path)
    return data, time.perf_counter() - t0, False


@dataclass
class Windows:
    """The benchmark's rule on the recorded steps, plus the information-only mask."""

    rule: detection_scoring.Windows
    near_mask: np.ndarray  # pushed episodes outside fall windows (information only)
    near_minutes: float

    @property
    def fall_eps(self) -> np.ndarray:
        return self.rule.fall_eps

    @property
    def fa_minutes(self) -> float:
        return self.rule.fa_minutes


def windows(data: Data) -> Windows:
    """:func:`pushbench.baselines.detection_scoring.windows` of the rollouts, and the
    steps of pushed episodes outside their fall window (alarms there are reported, not scored)."""
    rule = detection_scoring.windows(
        data.t, data.start, data.stop, data.fall_time, data.pushes, data.undisturbed, CONTROL_DT
    )
    near = np.zeros(len(data.t), dtype=bool)
    for i, (a, b) in enumerate(zip(data.start, data.stop, strict=True)):
        if not data.undisturbed[i]:
            near[a:b] = True
    for lo, hi in zip(rule.w_start, rule.w_stop, strict=True):
        near[lo:hi] = False
    return Windows(rule, near, near.sum() * CONTROL_DT / 60.0)


def evaluate_scores(
    score: np.ndarray, data: Data, w: Windows, ts: np.ndarray, near: bool = True
) -> dict:
    """Detection rate, median lead and false alarms per minute for each threshold in ``ts``,
    by the benchmark's rule (``near``: also the onsets on pushed motion outside fall
    windows, information only). A threshold that detects nothing has lead 0 (no warning)."""
    out = detection_scoring.threshold_sweep(score, data.t, w.rule, ts)
    out["lead"] = np.nan_to_num(out["lead"], nan=0.0)
    if near:
        counts = detection_scoring.onset_counts(score, w.near_mask, data.start, ts)
        out["near"] = counts / max(w.near_minutes, 1e-9)
    return out


def check_with_detector(detector_factory: Callable[[], Detector], data: Data, w: Windows) -> dict:
    """The figures of a real per-step detector on the cached rollouts (the rule above)."""
    score = np.empty(len(data.t))
    for a, b in zip(data.start, data.stop, strict=True):
        det = detector_factory()
        for k in range(a, b):
            r, p, rr, pr = data.obs[k].tolist()
            score[k] = det.update(r, p, rr, pr).score
    # unstable = score > 1: the threshold sweep at t = 1 (score scale of the real detector)
    m = evaluate_scores(score, data, w, np.array([1.0]))
    return {k: float(v[0]) for k, v in m.items()}


__all__ = [
    "SUITES",
    "Data",
    "Windows",
    "cache_path",
    "check_env_kwargs",
    "check_with_detector",
    "evaluate_scores",
    "record",
    "rollout",
    "rollout_jobs",
    "windows",
]
