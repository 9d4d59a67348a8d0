"""The kid-size robot's training suites (``train-push-v0``, ``train-undisturbed-v0``): the
version-stable draws (``random.Random.random()`` only) and the random pushes every robot's
``train-push`` makes.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from typing import Any

from pushbench.envs.disturbances.events import Push
from pushbench.envs.robot.motion_config import WalkConfig
from pushbench.envs.suite_recipes.eval_suites import SEED_BASE, episode, push, suite


# ---------------------------------------------------------------------------- train suites
class _Draw:
    """Version-stable draws: everything goes through ``random.Random.random()``."""

    def __init__(self, seed: int) -> None:
        self._rng = random.Random(seed)

    def uniform(self, low: float, high: float) -> float:
        return low + (high - low) * self._rng.random()

    def log_uniform(self, low: float, high: float) -> float:
        return math.exp(self.uniform(math.log(low), math.log(high)))

    def index(self, n: int) -> int:
        return min(int(self._rng.random() * n), n - 1)

    def weighted(self, options: Sequence[tuple[str, float]]) -> str:
        u = self._rng.random() * sum(w for _, w in options)
        for option, w in options:
            u -= w
            if u < 0:
                return option
        return options[-1][0]

    def command(self, walk: WalkConfig | None = None) -> tuple[float, float, float]:
        """A command within the engine's declared limits (``walk``, default the kid-size
        WalkConfig), rejection-sampled for the combined limit; the range ends are whole
        mm/s, so rounding cannot leave them."""
        walk = walk or WalkConfig()
        while True:
            cmd = (
                round(self.uniform(*walk.vx_range), 3),
                round(self.uniform(*walk.vy_range), 3),
                round(self.uniform(*walk.yaw_rate_range), 3),
            )
            try:
                walk.check_command(*cmd)
            except ValueError:
                continue
            return cmd


def _random_motion(
    draw: _Draw, walk: WalkConfig | None = None
) -> tuple[str, tuple[float, float, float], str | None]:
    motion = draw.weighted((("stand", 0.3), ("walk", 0.5), ("kick", 0.2)))
    command = draw.command(walk) if motion == "walk" else (0.0, 0.0, 0.0)
    kick_leg = ("left", "right")[draw.index(2)] if motion == "kick" else None
    return motion, command, kick_leg


TRAIN_PUSH_DURATION_S = 10.0


def random_pushes(
    draw: _Draw, motion: str, low: float, high: float, top: float, duration: float
) -> list[Push]:
    """One training episode's 1-3 trunk pushes, the draws every robot's ``train-push`` makes:
    impulse log-uniform ``low``..``high`` N*s, 0.05..0.15 s, any direction, height
    0..``top`` m, the first at 1..3 s, then every 2..3.5 s (walking: half of them at a random
    gait phase), none later than 1 s before the end of ``duration``."""
    events: list[Push] = []
    n_pushes = 1 + draw.index(3)
    t = draw.uniform(1.0, 3.0)
    while len(events) < n_pushes and t < duration - 1.0:
        impulse = round(draw.log_uniform(low, high), 3)
        push_duration = round(draw.uniform(0.05, 0.15), 3)
        phase = None
        if motion == "walk" and draw.index(2):
            phase = draw.index(1000) / 1000
        events.append(
            push(
                impulse,
                round(draw.uniform(0.0, 360.0), 1) % 360.0,
                start_time=round(t, 3),
                start_phase=phase,
                duration=push_duration,
                height=round(draw.uniform(0.0, top), 3),
            )
        )
        t += draw.uniform(2.0, 3.5)
    return events


def train_push_episodes(
    seed: int,
    walk: WalkConfig | None = None,
    low: float = 0.3,
    high: float = 6.0,
    top: float = 0.12,
) -> list[dict[str, Any]]:
    """``train-push-v0``'s 512 episodes, every robot's: random motion (commands within
    ``walk``'s limits) with :func:`random_pushes`, all drawn from ``_Draw(seed)``."""
    name = "train-push-v0"
    draw = _Draw(seed)
    eps: list[dict[str, Any]] = []
    for _ in range(512):
        motion, command, kick_leg = _random_motion(draw, walk)
        events = random_pushes(draw, motion, low, high, top, TRAIN_PUSH_DURATION_S)
        tags = {"n_pushes": len(events), "max_impulse": max(round(e.impulse, 3) for e in events)}
        eps.append(
            episode(
                name,
                len(eps),
                motion,
                command=command,
                kick_leg=kick_leg,
                events=events,
                tags=tags,
            )
        )
    return eps


def train_push_v0() -> dict[str, Any]:
    name = "train-push-v0"
    duration = TRAIN_PUSH_DURATION_S
    eps = train_push_episodes(SEED_BASE[name])
    return suite(
        name,
        "both",
        "train",
        "Training split: 512 episodes of random motion (stand 30%, walk 50% at a command drawn "
        "within the engine's limits, kick 20%) with 1-3 trunk pushes: impulse log-uniform "
        "0.3..6 N*s, duration 0.05..0.15 s, any direction, height 0..0.12 m, first at 1..3 s, "
        "then every 2..3.5 s (walking: half of them at a random gait phase).",
        duration,
        eps,
    )


def train_undisturbed_episodes(seed: int, walk: WalkConfig | None = None) -> list[dict[str, Any]]:
    """``train-undisturbed-v0``'s 128 episodes of random motion, every robot's."""
    name = "train-undisturbed-v0"
    draw = _Draw(seed)
    eps: list[dict[str, Any]] = []
    for _ in range(128):
        motion, command, kick_leg = _random_motion(draw, walk)
        eps.append(episode(name, len(eps), motion, command=command, kick_leg=kick_leg))
    return eps


def train_undisturbed_v0() -> dict[str, Any]:
    name = "train-undisturbed-v0"
    eps = train_undisturbed_episodes(SEED_BASE[name])
    return suite(
        name,
        "detection",
        "train",
        "Training split without disturbances (negatives for detectors): 128 episodes of random "
        "motion (stand 30%, walk 50% at a command within the engine's limits, kick 20%), 20 s.",
        20.0,
        eps,
    )
