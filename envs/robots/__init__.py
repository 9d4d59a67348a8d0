"""The robots pushbench ships: one module per robot, one registry line per module.

A robot is a module ``pushbench.envs.robots.<name>`` holding ``ROBOT``, a :class:`Robot`
(its :class:`~pushbench.envs.robot.spec.RobotSpec`, the tracking camera, its default walk,
kick, lunge and capture-step configs, its fall criteria and the inputs of its capturability
bounds), plus its MJCF in ``assets/<name>/`` (``robot.xml``, ``scene.xml`` with a ``home``
key). :data:`ROBOTS` maps the name to the module; everything else (the env's ``robot=``
kwarg, suites, the runner, the tuning and benchmark commands) looks robots up by name here.

An installed package adds robots through the entry-point group ``pushbench.robots``: each
entry point's name is the robot's name and its value a module holding ``ROBOT``
(``myrobot = "mypkg.myrobot"``), a :class:`Robot` (``"mypkg.myrobot:ROBOT"``) or a function
returning one. Entry points are read in every process, so a plugin robot reaches worker
processes, Ray workers and the commands' ``--robot`` choices with no registration call.
"""

from __future__ import annotations

import importlib
from functools import cache
from importlib import metadata
from typing import Any

from pushbench.envs.robot.entry import Robot  # defined beside the engine; public here too
from pushbench.envs.robot.spec import RobotSpec

ROBOTS: dict[str, str] = {
    "kidsize": "pushbench.envs.robots.kidsize",
    "teensize": "pushbench.envs.robots.teensize",
}
"""Robot name -> the module that defines its ``ROBOT``. Adding a robot is one line here."""

DEFAULT_ROBOT = "kidsize"
ROBOT_ENTRY_POINT_GROUP = "pushbench.robots"


@cache
def _plugin_robots() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ROBOT_ENTRY_POINT_GROUP)}


def robot_names() -> tuple[str, ...]:
    """The shipped robots, then the installed packages' (``pushbench.robots``)."""
    return tuple(ROBOTS) + tuple(sorted(n for n in _plugin_robots() if n not in ROBOTS))


def _load_plugin(name: str) -> Robot:
    ep = _plugin_robots()[name]
    try:
        obj = ep.load()
    except Exception as exc:
        raise ValueError(
            f"robot {name!r}: loading entry point {ep.value} ({ROBOT_ENTRY_POINT_GROUP}) failed: "
            f"{type(exc).__name__}: {exc}"
        ) from None
    if not isinstance(obj, Robot):
        obj = getattr(obj, "ROBOT", None) if hasattr(obj, "ROBOT") else obj
    if callable(obj) and not isinstance(obj, Robot):
        obj = obj()
    if not isinstance(obj, Robot):
        raise ValueError(
            f"robot {name!r}: entry point {ep.value} gives {type(obj).__name__}, not a Robot "
            f"(a module with ROBOT, a Robot, or a function returning one)"
        )
    return obj


def get_robot(name: Any, argument: str = "robot") -> Robot:
    """The registered robot ``name``; a ValueError naming ``argument``, the value and the
    registered names otherwise."""
    if isinstance(name, str) and name not in ROBOTS and name in _plugin_robots():
        robot = _load_plugin(name)
        if robot.name != name:
            raise ValueError(f"robot entry point {name!r} defines {robot.name!r}, not {name!r}")
        return robot
    if not isinstance(name, str) or name not in ROBOTS:
        raise ValueError(
            f"{argument} must be one of the registered robots {robot_names()} "
            f"(pushbench.envs.robots.ROBOTS, or entry points {ROBOT_ENTRY_POINT_GROUP}), "
            f"got {name!r}"
        )
    robot = importlib.import_module(ROBOTS[name]).ROBOT
    if robot.name != name:
        raise ValueError(f"robot module {ROBOTS[name]!r} defines {robot.name!r}, not {name!r}")
    return robot


def robot_for_spec(spec: RobotSpec, argument: str = "robot") -> Robot:
    """The registered robot whose spec has ``spec``'s name, carrying ``spec`` itself (a
    modified spec of a registered robot keeps that robot's defaults)."""
    import dataclasses

    robot = get_robot(spec.name, f"{argument}.name")
    return robot if robot.spec == spec else dataclasses.replace(robot, spec=spec)


def resolve_robot(value: Any, argument: str = "robot") -> Robot:
    """``value`` as a :class:`Robot`: a registered name, a :class:`RobotSpec` of one, or a
    :class:`Robot`."""
    if isinstance(value, Robot):
        return value
    if isinstance(value, RobotSpec):
        return robot_for_spec(value, argument)
    if isinstance(value, str):
        return get_robot(value, argument)
    from pushbench.envs.validation import ArgumentTypeError, describe

    raise ArgumentTypeError(
        f"{argument} must be a registered robot name {robot_names()} or a RobotSpec, "
        f"got {describe(value)}"
    )
