"""Every shipped suite's builder (:data:`BUILDERS`), the file text (one episode per line) and
the validated builds of the published suites and of one robot's four.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

from pushbench.envs.suite_recipes.eval_suites import (
    collisions_v0,
    kick_push_v0,
    sensor_faults_v0,
    stand_push_v0,
    walk_push_v0,
    walk_undisturbed_v0,
)
from pushbench.envs.suite_recipes.robot_suites import _robot_builders, robot_builders
from pushbench.envs.suite_recipes.train_suites import train_push_v0, train_undisturbed_v0
from pushbench.envs.suites import parse_suite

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
