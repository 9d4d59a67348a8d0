"""The motion engine's layers: the robot entry is resolved once, at the env, and handed down.

``envs/robot/`` (the simulation, the engine and its parts) imports nothing above it: not the
registry of robots (``envs/robots/``), not the envs, not the baselines; and what it runs
with is the :class:`Robot` it is given, never one it looks up by name.
"""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np

import pushbench.envs.robot
from pushbench.envs.robot.entry import Robot
from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robots import get_robot

ABOVE = ("pushbench.envs.robots", "pushbench.envs.push_env", "pushbench.envs.vector_env",
         "pushbench.envs.registration", "pushbench.baselines", "pushbench.scripts")  # fmt: skip


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    return names


def test_robot_layer_imports_nothing_above_it() -> None:
    """No module of ``envs/robot/`` imports the robot registry, an env or the baselines (at
    the top or inside a function). If this failed, the engine could look a robot up by name
    again (and the registry, which imports the engine's configs, would be in a circle)."""
    folder = Path(next(iter(pushbench.envs.robot.__path__)))
    bad = {
        f"{p.name}: {name}"
        for p in sorted(folder.glob("*.py"))
        for name in _imports(p)
        if name.startswith(ABOVE)
    }
    assert not bad


def test_simulation_runs_the_robot_it_is_handed() -> None:
    """A registered robot's entry with another walk config (same spec name) gives the engine
    that config and the fall detector its criteria, and walks otherwise than the registered
    one. If this failed, a layer below the env would take the configs from the registry by
    the spec's name, and an env's (or a plugin's) own configs would be silently ignored."""
    teen = get_robot("teensize")
    walk = dataclasses.replace(teen.walk, foot_lift=0.5 * teen.walk.foot_lift)
    mine: Robot = dataclasses.replace(teen, walk=walk)
    sims = {"registered": HumanoidSim(teen), "handed": HumanoidSim(mine)}
    assert sims["handed"].engine.walk_config == walk
    assert sims["registered"].engine.walk_config == teen.walk
    for name, sim in sims.items():
        entry = mine if name == "handed" else teen
        assert sim.engine.kick_config == entry.kick and sim.engine.capture_config == entry.capture
        assert sim.fall_detector.criteria == entry.falls
    ctrl = {}
    for name, sim in sims.items():
        sim.reset(np.random.default_rng(0), motion="walk", command=(0.1, 0.0, 0.0))
        ctrl[name] = [sim.engine.step() for _ in range(60)]
    assert not np.array_equal(ctrl["registered"], ctrl["handed"])
