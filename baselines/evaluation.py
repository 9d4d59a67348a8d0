"""The benchmark runner: a policy over a suite, one JSON line per episode, then a summary.

Protocol: every suite episode is
``gym.make("pushbench/<Motion>-v0", command=…, kick_leg=…, disturbances=<the episode's
events>, max_episode_steps=round(duration / 10 ms))`` then ``reset(seed=episode.seed)`` and the
policy stepped to the end. Two tracks:

* ``recovery`` (closed loop): the policy's actions go to the env.
* ``detection`` (open loop): the env gets zero actions (the reaction is disabled) while the
  policy is still called every step so its detector runs; alarms are scored against the
  simulator's fall labels.

Results are written to ``out/episodes.jsonl`` as each episode finishes (append, flush,
fsync), so an interrupted run loses at most the episodes in flight; re-running with the same
``out`` resumes (episodes already there are skipped) and refuses a folder that holds another
suite, policy, track or env configuration. Episodes are seeded and independent, so the
records do not depend on the worker count, the backend they run on (a process pool or Ray
tasks, :mod:`pushbench.baselines.backends`) or the order episodes finish in; the summary sorts
them by suite index. Metric definitions live in :mod:`pushbench.envs.metrics` (and the
README); the 95 % intervals and paired comparisons in :mod:`pushbench.baselines.confidence`.

Ctrl-C (``KeyboardInterrupt``) stops the run cleanly: workers ignore SIGINT, the episodes
already saved stay saved, and :class:`EvaluationInterrupted` says how many; rerunning the
same call resumes.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import statistics
import time
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import pushbench
from pushbench.baselines import confidence
from pushbench.baselines.backends import check_backend, make_executor
from pushbench.baselines.policies import checkpoint_env_kwargs, make_policy, policy_env_kwargs
from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs import metrics
from pushbench.envs.disturbance_events import Push, event_from_dict, event_to_dict
from pushbench.envs.suites import Suite, content_hash, load_suite

ENV_IDS: dict[str, str] = {
    "stand": "pushbench/Stand-v0",
    "walk": "pushbench/Walk-v0",
    "kick": "pushbench/Kick-v0",
}
CONTROL_DT = 0.01
TRACKS: tuple[str, ...] = ("recovery", "detection")
EPISODES_FILE = "episodes.jsonl"
BISECTION_FILE = "bisection.jsonl"
BISECT_DIRECTIONS: tuple[float, ...] = tuple(45.0 * k for k in range(8))
BISECT_SAMPLES = 4
"""Bisections per direction (gait phases k / n while walking, each with its own seed)."""
BISECT_REL_TOL = 0.02
"""Bisection resolution: it stops once the bracket is within this fraction of the value."""
BISECT_ABS_TOL = 0.01
"""N·s: the bracket width at which a bisection stops when nothing is survived (value 0)."""
RECORD_VERSION = 2
"""What an episode or bisection record means. 2: records carry ``lunge_onsets``; a
bisection record is one (direction, gait phase, seed) sample bisected to a relative
resolution. A folder of another version is refused, not mixed."""
IDENTITY_KEYS: tuple[str, ...] = (
    "record_version",
    "suite",
    "suite_hash",
    "policy",
    "policy_sha256",
    "track",
    "env_kwargs",
    "pushbench_version",
)
"""What makes two records part of the same experiment (resume refuses anything else): a
results folder of another pushbench version is refused, not silently extended."""
TIMING_KEYS: frozenset[str] = frozenset({"wall_time_s"})
"""Record fields that depend on the machine, not on the experiment."""
_RESERVED_ENV_KWARGS = frozenset({"motion", "command", "kick_leg", "disturbances"})


# ----------------------------------------------------------------------------- one episode
@dataclass(frozen=True)
class EpisodeSpec:
    """Everything a worker needs to run one episode (plain data: it crosses processes)."""

    motion: str
    command: tuple[float, float, float]
    kick_leg: str | None
    seed: int
    events: tuple[dict[str, Any], ...]
    duration_s: float
    policy: str
    detection: bool = False
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def from_suite(
        cls,
        suite: Suite,
        index: int,
        policy: str,
        detection: bool = False,
        env_kwargs: Mapping[str, Any] | None = None,
    ) -> EpisodeSpec:
        """Episode ``index`` of ``suite``, run by ``policy``, as the protocol fixes it."""
        ep = suite.episodes[index]
        return cls(
            motion=ep.motion,
            command=ep.command,
            kick_leg=ep.kick_leg,
            seed=ep.seed,
            events=tuple(ep.to_dict()["disturbances"]),
            duration_s=suite.episode_duration_s,
            policy=policy,
            detection=detection,
            env_kwargs={**suite.env_kwargs, **dict(env_kwargs or {})},  # the suite's robot
        )


def make_env(spec: EpisodeSpec) -> gym.Env:
    """The env of one episode exactly as the protocol fixes it."""
    kwargs: dict[str, Any] = policy_env_kwargs(spec.policy, dict(spec.env_kwargs))
    kwargs["command"] = tuple(spec.command)
    if spec.kick_leg is not None:
        kwargs["kick_leg"] = spec.kick_leg
    kwargs["disturbances"] = [event_from_dict(e) for e in spec.events]
    return gym.make(
        ENV_IDS[spec.motion],
        max_episode_steps=round(spec.duration_s / CONTROL_DT),
        disable_env_checker=True,
        **kwargs,
    )


class _ScoreTrace:
    """Per-step detector bookkeeping kept O(1) per step (the hot loop runs ~10^5 times)."""

    def __init__(self) -> None:
        self.seen = False
        self.onsets: list[float] = []
        self.excursions: list[list[float]] = []
        self.peak = -math.inf
        self.peak_time: float | None = None
        self._unstable = False
        self._open: list[float] | None = None  # [start, end, peak, peak_time]

    def add(self, t: float, score: float, unstable: bool) -> None:
        self.seen = True
        if unstable and not self._unstable:
            self.onsets.append(t)
        self._unstable = unstable
        if not math.isfinite(score):
            score = -math.inf
        if score > self.peak:
            self.peak, self.peak_time = score, t
        if score > metrics.EXCURSION_FLOOR:
            if self._open is None:
                self._open = [t, t, score, t]
            else:
                self._open[1] = t
                if score > self._open[2]:
                    self._open[2], self._open[3] = score, t
        elif self._open is not None:
            self.excursions.append(self._open)
            self._open = None

    def close(self) -> None:
        if self._open is not None:
            self.excursions.append(self._open)
            self._open = None


def _t(seconds: Any) -> float:
    """Simulated times to the microsecond: the clock is a sum of 2 ms substeps, so the raw
    float carries 1e-16 noise that only bloats the records and the lead-time arithmetic."""
    return round(float(seconds), 6)


def _event_summary(event: Mapping[str, Any]) -> dict[str, Any]:
    keep = ("type", "start_time", "end_time", "direction_deg", "kind", "magnitude")
    out = {k: event[k] for k in keep if k in event}
    for k in ("start_time", "end_time"):
        if out.get(k) is not None:
            out[k] = _t(out[k])
    if event.get("type") == "push":
        out["impulse"] = event.get("impulse")
    elif event.get("type") == "collision":
        out["momentum"] = event.get("momentum")
        out["impulse"] = event.get("transferred_impulse")
        out["hit"] = event.get("hit")
    return out


def _mechanical(events: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return [e for e in events if e.get("type") in ("push", "collision")]


def _resumed(motion: str, command: Sequence[float], final: str, survived: bool) -> bool:
    """Back in its own motion at the end: a walk with a zero command settles to stand, and a
    kick ends standing, so those count."""
    if not survived:
        return False
    if motion == "walk":
        return final == "walk" or (final == "stand" and not any(command))
    if motion == "kick":
        return final in ("kick", "stand")
    return final == "stand"


def simulate(
    spec: EpisodeSpec, policy_factory: Callable[[PolicyContext], Any] | None = None
) -> dict[str, Any]:
    """Run one episode; return its outcome fields (no suite identity: see :func:`run_episode`).

    ``policy_factory`` builds the policy from the env's context instead of ``spec.policy``'s
    name (tuning scripts try parameters that no name stands for)."""
    t0 = time.perf_counter()
    env = make_env(spec)
    try:
        context = PolicyContext.from_env(env)
        policy = (policy_factory or (lambda c: make_policy(spec.policy, c)))(context)
        obs, info = env.reset(seed=spec.seed)
        dt = float(env.unwrapped.control_dt)
        force = env.unwrapped.data.actuator_force
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        trace = _ScoreTrace()
        state: Any = None
        t_obs = _t(info["time"])
        effort, lunging, steps = 0.0, False, 0
        lunge_onsets: list[float] = []
        first = True
        while True:
            action, state = policy.predict(
                obs, state=state, episode_start=np.array([first]), deterministic=True
            )
            first = False
            det = getattr(policy, "detection", None)
            if det is not None:
                trace.add(t_obs, float(det.score), bool(det.unstable))
            obs, _r, terminated, truncated, info = env.step(zero if spec.detection else action)
            steps += 1
            power = float(np.dot(force, force))
            if math.isfinite(power):  # a diverged step has NaN forces; it is flagged anyway
                effort += power * dt
            now_lunging = info["motion"] == "lunge"
            if now_lunging and not lunging:
                lunge_onsets.append(_t(info["time"]))
            lunging = now_lunging
            t_obs = _t(info["time"])
            if terminated or truncated:
                break
        trace.close()
    finally:
        env.close()
    fell = bool(info["fallen"])
    diverged = bool(info["physics_diverged"])
    events = [_event_summary(e) for e in info["disturbances"]]
    mech = _mechanical(events)
    first_push = mech[0] if mech else None
    scheduled_mech = sum(1 for e in spec.events if e.get("type") in ("push", "collision"))
    fall_time = _t(info["fall_time"]) if fell else None
    return {
        "motion": spec.motion,
        "command": list(spec.command),
        "fell": fell,
        "fall_time": fall_time,
        "fall_cause": info["fall_cause"],
        "physics_diverged": diverged,
        "survived": not fell and not diverged,
        # From the step count: MuJoCo resets data.time when the physics diverges.
        "duration_s": _t(steps * dt),
        "steps": steps,
        "final_motion": info["motion"],
        "mechanical_disturbances": scheduled_mech,
        "disturbances": events,
        "push_start_time": None if first_push is None else first_push["start_time"],
        "push_impulse": None if first_push is None else first_push.get("impulse"),
        "push_direction_deg": None if first_push is None else first_push.get("direction_deg"),
        "has_detector": trace.seen,
        "first_alarm_time": trace.onsets[0] if trace.onsets else None,
        "alarm_onsets": trace.onsets,
        "peak_score": trace.peak if trace.seen and math.isfinite(trace.peak) else None,
        "peak_score_time": trace.peak_time if trace.seen else None,
        "excursions": trace.excursions,
        "lunges": len(lunge_onsets),
        "lunge_onsets": lunge_onsets,
        "resumed_motion": _resumed(
            spec.motion, spec.command, info["motion"], not fell and not diverged
        ),
        "effort": effort,
        "wall_time_s": time.perf_counter() - t0,
    }


@dataclass(frozen=True)
class EpisodeTask:
    """One suite episode to run, with the identity its record carries."""

    index: int
    episode_id: str
    tags: Mapping[str, Any]
    identity: Mapping[str, Any]
    spec: EpisodeSpec


def run_episode(task: EpisodeTask) -> dict[str, Any]:
    """Top-level (spawn-safe) worker: one suite episode → its JSON record."""
    outcome = simulate(task.spec)
    return {
        "id": task.episode_id,
        "index": task.index,
        "seed": task.spec.seed,
        **task.identity,
        "tags": dict(task.tags),
        **outcome,
    }


# ----------------------------------------------------------------------------- bisection
def push_spec(
    policy: str,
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
    policy: str,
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
    """:func:`largest_survivable_impulse` plus its trials ``[(impulse, survived)]``."""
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
    why the grid metric :func:`~pushbench.envs.metrics.max_impulse_by_direction` is kept
    alongside it, and why the runner bisects several gait phases and seeds per direction.
    """
    return bisect_impulse(*args, **kwargs)[0]


@dataclass(frozen=True)
class BisectionTask:
    """One (direction, sample) bisection (a pool job like an episode)."""

    identity: Mapping[str, Any]
    config: Mapping[str, Any]


def run_bisection(task: BisectionTask) -> dict[str, Any]:
    """Top-level (spawn-safe) worker: one bisection → its JSON record."""
    t0 = time.perf_counter()
    c = {k: v for k, v in task.config.items() if k != "sample"}  # bisect_impulse's arguments
    value, trials = bisect_impulse(
        task.identity["policy"], **c, env_kwargs=task.identity["env_kwargs"]
    )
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


def _bisection_key(config: Mapping[str, Any]) -> tuple[str, int]:
    return metrics.direction_key(config["direction_deg"]), int(config["sample"])


def bisection_values(
    configs: Sequence[Mapping[str, Any]], done: Mapping[tuple[str, int], Mapping[str, Any]]
) -> dict[str, Any]:
    """The summary's bisection keys from the finished samples (configs in order)."""
    samples: dict[str, list[float]] = {}
    for c in configs:
        d, j = _bisection_key(c)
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
            "seeds": {
                d: [c["seed"] for c in configs if _bisection_key(c)[0] == d] for d in samples
            },
        },
    }


# ----------------------------------------------------------------------------- results file
def read_jsonl(path: Path) -> list[dict[str, Any]]:
    """The records of a results file; a half-written last line (an interrupted run) is cut
    off the file so the next append starts on a clean line. A broken line elsewhere is
    corruption, not an interruption, and raises ``ValueError`` naming the line."""
    if not path.exists():
        return []
    data = path.read_bytes()
    lines = data.split(b"\n")  # a complete file ends in b"\n", so the last item is b""
    last = max((i for i, raw in enumerate(lines) if raw.strip()), default=-1)
    records: list[dict[str, Any]] = []
    offset = 0
    for i, raw in enumerate(lines):
        if raw.strip():
            rec = _parse_line(raw) if i < len(lines) - 1 else None
            if rec is None:
                if i != last:
                    raise ValueError(f"{path}: line {i + 1} is not a JSON record: {raw[:80]!r}")
                with path.open("r+b") as f:  # an interrupted write: drop it
                    f.truncate(offset)
                break
            records.append(rec)
        offset += len(raw) + 1
    return records


def _parse_line(raw: bytes) -> dict[str, Any] | None:
    try:
        rec = json.loads(raw)
    except ValueError:
        return None
    return rec if isinstance(rec, dict) else None


def _append(path: Path, record: Mapping[str, Any]) -> None:
    """One line, on disk before we go on (an interruption loses only episodes in flight)."""
    line = json.dumps(record, allow_nan=False, separators=(",", ":")) + "\n"
    with path.open("a", encoding="utf-8") as f:
        f.write(line)
        f.flush()
        os.fsync(f.fileno())


def policy_file_hash(policy: str) -> str | None:
    """sha256 of the checkpoint a ``NAME:PATH`` policy loads (None for built-in policies),
    with the VecNormalize statistics its loader applies when the run has them: a retrained
    file (or re-fitted statistics) at the same path is another policy, and resuming must not
    mix them."""
    _, sep, path = policy.partition(":")
    if not sep:
        return None
    file = Path(path)
    if not file.is_file() and Path(path + ".zip").is_file():
        file = Path(path + ".zip")
    if not file.is_file():
        return None  # make_policy reports the missing file by name
    digest = hashlib.sha256(file.read_bytes())
    try:
        from pushbench.baselines.zoo import find_vecnormalize
    except ImportError:  # no rl extra: no loader would apply statistics either
        return digest.hexdigest()
    stats = find_vecnormalize(file)
    if stats is not None:
        digest.update(b"\0vecnormalize\0" + stats.read_bytes())
    return digest.hexdigest()


def _check_identity(path: Path, records: Iterable[Mapping[str, Any]], identity: Mapping) -> None:
    for rec in records:
        theirs = {k: rec.get(k) for k in IDENTITY_KEYS}
        if theirs != dict(identity):
            diff = {k: (theirs[k], identity[k]) for k in IDENTITY_KEYS if theirs[k] != identity[k]}
            detail = "; ".join(
                f"{k}: folder has {a!r}, this run {b!r}" for k, (a, b) in diff.items()
            )
            raise ValueError(
                f"{path} holds results of another experiment ({detail}); "
                f"use another --out folder or delete it"
            )


# ----------------------------------------------------------------------------- summary
@dataclass(frozen=True)
class Summary:
    """What :func:`evaluate` returns: the ``summary.json`` values and where they were written."""

    values: Mapping[str, Any]
    out: Path
    records: tuple[Mapping[str, Any], ...] = ()

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    @property
    def episodes(self) -> int:
        return self.values["episodes"]

    @property
    def falls(self) -> int:
        return self.values["falls"]

    @property
    def survival_rate(self) -> float | None:
        return self.values["survival_rate"]

    @property
    def tpr(self) -> float | None:
        return self.values["tpr"]

    @property
    def false_alarms_per_min(self) -> float | None:
        return self.values["false_alarms_per_min"]

    @property
    def lead_time_median_s(self) -> float | None:
        return self.values["lead_time_median_s"]

    @property
    def max_impulse_by_direction(self) -> Mapping[str, float]:
        return self.values["max_impulse_by_direction"]

    def to_markdown(self) -> str:
        return summary_markdown(self.values)


SCALAR_COLUMNS: tuple[tuple[str, str], ...] = (
    ("policy", "policy"),
    ("suite", "suite"),
    ("track", "track"),
    ("episodes", "episodes"),
    ("falls", "falls"),
    ("survival_rate", "survival"),
    ("tpr", "TPR"),
    ("false_alarms_per_min", "false alarms/min"),
    ("false_alarms_per_min_pre_push", "false alarms/min (pre-push)"),
    ("lead_time_median_s", "lead time median (s)"),
    ("latency_median_s", "latency after push median (s)"),
    ("resume_rate", "resume rate"),
    ("lunges_per_episode", "lunges/episode"),
    ("lunges_per_min_undisturbed", "lunges/min undisturbed"),
    ("max_impulse_bisection_mean", "max impulse, bisection mean (N·s)"),
    ("mean_effort_per_s", "effort (N²m²)/s"),
    ("physics_diverged", "diverged"),
)


CI_KEYS: tuple[str, ...] = (
    "survival_rate",
    "tpr",
    "false_alarms_per_min",
    "lead_time_median_s",
    "max_impulse_bisection_mean",
)
"""Headline figures that carry a ``<key>_ci95: [low, high]`` (None where undefined)."""


def interval_values(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The 95 % intervals of the episode figures (:mod:`~pushbench.baselines.confidence`):
    Wilson for survival and TPR, exact Poisson for the false-alarm count over the minutes
    observed, the bootstrap for the median lead time."""
    alive = sum(1 for r in records if metrics.survived(r))
    hits, falls = metrics.detected_falls(records)
    detecting = any(r.get("has_detector") for r in records)
    alarms, seconds = metrics.false_alarm_count(records)
    return {
        "survival_rate_ci95": confidence.proportion_ci(alive, len(records)),
        "tpr_ci95": confidence.proportion_ci(hits, falls) if detecting else None,
        "false_alarms_per_min_ci95": (
            confidence.poisson_rate_ci(alarms, seconds / 60.0) if detecting else None
        ),
        "lead_time_median_s_ci95": confidence.median_ci(metrics.lead_times(records)),
    }


def fmt_value(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def table_row(values: Mapping[str, Any]) -> dict[str, Any]:
    """A summary as one flat row (scalars + ``max_impulse_<dir>``): the CSV/compare format."""
    row = {key: values.get(key) for key, _ in SCALAR_COLUMNS}
    for key in CI_KEYS:
        ci = values.get(f"{key}_ci95")
        row[f"{key}_ci95_low"], row[f"{key}_ci95_high"] = ci if ci else (None, None)
    for d, imp in values.get("max_impulse_by_direction", {}).items():
        row[f"max_impulse_{d}"] = imp
    for d, imp in (values.get("max_impulse_bisection_by_direction") or {}).items():
        row[f"max_impulse_bisection_{d}"] = imp
    return row


def summary_markdown(values: Mapping[str, Any]) -> str:
    """The summary as Markdown: headline table, max impulse per direction, survival grid."""
    lines = [f"# {values.get('policy')} on {values.get('suite')} ({values.get('track')} track)", ""]
    if not values.get("complete", True):
        lines += [f"**Incomplete**: {values['episodes']} of {values['episodes_requested']}.", ""]
    lines += ["| metric | value | 95 % interval |", "|---|---|---|"]
    for k, label in SCALAR_COLUMNS[3:]:
        ci = values.get(f"{k}_ci95")
        ci_text = "–" if ci is None else f"[{fmt_value(ci[0])}, {fmt_value(ci[1])}]"
        lines.append(f"| {label} | {fmt_value(values.get(k))} | {ci_text} |")
    grid = values.get("max_impulse_by_direction") or {}
    bis = values.get("max_impulse_bisection_by_direction") or {}
    dirs = sorted(set(grid) | set(bis), key=float)
    if dirs:
        lines += ["", "## Max survivable impulse (N·s) by push direction (deg, 0 = forward)", ""]
        lines += ["| direction | " + " | ".join(dirs) + " |", "|---" * (len(dirs) + 1) + "|"]
        if grid:
            lines.append("| grid | " + " | ".join(fmt_value(grid.get(d)) for d in dirs) + " |")
        if bis:
            lines.append(
                "| bisection (mean) | " + " | ".join(fmt_value(bis.get(d)) for d in dirs) + " |"
            )
        samples = values.get("max_impulse_bisection_samples") or {}
        phases = (values.get("bisection") or {}).get("push_phases") or []
        for j in range(max((len(v) for v in samples.values()), default=0)):
            name = f"phase {phases[j]:g}" if j < len(phases) and phases[j] is not None else j
            cells_j = [samples[d][j] if d in samples else None for d in dirs]
            lines.append(f"| sample {name} | " + " | ".join(map(fmt_value, cells_j)) + " |")
        bounds = values.get("capturability_bound_by_direction") or {}
        for k, name in (("0", "0 steps"), ("1", "1 step"), ("2", "2 steps")):
            if bounds:
                cells = " | ".join(fmt_value((bounds.get(d) or {}).get(k)) for d in dirs)
                lines.append(f"| bound, {name} | {cells} |")
    cells = values.get("survival_by_cell") or []
    if cells:
        imps = sorted({c["impulse"] for c in cells})
        by = {(c["direction_deg"], c["impulse"]): c for c in cells}
        lines += ["", "## Survival by direction (rows, deg) and impulse (columns, N·s)", ""]
        lines += ["| dir \\ N·s | " + " | ".join(f"{i:g}" for i in imps) + " |"]
        lines += ["|---" * (len(imps) + 1) + "|"]
        for d in sorted({c["direction_deg"] for c in cells}):
            row = [by.get((d, i)) for i in imps]
            lines.append(
                f"| {d:g} | "
                + " | ".join("–" if c is None else f"{c['survived']}/{c['episodes']}" for c in row)
                + " |"
            )
    return "\n".join(lines) + "\n"


def write_summary_files(out: Path, values: Mapping[str, Any]) -> None:
    """``summary.json`` (all values), ``summary.md`` (tables), ``summary.csv`` (one row)."""
    import csv

    (out / "summary.json").write_text(
        json.dumps(values, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    (out / "summary.md").write_text(summary_markdown(values), encoding="utf-8")
    row = table_row(values)
    with (out / "summary.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(row))
        writer.writeheader()
        writer.writerow({k: "" if v is None else v for k, v in row.items()})


# ----------------------------------------------------------------------------- runner
def _canonical_kwargs(env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    kwargs = dict(env_kwargs or {})
    bad = sorted(_RESERVED_ENV_KWARGS & set(kwargs))
    if bad:
        raise ValueError(f"env_kwargs may not set {bad}: the suite fixes them per episode")
    try:
        return json.loads(json.dumps(kwargs, sort_keys=True))
    except TypeError as exc:
        raise ValueError(
            f"env_kwargs must be JSON data (it is recorded with the results): {exc}"
        ) from None


class EvaluationInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`evaluate`: what is saved stays saved; rerun to resume. A
    ``KeyboardInterrupt``, so nothing that catches ``Exception`` swallows it."""

    def __init__(
        self, saved: int, total: int, out: Path, bisections: tuple[int, int] = (0, 0)
    ) -> None:
        self.saved, self.total, self.out, self.bisections = saved, total, out, bisections
        extra = f" (and {bisections[0]} of {bisections[1]} bisections)" if bisections[1] else ""
        super().__init__(
            f"interrupted: {saved} of {total} episodes{extra} saved in {out}; "
            "rerun the same command to resume"
        )


def prepare_out(out: Path | str) -> Path:
    """``out`` as a folder this process can write into, created if missing; otherwise a
    ValueError naming the path and the reason (an existing file, no permission …)."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ValueError(f"cannot use {os.fspath(path)!r} as the output folder: it is a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        where = f" ({exc.filename})" if exc.filename and exc.filename != os.fspath(path) else ""
        raise ValueError(
            f"cannot create the output folder {os.fspath(path)!r}: {reason}{where}"
        ) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write into the output folder {os.fspath(path)!r}: no permission")
    return path


def resolve_env_kwargs(policy: str, env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    """The env kwargs a run uses: the checkpoint's training record (the ``.json`` beside an
    SB3 ``.zip``, or the run's ``config.yml``) names the env it was trained in; explicit
    ``env_kwargs`` override it key by key."""
    return {**checkpoint_env_kwargs(policy), **dict(env_kwargs or {})}


def evaluate(
    policy: str,
    suite: str | Suite,
    out: Path | str,
    workers: int = 1,
    episodes: int | None = None,
    detection: bool = False,
    progress: bool = True,
    env_kwargs: Mapping[str, Any] | None = None,
    bisect: bool = False,
    bisect_range: tuple[float, float] = (0.0, 8.0),
    bisect_samples: int = BISECT_SAMPLES,
    bisect_rel_tol: float = BISECT_REL_TOL,
    backend: str = "process",
    address: str | None = None,
) -> Summary:
    """Evaluate ``policy`` on ``suite`` (name, file path or :class:`Suite`) into ``out``.

    ``episodes`` runs only the suite's first N episodes (file order); ``detection`` selects
    the detection track (zero actions to the env, detector still run); ``bisect`` adds the
    8-direction bisection (recovery track only), ``bisect_samples`` gait phases / seeds per
    direction, each to a resolution of ``bisect_rel_tol`` of its value. ``env_kwargs``
    default to the checkpoint's training record (:func:`resolve_env_kwargs`). Writes
    ``episodes.jsonl`` (resumable), ``summary.json/.md/.csv`` and the plots; returns the
    :class:`Summary`. Ctrl-C raises :class:`EvaluationInterrupted` (nothing saved is lost).
    ``backend`` runs the episodes and bisections in a process pool of ``workers`` or as Ray
    tasks (:mod:`pushbench.baselines.backends`; ``address``: join that Ray cluster); the
    records are the same either way.
    """
    check_backend(backend, workers, address)
    if episodes is not None and not (isinstance(episodes, int) and episodes >= 1):
        raise ValueError(f"episodes must be an int >= 1 or None, got {episodes!r}")
    if bisect and detection:
        raise ValueError("bisection measures recovery; it cannot run on the detection track")
    if not (math.isfinite(bisect_rel_tol) and 0.0 < bisect_rel_tol < 1.0):
        raise ValueError(f"bisect_rel_tol must be in (0, 1), got {bisect_rel_tol!r}")
    suite_obj = suite if isinstance(suite, Suite) else load_suite(suite)
    kwargs = _canonical_kwargs(_with_suite_robot(suite_obj, resolve_env_kwargs(policy, env_kwargs)))
    track = "detection" if detection else "recovery"
    identity = {
        "record_version": RECORD_VERSION,
        "suite": suite_obj.name,
        "suite_hash": content_hash(suite_obj),
        "policy": policy,
        "policy_sha256": policy_file_hash(policy),
        "track": track,
        "env_kwargs": kwargs,
        "pushbench_version": pushbench.__version__,
    }
    selected = list(enumerate(suite_obj.episodes))[: episodes or len(suite_obj)]
    tasks = [
        EpisodeTask(
            index=i,
            episode_id=ep.id,
            tags=dict(ep.tags),
            identity=identity,
            spec=EpisodeSpec.from_suite(suite_obj, i, policy, detection, kwargs),
        )
        for i, ep in selected
    ]
    bis_configs = (
        bisection_configs(suite_obj, *bisect_range, bisect_samples, bisect_rel_tol)
        if bisect
        else []
    )
    # Fail fast (before any pool or file) on a policy that cannot be built for this env.
    probe = make_env(tasks[0].spec)
    try:
        make_policy(policy, PolicyContext.from_env(probe))
    finally:
        probe.close()

    out = prepare_out(out)
    ep_path = out / EPISODES_FILE
    existing = read_jsonl(ep_path)
    _check_identity(ep_path, existing, identity)
    done = {r["id"]: r for r in existing}
    todo = [t for t in tasks if t.episode_id not in done]

    bis_path = out / BISECTION_FILE
    bis_done: dict[tuple[str, int], dict[str, Any]] = {}
    if bisect:
        old = read_jsonl(bis_path)
        _check_identity(bis_path, old, identity)
        for rec in old:
            if rec.get("config") in bis_configs:
                bis_done[_bisection_key(rec["config"])] = rec
    bis_todo = [c for c in bis_configs if _bisection_key(c) not in bis_done]

    jobs: list[tuple[Callable[[Any], dict[str, Any]], Any]] = [(run_episode, t) for t in todo]
    jobs += [(run_bisection, BisectionTask(identity, c)) for c in bis_todo]
    from tqdm import tqdm

    wanted = {t.episode_id for t in tasks}
    n_total = len(tasks) + len(bis_configs)

    def n_saved() -> int:
        return sum(1 for i in done if i in wanted) + len(bis_done)

    def n_episodes_saved() -> int:
        return sum(1 for i in done if i in wanted)

    what = f"{len(tasks)} episodes" + (f" + {len(bis_configs)} bisections" if bisect else "")
    bar = tqdm(
        total=n_total,
        initial=n_saved(),
        disable=not progress,
        desc=f"{policy} on {suite_obj.name} ({what})",
        unit="run",
    )

    def on_result(i: int, rec: dict[str, Any]) -> None:
        if i < len(todo):
            _append(ep_path, rec)
            done[rec["id"]] = rec
        else:
            _append(bis_path, rec)
            bis_done[_bisection_key(rec["config"])] = rec
        bar.update(1)

    try:
        with make_executor(backend, workers, address) as executor:
            executor.run(jobs, on_result)
    except KeyboardInterrupt:
        bar.close()
        raise EvaluationInterrupted(
            n_episodes_saved(), len(tasks), out, (len(bis_done), len(bis_configs))
        ) from None
    finally:
        bar.close()

    records = sorted((r for r in done.values() if r["id"] in wanted), key=lambda r: r["index"])
    values: dict[str, Any] = {
        **identity,
        "episodes_requested": len(tasks),
        "complete": len(records) == len(tasks),
        **metrics.summarize(records),
        **interval_values(records),
        "max_impulse_bisection_mean": None,
        "max_impulse_bisection_mean_ci95": None,
    }
    if bisect:
        values.update(bisection_values(bis_configs, bis_done))
        values.update(
            capturability_summary(
                values["max_impulse_bisection_by_direction"], kwargs.get("robot", "kidsize")
            )
        )
    write_summary_files(out, values)
    from pushbench.baselines.plots import plot_summary

    plot_summary(out)
    return Summary(values=values, out=out, records=tuple(records))


@functools.lru_cache(maxsize=4)
def _capturability(robot: str = "kidsize") -> Any:
    from pushbench.envs.robots import get_robot

    # Step time: one swing of the robot's gait (Robot.step_time).
    return get_robot(robot).capturability()


def _with_suite_robot(suite: Suite, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``env_kwargs`` with the suite's robot (``robot=`` may repeat it, not change it)."""
    fixed = suite.env_kwargs
    if "robot" in env_kwargs and env_kwargs["robot"] != fixed.get("robot", "kidsize"):
        raise ValueError(
            f"env_kwargs robot={env_kwargs['robot']!r}: suite {suite.name!r} runs on robot "
            f"{suite.robot!r}"
        )
    return {**dict(env_kwargs), **fixed}


def capturability_summary(bisection: Mapping[str, float], robot: str = "kidsize") -> dict[str, Any]:
    """The ceiling beside a run's bisection: ``capturability_bound_by_direction`` (direction
    → {"0", "1", "2"} steps → N·s, :mod:`pushbench.envs.capturability`), its step time, and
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


def strip_timing(record: Mapping[str, Any]) -> dict[str, Any]:
    """A record without the machine-dependent fields (for comparing runs)."""
    return {k: v for k, v in record.items() if k not in TIMING_KEYS}


__all__ = [
    "CI_KEYS",
    "ENV_IDS",
    "TRACKS",
    "EpisodeSpec",
    "EvaluationInterrupted",
    "Summary",
    "bisect_impulse",
    "evaluate",
    "largest_survivable_impulse",
    "make_env",
    "prepare_out",
    "read_jsonl",
    "resolve_env_kwargs",
    "simulate",
    "strip_timing",
    "summary_markdown",
]
