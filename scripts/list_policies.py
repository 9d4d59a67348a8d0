"""``pushbench policies``: every policy name ``evaluate`` takes, with a line on each.

Built-in names first, then the policies of installed packages (entry-point group
``pushbench.policies``), then the two forms of a user's own policy (``path/to/file.py:factory``,
``package.module:factory``; see :mod:`pushbench.baselines.user_policies`).
"""

from __future__ import annotations

from pushbench.baselines import policies
from pushbench.baselines.user_policies import (
    ENTRY_POINT_GROUP,
    entry_point_names,
    parse_user_policy,
    user_policy_description,
)
from pushbench.scripts.cli_support import ArgumentParser


def main(argv: list[str] | None = None) -> int:
    ArgumentParser(prog="pushbench policies", description=__doc__).parse_args(argv)
    print("| policy | from | description |")
    print("|---|---|---|")
    for entry in policies.BUILTIN_POLICIES:
        print(f"| {entry.name} | pushbench | {entry.description} |")
    for name in entry_point_names():
        spec = parse_user_policy(name)
        assert spec is not None  # an installed entry point parses as itself
        try:
            line = user_policy_description(spec) or "(no description)"
        except ValueError as exc:  # a broken plugin is listed with why, not hidden
            line = f"cannot load: {exc}"
        print(f"| {name} | {ENTRY_POINT_GROUP}: {spec.factory} | {line} |")
    print("| path/to/file.py:factory | your file | factory(PolicyContext) -> policy |")
    print("| package.module:factory | your module | the same, from an importable module |")
    return 0
