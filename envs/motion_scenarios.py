"""The undisturbed motion scenarios: does the robot stay up, and walk at its command?

:data:`SCENARIOS` are written for the kid-size robot; :func:`robot_scenarios` scales their
commands to another robot (velocities by its ``walk_command`` over the kid-size 0.1 m/s, yaw
rates by the inverse, each capped to its command ranges). :func:`run_scenario` runs one on
:class:`~pushbench.envs.robot.simulation.HumanoidSim` (no env, no disturbances) and returns
its :class:`Outcome`: the fall, the heading-frame velocity averaged after ``SETTLE_S`` and
the completed kick or stop-start cycles. ``pushbench bench-motion`` tabulates them and
``pushbench tune-motion`` scores gait parameters with them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushbench.envs.robot.motion_config import KickConfig, WalkConfig
from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robots import DEFAULT_ROBOT, Robot, get_robot

VELOCITY_TOLERANCE = 0.30
SETTLE_S = 5.0  # velocity is averaged after the start transition and the command ramp


@dataclass(frozen=True)
class Scenario:
    name: str
    kind: str  # "stand", "walk", "start-stop", "kick"
    command: tuple[float, float, float] = (0.0, 0.0, 0.0)
    leg: str = "left"


SCENARIOS = (
    Scenario("stand", "stand"),
    Scenario("walk in place", "walk", (0.0, 0.0, 0.0)),
    Scenario("walk vx=0.1", "walk", (0.1, 0.0, 0.0)),
    Scenario("walk vx=0.2", "walk", (0.2, 0.0, 0.0)),
    Scenario("walk vx=-0.1", "walk", (-0.1, 0.0, 0.0)),
    Scenario("walk vy=0.05", "walk", (0.0, 0.05, 0.0)),
    Scenario("walk yaw=0.5", "walk", (0.0, 0.0, 0.5)),
    Scenario("start-walk-stop-start", "start-stop"),
    Scenario("kick left", "kick", leg="left"),
    Scenario("kick right", "kick", leg="right"),
)


@dataclass
class Outcome:
    fell_at: float | None
    cause: str | None
    velocity: tuple[float, float, float]
    cycles: int  # completed kicks or completed stop-start cycles


KID_WALK_SPEED = 0.1  # m/s, the kid-size walk_command the scenarios are written for


def scaled_command(robot: Robot, command: tuple[float, float, float]) -> tuple[float, ...]:
    """A kid-size scenario command for ``robot`` (module docstring), within its ranges."""
    k = robot.walk_command[0] / KID_WALK_SPEED
    cfg = robot.walk
    out = []
    for value, factor, (low, high) in zip(
        command, (k, k, 1.0 / k), (cfg.vx_range, cfg.vy_range, cfg.yaw_rate_range), strict=True
    ):
        # Rounded, then clamped: a limit that is not a 4-digit number stays the limit.
        out.append(min(max(round(value * factor, 4), low), high))
    return tuple(out)


def robot_scenarios(robot: Robot) -> tuple[Scenario, ...]:
    """:data:`SCENARIOS` with their commands scaled to ``robot`` (names keep the kid-size
    commands, the table prints the scaled ones)."""
    return tuple(
        Scenario(s.name, s.kind, scaled_command(robot, s.command), s.leg) for s in SCENARIOS
    )


def run_scenario(
    scenario: Scenario,
    seed: int,
    duration: float,
    robot: str = DEFAULT_ROBOT,
    walk: WalkConfig | None = None,
    kick: KickConfig | None = None,
) -> Outcome:
    """One scenario on ``robot`` (``walk`` / ``kick``: configs to try instead of its own)."""
    entry = get_robot(robot)
    sim = HumanoidSim(entry, walk=walk, kick=kick)
    rng = np.random.default_rng(seed)
    motion = {"start-stop": "stand"}.get(scenario.kind, scenario.kind)
    sim.reset(rng, motion=motion, command=scenario.command, kick_leg=scenario.leg)
    engine = sim.engine
    steps = round(duration / sim.control_dt)
    vel_sum = np.zeros(3)
    vel_n = 0
    cycles = 0
    # start-stop: walk forward, stop, stand, walk backward, stop, stand, ...
    plan_t = 0.0
    plan_i = 0
    plan = tuple(
        (scaled_command(entry, cmd), t)
        for cmd, t in (((0.15, 0.0, 0.0), 6.0), ((-0.1, 0.0, 0.0), 6.0), ((0.0, 0.04, 0.3), 6.0))
    )
    walking = False
    stand_since: float | None = 0.0
    for i in range(steps):
        t = i * sim.control_dt
        if scenario.kind == "start-stop":
            if not walking and stand_since is not None and t - stand_since >= 1.0:
                engine.start_walking(plan[plan_i % len(plan)][0])
                walking, plan_t, stand_since = True, t, None
            elif walking and t - plan_t >= plan[plan_i % len(plan)][1]:
                engine.stop_walking()
                walking = False
                plan_i += 1
            elif not walking and stand_since is None and engine.motion == "stand":
                stand_since = t
                cycles += 1
        elif scenario.kind == "kick" and engine.kick_done:
            if stand_since is None:
                stand_since = t
                cycles += 1
            elif t - stand_since >= 1.0:
                engine.start_kick(scenario.leg)
                stand_since = None
        if scenario.kind == "kick" and i == 0:
            stand_since = None
        sim.step()
        cause = sim.fall_cause()
        if cause is not None:
            return Outcome(sim.time, cause, (math.nan,) * 3, cycles)
        if t >= SETTLE_S:
            vel_sum += sim.trunk_heading_velocity()
            vel_n += 1
    return Outcome(None, None, tuple(vel_sum / max(vel_n, 1)), cycles)


__all__ = [
    "KID_WALK_SPEED",
    "SCENARIOS",
    "SETTLE_S",
    "VELOCITY_TOLERANCE",
    "Outcome",
    "Scenario",
    "robot_scenarios",
    "run_scenario",
    "scaled_command",
]
