"""Whether a motion's foot targets stay inside the legs' reach and joint ranges, checked once.

The motion engine is open loop: what it asks of the leg IK while standing, walking at a fixed
command or kicking depends only on its configs, never on the physics. So running the engine
kinematically (no ``mj_step``) through the motion's start transition and then two full gait cycles
at steady state (the whole kick, for a kick) visits every pose the motion will ask for in an
episode, and an unreachable one raises :class:`~pushbench.envs.robot.leg_ik.IKUnreachableError`
there, when the env is made, instead of in ``step`` a few seconds into an episode. Lunges are not
run here: the engine clamps their poses to the leg (and counts it) by design; only their phases must
each last a control period (:func:`check_lunge_phases`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from pushbench.envs.robot.motion_config import LungeConfig, WalkConfig
from pushbench.envs.robot.motion_engine import MotionEngine

MAX_TRANSITION_S = 30.0
"""Longest start transition of the walk (``start_cycles`` periods, or the command's ramp at
``accel_limit`` if longer) and longest kick (s) an env accepts: the check runs through it."""


def walk_transition_s(walk: WalkConfig, command: tuple[float, float, float]) -> float:
    """Seconds until the walk has its full amplitude and the command its target."""
    ramp = max(abs(c) / a for c, a in zip(command, walk.accel_limit, strict=True))
    return max(walk.start_cycles * walk.period, ramp)


def _changed(config: Any) -> str:
    """The fields of ``config`` that differ from its class's defaults, as ``a=1, b=2``."""
    default = type(config)()
    out = [
        f"{f.name}={getattr(config, f.name)!r}"
        for f in dataclasses.fields(config)
        if getattr(config, f.name) != getattr(default, f.name)
    ]
    return ", ".join(out)


def _blame(config_name: str, config: Any, command: tuple[float, float, float] | None) -> str:
    """Which argument the user set that shapes the refused poses: config fields, command."""
    changed = _changed(config)
    if changed:
        return f"{config_name} (fields set: {changed})"
    if command is not None and any(command):
        return f"command {command!r} (with the default {type(config).__name__})"
    return f"robot (its legs cannot hold the default {type(config).__name__})"


def check_motion_reachable(
    engine: MotionEngine, motion: str, command: tuple[float, float, float], kick_leg: str
) -> None:
    """Raise ``ValueError`` naming the argument if ``motion`` (and the standing posture every
    motion starts and ends in) would ask the IK for an unreachable pose. Leaves ``engine``
    reset to standing."""
    walk, kick, dt = engine.walk_config, engine.kick_config, engine.dt
    runs: list[tuple[str, str, int]] = [("stand", _blame("walk_config", walk, None), 1)]
    if motion == "walk":
        transition = walk_transition_s(walk, command)
        if transition > MAX_TRANSITION_S:
            raise ValueError(
                f"walk_config: the walk needs {transition:.4g} s to start (start_cycles="
                f"{walk.start_cycles!r} cycles of {walk.period:.4g} s, or command {command!r} "
                f"at accel_limit={walk.accel_limit!r}); at most {MAX_TRANSITION_S} s allowed"
            )
        steps = math.ceil((transition + 2.0 * walk.period) / dt) + 2
        runs.append(("walk", _blame("walk_config", walk, command), steps))
    elif motion == "kick":
        if kick.duration > MAX_TRANSITION_S:
            raise ValueError(
                f"kick_config: the kick lasts {kick.duration:.4g} s (the sum of the keyframe "
                f"durations); at most {MAX_TRANSITION_S} s allowed"
            )
        runs.append(("kick", _blame("kick_config", kick, None), math.ceil(kick.duration / dt) + 2))
    for run, blame, steps in runs:
        try:
            engine.reset(run, command=command, kick_leg=kick_leg)
            for _ in range(steps):
                engine.step()
        except (ValueError, ArithmeticError) as exc:
            engine.reset("stand")
            raise ValueError(
                f"{blame}: the {run} asks the leg for a pose it cannot reach or hold: {exc}"
            ) from exc
    engine.reset("stand")


def check_lunge_phases(lunge: LungeConfig, dt: float) -> None:
    """Raise ``ValueError`` naming the field if a lunge phase is shorter than a control
    period: the engine advances the lunge ``dt`` at a time, so such a phase would be skipped
    whole (a swing skipped leaves no landing pose for the hold). Every ``*_time`` field but
    ``refractory_time`` (a pause after the lunge, 0 allowed) is a phase."""
    for f in dataclasses.fields(lunge):
        if f.name.endswith("_time") and f.name != "refractory_time":
            value = getattr(lunge, f.name)
            if value < dt:
                raise ValueError(
                    f"lunge_config: LungeConfig.{f.name}={value!r} s is shorter than the control "
                    f"period {dt} s; a lunge phase must last at least one period"
                )
