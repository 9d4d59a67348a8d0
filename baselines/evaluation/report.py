"""A run's summary: the values of ``summary.json`` and their Markdown and CSV forms.

Metric definitions live in :mod:`~pushbench.baselines.evaluation.metrics`; the 95 %
intervals in :mod:`pushbench.baselines.confidence`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pushbench.baselines import confidence
from pushbench.baselines.evaluation import metrics


@dataclass(frozen=True)
class Summary:
    """What :func:`evaluate` returns: the ``summary.json`` values and where they were written."""

    values: Mapping[str, Any]
    out: Path
    records: tuple[Mapping[str, Any], ...] = ()

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    @property
    def episodes(self) -> int:
        return self.values["episodes"]

    @property
    def falls(self) -> int:
        return self.values["falls"]

    @property
    def survival_rate(self) -> float | None:
        return self.values["survival_rate"]

    @property
    def tpr(self) -> float | None:
        return self.values["tpr"]

    @property
    def false_alarms_per_min(self) -> float | None:
        return self.values["false_alarms_per_min"]

    @property
    def lead_time_median_s(self) -> float | None:
        return self.values["lead_time_median_s"]

    @property
    def max_impulse_by_direction(self) -> Mapping[str, float]:
        return self.values["max_impulse_by_direction"]

    def to_markdown(self) -> str:
        return summary_markdown(self.values)


IDENTITY_COLUMNS: tuple[tuple[str, str], ...] = (
    ("policy", "policy"),
    ("suite", "suite"),
    ("track", "track"),
)
"""The run's identity, the first columns of ``summary.csv`` (the title of ``summary.md``)."""


def scalar_columns() -> tuple[tuple[str, str], ...]:
    """(key, label) of every column: the identity, then each
    :data:`~pushbench.baselines.evaluation.metrics.METRICS` entry with a label in its order,
    those marked ``column_last`` at the end."""
    labelled = [m for m in metrics.METRICS if m.label is not None]
    ordered = [m for m in labelled if not m.column_last] + [m for m in labelled if m.column_last]
    return IDENTITY_COLUMNS + tuple((m.key, str(m.label)) for m in ordered)


SCALAR_COLUMNS: tuple[tuple[str, str], ...] = scalar_columns()
"""The columns at import (:func:`scalar_columns`, which the report reads when it writes)."""


CI_KEYS: tuple[str, ...] = (
    "survival_rate",
    "tpr",
    "false_alarms_per_min",
    "lead_time_median_s",
    "max_impulse_bisection_mean",
)
"""Headline figures that carry a ``<key>_ci95: [low, high]`` (None where undefined)."""


def interval_values(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The 95 % intervals of the episode figures (:mod:`~pushbench.baselines.confidence`):
    Wilson for survival and TPR, exact Poisson for the false-alarm count over the minutes
    observed, the bootstrap for the median lead time."""
    alive = sum(1 for r in records if metrics.survived(r))
    hits, falls = metrics.detected_falls(records)
    detecting = any(r.get("has_detector") for r in records)
    alarms, seconds = metrics.false_alarm_count(records)
    return {
        "survival_rate_ci95": confidence.proportion_ci(alive, len(records)),
        "tpr_ci95": confidence.proportion_ci(hits, falls) if detecting else None,
        "false_alarms_per_min_ci95": (
            confidence.poisson_rate_ci(alarms, seconds / 60.0) if detecting else None
        ),
        "lead_time_median_s_ci95": confidence.median_ci(metrics.lead_times(records)),
    }


def fmt_value(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def table_row(values: Mapping[str, Any]) -> dict[str, Any]:
    """A summary as one flat row (scalars + ``max_impulse_<dir>``): the CSV/compare format."""
    row = {key: values.get(key) for key, _ in scalar_columns()}
    for key in CI_KEYS:
        ci = values.get(f"{key}_ci95")
        row[f"{key}_ci95_low"], row[f"{key}_ci95_high"] = ci if ci else (None, None)
    for d, imp in values.get("max_impulse_by_direction", {}).items():
        row[f"max_impulse_{d}"] = imp
    for d, imp in (values.get("max_impulse_bisection_by_direction") or {}).items():
        row[f"max_impulse_bisection_{d}"] = imp
    return row


def trained_env_note(values: Mapping[str, Any]) -> str:
    """The warning on a run whose agent was trained in another env version than the one it
    was evaluated in (``trained_env_mismatch``)."""
    return (
        f"trained in {values.get('trained_env_id')}, evaluated in "
        f"{', '.join(values.get('env_ids') or [])}: another env version"
    )


def summary_markdown(values: Mapping[str, Any]) -> str:
    """The summary as Markdown: headline table, max impulse per direction, survival grid."""
    lines = [f"# {values.get('policy')} on {values.get('suite')} ({values.get('track')} track)", ""]
    if not values.get("complete", True):
        lines += [f"**Incomplete**: {values['episodes']} of {values['episodes_requested']}.", ""]
    if values.get("trained_env_mismatch"):
        lines += [f"**{trained_env_note(values)}**", ""]
    lines += ["| metric | value | 95 % interval |", "|---|---|---|"]
    for k, label in scalar_columns()[len(IDENTITY_COLUMNS) :]:
        ci = values.get(f"{k}_ci95")
        ci_text = "–" if ci is None else f"[{fmt_value(ci[0])}, {fmt_value(ci[1])}]"
        lines.append(f"| {label} | {fmt_value(values.get(k))} | {ci_text} |")
    grid = values.get("max_impulse_by_direction") or {}
    bis = values.get("max_impulse_bisection_by_direction") or {}
    dirs = sorted(set(grid) | set(bis), key=float)
    if dirs:
        lines += ["", "## Max survivable impulse (N·s) by push direction (deg, 0 = forward)", ""]
        lines += ["| direction | " + " | ".join(dirs) + " |", "|---" * (len(dirs) + 1) + "|"]
        if grid:
            lines.append("| grid | " + " | ".join(fmt_value(grid.get(d)) for d in dirs) + " |")
        if bis:
            lines.append(
                "| bisection (mean) | " + " | ".join(fmt_value(bis.get(d)) for d in dirs) + " |"
            )
        samples = values.get("max_impulse_bisection_samples") or {}
        phases = (values.get("bisection") or {}).get("push_phases") or []
        for j in range(max((len(v) for v in samples.values()), default=0)):
            name = f"phase {phases[j]:g}" if j < len(phases) and phases[j] is not None else j
            cells_j = [samples[d][j] if d in samples else None for d in dirs]
            lines.append(f"| sample {name} | " + " | ".join(map(fmt_value, cells_j)) + " |")
        bounds = values.get("capturability_bound_by_direction") or {}
        for k, name in (("0", "0 steps"), ("1", "1 step"), ("2", "2 steps")):
            if bounds:
                cells = " | ".join(fmt_value((bounds.get(d) or {}).get(k)) for d in dirs)
                lines.append(f"| bound, {name} | {cells} |")
    cells = values.get("survival_by_cell") or []
    if cells:
        imps = sorted({c["impulse"] for c in cells})
        by = {(c["direction_deg"], c["impulse"]): c for c in cells}
        lines += ["", "## Survival by direction (rows, deg) and impulse (columns, N·s)", ""]
        lines += ["| dir \\ N·s | " + " | ".join(f"{i:g}" for i in imps) + " |"]
        lines += ["|---" * (len(imps) + 1) + "|"]
        for d in sorted({c["direction_deg"] for c in cells}):
            row = [by.get((d, i)) for i in imps]
            lines.append(
                f"| {d:g} | "
                + " | ".join("–" if c is None else f"{c['survived']}/{c['episodes']}" for c in row)
                + " |"
            )
    return "\n".join(lines) + "\n"


def write_summary_files(out: Path, values: Mapping[str, Any]) -> None:
    """``summary.json`` (all values), ``summary.md`` (tables), ``summary.csv`` (one row)."""
    import csv

    (out / "summary.json").write_text(
        json.dumps(values, indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )
    (out / "summary.md").write_text(summary_markdown(values), encoding="utf-8")
    row = table_row(values)
    with (out / "summary.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(row))
        writer.writeheader()
        writer.writerow({k: "" if v is None else v for k, v in row.items()})


__all__ = [
    "CI_KEYS",
    "IDENTITY_COLUMNS",
    "SCALAR_COLUMNS",
    "Summary",
    "fmt_value",
    "interval_values",
    "scalar_columns",
    "summary_markdown",
    "table_row",
    "trained_env_note",
    "write_summary_files",
]
