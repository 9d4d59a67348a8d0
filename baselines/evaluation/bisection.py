"""The max-impulse bisection: per push direction, the largest impulse a policy survives.

Each (direction, sample) bisection is one pool job like an episode; its record is a line of
``bisection.jsonl``. :func:`capturability_summary` puts the robot's capturability bounds
beside the result.
"""

from __future__ import annotations

import functools
import math
import statistics
import time
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pushbench.baselines import confidence
from pushbench.baselines.evaluation import metrics
from pushbench.baselines.evaluation.episode import simulate
from pushbench.baselines.evaluation.protocol import EpisodeSpec
from pushbench.baselines.policies import PolicySpec, parse_policy
from pushbench.envs.disturbances.events import Push, event_to_dict
from pushbench.envs.suites import Suite

BISECT_DIRECTIONS: tuple[float, ...] = tuple(45.0 * k for k in range(8))
BISECT_SAMPLES = 4
"""Bisections per direction (gait phases k / n while walking, each with its own seed)."""
BISECT_REL_TOL = 0.02
"""Bisection resolution: it stops once the bracket is within this fraction of the value."""
BISECT_ABS_TOL = 0.01
"""N·s: the bracket width at which a bisection stops when nothing is survived (value 0)."""


def push_spec(
    policy: str | PolicySpec,
    motion: str,
    direction_deg: float,
    seed: int,
    impulse: float,
    push_at: float,
    duration: float,
    height: float,
    episode_duration_s: float,
    command: Sequence[float] | None,
    kick_leg: str | None,
    detection: bool,
    env_kwargs: Mapping[str, Any] | None,
    push_phase: float | None = None,
) -> EpisodeSpec:
    """One episode with a single push of ``impulse`` N·s (none at 0): the bisection's trial.

    The push starts at ``push_at`` s or, with ``push_phase``, at the first crossing of that
    gait phase after ``push_at`` (walking), as the suites' pushes do."""
    events: tuple[dict[str, Any], ...] = ()
    if impulse > 0.0:
        push = Push(
            force=impulse / duration,
            duration=duration,
            direction_deg=direction_deg,
            start_time=push_at,
            start_phase=push_phase,
            height=height,
        )
        events = (event_to_dict(push),)
    if command is None:
        command = (0.1, 0.0, 0.0) if motion == "walk" else (0.0, 0.0, 0.0)
    return EpisodeSpec(
        motion=motion,
        command=tuple(float(c) for c in command),
        kick_leg=(kick_leg or "left") if motion == "kick" else None,
        seed=seed,
        events=events,
        duration_s=episode_duration_s,
        policy=policy,
        detection=detection,
        env_kwargs=dict(env_kwargs or {}),
    )


def bisect_impulse(
    policy: str | PolicySpec,
    motion: str,
    direction_deg: float,
    seed: int,
    lo: float = 0.0,
    hi: float = 8.0,
    rel_tol: float = BISECT_REL_TOL,
    abs_tol: float = BISECT_ABS_TOL,
    max_halvings: int = 30,
    push_at: float = 2.0,
    push_phase: float | None = None,
    duration: float = 0.1,
    height: float = 0.08,
    episode_duration_s: float = 5.0,
    command: Sequence[float] | None = None,
    kick_leg: str | None = None,
    detection: bool = False,
    env_kwargs: Mapping[str, Any] | None = None,
) -> tuple[float, list[tuple[float, bool]]]:
    """:func:`largest_survivable_impulse` plus its trials ``[(impulse, survived)]``
    (``policy``: a name, parsed once here, or a :class:`~pushbench.baselines.policies.
    PolicySpec`)."""
    policy = parse_policy(policy)
    if not (0.0 <= lo < hi and math.isfinite(hi)):
        raise ValueError(f"bisection needs 0 <= lo < hi (finite), got lo={lo!r}, hi={hi!r}")
    if not (math.isfinite(rel_tol) and 0.0 < rel_tol < 1.0):
        raise ValueError(f"rel_tol must be in (0, 1), got {rel_tol!r}")
    if not (math.isfinite(abs_tol) and abs_tol > 0.0):
        raise ValueError(f"abs_tol must be a finite number > 0 N·s, got {abs_tol!r}")
    if not (isinstance(max_halvings, int) and max_halvings >= 1):
        raise ValueError(f"max_halvings must be an int >= 1, got {max_halvings!r}")
    if not push_at + duration < episode_duration_s:
        raise ValueError(
            f"the push ({push_at} s + {duration} s) must end before the episode "
            f"({episode_duration_s} s)"
        )
    trials: list[tuple[float, bool]] = []

    def ok(impulse: float) -> bool:
        spec = push_spec(
            policy, motion, direction_deg, seed, impulse, push_at, duration, height,
            episode_duration_s, command, kick_leg, detection, env_kwargs, push_phase,
        )  # fmt: skip
        alive = bool(simulate(spec)["survived"])
        trials.append((impulse, alive))
        return alive

    if ok(hi):
        return hi, trials
    for _ in range(max_halvings):
        if hi - lo <= max(rel_tol * lo, abs_tol):
            break
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo, trials


def largest_survivable_impulse(*args: Any, **kwargs: Any) -> float:
    """Largest push impulse (N·s) in ``direction_deg`` the policy survives, by bisection
    (the arguments of :func:`bisect_impulse`, without its trial list).

    One seed, one push of ``duration`` s at ``push_at`` s (or the first crossing of gait
    phase ``push_phase`` after it), ``height`` m above the trunk origin. ``hi`` is tried
    first (returned if survived); then ``[lo, hi]`` is halved, assuming ``lo`` survives
    (``lo=0`` is no push at all), until the failed ``hi`` is within ``rel_tol`` of the
    survived ``lo`` (``abs_tol`` N·s while nothing is survived), at most ``max_halvings``
    times: the answer is within ``rel_tol`` of *a* threshold. Survival need not be monotone in
    the impulse (a bigger push can land a lucky step): bisection finds *a* crossing, which is
    why the grid metric :func:`~.metrics.max_impulse_by_direction` is kept alongside it,
    and why the runner bisects several gait phases and seeds per direction.
    """
    return bisect_impulse(*args, **kwargs)[0]


@dataclass(frozen=True)
class BisectionTask:
    """One (direction, sample) bisection (a pool job like an episode). ``policy``: the
    run's parsed policy (None: parsed from ``identity["policy"]``, the name it records)."""

    identity: Mapping[str, Any]
    config: Mapping[str, Any]
    policy: PolicySpec | None = None


def run_bisection(task: BisectionTask) -> dict[str, Any]:
    """Top-level (spawn-safe) worker: one bisection → its JSON record."""
    t0 = time.perf_counter()
    c = {k: v for k, v in task.config.items() if k != "sample"}  # bisect_impulse's arguments
    policy = task.policy if task.policy is not None else task.identity["policy"]
    value, trials = bisect_impulse(policy, **c, env_kwargs=task.identity["env_kwargs"])
    return {
        **task.identity,
        "config": dict(task.config),
        "max_impulse": value,
        "trials": [[imp, ok] for imp, ok in trials],
        "wall_time_s": time.perf_counter() - t0,
    }


def bisection_configs(
    suite: Suite,
    lo: float = 0.0,
    hi: float = 8.0,
    samples: int = BISECT_SAMPLES,
    rel_tol: float = BISECT_REL_TOL,
) -> list[dict[str, Any]]:
    """The bisections' settings, ``samples`` per direction, taken from the suite so they match
    its pushes: its most common motion (and that motion's first command / kick leg), the
    median start, duration and height of its pushes (2 s, 0.1 s, 8 cm without pushes), its
    episode length. Sample ``j`` of direction ``k`` has seed ``k * samples + j`` and, while
    walking, pushes at the first crossing of gait phase ``j / samples`` after the start (the
    stance foot differs between phases, so one phase alone would make a symmetric robot look
    lopsided); the seeds and phases are fixed, so a rerun is the same experiment."""
    if not (isinstance(samples, int) and samples >= 1):
        raise ValueError(f"samples (bisections per direction) must be an int >= 1, got {samples!r}")
    motion = Counter(ep.motion for ep in suite).most_common(1)[0][0]
    first = next(ep for ep in suite if ep.motion == motion)
    pushes = [e for ep in suite for e in ep.disturbances if isinstance(e, Push)]

    def med(values: list[float], default: float) -> float:
        return float(statistics.median(values)) if values else default

    push_at = med([p.start_time for p in pushes], 2.0)
    duration = med([p.duration for p in pushes], 0.1)
    return [
        {
            "motion": motion,
            "command": list(first.command),
            "kick_leg": first.kick_leg,
            "direction_deg": d,
            "sample": j,
            "seed": k * samples + j,
            "lo": float(lo),
            "hi": float(hi),
            "rel_tol": float(rel_tol),
            "push_at": push_at,
            "push_phase": round(j / samples, 6) if motion == "walk" else None,
            "duration": duration,
            "height": med([p.height for p in pushes], 0.08),
            # 1 s to fall after the push; a phase crossing waits up to a gait period (< 1 s)
            "episode_duration_s": max(
                suite.episode_duration_s, push_at + duration + (2.0 if motion == "walk" else 1.0)
            ),
        }
        for k, d in enumerate(BISECT_DIRECTIONS)
        for j in range(samples)
    ]


def bisection_key(config: Mapping[str, Any]) -> tuple[str, int]:
    return metrics.direction_key(config["direction_deg"]), int(config["sample"])


def bisection_values(
    configs: Sequence[Mapping[str, Any]], done: Mapping[tuple[str, int], Mapping[str, Any]]
) -> dict[str, Any]:
    """The summary's bisection keys from the finished samples (configs in order)."""
    samples: dict[str, list[float]] = {}
    for c in configs:
        d, j = bisection_key(c)
        samples.setdefault(d, []).append(float(done[(d, j)]["max_impulse"]))
    per_dir = {d: float(np.mean(v)) for d, v in samples.items()}
    shared = {
        k: v
        for k, v in configs[0].items()
        if k not in ("direction_deg", "seed", "sample", "push_phase")
    }
    n = len(next(iter(samples.values())))
    return {
        "max_impulse_bisection_by_direction": per_dir,
        "max_impulse_bisection_by_direction_ci95": {
            d: confidence.mean_ci(v) for d, v in samples.items()
        },
        "max_impulse_bisection_samples": samples,
        "max_impulse_bisection_mean": confidence.stratified_mean(samples),
        "max_impulse_bisection_mean_ci95": confidence.stratified_mean_ci(samples),
        "bisection": {
            **shared,
            "samples_per_direction": n,
            "push_phases": [c["push_phase"] for c in configs[:n]],
            "seeds": {d: [c["seed"] for c in configs if bisection_key(c)[0] == d] for d in samples},
        },
    }


@functools.lru_cache(maxsize=4)
def _capturability(robot: str = "kidsize") -> Any:
    from pushbench.envs.robots import get_robot

    # Step time: one swing of the robot's gait (Robot.step_time).
    return get_robot(robot).capturability()


def capturability_summary(bisection: Mapping[str, float], robot: str = "kidsize") -> dict[str, Any]:
    """The ceiling beside a run's bisection: ``capturability_bound_by_direction`` (direction
    → {"0", "1", "2"} steps → N·s, :mod:`pushbench.envs.robot.capturability`), its step time, and
    the bisection values as fractions of the one-step bound (per direction and of the means)."""
    cap = _capturability(robot)
    bounds = {d: cap.bound_by_direction[d] for d in bisection if d in cap.bound_by_direction}
    frac = {d: bisection[d] / b["1"] for d, b in bounds.items()}
    mean_bis = sum(bisection[d] for d in bounds) / len(bounds) if bounds else None
    mean_one = sum(b["1"] for b in bounds.values()) / len(bounds) if bounds else None
    return {
        "capturability_bound_by_direction": bounds,
        "capturability_step_time_s": cap.step_time,
        "max_impulse_bisection_fraction_of_one_step_by_direction": frac,
        "max_impulse_bisection_fraction_of_one_step": (
            mean_bis / mean_one if mean_bis is not None and mean_one else None
        ),
    }


__all__ = [
    "BISECT_ABS_TOL",
    "BISECT_DIRECTIONS",
    "BISECT_REL_TOL",
    "BISECT_SAMPLES",
    "BisectionTask",
    "bisect_impulse",
    "bisection_configs",
    "bisection_key",
    "bisection_values",
    "capturability_summary",
    "largest_survivable_impulse",
    "push_spec",
    "run_bisection",
]
