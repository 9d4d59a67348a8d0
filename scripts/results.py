"""``pushbench results``: the benchmark's results table, from runs, into the README.

Runs (or resumes) every evaluation the table needs, on the same suites and seeds for all:

* recovery track on ``walk-push-v0`` with the 8-direction bisection: ``no-reflex``,
  ``threshold``, ``paper-reflex``, ``paper-lunge`` and every shipped SB3 agent;
* detection track on ``walk-push-v0`` (falls, lead time) and ``walk-undisturbed-v0`` (false
  alarms): the paper's classifier, the threshold baseline and the learned detector;

then writes ``OUT/results.md`` and, with ``--readme``, replaces the README's block between
``<!-- results:begin -->`` and ``<!-- results:end -->`` with it, so the README's numbers are
always a command's output, never typed.

    pushbench results --out runs/results --readme README.md --workers 2
"""

from __future__ import annotations

import json
import os
import re
import sys
from importlib import resources
from pathlib import Path
from typing import Any

from pushbench.baselines.policies import PolicySpec, check_policy_name
from pushbench.scripts.cli_support import (
    ArgumentParser,
    add_backend_options,
    backend_checked,
    fail,
    out_folder,
)

RECOVERY_SUITE = "walk-push-v0"
DETECTION_SUITES = ("walk-push-v0", "walk-undisturbed-v0")
CHECKPOINTS = Path(str(resources.files("pushbench.baselines").joinpath("checkpoints")))
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"
PROG = "pushbench results"


def shipped_agents() -> list[tuple[str, str, dict[str, Any]]]:
    """(label, policy name, env kwargs) of the SB3 agents in ``baselines/checkpoints``.

    Each ``<algo>_<mode>_v0.zip`` ships with a ``.json`` beside it naming its env kwargs and
    training command (written when it was trained); its ``policy`` key names the loader when
    it is not the algorithm's (``residual-reflex``)."""
    out = []
    for zip_path in sorted(CHECKPOINTS.glob("*.zip")):
        meta_path = zip_path.with_suffix(".json")
        meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
        prefix = meta.get("policy") or zip_path.stem.split("_")[0]
        out.append((zip_path.stem, f"{prefix}:{zip_path}", dict(meta.get("env_kwargs", {}))))
    return out


def learned_detector() -> str | None:
    path = CHECKPOINTS / "learned_detector_v0.npz"
    return f"learned-detector:{path}" if path.is_file() else None


RECOVERY_POLICIES: tuple[tuple[str, str], ...] = (
    ("no reflex", "no-reflex"),
    ("threshold, capture steps", "threshold"),
    ("paper, capture steps", "paper-reflex"),
    ("paper, one-shot lunge", "paper-lunge"),
)
"""(label, policy) of the hand-made recovery rows, no reflex first (the paired baseline);
the shipped SB3 agents follow. A new built-in policy is one more entry here."""


def _run(
    policy: str | PolicySpec,
    suite: str,
    out: Path,
    workers: int,
    detection: bool,
    options: dict[str, Any],
) -> Path:
    """One resumable ``pushbench evaluate`` run (recovery runs add the bisection)."""
    from pushbench.baselines.evaluation import evaluate

    evaluate(
        policy,
        suite,
        out,
        workers=workers,
        detection=detection,
        bisect=not detection,
        progress=False,
        episodes=options.get("episodes"),
        backend=options.get("backend", "process"),
        address=options.get("address"),
        **({} if detection else options.get("bisect", {})),
    )
    print(f"{policy} on {suite} ({'detection' if detection else 'recovery'}): {out}", flush=True)
    return out


def _tag(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", label)


def build_tables(out: Path, workers: int, options: dict[str, Any] | None = None) -> tuple[str, str]:
    """(terminal text, Markdown) of the results: recovery headline and detection table.

    ``options``: ``episodes`` (first N of each suite), ``backend`` / ``address``
    (:mod:`~pushbench.baselines.evaluation.backends`) and ``bisect`` (``bisect_samples``,
    ``bisect_rel_tol`` of :func:`~pushbench.baselines.evaluation.evaluate`) and
    ``extra_policies`` (more recovery rows: any policy name or
    :class:`~pushbench.baselines.policies.PolicySpec`, a user's own included)."""
    options = options or {}
    from pushbench.baselines import comparison as cmp

    recovery = list(RECOVERY_POLICIES)
    # a checkpoint's env kwargs come from its training record (the runner reads it)
    recovery += [(label, name) for label, name, _kw in shipped_agents()]
    recovery += [(cmp.short_policy_label(n), n) for n in options.get("extra_policies", ())]
    runs = []
    for label, name in recovery:
        folder = out / "recovery" / _tag(label)
        runs.append(cmp.load_run(_run(name, RECOVERY_SUITE, folder, workers, False, options)))
    rows = cmp.headline_rows(runs, [label for label, _ in recovery])
    detectors = [
        ("paper classifier", "paper-reflex"),
        ("paper classifier, early-warning preset", "early-reflex"),
        ("threshold", "threshold"),
    ]
    if learned_detector():
        detectors.append(("learned (logistic regression)", learned_detector()))
    pushed, calm = [], []
    for label, name in detectors:
        folder = out / "detection" / _tag(label)
        pushed.append(cmp.load_run(_run(name, DETECTION_SUITES[0], Path(f"{folder}-push"),
                                         workers, True, options)).summary)  # fmt: skip
        calm.append(cmp.load_run(_run(name, DETECTION_SUITES[1], Path(f"{folder}-calm"),
                                       workers, True, options)).summary)  # fmt: skip
    det_rows = cmp.detection_rows(pushed, calm, [label for label, _ in detectors])
    s0 = runs[0].summary
    bis = s0.get("bisection") or {}
    rec_title = (
        f"Recovery track ({RECOVERY_SUITE}, {s0['episodes']} episodes per policy; bisection: "
        f"8 directions x {bis.get('samples_per_direction', '–')} gait phases, to "
        f"{100 * bis.get('rel_tol', 0.02):g} % of the value)"
    )
    det_title = (
        f"Detection track (reaction disabled; falls on {DETECTION_SUITES[0]}, false alarms on "
        f"{DETECTION_SUITES[1]})"
    )
    sig = [
        f"{r['policy']} ({r['vs'].rsplit(' ', 1)[-1]})"
        for r in rows[1:]
        if r["vs"].endswith(("better", "worse"))
    ]
    verdict = (
        "Significant max-impulse differences to no reflex (95 % paired CI excludes 0): "
        + (", ".join(sig) if sig else "none")
        + "."
    )
    source = f"Generated by `pushbench results --out {out}`; every number is a run's summary."
    text = "\n".join(
        [rec_title, "", cmp.headline_text(rows), verdict, "", det_title, "",
         cmp.text_table(cmp.DETECTION_HEADERS, det_rows)]
    )  # fmt: skip
    md = "\n".join(
        [f"**{rec_title}**", "", cmp.headline_markdown(rows), verdict, "", f"**{det_title}**",
         "", cmp.markdown_table(cmp.DETECTION_HEADERS, det_rows), source]
    )  # fmt: skip
    return text, md + "\n"


def update_readme(readme: Path, table: str) -> None:
    text = readme.read_text(encoding="utf-8")
    if BEGIN not in text or END not in text:
        raise ValueError(f"{readme} has no {BEGIN} ... {END} block to fill")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{BEGIN}\n{table}{END}{tail}", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog=PROG, description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("runs/results"), help="results folder")
    parser.add_argument("--readme", type=Path, default=None, help="README to update in place")
    parser.add_argument(
        "--workers", type=int, default=min(2, os.cpu_count() or 1), help="parallel processes"
    )
    parser.add_argument(
        "--episodes", type=int, default=None, help="only the first N episodes of each suite"
    )
    parser.add_argument(
        "--bisect-samples", type=int, default=4, help="bisections per push direction"
    )
    parser.add_argument(
        "--bisect-rel-tol", type=float, default=0.02, help="bisection resolution (fraction)"
    )
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="NAME",
        help="one more recovery row (repeatable): any policy evaluate takes, your own included",
    )
    add_backend_options(parser)
    args = parser.parse_args(argv)
    if not backend_checked(PROG, args.backend, args.workers, args.address):
        return 2
    try:  # each parsed once, here; the runs get the specs
        extra = tuple(check_policy_name(name, "--policy") for name in args.policy)
    except ValueError as exc:
        return fail(PROG, str(exc))
    if args.readme is not None and not args.readme.is_file():
        return fail(PROG, f"--readme: {str(args.readme)!r} is not a file")
    if out_folder(PROG, args.out) is None:
        return 2
    try:
        options = {
            "episodes": args.episodes,
            "extra_policies": extra,
            "backend": args.backend,
            "address": args.address,
            "bisect": {
                "bisect_samples": args.bisect_samples,
                "bisect_rel_tol": args.bisect_rel_tol,
            },
        }
        text, md = build_tables(args.out, args.workers, options)
    except ValueError as exc:
        return fail(PROG, str(exc))
    (args.out / "results.md").write_text(md, encoding="utf-8")
    print(text)
    print(f"wrote {args.out / 'results.md'}")
    if args.readme is not None:
        try:
            update_readme(args.readme, md)
        except ValueError as exc:
            return fail(PROG, str(exc))
        print(f"updated {args.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
