"""One episode run to its end: the policy stepped, the outcome recorded as plain data.

Two tracks: ``recovery`` (closed loop: the policy's actions go to the env) and
``detection`` (open loop: the env gets zero actions while the policy is still called every
step so its detector runs; alarms are scored against the simulator's fall labels).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from pushbench.baselines.evaluation import metrics
from pushbench.baselines.evaluation.protocol import EpisodeSpec, EpisodeTask, make_env
from pushbench.baselines.policies import make_policy
from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs.disturbances.events import event_type, is_mechanical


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
    """What the record keeps of one ``info["disturbances"]`` entry (its type's choice)."""
    out = event_type(event["type"]).summarize(event)
    for k in ("start_time", "end_time"):
        if out.get(k) is not None:
            out[k] = _t(out[k])
    return out


def _mechanical(events: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return [e for e in events if is_mechanical(e["type"])]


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

    ``policy_factory`` builds the policy from the env's context instead of ``spec.policy``
    (tuning scripts try parameters that no name stands for)."""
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
    scheduled_mech = len(_mechanical(spec.events))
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


__all__ = ["run_episode", "simulate"]
