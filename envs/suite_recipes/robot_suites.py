"""Every registered robot's suites but the kid-size one's, from its ``Robot`` entry: the
kid-size recipes at the robot's scale and seed block.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from pushbench.envs.suite_recipes.eval_suites import (
    PUSH_HEIGHT,
    STAND_IMPULSES,
    WALK_IMPULSES,
    stand_push_episodes,
    suite,
    walk_push_episodes,
)
from pushbench.envs.suite_recipes.train_suites import (
    TRAIN_PUSH_DURATION_S,
    train_push_episodes,
    train_undisturbed_episodes,
)
from pushbench.envs.suites import TRAIN_SEED_START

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
