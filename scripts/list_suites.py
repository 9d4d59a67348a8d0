"""``pushbench suites``: the published suites as a Markdown table."""

from __future__ import annotations

from pushbench.envs.suites import list_suites
from pushbench.scripts.cli_support import ArgumentParser


def main(argv: list[str] | None = None) -> int:
    ArgumentParser(prog="pushbench suites", description=__doc__).parse_args(argv)
    print("| suite | split | track | episodes | episode s | description |")
    print("|---|---|---|---|---|---|")
    for s in list_suites():
        print(
            f"| {s.name} | {s.split} | {s.track} | {s.episodes} | {s.episode_duration_s:g} "
            f"| {s.description} |"
        )
    return 0
