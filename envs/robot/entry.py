"""A robot's entry: everything pushbench needs to know about one robot beyond its MJCF.

The registry of robots (:mod:`pushbench.envs.robots`) maps names to these entries; the env
resolves its ``robot`` argument to one once and hands it (or the configs it needs) down to
the simulation and the motion engine, which never look a robot up by name.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pushbench.envs.robot.capturability import Capturability, model_capturability
from pushbench.envs.robot.falls import FallCriteria
from pushbench.envs.robot.motion_config import (
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.spec import RobotSpec


@dataclass(frozen=True)
class Robot:
    """Everything pushbench needs to know about one robot beyond its MJCF.

    Attributes:
        spec: names of its joints, sites, sensors and the scene file.
        tracking_camera: the MJCF camera ``render`` looks through.
        walk, kick, lunge, capture: the motion engine's configs for this robot (an env or
            a simulation given ``None`` for a config uses these and hands them down).
        falls: its fall criteria (the trunk height below which it counts as fallen scales
            with the robot).
        max_step_offset: m of step request at a ``step`` action of +-1 (the env's default).
        walk_command: the walking command its suites and ``bench-motion`` use (vx, vy, yaw).
        push_height: m above the trunk origin where its suites push.
        seed_block: which block of seeds its generated suites use (``scripts/make_suites``;
            0: the kid-size robot, whose suites are the original ones; each robot its own).
        reflex: ``ReflexParams`` field -> value that differ from the kid-size defaults
            (plain data: ``envs`` does not import ``baselines``).
    """

    spec: RobotSpec
    tracking_camera: str
    walk: WalkConfig = field(default_factory=WalkConfig)
    kick: KickConfig = field(default_factory=KickConfig)
    lunge: LungeConfig = field(default_factory=LungeConfig)
    capture: CaptureStepConfig = field(default_factory=CaptureStepConfig)
    falls: FallCriteria = field(default_factory=FallCriteria)
    max_step_offset: float = 0.1
    walk_command: tuple[float, float, float] = (0.1, 0.0, 0.0)
    push_height: float = 0.08
    seed_block: int = 0
    reflex: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def step_time(self) -> float:
        """s, the fastest step the robot makes: one swing of its gait (the capture-step
        executor swings at once from standing, and while walking the swing is under way);
        the step time of its capturability bounds."""
        return self.walk.swing_fraction / self.walk.step_frequency

    def capturability(self) -> Capturability:
        """Its 0/1/2-step bounds per push direction (:mod:`pushbench.envs.robot.capturability`),
        its legs at its walk's stand height."""
        return model_capturability(
            self.spec, step_time=self.step_time, leg_height=self.walk.leg_height
        )
