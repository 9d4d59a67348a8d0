"""The kid-size robot's evaluation suites (``stand-push-v0`` ... ``kick-push-v0``) and the
helpers every recipe builds from: pushes, episodes, suites, the seed blocks.

Every number is fixed here or drawn from :class:`random.Random` through ``random()`` only
(see :mod:`pushbench.envs.suite_recipes`), so a reviewer gets the same bytes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pushbench.envs.disturbances.events import Collision, Push, SensorFault, event_to_dict
from pushbench.envs.suites import TRAIN_SEED_START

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
