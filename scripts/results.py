"""``pushbench results``: the benchmark's results table, from runs, into the README.

Runs (or resumes) every evaluation the table needs, on the same suites and seeds for all:

* recovery track on ``walk-push-v0`` with the 8-direction bisection: ``no-reflex``,
  ``threshold``, ``paper-reflex`` and every shipped SB3 agent;
* detection track on ``walk-push-v0`` (falls, lead time) and ``walk-undisturbed-v0`` (false
  alarms): the paper's classifier, the threshold baseline and the learned detector;

then writes ``OUT/results.md`` and, with ``--readme``, replaces the README's block between
``<!-- results:begin -->`` and ``<!-- results:end -->`` with it, so the README's numbers are
always a command's output, never typed.

    pushbench results --out runs/results --readme README.md --workers 2
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from importlib import resources
from pathlib import Path
from typing import Any

from pushbench.baselines.evaluation import fmt_value

RECOVERY_SUITE = "walk-push-v0"
DETECTION_SUITES = ("walk-push-v0", "walk-undisturbed-v0")
CHECKPOINTS = Path(str(resources.files("pushbench.baselines").joinpath("checkpoints")))
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"


def shipped_agents() -> list[tuple[str, str, dict[str, Any]]]:
    """(label, policy name, env kwargs) of the SB3 agents in ``baselines/checkpoints``.

    Each ``<algo>_<mode>_v0.zip`` ships with a ``.json`` beside it naming its env kwargs and
    training command (written when it was trained)."""
    out = []
    for zip_path in sorted(CHECKPOINTS.glob("*.zip")):
        meta_path = zip_path.with_suffix(".json")
        meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
        algo = zip_path.stem.split("_")[0]
        out.append((zip_path.stem, f"{algo}:{zip_path}", dict(meta.get("env_kwargs", {}))))
    return out


def learned_detector() -> str | None:
    path = CHECKPOINTS / "learned_detector_v0.npz"
    return f"learned-detector:{path}" if path.is_file() else None


def _run(policy: str, suite: str, out: Path, workers: int, detection: bool, kwargs: dict) -> dict:
    """One resumable ``pushbench evaluate`` run (recovery runs add the bisection)."""
    from pushbench.baselines.evaluation import evaluate

    summary = evaluate(
        policy,
        suite,
        out,
        workers=workers,
        detection=detection,
        bisect=not detection,
        progress=False,
        env_kwargs=kwargs,
    )
    print(f"{policy} on {suite} ({'detection' if detection else 'recovery'}): {out}", flush=True)
    return dict(summary.values)


def _mean(values: dict | None) -> float | None:
    vals = [float(v) for v in (values or {}).values()]
    return sum(vals) / len(vals) if vals else None


def build_tables(out: Path, workers: int) -> str:
    recovery = [("no reflex", "no-reflex", {}), ("threshold + lunge", "threshold", {})]
    recovery += [("paper classifier + lunge", "paper-reflex", {})]
    recovery += [(label, name, kw) for label, name, kw in shipped_agents()]
    rows = []
    for label, name, kwargs in recovery:
        folder = out / "recovery" / re.sub(r"[^A-Za-z0-9_.-]+", "_", label)
        s = _run(name, RECOVERY_SUITE, folder, workers, detection=False, kwargs=kwargs)
        rows.append((label, name, s))
    base = _mean(rows[0][2].get("max_impulse_bisection_by_direction"))
    lines = [
        f"**Recovery track** (`{RECOVERY_SUITE}`, {rows[0][2]['episodes']} episodes; max "
        "survivable impulse: mean over the 8 push directions, N·s)",
        "",
        "| policy | survival | max impulse, grid | max impulse, bisection | vs no reflex | "
        "lunges/episode |",
        "|---|---|---|---|---|---|",
    ]
    for label, _, s in rows:
        bis = _mean(s.get("max_impulse_bisection_by_direction"))
        rel = f"{100 * (bis / base - 1):+.0f} %" if bis is not None and base else "–"
        lines.append(
            f"| {label} | {fmt_value(s.get('survival_rate'))} | "
            f"{fmt_value(_mean(s.get('max_impulse_by_direction')))} | {fmt_value(bis)} | {rel} | "
            f"{fmt_value(s.get('lunges_per_episode'))} |"
        )
    detectors = [("paper classifier", "paper-reflex"), ("threshold", "threshold")]
    if learned_detector():
        detectors.append(("learned (logistic regression)", learned_detector()))
    lines += [
        "",
        "**Detection track** (reaction disabled; falls on `walk-push-v0`, false alarms on "
        "`walk-undisturbed-v0`)",
        "",
        "| detector | falls detected | lead time median (s) | false alarms / min |",
        "|---|---|---|---|",
    ]
    for label, name in detectors:
        tag = re.sub(r"[^A-Za-z0-9_.-]+", "_", label)
        pushed = _run(
            name, DETECTION_SUITES[0], out / "detection" / f"{tag}-push", workers, True, {}
        )
        calm = _run(name, DETECTION_SUITES[1], out / "detection" / f"{tag}-calm", workers, True, {})
        lines.append(
            f"| {label} | {fmt_value(pushed.get('tpr'))} | "
            f"{fmt_value(pushed.get('lead_time_median_s'))} | "
            f"{fmt_value(calm.get('false_alarms_per_min'))} |"
        )
    lines += ["", f"Generated by `pushbench results --out {out}`; every number is a run's summary."]
    return "\n".join(lines) + "\n"


def update_readme(readme: Path, table: str) -> None:
    text = readme.read_text(encoding="utf-8")
    if BEGIN not in text or END not in text:
        raise ValueError(f"{readme} has no {BEGIN} ... {END} block to fill")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{BEGIN}\n{table}{END}{tail}", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pushbench results", description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("runs/results"))
    parser.add_argument("--readme", type=Path, default=None, help="README to update in place")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    table = build_tables(args.out, args.workers)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.md").write_text(table, encoding="utf-8")
    print(table)
    if args.readme is not None:
        try:
            update_readme(args.readme, table)
        except ValueError as exc:
            print(f"pushbench results: {exc}", file=sys.stderr)
            return 2
        print(f"updated {args.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
