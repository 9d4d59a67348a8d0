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

import sys
from pathlib import Path

from pushbench.envs.suite_recipes import (
    BUILDERS,
    CARDINAL,
    DIRECTIONS,
    KICK_PUSH_TIMES,
    MANIFEST,
    MODERATE_IMPULSE,
    PUSH_DURATION,
    PUSH_HEIGHT,
    ROBOT_SUITES,
    SEED_BASE,
    SENSOR_FAULTS,
    STAND_IMPULSES,
    TRAIN_PUSH_DURATION_S,
    UNDISTURBED_CONDITIONS,
    WALK_COMMAND,
    WALK_IMPULSES,
    _Draw,
    _random_motion,
    _robot_builders,
    _robot_suite,
    _scaled,
    build_all,
    build_robot,
    collisions_v0,
    episode,
    geometric,
    kick_push_v0,
    mass_ratio,
    push,
    random_pushes,
    render,
    robot_builders,
    robot_seed_bases,
    robot_stand_push_v0,
    robot_train_push_v0,
    robot_train_undisturbed_v0,
    robot_walk_push_v0,
    sensor_faults_v0,
    stand_push_episodes,
    stand_push_v0,
    suite,
    train_push_episodes,
    train_push_v0,
    train_undisturbed_episodes,
    train_undisturbed_v0,
    walk_push_episodes,
    walk_push_v0,
    walk_undisturbed_v0,
)
from pushbench.scripts.cli_support import ArgumentParser, fail, out_folder

# The recipes moved to envs/suite_recipes/; their names stay importable from here.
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
    "SUITE_DIR",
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
    "main",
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
    "write_robot_suites",
]

SUITE_DIR = Path(__file__).resolve().parents[1] / "envs" / "suite_data"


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
