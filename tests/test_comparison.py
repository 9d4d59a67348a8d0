"""Paired comparisons of run folders and the headline table, on runs with known outcomes.

The folders are written the way the runner writes them (records → ``metrics.summarize`` +
intervals → ``summary.json``), with outcomes chosen so the right answer is known: a policy
against itself, and no reflex against a policy that falls on every push.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from pushbench.baselines import comparison, evaluation
from pushbench.baselines.evaluation import metrics

N_EPISODES = 192
DIRS = [45.0 * k for k in range(8)]


def _fake_run(folder: Path, policy: str, survived: list[bool], impulses: dict[float, list]) -> Path:
    folder.mkdir(parents=True)
    identity = {
        "record_version": evaluation.RECORD_VERSION,
        "suite": "walk-push-v0",
        "suite_hash": "h",
        "policy": policy,
        "policy_sha256": None,
        "track": "recovery",
        "env_kwargs": {},
        "pushbench_version": "test",
    }
    records = [
        {
            "id": f"walk-push-v0/{i:04d}",
            "index": i,
            **identity,
            "tags": {"direction_deg": DIRS[i % 8], "impulse": 1.0},
            "fell": not ok,
            "fall_time": None if ok else 4.0,
            "physics_diverged": False,
            "duration_s": 8.0 if ok else 4.0,
            "mechanical_disturbances": 1,
            "push_start_time": 3.0,
            "has_detector": False,
            "alarm_onsets": [],
            "excursions": [],
            "lunges": 1 if i % 48 == 0 else 0,
            "lunge_onsets": [1.5] if i % 48 == 0 else [],
            "resumed_motion": ok,
            "effort": 1.0,
        }
        for i, ok in enumerate(survived)
    ]
    configs = [
        {"direction_deg": d, "sample": j, "seed": 4 * k + j, "push_phase": j / 4, "rel_tol": 0.02}
        for k, d in enumerate(DIRS)
        for j in range(len(impulses[d]))
    ]
    done = {
        evaluation.bisection_key(c): {"config": c, "max_impulse": impulses[c["direction_deg"]][
            c["sample"]]}
        for c in configs
    }  # fmt: skip
    for name, rows in (("episodes.jsonl", records), ("bisection.jsonl", done.values())):
        text = "".join(json.dumps({**identity, **r}) + "\n" for r in rows)
        (folder / name).write_text(text, encoding="utf-8")
    values = {
        **identity,
        **metrics.summarize(records),
        **evaluation.interval_values(records),
        **evaluation.bisection_values(configs, done),
    }
    (folder / "summary.json").write_text(json.dumps(values), encoding="utf-8")
    return folder


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("runs")
    rng = np.random.default_rng(0)
    alive = [bool(x) for x in rng.random(N_EPISODES) < 0.35]
    imp = {d: [float(x) for x in rng.uniform(0.9, 2.1, 4)] for d in DIRS}
    return {
        "no-reflex": _fake_run(tmp / "a", "no-reflex", alive, imp),
        "faller": _fake_run(
            tmp / "b", "faller", [False] * N_EPISODES, {d: [0.0] * 4 for d in DIRS}
        ),
    }


def test_a_policy_against_itself_shows_no_detectable_difference(runs: dict[str, Path]) -> None:
    """If this fails, the paired comparison invents a difference where the episodes are
    identical (or does not pair them)."""
    a = comparison.load_run(runs["no-reflex"])
    res = comparison.paired(a, a)
    for key in ("survival_rate", "max_impulse_bisection_mean"):
        assert res[key]["difference"] == 0.0
        assert res[key]["verdict"] == "no detectable difference"
    assert res["survival_rate"]["pairs"] == N_EPISODES
    assert res["max_impulse_bisection_mean"]["pairs"] == 32


def test_a_policy_that_falls_on_every_push_is_worse(runs: dict[str, Path]) -> None:
    """If this fails, `compare` does not call a real loss a loss: the faller survives no
    episode and no push, so both paired differences must be negative and 'worse'."""
    a, b = comparison.load_run(runs["no-reflex"]), comparison.load_run(runs["faller"])
    res = comparison.paired(a, b)
    surv = res["survival_rate"]
    assert surv["difference"] == pytest.approx(-a.summary["survival_rate"])
    assert surv["verdict"] == "worse" and surv["mcnemar_p"] < 1e-6
    imp = res["max_impulse_bisection_mean"]
    assert imp["difference"] == pytest.approx(-a.summary["max_impulse_bisection_mean"])
    assert imp["verdict"] == "worse" and imp["ci95"][1] < 0


def test_runs_of_different_suites_are_not_paired(runs: dict[str, Path], tmp_path: Path) -> None:
    """If this fails, episodes of two different suites are paired by index, a meaningless
    difference."""
    other = tmp_path / "other"
    other.mkdir()
    s = json.loads((runs["faller"] / "summary.json").read_text())
    (other / "summary.json").write_text(json.dumps({**s, "suite_hash": "other"}))
    with pytest.raises(ValueError, match="suite_hash"):
        comparison.paired(comparison.load_run(runs["no-reflex"]), comparison.load_run(other))


def test_headline_table_fits_and_carries_intervals(runs: dict[str, Path]) -> None:
    """If this fails, the main job's first screen is wider than a terminal, lacks the
    intervals or the legend, or does not say that the faller is worse."""
    loaded = [comparison.load_run(runs[k]) for k in ("no-reflex", "faller")]
    text = comparison.headline_text(comparison.headline_rows(loaded, ["no reflex", "faller"]))
    lines = text.splitlines()
    assert max(len(line) for line in lines) <= comparison.WIDTH
    assert lines[-2:] == list(comparison.HEADLINE_LEGEND)
    assert lines[1].split()[:2] == ["no", "reflex"] and "[" in lines[1]
    assert lines[2].rstrip().split()[-2] == "worse"
    # lunges/min undisturbed: 4 lunges in 192 x 3 s before the pushes
    assert lines[1].split()[-1] == f"{4 / (N_EPISODES * 3.0 / 60.0):.2f}"
    md = comparison.headline_markdown(comparison.headline_rows(loaded))
    assert md.startswith("| policy |") and "worse" in md


def test_cli_compare_writes_paired_results(runs: dict[str, Path], tmp_path: Path, capsys) -> None:
    """If this fails, `pushbench compare A B` does not report the paired verdicts."""
    from pushbench.scripts.cli import main

    out = tmp_path / "cmp"
    assert main(["compare", str(runs["no-reflex"]), str(runs["faller"]), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "faller vs no-reflex" in printed and "worse" in printed
    paired: list[dict[str, Any]] = json.loads((out / "paired.json").read_text())
    assert paired[0]["survival_rate"]["verdict"] == "worse"
    assert (out / "comparison_polar.png").is_file()


def test_iqm_over_training_seeds(runs: dict[str, Path]) -> None:
    """If this fails, learned agents trained with several seeds are not aggregated the
    rliable way (IQM over runs x directions, stratified interval), or runs of different
    suites are mixed."""
    s = json.loads((runs["no-reflex"] / "summary.json").read_text())
    seeds = []
    for k in range(4):  # four "seeds": the same agent shifted by k/10 N·s
        per_dir = {d: v + k / 10 for d, v in s["max_impulse_bisection_by_direction"].items()}
        seeds.append({**s, "max_impulse_bisection_by_direction": per_dir})
    res = comparison.iqm_over_seeds(seeds)
    from scipy.stats import trim_mean

    flat = [v for x in seeds for v in x["max_impulse_bisection_by_direction"].values()]
    assert res["iqm"] == pytest.approx(trim_mean(flat, 0.25)) and res["runs"] == 4
    assert res["ci95"][0] <= res["iqm"] <= res["ci95"][1]
    assert comparison.iqm_over_seeds(seeds, "survival_rate")["iqm"] == s["survival_rate"]
    with pytest.raises(ValueError, match="different suites"):
        comparison.iqm_over_seeds([s, {**s, "suite_hash": "x"}])


def test_headline_names_another_baseline(runs: dict[str, Path]) -> None:
    """If this fails, `compare B A` labels its paired column 'vs no reflex' although A is
    not no reflex, or a long baseline name pushes the legend past the terminal width."""
    loaded = [comparison.load_run(runs[k]) for k in ("faller", "no-reflex")]
    text = comparison.headline_text(comparison.headline_rows(loaded), "a-very-long-policy-name")
    assert "vs no reflex" not in text and "vs a-very-long-pol" in text
    assert max(len(line) for line in text.splitlines()) <= comparison.WIDTH


def test_headline_tells_checkpoints_of_one_folder_apart(tmp_path: Path) -> None:
    """If this fails, three training seeds' rows in ``pushbench compare`` all read
    ``residual-reflex:/long/path/to`` (the column is cut at 26 characters)."""
    rng = np.random.default_rng(1)
    alive = [bool(x) for x in rng.random(N_EPISODES) < 0.35]
    imp = {d: [float(x) for x in rng.uniform(0.9, 2.1, 4)] for d in DIRS}
    deep = "/a/very/long/folder/name/of/checkpoints"
    names = [f"residual-reflex:{deep}/agent_s{s}.zip" for s in range(2)]
    loaded = [
        comparison.load_run(_fake_run(tmp_path / str(k), name, alive, imp))
        for k, name in enumerate(["no-reflex", *names])
    ]
    cells = [row["policy"] for row in comparison.headline_rows(loaded)]
    assert cells == ["no-reflex", "agent_s0", "agent_s1"]
