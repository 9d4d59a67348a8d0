"""The ``pushbench`` command line: one subcommand per job."""

from __future__ import annotations

import sys
from collections.abc import Callable


def _demo(argv: list[str]) -> int:
    from pushbench.scripts.demo import main

    return main(argv)


def _bench_motion(argv: list[str]) -> int:
    from pushbench.scripts.bench_motion import main

    return main(argv)


COMMANDS: dict[str, tuple[Callable[[list[str]], int], str]] = {
    "demo": (_demo, "scripted demo episode: stand, walk, turn, stop, kick"),
    "bench-motion": (_bench_motion, "undisturbed motions over seeds: falls, velocity, throughput"),
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: pushbench COMMAND [options]\n\ncommands:")
        for name, (_, help_text) in COMMANDS.items():
            print(f"  {name:14s} {help_text}")
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(
            f"pushbench: unknown command {name!r}; choose from {sorted(COMMANDS)}", file=sys.stderr
        )
        return 2
    return COMMANDS[name][0](rest)


if __name__ == "__main__":
    sys.exit(main())
