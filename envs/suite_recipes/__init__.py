"""The recipes of the published suite files in ``envs/suite_data/`` (deterministically); the
command ``pushbench make-suites`` (``scripts/make_suites.py``) writes and checks them.

* :mod:`.eval_suites`: the kid-size robot's evaluation suites and the helpers every recipe
  builds from (pushes, episodes, suites, the seed blocks);
* :mod:`.train_suites`: its training suites and their version-stable draws;
* :mod:`.robot_suites`: every other registered robot's four suites, from its ``Robot`` entry;
* :mod:`.build`: the builders by suite name, the file text and the validated builds.

Every number is fixed here or drawn from :class:`random.Random` through ``random()`` only,
whose output for an integer seed Python keeps stable across versions (unlike NumPy's
``Generator`` methods and ``random.choice``), so a reviewer gets the same bytes. A change to a
suite is a new function ``<name>_v1`` and a new file; the ``_v0`` builders stay as they are.
"""

from __future__ import annotations

from pushbench.envs.suite_recipes.build import (
    BUILDERS,
    MANIFEST,
    build_all,
    build_robot,
    render,
)
from pushbench.envs.suite_recipes.eval_suites import (
    CARDINAL,
    DIRECTIONS,
    KICK_PUSH_TIMES,
    MODERATE_IMPULSE,
    PUSH_DURATION,
    PUSH_HEIGHT,
    SEED_BASE,
    SENSOR_FAULTS,
    STAND_IMPULSES,
    UNDISTURBED_CONDITIONS,
    WALK_COMMAND,
    WALK_IMPULSES,
    collisions_v0,
    episode,
    geometric,
    kick_push_v0,
    push,
    sensor_faults_v0,
    stand_push_episodes,
    stand_push_v0,
    suite,
    walk_push_episodes,
    walk_push_v0,
    walk_undisturbed_v0,
)
from pushbench.envs.suite_recipes.robot_suites import (
    ROBOT_SUITES,
    _robot_builders,
    _robot_suite,
    _scaled,
    mass_ratio,
    robot_builders,
    robot_seed_bases,
    robot_stand_push_v0,
    robot_train_push_v0,
    robot_train_undisturbed_v0,
    robot_walk_push_v0,
)
from pushbench.envs.suite_recipes.train_suites import (
    TRAIN_PUSH_DURATION_S,
    _Draw,
    _random_motion,
    random_pushes,
    train_push_episodes,
    train_push_v0,
    train_undisturbed_episodes,
    train_undisturbed_v0,
)

__all__ = [
    "BUILDERS",
    "CARDINAL",
    "DIRECTIONS",
    "KICK_PUSH_TIMES",
    "MANIFEST",
    "MODERATE_IMPULSE",
    "PUSH_DURATION",
    "PUSH_HEIGHT",
    "ROBOT_SUITES",
    "SEED_BASE",
    "SENSOR_FAULTS",
    "STAND_IMPULSES",
    "TRAIN_PUSH_DURATION_S",
    "UNDISTURBED_CONDITIONS",
    "WALK_COMMAND",
    "WALK_IMPULSES",
    "_Draw",
    "_random_motion",
    "_robot_builders",
    "_robot_suite",
    "_scaled",
    "build_all",
    "build_robot",
    "collisions_v0",
    "episode",
    "geometric",
    "kick_push_v0",
    "mass_ratio",
    "push",
    "random_pushes",
    "render",
    "robot_builders",
    "robot_seed_bases",
    "robot_stand_push_v0",
    "robot_train_push_v0",
    "robot_train_undisturbed_v0",
    "robot_walk_push_v0",
    "sensor_faults_v0",
    "stand_push_episodes",
    "stand_push_v0",
    "suite",
    "train_push_episodes",
    "train_push_v0",
    "train_undisturbed_episodes",
    "train_undisturbed_v0",
    "walk_push_episodes",
    "walk_push_v0",
    "walk_undisturbed_v0",
]
