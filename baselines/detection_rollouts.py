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
WALK_COMMANDS = "walk-commands"
"""The job group of the extra undisturbed walks (``record(walk_commands=N)``): N episodes at
each of walk-undisturbed-v0's seven walking commands (its commands, not its seeds: training
seeds from :data:`WALK_COMMANDS_SEED`), :data:`WALK_COMMANDS_S` long. train-undisturbed-v0
walks at random commands up to 0.16 m/s, so a detector tuned on it alone never saw the
benchmark's 0.2 m/s gait."""
WALK_COMMANDS_SEED = 3_900_000
WALK_COMMANDS_S = 20.0


def rollout(job: tuple[str, int], env_kwargs: Mapping[str, Any] | None = None) -> dict:
    """One open-loop episode: per-step filtered obs, times, pushes and the fall label
    (``env_kwargs``: over the suite's, e.g. ``{"imu_filter": "fixed_point_bias"}``)."""
    suite_name, index = job
    spec = _episode_spec(suite_name, index, env_kwargs)
    # The protocol's env of that episode, open loop (the runner's own construction).
    env = make_env(spec).unwrapped
    obs, info = env.reset(seed=spec.seed)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    n = round(spec.duration_s / CONTROL_DT)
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
        "id": f"{WALK_COMMANDS}-{index}" if suite_name == WALK_COMMANDS else _suite_id(job),
        "motion": spec.motion,
        "obs": np.asarray(rows, dtype=np.float64),
        "t": np.asarray(times, dtype=np.float64),
        "fall_time": float(info["fall_time"]) if info["fallen"] else math.nan,
        "diverged": bool(info["physics_diverged"]),
        "pushes": pushes,
    }


def _episode_spec(suite_name: str, index: int, env_kwargs: Mapping[str, Any] | None) -> EpisodeSpec:
    if suite_name == WALK_COMMANDS:
        from pushbench.baselines.zoo import UNDISTURBED_WALK_COMMANDS

        command = UNDISTURBED_WALK_COMMANDS[index % len(UNDISTURBED_WALK_COMMANDS)]
        return EpisodeSpec(
            motion="walk",
            command=command,
            kick_leg=None,
            seed=WALK_COMMANDS_SEED + index,
            events=(),
            duration_s=WALK_COMMANDS_S,
            policy="no-reflex",
            env_kwargs=dict(env_kwargs or {}),
        )
    return EpisodeSpec.from_suite(load_suite(suite_name), index, "no-reflex", env_kwargs=env_kwargs)


def _suite_id(job: tuple[str, int]) -> str:
    return load_suite(job[0]).episodes[job[1]].id


def walk_command_jobs(per_command: int) -> list[tuple[str, int]]:
    """The extra undisturbed walks: ``per_command`` episodes at each of the seven commands."""
    from pushbench.baselines.zoo import UNDISTURBED_WALK_COMMANDS

    return [(WALK_COMMANDS, i) for i in range(per_command * len(UNDISTURBED_WALK_COMMANDS))]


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
    if any(name == WALK_COMMANDS for name, _ in jobs):
        parts.append([WALK_COMMANDS_SEED, WALK_COMMANDS_S])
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
    walk_commands: int = 0,
) -> tuple[Data, float, bool]:
    """The rollouts from the cache, or simulated (``workers`` on ``backend``) and cached;
    ``env_kwargs`` go to every episode's env (over the suite's) and into the cache key;
    ``walk_commands`` adds that many undisturbed walks per benchmark command
    (:data:`WALK_COMMANDS`, cached apart). Returns (data, seconds, all from the cache)."""
    if walk_commands < 0:
        raise ValueError(f"walk_commands must be >= 0, got {walk_commands}")
    t0 = time.perf_counter()
    run = (workers, cache_dir, backend, address, env_kwargs)
    data, cached = _record_jobs(rollout_jobs(episodes), *run)
    if walk_commands:
        extra, extra_cached = _record_jobs(walk_command_jobs(walk_commands), *run)
        data, cached = _concat(data, extra), cached and extra_cached
    return data, time.perf_counter() - t0, cached


def _concat(a: Data, b: Data) -> Data:
    return Data(
        obs=np.concatenate([a.obs, b.obs]),
        t=np.concatenate([a.t, b.t]),
        start=np.concatenate([a.start, b.start + len(a.t)]),
        stop=np.concatenate([a.stop, b.stop + len(a.t)]),
        undisturbed=np.concatenate([a.undisturbed, b.undisturbed]),
        fall_time=np.concatenate([a.fall_time, b.fall_time]),
        pushes=[*a.pushes, *b.pushes],
        ids=[*a.ids, *b.ids],
        motions=[*a.motions, *b.motions],
    )


def _record_jobs(
    jobs: list[tuple[str, int]],
    workers: int,
    cache_dir: Path,
    backend: str,
    address: str | None,
    env_kwargs: Mapping[str, Any] | None,
) -> tuple[Data, bool]:
    path = cache_path(cache_dir, jobs, env_kwargs)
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
        return data, True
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
        undisturbed=np.array([r["suite"] in (SUITES[1], WALK_COMMANDS) for r in results]),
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
    return data, False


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
    "WALK_COMMANDS",
    "WALK_COMMANDS_S",
    "WALK_COMMANDS_SEED",
    "Data",
    "Windows",
    "cache_path",
    "check_env_kwargs",
    "check_with_detector",
    "evaluate_scores",
    "record",
    "rollout",
    "rollout_jobs",
    "walk_command_jobs",
    "windows",
]
