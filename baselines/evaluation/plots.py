"""Plots and comparison tables of evaluation runs (read from their ``summary.json``).

Everything works from the files a run wrote, not from live objects, so a run folder that
was copied from a cluster, or published with a paper, can be re-plotted and compared.

Survival polar plot convention: the angle is the push direction in the robot's heading
frame (where the robot is pushed *towards*), 0° = forward at the **top**, counter-clockwise
(90° = pushed to its left, on the left, as seen from above with the robot facing up); the
radius is the largest survivable impulse in N·s. Each curve is closed (the last direction
joins the first); a shaded band is its 95 % interval where the run has one (bisection means
over gait phases). Grey rings are the robot's 0/1/2-step capturability bounds
(``capturability_bound_by_direction``: direction → {"0", "1", "2"} steps → N·s) when a
summary carries them: the ceiling the curves sit under.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; never open a window (headless workers, CI)
import matplotlib.pyplot as plt

from pushbench.baselines.evaluation.report import fmt_value, scalar_columns, table_row


def load_summary(run_dir: Path | str) -> dict[str, Any]:
    """A run folder's ``summary.json``, or a ValueError naming the folder."""
    path = Path(run_dir) / "summary.json"
    if not path.is_file():
        raise ValueError(f"{os.fspath(run_dir)!r} is not an evaluation folder (no summary.json)")
    return json.loads(path.read_text(encoding="utf-8"))


def _label(s: Mapping[str, Any]) -> str:
    return f"{s.get('policy')} ({s.get('track')})"


def _curve(impulses: Mapping[str, float]) -> tuple[list[float], list[float]]:
    dirs = sorted(impulses, key=float)
    theta = [math.radians(float(d)) for d in dirs]
    r = [float(impulses[d]) for d in dirs]
    return theta + theta[:1], r + r[:1]


def survival_polar(
    curves: Mapping[str, Mapping[str, float]],
    path: Path,
    title: str = "",
    bands: Mapping[str, Mapping[str, Sequence[float] | None]] | None = None,
    bounds: Mapping[str, Mapping[str, float]] | None = None,
) -> Path:
    """One closed curve per label: max survivable impulse (N·s) vs push direction (deg);
    ``bands[label]`` (direction → [low, high]) shades its interval; ``bounds``
    (``capturability_bound_by_direction``) adds the 0/1/2-step bounds as grey rings."""
    fig = plt.figure(figsize=(6.0, 6.4))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")  # 0° = forward, up
    ax.set_theta_direction(1)  # counter-clockwise: 90° = left
    for label, impulses in curves.items():
        if not impulses:
            continue
        theta, r = _curve(impulses)
        (line,) = ax.plot(theta, r, marker="o", label=label)
        band = (bands or {}).get(label) or {}
        if band and all(band.get(d) for d in impulses):
            lo, hi = (
                _curve({d: band[d][0] for d in impulses})[1],
                _curve({d: band[d][1] for d in impulses})[1],
            )
            ax.fill_between(theta, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
    for k, style in (("0", ":"), ("1", "--"), ("2", "-.")):
        ring = {d: b[k] for d, b in (bounds or {}).items() if k in b}
        if ring:
            theta, r = _curve(ring)
            steps = "step" if k == "1" else "steps"
            ax.plot(theta, r, style, color="0.55", lw=1.0, label=f"bound, {k} {steps}")
    # radial tick labels between spokes, not on the 0° (forward) one where curves start
    ax.set_rlabel_position(22.5)
    ax.tick_params(axis="y", labelsize=7)
    ax.text(math.radians(22.5), ax.get_rmax() * 1.12, "N·s", fontsize=8, ha="center", va="center")
    ax.set_title(title or "max survivable impulse (N·s) by push direction", fontsize=9, pad=14)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), fontsize=8, ncol=1)
    fig.text(
        0.5, 0.005, "radius: max survivable impulse (N·s); angle: push direction, 0° = forward, "
        "90° = left", ha="center", fontsize=7,
    )  # fmt: skip
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _polar_title(s: Mapping[str, Any], what: str) -> str:
    return f"{s.get('suite')}, {s.get('track')} track: {what}"


def roc_fa_key(points: Sequence[Mapping[str, Any]]) -> str | None:
    """Which false-alarm rate the ROC can use: undisturbed motion if the suite has it, else
    the pre-push part of pushed episodes; None when neither (or no falls) exists."""
    for key in ("false_alarms_per_min", "false_alarms_per_min_pre_push"):
        if any(p["tpr"] is not None and p.get(key) is not None for p in points):
            return key
    return None


def roc_plot(rocs: Mapping[str, Sequence[Mapping[str, Any]]], path: Path) -> Path:
    """TPR vs false alarms per minute over the bound scale (one line per label)."""
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    sources = set()
    for label, points in rocs.items():
        key = roc_fa_key(points)
        if key is None:
            continue
        sources.add(key)
        pts = [
            (p[key], p["tpr"], p["scale"])
            for p in points
            if p["tpr"] is not None and p[key] is not None
        ]
        if not pts:
            continue
        x, y, _scales = zip(*pts, strict=True)
        ax.plot(x, y, marker=".", label=label)
        for xi, yi, si in pts:
            if si == 1.0:  # offset inwards so the label stays inside the axes
                ax.annotate(
                    "s=1",
                    (xi, yi),
                    xytext=(6, -10 if yi > 0.5 else 6),
                    textcoords="offset points",
                    fontsize=7,
                    annotation_clip=False,
                )
    where = {"false_alarms_per_min": "undisturbed", "false_alarms_per_min_pre_push": "pre-push"}
    ax.set_xlabel("false alarms per minute (" + ", ".join(sorted(where[k] for k in sources)) + ")")
    ax.set_ylabel("true-positive rate (falls alarmed)")
    ax.set_ylim(-0.02, 1.08)
    # rates are >= 0: no negative axis even when every point is at 0 alarms/min
    right = max([line.get_xdata().max() for line in ax.get_lines()] + [0.1])
    ax.set_xlim(-0.04 * right, 1.1 * right)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def lead_time_histogram(lead_times: Sequence[float], path: Path, label: str = "") -> Path:
    """Distribution of fall − first alarm (s) over the detected falls."""
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.hist(lead_times, bins=min(30, max(5, len(lead_times) // 3)))
    ax.set_xlabel("lead time: fall − first alarm (s)")
    ax.set_ylabel("falls")
    ax.set_title(label, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_summary(out: Path | str) -> list[Path]:
    """The run's plots as PNGs next to its ``summary.json``; a plot without data is skipped
    (e.g. no ROC for a policy without a detector). Returns the files written."""
    out = Path(out)
    s = load_summary(out)
    written = []
    curves, bands = {}, {}
    if s.get("max_impulse_by_direction"):
        curves[f"{s.get('policy')} grid"] = s["max_impulse_by_direction"]
    if s.get("max_impulse_bisection_by_direction"):
        key = f"{s.get('policy')} bisection mean, 95 % CI"
        curves[key] = s["max_impulse_bisection_by_direction"]
        bands[key] = s.get("max_impulse_bisection_by_direction_ci95") or {}
    if curves:
        title = _polar_title(s, "max survivable impulse, grid and bisection")
        written.append(
            survival_polar(curves, out / "survival_polar.png", title, bands, _bounds([s]))
        )
    if roc_fa_key(s["roc"]) is not None:
        written.append(roc_plot({_label(s): s["roc"]}, out / "roc.png"))
    if s.get("lead_time_s"):
        written.append(lead_time_histogram(s["lead_time_s"], out / "lead_time_hist.png", _label(s)))
    return written


def compare(run_dirs: Sequence[Path | str], out: Path | str) -> dict[str, Path]:
    """Several runs side by side: ``comparison_polar.png`` (one curve per run, bisection
    where the run has it, else the grid) and ``comparison.md`` / ``comparison.csv`` (a row
    per run). Runs on different suites are allowed but flagged in the table's title."""
    if not run_dirs:
        raise ValueError("compare needs at least one run folder")
    summaries = [load_summary(d) for d in run_dirs]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [table_row(s) for s in summaries]
    columns: list[str] = []
    for row in rows:
        columns += [c for c in row if c not in columns]
    with (out / "comparison.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for row in rows:
            w.writerow({c: "" if row.get(c) is None else row.get(c) for c in columns})
    suites = sorted({str(s.get("suite")) for s in summaries})
    labels = dict(scalar_columns())
    md = [f"# Comparison on {', '.join(suites)}", ""]
    if len(suites) > 1:
        md += ["**Warning**: these runs used different suites; rows are not comparable.", ""]
    md.append("| " + " | ".join(labels.get(c, c) for c in columns) + " |")
    md.append("|---" * len(columns) + "|")
    md += ["| " + " | ".join(fmt_value(row.get(c)) for c in columns) + " |" for row in rows]
    (out / "comparison.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    curves, bands, kinds = {}, {}, set()
    for s in summaries:
        bis = s.get("max_impulse_bisection_by_direction")
        imp = bis or s.get("max_impulse_by_direction")
        if imp:
            kinds.add("bisection means with 95 % CI" if bis else "grid values")
            curves[_label(s)] = imp
            bands[_label(s)] = (
                (s.get("max_impulse_bisection_by_direction_ci95") or {}) if bis else {}
            )
    files = {"csv": out / "comparison.csv", "md": out / "comparison.md"}
    if curves:
        title = _polar_title(
            {
                "suite": ", ".join(suites),
                "track": "/".join(sorted({str(s.get("track")) for s in summaries})),
            },
            "max survivable impulse (" + ", ".join(sorted(kinds)) + ")",
        )
        files["polar"] = survival_polar(
            curves, out / "comparison_polar.png", title, bands, _bounds(summaries)
        )
    return files


def _bounds(summaries: Sequence[Mapping[str, Any]]) -> Mapping[str, Mapping[str, float]] | None:
    """The first capturability bounds the summaries carry (None: none does)."""
    return next(
        (s["capturability_bound_by_direction"] for s in summaries
         if s.get("capturability_bound_by_direction")),
        None,
    )  # fmt: skip


__all__ = [
    "compare",
    "lead_time_histogram",
    "load_summary",
    "plot_summary",
    "roc_fa_key",
    "roc_plot",
    "survival_polar",
]
