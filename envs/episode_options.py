"""The walking command and the disturbances of an episode: checked once when the env is made
(its ``command`` and ``disturbances`` arguments) and, for one episode, from
``reset(options=...)``.

``reset(options={"command": (vx, vy, yaw), "disturbances": "none"})`` changes that episode
only; the next reset without options is the env's own again. A training wrapper that mixes
commands and unpushed episodes (``baselines.zoo.TrainingMix``) uses the options, so every
wrapper around the env stays in the chain and the env is never reconfigured behind its back.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pushbench.envs import validation
from pushbench.envs.disturbances.events import (
    BOUNDARY_PUSHES,
    EVENT_TYPES,
    TRAIN_PUSHES,
    Disturbance,
    Event,
    RandomPushes,
    event_from_dict,
)
from pushbench.envs.robot.motion_config import WalkConfig

RESET_OPTIONS: tuple[str, ...] = ("command", "disturbances")
"""The keys ``PushRecoveryEnv.reset(options=...)`` reads (any other key is refused)."""

DISTURBANCES_ALLOWED = (
    "'train', 'boundary', 'random', 'none', a RandomPushes or a list of events / event dicts"
)

Schedule = RandomPushes | list[Any]


def checked_command(name: str, value: Any, walk_config: WalkConfig) -> tuple[float, float, float]:
    """``value`` as a (vx, vy, yaw_rate) command inside ``walk_config``'s limits."""
    command = validation.vector(
        name, value, 3, what="(vx m/s, vy m/s, yaw_rate rad/s): 3 finite numbers"
    )
    try:
        walk_config.check_command(*command)
    except ValueError as exc:  # the limits are walk_config's: say so
        raise ValueError(
            f"{name} {command!r} is outside walk_config's limits (vx_range, vy_range, "
            f"yaw_rate_range, combined_limit): {exc}"
        ) from None
    return command  # type: ignore[return-value]


def parse_disturbances(value: Any, name: str = "disturbances") -> Schedule:
    """``"train"``, ``"boundary"``, ``"random"``, ``"none"``, a RandomPushes, or a list of
    events / dicts."""
    if isinstance(value, str):
        named = {"train": TRAIN_PUSHES, "boundary": BOUNDARY_PUSHES, "none": []}
        if value == "random":
            return RandomPushes()
        if value in named:
            return named[value]
        raise ValueError(f"{name} must be {DISTURBANCES_ALLOWED}, got {value!r}")
    if isinstance(value, RandomPushes):
        return validation.config(name, value, RandomPushes)
    if not isinstance(value, list | tuple):
        hint = " (one event: put it in a list)" if isinstance(value, dict | Event) else ""
        raise validation.ArgumentTypeError(
            f"{name} must be {DISTURBANCES_ALLOWED}{hint}, got {validation.describe(value)}"
        )
    events = []
    for i, item in enumerate(value):
        item_name = f"{name}[{i}]"
        if isinstance(item, Disturbance):
            events.append(validation.config(item_name, item, type(item)))
        elif isinstance(item, dict):
            with validation.argument(item_name):
                events.append(event_from_dict(item))
        else:
            types = ", ".join(c.__name__ for c in EVENT_TYPES.values())
            raise validation.ArgumentTypeError(
                f"{item_name} must be a {types} or event dict, got {validation.describe(item)}"
            )
    return events


class EpisodeOptions:
    """The env's own command and schedule, and what one reset's options make of them.

    ``check_reachable(command)`` runs a command's walk through the leg IK and
    ``check_horizon(pushes)`` holds a random schedule to the episode horizon (both raising
    ``ValueError``); each command given as an option is checked once and remembered."""

    def __init__(
        self,
        *,
        motion: str,
        command: tuple[float, float, float],
        schedule: Schedule,
        walk_config: WalkConfig,
        check_reachable: Callable[[tuple[float, float, float]], None],
        check_horizon: Callable[[RandomPushes], None],
    ) -> None:
        self.motion = motion
        self.command = command
        self.schedule = schedule
        self._walk_config = walk_config
        self._check_reachable = check_reachable
        self._check_horizon = check_horizon
        self._reachable: set[tuple[float, float, float]] = {command}

    def episode(
        self, options: dict[str, Any] | None
    ) -> tuple[tuple[float, float, float], Schedule]:
        """The (command, schedule) of the episode ``reset(options=options)`` starts."""
        if options is None:
            return self.command, self.schedule
        if not isinstance(options, dict):
            raise validation.ArgumentTypeError(
                f"options must be a dict with keys from {list(RESET_OPTIONS)} or None, got "
                f"{validation.describe(options)}"
            )
        unknown = sorted(set(options) - set(RESET_OPTIONS), key=str)
        if unknown:
            raise ValueError(
                f"options: unknown key(s) {unknown}; reset reads {list(RESET_OPTIONS)}"
            )
        command, schedule = self.command, self.schedule
        if "command" in options:
            if self.motion != "walk":
                raise ValueError(
                    f"options['command'] sets the walking command; this env's motion is "
                    f"{self.motion!r}, allowed only with motion='walk'"
                )
            command = checked_command("options['command']", options["command"], self._walk_config)
            if command not in self._reachable:
                with validation.argument("options['command']"):
                    self._check_reachable(command)
                self._reachable.add(command)
        if "disturbances" in options:
            name = "options['disturbances']"
            schedule = parse_disturbances(options["disturbances"], name)
            if isinstance(schedule, RandomPushes):
                with validation.argument(name):
                    self._check_horizon(schedule)
        return command, schedule
