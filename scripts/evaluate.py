"""``pushbench evaluate``: run a policy over a suite; write episodes.jsonl, summary and plots.

Re-running with the same ``--out`` resumes: finished episodes are kept, only the missing
ones run (Ctrl-C is safe). A folder holding another policy, suite, track or record version
is refused. An SB3 checkpoint is evaluated in the env its training record names (the
``.json`` beside the ``.zip``, or the run's ``config.yml``); ``--env-kwargs`` override it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from pushbench.baselines.policies import POLICY_NAMES, check_policy_name
from pushbench.envs.suites import load_suite
from pushbench.scripts.cli_support import (
    ArgumentParser,
    add_backend_options,
    backend_checked,
    out_folder,
    parse_key_values,
)


def _parser() -> ArgumentParser:
    p = ArgumentParser(prog="pushbench evaluate", description=__doc__)
    p.add_argument(
        "--policy",
        required=True,
        help=f"one of {', '.join(POLICY_NAMES)}, an installed one (pushbench policies), or "
        "your own: path/to/file.py:factory or package.module:factory",
    )
    p.add_argument("--suite", required=True, help="a published suite name or a suite .json file")
    p.add_argument("--out", required=True, type=Path, help="results folder (resumable)")
    p.add_argument("--workers", type=int, default=1, help="parallel processes")
    p.add_argument("--episodes", type=int, default=None, help="only the suite's first N episodes")
    p.add_argument(
        "--detection", action="store_true", help="detection track: no reaction, alarms scored"
    )
    p.add_argument(
        "--bisect", action="store_true", help="add the 8-direction max-impulse bisection"
    )
    p.add_argument(
        "--bisect-samples",
        type=int,
        default=4,
        help="bisections per push direction (gait phases k/N, one seed each)",
    )
    p.add_argument(
        "--bisect-rel-tol",
        type=float,
        default=0.02,
        help="bisection resolution as a fraction of the value",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        default=argparse.SUPPRESS,  # shown once, in the help text
        metavar="KEY=VALUE",
        help="env kwargs for every episode, e.g. action_mode=joint_residual obs_mode=proprio "
        "(default: a checkpoint's training record, else none; recorded in the summary)",
    )
    add_backend_options(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed why
        return int(exc.code or 0)
    if args.workers < 1:
        parser.print_usage(sys.stderr)
        print(f"pushbench evaluate: --workers must be >= 1, got {args.workers}", file=sys.stderr)
        return 2
    if args.episodes is not None and args.episodes < 1:
        parser.print_usage(sys.stderr)
        print(f"pushbench evaluate: --episodes must be >= 1, got {args.episodes}", file=sys.stderr)
        return 2
    if args.bisect and args.detection:
        print(
            "pushbench evaluate: --bisect is a recovery measure; drop --detection", file=sys.stderr
        )
        return 2
    try:
        policy = check_policy_name(args.policy, "--policy")  # parsed once, here
        suite = load_suite(args.suite)
        env_kwargs = parse_key_values(getattr(args, "env_kwargs", []))
    except ValueError as exc:
        print(f"pushbench evaluate: {exc}", file=sys.stderr)
        return 2
    if not backend_checked("pushbench evaluate", args.backend, args.workers, args.address):
        return 2
    if out_folder("pushbench evaluate", args.out) is None:
        return 2

    from pushbench.baselines.evaluation import evaluate

    t0 = time.perf_counter()
    try:
        summary = evaluate(
            policy,
            suite,
            args.out,
            workers=args.workers,
            episodes=args.episodes,
            detection=args.detection,
            progress=not args.no_progress,
            bisect=args.bisect,
            env_kwargs=env_kwargs,
            bisect_samples=args.bisect_samples,
            bisect_rel_tol=args.bisect_rel_tol,
            backend=args.backend,
            address=args.address,
        )
    except ValueError as exc:
        print(f"pushbench evaluate: {exc}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    from pushbench.baselines.comparison import headline_rows, headline_text, load_run

    if summary["track"] == "recovery":
        print(headline_text(headline_rows([load_run(args.out)], baseline=None)))
    else:
        print(summary.to_markdown())
    if summary.values.get("trained_env_mismatch"):
        from pushbench.baselines.evaluation.report import trained_env_note

        print(
            f"pushbench evaluate: warning: {args.policy} was {trained_env_note(summary.values)}",
            file=sys.stderr,
        )
    print(f"wrote {args.out}/episodes.jsonl, summary.json, summary.md, summary.csv and plots")
    where = f"{args.workers} worker{'s' if args.workers > 1 else ''}"
    if args.backend == "ray":
        where = f"ray, {args.address}" if args.address else f"local ray, {where}"
    print(f"wall time {wall:.1f} s ({where})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
