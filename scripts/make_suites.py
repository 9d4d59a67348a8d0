"""Generate the published suite files in ``envs/suite_data/`` (deterministically).

Run ``python -m pushbench.scripts.make_suites --out DIR`` to regenerate every suite into
``DIR`` and diff it against the shipped files, or ``--check`` to do that comparison here.
Published suites never change: writing into the package folder only adds files that are not
there yet and refuses to touch one whose content would differ. A change to a suite is a new
function ``<name>_v1`` and a new file; the ``_v0`` builders stay as they are, so the files they
wrote can always be reproduced.

Every number is fixed here or drawn from :class:`random.Random` through ``random()`` only,
whose output for an integer seed Python keeps stable across versions (unlike NumPy's
``Generator`` methods and ``random.choice``), so a reviewer gets the same bytes.
"""

from __future__ import annotations

import json
import math
import random
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pushbench.envs.disturbances.events import Collision, Push, SensorFault, event_to_dict
from pushbench.envs.robot.motion_config import WalkConfig
from pushbench.envs.suites import TRAIN_SEED_START, parse_suite
from pushbench.scripts.cli_support import ArgumentParser, fail, out_folder

SUITE_DIR = Path(__file__).resolve().parents[1] / "envs" / "suite_data"

# Pushes on the trunk: 0.1 s, 8 cm above the trunk origin; force = impulse / duration.
PUSH_DURATION = 0.1
PUSH_HEIGHT = 0.08
DIRECTIONS = tuple(float(d) for d in range(0, 360, 45))
CARDINAL = (0.0, 90.0, 180.0, 270.0)
WALK_COMMAND = (0.1, 0.0, 0.0)
# A push that the grids also contain, so faulted and clean results can be compared cell by cell.
MODERATE_IMPULSE = 1.45

# Each eval suite owns a block of 10 000 seeds below TRAIN_SEED_START; seed = base + index.
SEED_BASE = {
    "stand-push-v0": 0,
    "walk-push-v0": 10_000,
    "walk-undisturbed-v0": 20_000,
    "sensor-faults-v0": 30_000,
    "collisions-v0": 40_000,
    "kick-push-v0": 50_000,
    "train-push-v0": TRAIN_SEED_START,
    "train-undisturbed-v0": TRAIN_SEED_START + 100_000,
}
# Other robots' suites take their seeds from their Robot.seed_block (robot_seed_bases).

# Kick keyframe segments (s after reset) of KickConfig as of v0, and a push start inside each
# that leaves the whole 0.1 s push inside the segment. Fixed numbers, not derived, so that
# tuning the kick cannot silently move a published suite; tests check they still fit.
KICK_PUSH_TIMES = {"lift": 1.05, "windup": 1.40, "kick": 1.62, "retract": 1.90}


def geometric(low: float, high: float, n: int, digits: int = 3) -> tuple[float, ...]:
    """``n`` values from ``low`` to ``high`` in equal ratios (survival falls off in log impulse)."""
    return tuple(round(low * (high / low) ** (k / (n - 1)), digits) for k in range(n))


STAND_IMPULSES = geometric(0.5, 6.0, 8)  # 0.5 ... 6.0 N*s
WALK_IMPULSES = geometric(0.5, 6.0, 6)


def push(
    impulse: float,
    direction_deg: float,
    start_time: float,
    start_phase: float | None = None,
    duration: float = PUSH_DURATION,
    height: float = PUSH_HEIGHT,
) -> Push:
    return Push(
        force=round(impulse / duration, 6),
        duration=duration,
        direction_deg=direction_deg,
        start_time=start_time,
        start_phase=start_phase,
        height=height,
    )


def episode(
    name: str,
    index: int,
    motion: str,
    *,
    command: Sequence[float] = (0.0, 0.0, 0.0),
    kick_leg: str | None = None,
    events: Sequence[Push | Collision | SensorFault] = (),
    tags: dict[str, Any] | None = None,
) -> dict[str, Any]:
    return {
        "id": f"{name}/{index:04d}",
        "motion": motion,
        "command": [float(c) for c in command],
        "kick_leg": kick_leg,
        "seed": SEED_BASE[name] + index,
        "disturbances": [event_to_dict(e) for e in events],
        "tags": tags or {},
    }


def suite(
    name: str,
    track: str,
    split: str,
    description: str,
    duration: float,
    episodes: list[dict[str, Any]],
) -> dict[str, Any]:
    return {
        "name": name,
        "version": int(name.rsplit("-v", 1)[1]),
        "track": track,
        "split": split,
        "description": description,
        "episode_duration_s": duration,
        "episodes": episodes,
    }


# ---------------------------------------------------------------------------- eval suites
def stand_push_episodes(
    impulses: Sequence[float], height: float = PUSH_HEIGHT
) -> list[dict[str, Any]]:
    """``stand-push-v0``'s grid, every robot's: 2 x 8 directions x ``impulses`` at 2.0 s,
    ``height`` above the trunk origin (numbered and seeded as ``stand-push-v0``)."""
    name = "stand-push-v0"
    eps: list[dict[str, Any]] = []
    for _ in range(2):  # outermost, so each half of the suite is one whole grid
        for direction in DIRECTIONS:
            for impulse in impulses:
                tags = {"direction_deg": direction, "impulse": impulse, "phase": None}
                ev = [push(impulse, direction, start_time=2.0, height=height)]
                eps.append(episode(name, len(eps), "stand", events=ev, tags=tags))
    return eps


def stand_push_v0() -> dict[str, Any]:
    name = "stand-push-v0"
    eps = stand_push_episodes(STAND_IMPULSES)
    return suite(
        name,
        "both",
        "eval",
        "Standing robot pushed once on the trunk at 2.0 s: 8 directions (0..315 deg) x 8 "
        "impulses (0.5..6 N*s, geometric; 0.1 s, 8 cm above the trunk origin) x 2 seeds.",
        6.0,
        eps,
    )


def walk_push_episodes(
    impulses: Sequence[float],
    command: Sequence[float] = WALK_COMMAND,
    height: float = PUSH_HEIGHT,
) -> list[dict[str, Any]]:
    """``walk-push-v0``'s grid, every robot's: walking at ``command``, 8 directions x
    ``impulses`` x 4 gait phases after 3.0 s, ``height`` above the trunk origin."""
    name = "walk-push-v0"
    eps: list[dict[str, Any]] = []
    for direction in DIRECTIONS:
        for impulse in impulses:
            for phase in (0.0, 0.25, 0.5, 0.75):
                tags = {"direction_deg": direction, "impulse": impulse, "phase": phase}
                ev = [push(impulse, direction, start_time=3.0, start_phase=phase, height=height)]
                eps.append(episode(name, len(eps), "walk", command=command, events=ev, tags=tags))
    return eps


def walk_push_v0() -> dict[str, Any]:
    name = "walk-push-v0"
    eps = walk_push_episodes(WALK_IMPULSES)
    return suite(
        name,
        "both",
        "eval",
        "Robot walking at (0.1, 0, 0) pushed once at the first crossing of a gait phase after "
        "3.0 s: 8 directions x 6 impulses (0.5..6 N*s, geometric; 0.1 s) x 4 phases "
        "(0, 0.25, 0.5, 0.75).",
        8.0,
        eps,
    )


UNDISTURBED_CONDITIONS: tuple[tuple[str, str, tuple[float, float, float]], ...] = (
    ("stand", "stand", (0.0, 0.0, 0.0)),
    ("forward-0.1", "walk", (0.1, 0.0, 0.0)),
    ("forward-0.2", "walk", (0.2, 0.0, 0.0)),
    ("backward-0.1", "walk", (-0.1, 0.0, 0.0)),
    ("left-0.05", "walk", (0.0, 0.05, 0.0)),
    ("right-0.05", "walk", (0.0, -0.05, 0.0)),
    ("turn-left-0.5", "walk", (0.0, 0.0, 0.5)),
    ("turn-right-0.5", "walk", (0.0, 0.0, -0.5)),
)


def walk_undisturbed_v0() -> dict[str, Any]:
    name = "walk-undisturbed-v0"
    eps = []
    for condition, motion, command in UNDISTURBED_CONDITIONS:
        for _ in range(4):
            tags = {"condition": condition}
            eps.append(episode(name, len(eps), motion, command=command, tags=tags))
    return suite(
        name,
        "detection",
        "eval",
        "No disturbances, for false alarms per minute: standing and walking from reset at a "
        "constant command (no start/stop) forward 0.1 and 0.2, backward 0.1, sideways +-0.05 "
        "m/s, turning +-0.5 rad/s; 4 seeds each, 20 s.",
        20.0,
        eps,
    )


SENSOR_FAULTS: tuple[tuple[str, float], ...] = (
    ("none", 0.0),
    ("acc_offset", 0.3),
    ("acc_offset", -0.3),
    ("acc_offset", 0.6),
    ("acc_offset", -0.6),
    ("acc_offset", 1.0),
    ("acc_offset", -1.0),
    ("gyro_drift", 0.02),
    ("gyro_drift", -0.02),
    ("gyro_drift", 0.05),
    ("gyro_drift", -0.05),
    ("noise", 3.0),
    ("dropout", 0.05),
)


def sensor_faults_v0() -> dict[str, Any]:
    name = "sensor-faults-v0"
    eps = []
    for kind, magnitude in SENSOR_FAULTS:
        faults = [] if kind == "none" else [SensorFault(kind, magnitude, start_time=0.0)]
        for motion in ("stand", "walk"):
            command = WALK_COMMAND if motion == "walk" else (0.0, 0.0, 0.0)
            phase = 0.0 if motion == "walk" else None
            # Two undisturbed seeds, then one moderate push per cardinal direction.
            cells: list[float | None] = [None, None, *CARDINAL]
            for direction in cells:
                tags = {
                    "fault": kind,
                    "magnitude": magnitude,
                    "direction_deg": direction,
                    "impulse": 0.0 if direction is None else MODERATE_IMPULSE,
                    "phase": None if direction is None else phase,
                }
                ev: list[Push | SensorFault] = list(faults)
                if direction is not None:
                    ev.append(push(MODERATE_IMPULSE, direction, start_time=3.0, start_phase=phase))
                eps.append(episode(name, len(eps), motion, command=command, events=ev, tags=tags))
    return suite(
        name,
        "both",
        "eval",
        "IMU faults for the whole episode (accelerometer x/y offset +-0.3, +-0.6, +-1.0 m/s^2 "
        "as in the paper's Fig. 3; gyro drift +-0.02, +-0.05 rad/s; noise x3; dropout 0.05; "
        "and a no-fault control), standing and walking at (0.1, 0, 0): 2 undisturbed seeds "
        "and a 1.45 N*s push at 3.0 s (walking: at phase 0) from each of 0/90/180/270 deg.",
        8.0,
        eps,
    )


def collisions_v0() -> dict[str, Any]:
    name = "collisions-v0"
    eps = []
    for motion in ("stand", "walk"):
        command = WALK_COMMAND if motion == "walk" else (0.0, 0.0, 0.0)
        for direction in DIRECTIONS:
            for mass in (0.2, 0.4, 0.6):
                for speed in (2.0, 3.5, 5.0):
                    tags = {
                        "direction_deg": direction,
                        "mass": mass,
                        "speed": speed,
                        "momentum": round(mass * speed, 6),
                        "phase": None,
                    }
                    ev = [
                        Collision(mass=mass, speed=speed, direction_deg=direction, start_time=3.0)
                    ]
                    eps.append(
                        episode(name, len(eps), motion, command=command, events=ev, tags=tags)
                    )
    return suite(
        name,
        "both",
        "eval",
        "A 5 cm ball thrown at the trunk (8 cm above its origin) at 3.0 s: masses 0.2/0.4/0.6 "
        "kg x speeds 2/3.5/5 m/s x 8 directions, standing and walking at (0.1, 0, 0).",
        8.0,
        eps,
    )


def kick_push_v0() -> dict[str, Any]:
    name = "kick-push-v0"
    eps = []
    for leg in ("left", "right"):
        for phase, start in KICK_PUSH_TIMES.items():
            for direction in CARDINAL:
                for impulse in (0.5, MODERATE_IMPULSE):
                    tags = {"direction_deg": direction, "impulse": impulse, "phase": phase}
                    ev = [push(impulse, direction, start_time=start)]
                    eps.append(episode(name, len(eps), "kick", kick_leg=leg, events=ev, tags=tags))
    return suite(
        name,
        "both",
        "eval",
        "Kicks with each leg from reset, pushed once while on one leg: 4 kick phases "
        "(lift 1.05 s, wind-up 1.40 s, kick 1.62 s, retract 1.90 s) x 4 directions "
        "x 0.5 and 1.45 N*s.",
        6.0,
        eps,
    )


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


# ---------------------------------------------------------------------------- other robots
# Every registered robot but the kid-size one gets its suites from its Robot entry: the
# kid-size recipes with every impulse scaled by the mass ratio (so a push changes its
# velocity as much), pushed at its push_height above the trunk origin, walking at its
# walk_command, with commands in its WalkConfig's limits, and seeds from its seed_block
# (eval: 40 000 + 20 000 x block, +10 000 for the walk; train: TRAIN_SEED_START + 200 000 x
# block, +100 000 undisturbed) under the same rule (eval < TRAIN_SEED_START <= train).


def mass_ratio(robot: str) -> float:
    """The robot's mass over the kid-size robot's (the suites' push scale)."""
    from pushbench.envs.robots import get_robot

    def mass(name: str) -> float:
        spec = get_robot(name).spec
        model = spec.load_model()
        return float(model.body_subtreemass[model.body(spec.trunk_body).id])

    return mass(robot) / mass("kidsize")


def robot_seed_bases(robot: str) -> dict[str, int]:
    """Suite name -> seed base of the robot's four suites (from its ``seed_block``)."""
    from pushbench.envs.robots import get_robot

    k = get_robot(robot).seed_block
    return {
        f"{robot}-stand-push-v0": 40_000 + 20_000 * k,
        f"{robot}-walk-push-v0": 50_000 + 20_000 * k,
        f"{robot}-train-push-v0": TRAIN_SEED_START + 200_000 * k,
        f"{robot}-train-undisturbed-v0": TRAIN_SEED_START + 100_000 + 200_000 * k,
    }


def _scaled(impulses: Sequence[float], ratio: float) -> tuple[float, ...]:
    return tuple(round(i * ratio, 3) for i in impulses)


def _robot_suite(
    robot: str,
    name: str,
    track: str,
    split: str,
    description: str,
    duration: float,
    eps: list[dict[str, Any]],
) -> dict[str, Any]:
    """A robot's suite from its episodes: numbered ids, seeds from the robot's own block
    (``episode`` draws them from SEED_BASE) and the suite naming its robot."""
    base = robot_seed_bases(robot)[name]
    eps = [{**ep, "id": f"{name}/{i:04d}", "seed": base + i} for i, ep in enumerate(eps)]
    return {**suite(name, track, split, description, duration, eps), "robot": robot}


def robot_stand_push_v0(robot: str) -> dict[str, Any]:
    from pushbench.envs.robots import get_robot

    name = f"{robot}-stand-push-v0"
    entry, ratio = get_robot(robot), mass_ratio(robot)
    impulses = _scaled(STAND_IMPULSES, ratio)
    eps = stand_push_episodes(impulses, height=entry.push_height)
    return _robot_suite(
        robot,
        name,
        "both",
        "eval",
        f"Robot {robot!r} standing, pushed once on the trunk at 2.0 s: 8 directions x 8 "
        f"impulses ({impulses[0]}..{impulses[-1]} N*s: stand-push-v0's x {ratio:.3f}, the mass "
        f"ratio; 0.1 s, {entry.push_height} m above the trunk origin) x 2 seeds.",
        6.0,
        eps,
    )


def robot_walk_push_v0(robot: str) -> dict[str, Any]:
    from pushbench.envs.robots import get_robot

    name = f"{robot}-walk-push-v0"
    entry, ratio = get_robot(robot), mass_ratio(robot)
    impulses = _scaled(WALK_IMPULSES, ratio)
    command = entry.walk_command
    eps = walk_push_episodes(impulses, command, height=entry.push_height)
    return _robot_suite(
        robot,
        name,
        "both",
        "eval",
        f"Robot {robot!r} walking at {tuple(command)} pushed once at the first crossing of a "
        f"gait phase after 3.0 s: 8 directions x 6 impulses ({impulses[0]}..{impulses[-1]} "
        f"N*s: walk-push-v0's x {ratio:.3f}, the mass ratio; 0.1 s, {entry.push_height} m "
        "above the trunk origin) x 4 phases (0, 0.25, 0.5, 0.75).",
        8.0,
        eps,
    )


def robot_train_push_v0(robot: str) -> dict[str, Any]:
    from pushbench.envs.robots import get_robot

    name = f"{robot}-train-push-v0"
    entry, ratio = get_robot(robot), mass_ratio(robot)
    low, high = round(0.3 * ratio, 3), round(6.0 * ratio, 3)
    top = round(0.12 / PUSH_HEIGHT * entry.push_height, 3)  # train-push-v0's 0.12 m, scaled
    seed = robot_seed_bases(robot)[name]
    eps = train_push_episodes(seed, entry.walk, low, high, top)
    return _robot_suite(
        robot,
        name,
        "both",
        "train",
        f"Training split for robot {robot!r}: train-push-v0's recipe (512 episodes; stand "
        "30%, walk 50% at a command within its engine's limits, kick 20%; 1-3 trunk pushes) "
        f"with impulses log-uniform {low}..{high} N*s (x {ratio:.3f}, the mass ratio) and "
        f"heights 0..{top} m.",
        TRAIN_PUSH_DURATION_S,
        eps,
    )


def robot_train_undisturbed_v0(robot: str) -> dict[str, Any]:
    from pushbench.envs.robots import get_robot

    name = f"{robot}-train-undisturbed-v0"
    eps = train_undisturbed_episodes(robot_seed_bases(robot)[name], get_robot(robot).walk)
    return _robot_suite(
        robot,
        name,
        "detection",
        "train",
        f"Training split without disturbances for robot {robot!r}: 128 episodes of random "
        "motion (stand 30%, walk 50% at a command within its engine's limits, kick 20%), 20 s.",
        20.0,
        eps,
    )


ROBOT_SUITES = (
    robot_stand_push_v0,
    robot_walk_push_v0,
    robot_train_push_v0,
    robot_train_undisturbed_v0,
)
"""The suites every registered robot but the kid-size one gets (``<robot>-...-v0``)."""


def robot_builders(robot: str) -> dict[str, Callable[[], dict[str, Any]]]:
    """Suite name -> builder of ``robot``'s four suites (:data:`ROBOT_SUITES`)."""
    import functools

    return {
        builder.__name__.replace("robot", robot, 1).replace("_", "-"): functools.partial(
            builder, robot
        )
        for builder in ROBOT_SUITES
    }


def _robot_builders() -> dict[str, Callable[[], dict[str, Any]]]:
    """The shipped robots' suites (a plugin robot's go to its own folder: ``--robot``)."""
    from pushbench.envs.robots import ROBOTS

    out: dict[str, Callable[[], dict[str, Any]]] = {}
    for robot in ROBOTS:
        if robot != "kidsize":
            out.update(robot_builders(robot))
    return out


BUILDERS: dict[str, Callable[[], dict[str, Any]]] = {
    "stand-push-v0": stand_push_v0,
    "walk-push-v0": walk_push_v0,
    "walk-undisturbed-v0": walk_undisturbed_v0,
    "sensor-faults-v0": sensor_faults_v0,
    "collisions-v0": collisions_v0,
    "kick-push-v0": kick_push_v0,
    "train-push-v0": train_push_v0,
    "train-undisturbed-v0": train_undisturbed_v0,
    **_robot_builders(),
}


# ---------------------------------------------------------------------------- output
def render(data: dict[str, Any]) -> str:
    """JSON with one episode per line, so a diff between versions reads episode by episode."""
    head = {k: v for k, v in data.items() if k != "episodes"}
    lines = ["{"]
    lines += [f"  {json.dumps(k)}: {json.dumps(v, allow_nan=False)}," for k, v in head.items()]
    lines.append('  "episodes": [')
    eps = [json.dumps(ep, allow_nan=False) for ep in data["episodes"]]
    lines += [f"    {e}," for e in eps[:-1]] + [f"    {eps[-1]}"]
    lines += ["  ]", "}"]
    return "\n".join(lines) + "\n"


def build_all() -> dict[str, str]:
    """Every suite's file text, validated; eval seeds are checked unique across suites."""
    texts: dict[str, str] = {}
    seen: dict[int, str] = {}
    for name, builder in BUILDERS.items():
        data = builder()
        parsed = parse_suite(data, f"{name} (generated)", expected_name=name)
        for seed in parsed.seeds:
            if seed in seen:
                raise ValueError(f"seed {seed} is in both {seen[seed]} and {name}")
            seen[seed] = name
        text = render(data)
        # What is written must read back as exactly what was built.
        assert parse_suite(json.loads(text), name, expected_name=name) == parsed
        texts[name] = text
    return texts


MANIFEST = "suites.sha256"
"""A plugin robot's folder: one ``<content hash>  <file>`` line per suite it holds."""


def build_robot(robot: str) -> dict[str, str]:
    """``robot``'s four suites' file texts, validated, their seeds clear of every published
    suite's (a ValueError naming the first that is not)."""
    from pushbench.envs.suites import list_suites, load_suite

    builders = robot_builders(robot)
    published = {
        seed: info.name
        for info in list_suites()
        if info.name not in builders  # a shipped robot's own published suites
        for seed in load_suite(info.name).seeds
    }
    texts: dict[str, str] = {}
    for name, builder in builders.items():
        data = builder()
        parsed = parse_suite(data, f"{name} (generated)", expected_name=name)
        clash = next((s for s in parsed.seeds if s in published), None)
        if clash is not None:
            raise ValueError(
                f"--robot {robot}: seed {clash} of {name} is in {published[clash]}; give the "
                f"robot its own Robot.seed_block"
            )
        texts[name] = render(data)
    return texts


def write_robot_suites(robot: str, out: Path, check: bool = False) -> int:
    """Write (or with ``check`` verify) ``robot``'s suites and their manifest in ``out``."""
    from pushbench.envs.suites import content_hash, load_suite

    texts = build_robot(robot)
    manifest = out / MANIFEST
    pinned = {}
    if manifest.is_file():
        for line in manifest.read_text(encoding="utf-8").splitlines():
            digest, _, file = line.partition("  ")
            pinned[file] = digest
    bad = 0
    for name, text in texts.items():
        path = out / f"{name}.json"
        if not path.exists():
            if check:
                print(f"{path}: missing", file=sys.stderr)
                bad += 1
                continue
            out.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
        elif path.read_text(encoding="utf-8") != text:
            print(f"{path}: differs from the generator (a suite never changes)", file=sys.stderr)
            bad += 1
            continue
        digest = content_hash(load_suite(path))
        if pinned.setdefault(path.name, digest) != digest:
            print(f"{path}: its content hash is not the one {manifest} pins", file=sys.stderr)
            bad += 1
    if not check:
        manifest.write_text("".join(f"{d}  {f}\n" for f, d in sorted(pinned.items())))
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench make-suites", description=__doc__)
    parser.add_argument("--out", type=Path, default=None, help="folder to write into")
    parser.add_argument("--check", action="store_true", help="only compare with the files in --out")
    parser.add_argument(
        "--robot",
        default=None,
        help="a registered or plugin robot: write its four suites and their manifest to --out",
    )
    args = parser.parse_args(argv)
    if args.robot is not None:
        from pushbench.envs.robots import robot_names

        if args.robot not in robot_names():
            return fail(
                "pushbench make-suites",
                f"--robot must be one of {robot_names()}, got {args.robot!r}",
            )
        if args.out is None:
            return fail("pushbench make-suites", "--robot needs --out (a folder of your own)")
        if not args.check and out_folder("pushbench make-suites", args.out) is None:
            return 2
        try:
            return write_robot_suites(args.robot, args.out, args.check)
        except ValueError as exc:
            return fail("pushbench make-suites", str(exc))
    args.out = args.out or SUITE_DIR
    if not args.check and out_folder("make_suites", args.out) is None:
        return 2
    texts = build_all()
    bad = 0
    for name, text in texts.items():
        path = args.out / f"{name}.json"
        if path.exists():
            if path.read_text(encoding="utf-8") != text:
                print(
                    f"{path}: differs from the generator; suites never change once published; "
                    "make a -v1",
                    file=sys.stderr,
                )
                bad += 1
            continue
        if args.check:
            print(f"{path}: missing", file=sys.stderr)
            bad += 1
            continue
        args.out.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
