"""Evaluation and training suites: named, versioned, seeded lists of episodes, as data.

A suite file (``envs/suite_data/<name>.json``) fixes everything an episode needs (motion,
command, kick leg, seed, disturbance events) so two runs of the same suite are the same
experiment. Published files never change: a change is a new version (``-v1``), and
:func:`content_hash` lets a result record exactly which suite produced it. Files are read
through :mod:`importlib.resources` so they work from a wheel as well as from a checkout, and
every load validates the whole file, naming the file, the episode and the field at fault,
because a silently wrong suite would corrupt every result computed on it.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, NoReturn

from pushbench.envs.disturbances.events import Event, event_from_dict, event_to_dict
from pushbench.envs.registration import ENV_IDS
from pushbench.envs.robot.motion_config import WalkConfig
from pushbench.envs.robot.motion_engine import KICK_LEGS, MOTIONS
from pushbench.envs.robots import get_robot

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

TRACKS: tuple[str, ...] = ("recovery", "detection")
"""The two tracks a run is scored on: closed-loop recovery, open-loop detection."""
SUITE_TRACKS: tuple[str, ...] = (*TRACKS, "both")
"""What a suite's ``track`` field may say: the track(s) it is published for."""
SPLITS: tuple[str, ...] = ("eval", "train")
TRAIN_SEED_START = 1_000_000
"""Eval seeds lie in ``[0, TRAIN_SEED_START)``, train seeds at or above it, so no agent or
detector can be trained on an episode it is evaluated on; every load enforces this."""
MAX_SEED = 2**31 - 1
SUITE_DATA = "suite_data"
NAME_PATTERN = re.compile(r"^[a-z0-9]+(?:-[a-z0-9]+)*-v(?P<version>[0-9]+)$")

Scalar = str | int | float | bool | None
_SUITE_FIELDS = frozenset(
    {"name", "version", "track", "split", "description", "episode_duration_s", "episodes"}
)
_SUITE_OPTIONAL = frozenset({"robot"})
DEFAULT_ROBOT = "kidsize"
"""The robot of a suite file without a ``robot`` field (every suite before the second
robot); such a suite's dict and hash carry no ``robot`` key, so their hashes stay as they were."""
_EPISODE_REQUIRED = frozenset({"id", "motion", "command", "kick_leg", "seed", "disturbances"})
_EPISODE_OPTIONAL = frozenset({"tags"})


@dataclass(frozen=True)
class SuiteEpisode:
    """One episode: ``env.reset(seed=seed)`` with this motion, command and event schedule.

    ``tags`` label the grid cell (direction, impulse, phase, condition) so a report can group
    results without re-deriving them from the events; they never affect the simulation.
    """

    id: str
    motion: str
    command: tuple[float, float, float]
    kick_leg: str | None
    seed: int
    disturbances: tuple[Event, ...]
    tags: Mapping[str, Scalar] = field(default_factory=lambda: MappingProxyType({}))

    def to_dict(self) -> dict[str, Any]:
        """The episode as it is written in a suite file."""
        return {
            "id": self.id,
            "motion": self.motion,
            "command": list(self.command),
            "kick_leg": self.kick_leg,
            "seed": self.seed,
            "disturbances": [event_to_dict(e) for e in self.disturbances],
            "tags": dict(self.tags),
        }


@dataclass(frozen=True)
class Suite:
    """A validated suite; iterate it for its episodes in file order."""

    name: str
    version: int
    track: str
    split: str
    description: str
    episode_duration_s: float
    episodes: tuple[SuiteEpisode, ...]
    robot: str = DEFAULT_ROBOT  # the registered robot its episodes run on (the env's robot=)

    def __len__(self) -> int:
        return len(self.episodes)

    def __iter__(self) -> Iterator[SuiteEpisode]:
        return iter(self.episodes)

    @property
    def seeds(self) -> tuple[int, ...]:
        return tuple(ep.seed for ep in self.episodes)

    def episode(self, episode_id: str) -> SuiteEpisode:
        """Look an episode up by id (resuming a run needs this)."""
        for ep in self.episodes:
            if ep.id == episode_id:
                return ep
        raise KeyError(f"suite {self.name!r} has no episode {episode_id!r}")

    def to_dict(self) -> dict[str, Any]:
        """The suite as it is written in a file (the inverse of :func:`parse_suite`)."""
        return {
            "name": self.name,
            "version": self.version,
            "track": self.track,
            "split": self.split,
            "description": self.description,
            "episode_duration_s": self.episode_duration_s,
            "episodes": [ep.to_dict() for ep in self.episodes],
        } | ({} if self.robot == DEFAULT_ROBOT else {"robot": self.robot})

    @property
    def env_ids(self) -> tuple[str, ...]:
        """The Gymnasium ids its episodes run in (one per motion, sorted): what a result of
        the suite was measured on, recorded with it."""
        return tuple(sorted({ENV_IDS[ep.motion] for ep in self.episodes}))

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """The env kwargs the suite fixes for every episode (its robot, unless kid-size)."""
        return {} if self.robot == DEFAULT_ROBOT else {"robot": self.robot}


@dataclass(frozen=True)
class SuiteInfo:
    """What ``pushbench suites`` lists, without handing out the episodes."""

    name: str
    split: str
    track: str
    episodes: int
    episode_duration_s: float
    description: str


# ---------------------------------------------------------------------------- validation
def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


class _Where:
    """Builds error messages that say which file, episode and field are at fault."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(
        self, reason: str, field_name: str | None = None, episode: str | None = None
    ) -> NoReturn:
        parts = [self.source]
        if episode is not None:
            parts.append(episode)
        if field_name is not None:
            parts.append(f"field {field_name!r}")
        raise ValueError(": ".join(parts) + f": {reason}")


def _check_fields(
    where: _Where,
    data: Any,
    required: frozenset[str],
    optional: frozenset[str] = frozenset(),
    episode: str | None = None,
) -> None:
    what = "an episode" if episode else "a suite"
    if not isinstance(data, Mapping):
        where.fail(f"{what} must be a JSON object, got {type(data).__name__}", episode=episode)
    missing = sorted(required - set(data))
    if missing:
        where.fail(f"missing fields {missing}", missing[0], episode)
    unknown = sorted(set(data) - required - optional)
    if unknown:
        allowed = sorted(required | optional)
        where.fail(f"unknown fields {unknown}; allowed: {allowed}", unknown[0], episode)


def _parse_episode(
    where: _Where,
    index: int,
    data: Any,
    suite_name: str,
    split: str,
    duration: float,
    walk: WalkConfig,
) -> SuiteEpisode:
    label = f"episode {index}"
    if isinstance(data, Mapping) and isinstance(data.get("id"), str):
        label += f" ({data['id']!r})"
    _check_fields(where, data, _EPISODE_REQUIRED, _EPISODE_OPTIONAL, label)

    def fail(name: str, reason: str) -> NoReturn:
        where.fail(reason, name, label)

    ep_id = data["id"]
    if (
        not isinstance(ep_id, str)
        or not ep_id.startswith(f"{suite_name}/")
        or ep_id == (f"{suite_name}/")
    ):
        fail("id", f"must be a string '{suite_name}/<n>', got {ep_id!r}")

    motion = data["motion"]
    if motion not in MOTIONS:
        fail("motion", f"must be one of {MOTIONS}, got {motion!r}")

    command = data["command"]
    if not (
        isinstance(command, list | tuple) and len(command) == 3 and all(map(_is_number, command))
    ):
        fail("command", f"must be [vx, vy, yaw_rate] (finite numbers), got {command!r}")
    cmd = (float(command[0]), float(command[1]), float(command[2]))
    try:
        walk.check_command(*cmd)
    except ValueError as exc:
        fail("command", str(exc))
    if motion != "walk" and any(cmd):
        fail("command", f"must be [0, 0, 0] for motion {motion!r}, got {command!r}")

    kick_leg = data["kick_leg"]
    if motion == "kick" and kick_leg not in KICK_LEGS:
        fail("kick_leg", f"must be one of {KICK_LEGS} for a kick, got {kick_leg!r}")
    if motion != "kick" and kick_leg is not None:
        fail("kick_leg", f"must be null for motion {motion!r}, got {kick_leg!r}")

    seed = data["seed"]
    if not (_is_int(seed) and 0 <= seed <= MAX_SEED):
        fail("seed", f"must be an integer in [0, {MAX_SEED}], got {seed!r}")
    if split == "eval" and seed >= TRAIN_SEED_START:
        fail("seed", f"eval seeds must be < {TRAIN_SEED_START} (train seeds), got {seed}")
    if split == "train" and seed < TRAIN_SEED_START:
        fail("seed", f"train seeds must be >= {TRAIN_SEED_START} (eval seeds), got {seed}")

    raw_events = data["disturbances"]
    if not isinstance(raw_events, list):
        fail("disturbances", f"must be a list of events, got {type(raw_events).__name__}")
    events: list[Event] = []
    for k, raw in enumerate(raw_events):
        name = f"disturbances[{k}]"
        try:
            event = event_from_dict(raw)
        except ValueError as exc:
            fail(name, str(exc))
        if event.start_time >= duration:
            fail(
                name,
                f"starts at {event.start_time} s, at or after the episode end "
                f"({duration} s), so it would never happen",
            )
        if getattr(event, "start_phase", None) is not None and motion != "walk":
            fail(name, f"start_phase needs a gait phase (motion 'walk'), motion is {motion!r}")
        events.append(event)

    tags = data.get("tags", {})
    if not isinstance(tags, Mapping) or not all(
        isinstance(k, str) and (v is None or isinstance(v, str | bool) or _is_number(v))
        for k, v in tags.items()
    ):
        fail("tags", f"must map names to strings, finite numbers, booleans or null, got {tags!r}")

    return SuiteEpisode(
        id=ep_id,
        motion=motion,
        command=cmd,
        kick_leg=kick_leg,
        seed=seed,
        disturbances=tuple(events),
        tags=MappingProxyType(dict(tags)),
    )


def parse_suite(data: Any, source: str = "<suite>", expected_name: str | None = None) -> Suite:
    """Validate a suite's JSON data and build a :class:`Suite`.

    ``source`` names the file in error messages; ``expected_name`` (the file's stem) must equal
    the name inside the file, so ``walk-push-v0.json`` cannot quietly hold another suite.
    """
    where = _Where(source)
    _check_fields(where, data, _SUITE_FIELDS, _SUITE_OPTIONAL)

    name = data["name"]
    match = NAME_PATTERN.match(name) if isinstance(name, str) else None
    if match is None:
        where.fail(
            f"must look like 'walk-push-v0' (lowercase, '-v<version>'), got {name!r}", "name"
        )
    if expected_name is not None and name != expected_name:
        where.fail(f"{name!r} differs from the file name {expected_name!r}", "name")
    version = data["version"]
    if not (_is_int(version) and version >= 0):
        where.fail(f"must be an integer >= 0, got {version!r}", "version")
    if int(match["version"]) != version:
        where.fail(f"{version} does not match the name {name!r}", "version")
    if data["track"] not in SUITE_TRACKS:
        where.fail(f"must be one of {SUITE_TRACKS}, got {data['track']!r}", "track")
    split = data["split"]
    if split not in SPLITS:
        where.fail(f"must be one of {SPLITS}, got {split!r}", "split")
    if not (isinstance(data["description"], str) and data["description"].strip()):
        where.fail("must be a non-empty string", "description")
    duration = data["episode_duration_s"]
    if not (_is_number(duration) and duration > 0):
        where.fail(f"must be a finite number > 0, got {duration!r}", "episode_duration_s")
    raw_episodes = data["episodes"]
    if not (isinstance(raw_episodes, list) and raw_episodes):
        where.fail("must be a non-empty list", "episodes")

    robot = data.get("robot", DEFAULT_ROBOT)
    try:
        walk = get_robot(robot, "robot").walk  # commands must lie in that robot's limits
    except ValueError as exc:
        where.fail(str(exc), "robot")
    episodes: list[SuiteEpisode] = []
    ids: dict[str, int] = {}
    seeds: dict[int, int] = {}
    for i, raw in enumerate(raw_episodes):
        ep = _parse_episode(where, i, raw, name, split, float(duration), walk)
        label = f"episode {i} ({ep.id!r})"
        if ep.id in ids:
            where.fail(f"duplicate id {ep.id!r}, also episode {ids[ep.id]}", "id", label)
        if ep.seed in seeds:
            where.fail(f"duplicate seed {ep.seed}, also episode {seeds[ep.seed]}", "seed", label)
        ids[ep.id] = i
        seeds[ep.seed] = i
        episodes.append(ep)

    return Suite(
        name=name,
        version=version,
        track=data["track"],
        split=split,
        description=data["description"],
        episode_duration_s=float(duration),
        episodes=tuple(episodes),
        robot=robot,
    )


# ---------------------------------------------------------------------------- files
def _data_dir() -> Traversable:
    return resources.files("pushbench.envs").joinpath(SUITE_DATA)


def suite_names() -> list[str]:
    """Names of the published suites, sorted."""
    return sorted(
        p.name.removesuffix(".json")
        for p in _data_dir().iterdir()
        if p.is_file() and p.name.endswith(".json")
    )


def suite_path(name: str) -> Traversable:
    """Where the published suite ``name`` lives inside the installed package."""
    path = _data_dir().joinpath(f"{name}.json")
    if not path.is_file():
        raise ValueError(f"unknown suite {name!r}; published suites: {suite_names()}")
    return path


def _read(path: Traversable | Path, label: str) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{label}: not valid JSON: {exc}") from None


@cache
def _load_published(name: str) -> Suite:
    # Published files never change, and a Suite is immutable, so one parse per process is safe.
    path = suite_path(name)
    return parse_suite(_read(path, f"{name}.json"), f"{name}.json", expected_name=name)


def load_suite(name_or_path: str | os.PathLike[str]) -> Suite:
    """Load and validate a published suite by name (``"walk-push-v0"``) or a suite file.

    A string is taken as a file path if it ends in ``.json`` or names a path; otherwise it must
    be a published suite's name.
    """
    text = os.fspath(name_or_path)
    if isinstance(name_or_path, os.PathLike) or text.endswith(".json") or os.sep in text:
        path = Path(text)
        if not path.is_file():
            raise ValueError(f"suite file {text!r} does not exist")
        return parse_suite(_read(path, str(path)), str(path), expected_name=path.stem)
    return _load_published(text)


def list_suites() -> list[SuiteInfo]:
    """Every published suite (validated), sorted by split (eval first) and name."""
    infos = []
    for name in suite_names():
        s = load_suite(name)
        infos.append(
            SuiteInfo(s.name, s.split, s.track, len(s), s.episode_duration_s, s.description)
        )
    return sorted(infos, key=lambda i: (SPLITS.index(i.split), i.name))


# ---------------------------------------------------------------------------- identity
def _canonical_numbers(value: Any, key: str | None = None) -> Any:
    # Numbers hash by value: 5 and 5.0 in a file are the same suite. Seeds and the version
    # are identities, not quantities, and stay integers.
    if isinstance(value, Mapping):
        return {k: _canonical_numbers(v, k) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_canonical_numbers(v) for v in value]
    if _is_int(value) and key not in ("seed", "version"):
        return float(value)
    return value


def canonical_json(suite: Suite) -> str:
    """The suite as canonical JSON: sorted keys, no whitespace, every event field explicit."""
    return json.dumps(
        _canonical_numbers(suite.to_dict()),
        sort_keys=True,
        separators=(",", ":"),
        ensure_ascii=True,
        allow_nan=False,
    )


def content_hash(suite: Suite) -> str:
    """sha256 (hex) of :func:`canonical_json`: what a result records to name its suite exactly.

    It hashes the parsed content, not the file's bytes, so re-indenting a file keeps its hash
    but any change to an episode, an event or a default an event relied on changes it.
    """
    return hashlib.sha256(canonical_json(suite).encode("ascii")).hexdigest()


def train_suites(robot: str) -> tuple[str, str]:
    """The robot's training suites: pushed, undisturbed (``<robot>-train-*`` but kid-size's,
    which are ``train-push-v0`` and ``train-undisturbed-v0``)."""
    if robot == "kidsize":
        return "train-push-v0", "train-undisturbed-v0"
    return f"{robot}-train-push-v0", f"{robot}-train-undisturbed-v0"


__all__ = [
    "SPLITS",
    "SUITE_TRACKS",
    "TRACKS",
    "TRAIN_SEED_START",
    "Suite",
    "SuiteEpisode",
    "SuiteInfo",
    "canonical_json",
    "content_hash",
    "list_suites",
    "load_suite",
    "parse_suite",
    "suite_names",
    "suite_path",
    "train_suites",
]
