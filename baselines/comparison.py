"""Paired comparisons of evaluation runs and the compact headline table.

Two runs of the same suite and track saw the same episodes (same seeds, same pushes), and
two bisections of the same settings the same (direction, gait phase, seed) samples, so their
difference is measured *paired*: per episode (survival) and per bisection sample (max
impulse), with the bootstrap of :mod:`pushbench.baselines.confidence`; the survival
difference also gets an exact McNemar p-value. A difference whose 95 % interval excludes 0
is called ``better`` or ``worse``; otherwise ``no detectable difference``.

Everything is read from the run folders (``summary.json``, ``episodes.jsonl``,
``bisection.jsonl``), so published folders can be compared without re-running anything.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pushbench.baselines import confidence
from pushbench.baselines.evaluation import metrics
from pushbench.baselines.evaluation.store import BISECTION_FILE, EPISODES_FILE, read_jsonl
from pushbench.baselines.policies import PolicySpec

WIDTH = 110
"""Characters the terminal headline table may take."""
SHORT_VERDICT = {"better": "better", "worse": "worse", "no detectable difference": "no diff."}
HEADLINE_LEGEND: tuple[str, str] = (
    "survival: share of episodes survived; max impulse: bisection mean over 8 push directions "
    "x gait phases",
    "[ ]: 95 % CI; vs no reflex: paired max-impulse difference (no diff.: CI holds 0); "
    "lunges/min: pre-push",
)
"""The two legend lines printed under the headline table (each at most ``WIDTH`` wide)."""


def short_policy_label(policy: str | PolicySpec) -> str:
    """A policy name for a narrow column: a checkpoint's (``NAME:PATH``) as its file's stem,
    a user's file policy as ``stem:factory(args)``."""
    from pushbench.baselines.policies import user_policy_spec

    name = str(policy)
    user = user_policy_spec(policy)
    if user is not None:  # "dir/reflex.py:make(gain=1)" -> "reflex:make(gain=1)"
        if user.source != "file":
            return name
        return Path(user.target).stem + name[len(user.target) :]
    _, sep, path = name.partition(":")
    return Path(path).stem if sep and path else name


@dataclass(frozen=True)
class Run:
    """One evaluation folder: its summary and its records."""

    folder: Path
    summary: Mapping[str, Any]
    episodes: tuple[Mapping[str, Any], ...]
    bisections: tuple[Mapping[str, Any], ...]

    @property
    def label(self) -> str:
        return str(self.summary.get("policy"))

    @property
    def short_label(self) -> str:
        """The policy name, a checkpoint's (``NAME:PATH``) as its file's stem: the headline's
        narrow column then still tells checkpoints of one folder apart."""
        return short_policy_label(self.label)


def load_run(folder: Path | str) -> Run:
    """A run folder (ValueError naming it when it holds no ``summary.json``)."""
    path = Path(folder)
    summary_file = path / "summary.json"
    if not summary_file.is_file():
        raise ValueError(f"{os.fspath(path)!r} is not an evaluation folder (no summary.json)")
    summary = json.loads(summary_file.read_text(encoding="utf-8"))
    return Run(
        path,
        summary,
        tuple(read_jsonl(path / EPISODES_FILE)),
        tuple(read_jsonl(path / BISECTION_FILE)),
    )


def _bisection_strata(run: Run) -> dict[tuple[str, int], tuple[str, float]]:
    """(direction, sample) → (settings, value) of the bisections the summary used."""
    used = run.summary.get("max_impulse_bisection_samples")
    if not used:
        return {}
    out = {}
    for rec in run.bisections:
        c = rec.get("config") or {}
        if "sample" not in c:
            continue
        key = (metrics.direction_key(c["direction_deg"]), int(c["sample"]))
        settings = json.dumps({k: v for k, v in c.items() if k != "seed"}, sort_keys=True)
        out[key] = (f"{settings}|{c['seed']}", float(rec["max_impulse"]))
    return out


def paired(a: Run, b: Run) -> dict[str, Any]:
    """B − A: survival per shared episode, max impulse per shared bisection sample.

    Runs of different suites or tracks cannot be paired (ValueError naming both); a figure
    that one run lacks (no bisection, no shared samples) is None."""
    for key in ("suite_hash", "track"):
        if a.summary.get(key) != b.summary.get(key):
            raise ValueError(
                f"cannot pair {os.fspath(a.folder)!r} and {os.fspath(b.folder)!r}: different "
                f"{key} ({a.summary.get(key)!r} vs {b.summary.get(key)!r}); a paired comparison "
                "needs the same episodes"
            )
    eb = {r["id"]: r for r in b.episodes}
    common = [(r, eb[r["id"]]) for r in a.episodes if r["id"] in eb]
    sa = [metrics.survived(x) for x, _ in common]
    sb = [metrics.survived(y) for _, y in common]
    survival = confidence.paired_difference(
        {"episodes": [float(v) for v in sa]}, {"episodes": [float(v) for v in sb]}
    )
    survival["mcnemar_p"] = confidence.mcnemar_p(sa, sb)
    ba, bb = _bisection_strata(a), _bisection_strata(b)
    shared = sorted(k for k in ba if k in bb and ba[k][0] == bb[k][0])
    impulse = None
    if shared:
        dirs = sorted({d for d, _ in shared}, key=float)
        impulse = confidence.paired_difference(
            {d: [ba[k][1] for k in shared if k[0] == d] for d in dirs},
            {d: [bb[k][1] for k in shared if k[0] == d] for d in dirs},
        )
    return {
        "a": a.label,
        "b": b.label,
        "a_folder": os.fspath(a.folder),
        "b_folder": os.fspath(b.folder),
        "survival_rate": survival,
        "max_impulse_bisection_mean": impulse,
    }


def paired_lines(result: Mapping[str, Any]) -> list[str]:
    """``B vs A`` as two readable lines (difference, interval, verdict)."""
    out = [f"{result['b']} vs {result['a']} (paired, B − A):"]
    s = result["survival_rate"]
    p = s.get("mcnemar_p")
    out.append(
        f"  survival {confidence.fmt_ci(s['difference'], s['ci95'], 3, True)} over "
        f"{s['pairs']} episodes: {s['verdict'] or '–'}"
        + ("" if p is None else f" (McNemar p = {p:.3g})")
    )
    m = result["max_impulse_bisection_mean"]
    if m is None:
        out.append("  max impulse: – (no shared bisection samples)")
    else:
        out.append(
            f"  max impulse {confidence.fmt_ci(m['difference'], m['ci95'], 3, True)} N·s over "
            f"{m['pairs']} bisection samples: {m['verdict'] or '–'}"
        )
    return out


def iqm_over_seeds(
    summaries: Sequence[Mapping[str, Any]], key: str = "max_impulse_bisection_by_direction"
) -> dict[str, Any]:
    """One learned agent trained with several seeds (one run each, same suite): the IQM of
    ``key`` over the runs with its stratified bootstrap interval, rliable's aggregate.

    A per-direction mapping makes each direction a task (the runs are resampled within each
    direction); a scalar key (e.g. ``survival_rate``) is a single task."""
    if len(summaries) < 2:
        raise ValueError(f"an aggregate over seeds needs >= 2 runs, got {len(summaries)}")
    suites = {s.get("suite_hash") for s in summaries}
    if len(suites) > 1:
        raise ValueError(
            f"runs of different suites cannot be aggregated: {sorted(map(str, suites))}"
        )
    values = [s.get(key) for s in summaries]
    if any(v is None for v in values):
        raise ValueError(f"{key!r} is missing from some of the runs")
    if isinstance(values[0], Mapping):
        tasks = sorted(values[0], key=float)
        if any(sorted(v, key=float) != tasks for v in values):
            raise ValueError(f"{key!r} has different directions in different runs")
        matrix = [[float(v[t]) for t in tasks] for v in values]
    else:
        matrix = [[float(v)] for v in values]
    return {"key": key, **confidence.iqm_ci(matrix)}


# ----------------------------------------------------------------------------- headline
def headline_rows(
    runs: Sequence[Run], labels: Sequence[str] | None = None, baseline: int | None = 0
) -> list[dict[str, str]]:
    """One row of formatted cells per run; ``vs`` is the paired max-impulse difference to
    ``runs[baseline]`` (None: no such column content)."""
    rows = []
    for i, run in enumerate(runs):
        s = run.summary
        vs = "–"
        if baseline is not None and i != baseline:
            try:
                m = paired(runs[baseline], run)["max_impulse_bisection_mean"]
            except ValueError:
                m = None
            if m is not None:
                word = SHORT_VERDICT.get(m["verdict"] or "", "")
                vs = f"{confidence.fmt_ci(m['difference'], m['ci95'], 2, True)} {word}".strip()
        lunges = s.get("lunges_per_min_undisturbed")
        label = (labels[i] if labels else run.short_label)[:26]
        if s.get("trained_env_mismatch"):
            label = f"{label[:24]} {OTHER_ENV_MARK}"
        rows.append(
            {
                "policy": label,
                "survival": confidence.fmt_ci(s.get("survival_rate"), s.get("survival_rate_ci95")),
                "impulse": confidence.fmt_ci(
                    s.get("max_impulse_bisection_mean"), s.get("max_impulse_bisection_mean_ci95")
                ),
                "vs": vs,
                "lunges": "–" if lunges is None else f"{lunges:.2f}",
            }
        )
    return rows


HEADERS = {
    "policy": "policy",
    "survival": "survival [95 % CI]",
    "impulse": "max impulse N·s [CI]",
    "vs": "vs no reflex N·s [CI]",
    "lunges": "lunges/min",
}


OTHER_ENV_MARK = "†"
OTHER_ENV_LEGEND = (
    f"{OTHER_ENV_MARK} trained in another env version than it is evaluated in "
    "(summary.json: trained_env_id)"
)


def _legend(rows: Sequence[Mapping[str, str]], legend: tuple[str, ...]) -> tuple[str, ...]:
    """The legend, with the other-env-version line when a row carries its mark."""
    if any(r.get("policy", "").endswith(f" {OTHER_ENV_MARK}") for r in rows):
        return (*legend, OTHER_ENV_LEGEND)
    return legend


def _headers(versus: str) -> tuple[dict[str, str], tuple[str, ...]]:
    """The headline's column titles and legend, the paired baseline named ``versus``."""
    if versus == "no reflex":
        return HEADERS, HEADLINE_LEGEND
    versus = versus[:16]  # the legend line stays within WIDTH
    vs = {**HEADERS, "vs": f"vs {versus} N·s [CI]"}
    return vs, (HEADLINE_LEGEND[0], HEADLINE_LEGEND[1].replace("vs no reflex", f"vs {versus}"))


def headline_text(rows: Sequence[Mapping[str, str]], versus: str = "no reflex") -> str:
    """The terminal table: aligned columns, then the two legend lines (``versus``: the
    baseline run the ``vs`` column is paired with)."""
    headers, legend = _headers(versus)
    return text_table(headers, rows) + "\n".join(_legend(rows, legend)) + "\n"


def headline_markdown(rows: Sequence[Mapping[str, str]], versus: str = "no reflex") -> str:
    """The same table in Markdown (the README's results block), legend below it."""
    headers, legend = _headers(versus)
    return markdown_table(headers, rows) + "\n" + "".join(f"{x}.\n" for x in _legend(rows, legend))


DETECTION_HEADERS = {
    "detector": "detector",
    "tpr": "falls detected [95 % CI]",
    "lead": "lead time median s [CI]",
    "fa": "false alarms/min [CI]",
}


def detection_rows(
    pushed: Sequence[Mapping[str, Any]], calm: Sequence[Mapping[str, Any]], labels: Sequence[str]
) -> list[dict[str, str]]:
    """Detection-track rows: TPR and lead time from the pushed runs' summaries, false alarms
    from the undisturbed ones'."""
    return [
        {
            "detector": label[:30],
            "tpr": confidence.fmt_ci(p.get("tpr"), p.get("tpr_ci95")),
            "lead": confidence.fmt_ci(
                p.get("lead_time_median_s"), p.get("lead_time_median_s_ci95")
            ),
            "fa": confidence.fmt_ci(
                c.get("false_alarms_per_min"), c.get("false_alarms_per_min_ci95")
            ),
        }
        for p, c, label in zip(pushed, calm, labels, strict=True)
    ]


def markdown_table(headers: Mapping[str, str], rows: Sequence[Mapping[str, str]]) -> str:
    keys = list(headers)
    lines = ["| " + " | ".join(headers[k] for k in keys) + " |", "|---" * len(keys) + "|"]
    lines += ["| " + " | ".join(r[k] for k in keys) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def text_table(headers: Mapping[str, str], rows: Sequence[Mapping[str, str]]) -> str:
    keys = list(headers)
    widths = {k: max(len(headers[k]), *(len(r[k]) for r in rows)) for k in keys}
    lines = ["  ".join(headers[k].ljust(widths[k]) for k in keys).rstrip()]
    lines += ["  ".join(r[k].ljust(widths[k]) for k in keys).rstrip() for r in rows]
    return "\n".join(lines) + "\n"


__all__ = [
    "HEADLINE_LEGEND",
    "WIDTH",
    "Run",
    "detection_rows",
    "headline_markdown",
    "headline_rows",
    "headline_text",
    "iqm_over_seeds",
    "load_run",
    "markdown_table",
    "paired",
    "paired_lines",
    "text_table",
]
