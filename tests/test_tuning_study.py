"""Optuna studies in SQLite: resume without repeating trials, rerun a trial cut short, pick
the best admissible trial, refuse bad storage and foreign settings."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from pushbench.baselines import tuning_study as ts
from pushbench.baselines.tuning_study import Outcome, Param

SPACE = (Param("x", (0.0, 0.25, 0.5, 0.75)), Param("y", (1.0, 2.0)))


def _objective(calls: list[dict[str, float]], interrupt_at: int | None = None) -> Any:
    """value = x (in [0, 1]); admissible only for y == 1 (so the best, x=0.75 y=2, is not)."""

    def objective(p: dict[str, float]) -> Outcome:
        calls.append(dict(p))
        if interrupt_at is not None and len(calls) == interrupt_at:
            raise KeyboardInterrupt
        ok = p["y"] <= 1.0
        return Outcome(value=p["x"], admissible=ok, violations=(p["y"] - 1.0,), info={"y": p["y"]})

    return objective


def _study(path: Path, sampler: str, settings: dict | None = None) -> Any:
    url = f"sqlite:///{path}"
    return ts.open_study("s", url, sampler, SPACE, settings or {"case": 1}, seed=3)


def _key(p: dict[str, float]) -> tuple[float, float]:
    return (p["x"], p["y"])


def test_a_grid_study_resumes_from_its_file_without_repeating_a_trial(tmp_path: Path) -> None:
    """If this fails, a rerun after a crash runs finished trials again (wasting their
    episodes) or never finishes the grid."""
    db = tmp_path / "tune.db"
    calls: list[dict[str, float]] = []
    ts.run_study(_study(db, "grid"), "grid", SPACE, _objective(calls), n_trials=3)
    assert len(calls) == 3
    # A new process: the study is read back from the file and runs the 5 points left.
    ts.run_study(_study(db, "grid"), "grid", SPACE, _objective(calls), n_trials=100)
    grid = {(x, y) for x in (0.0, 0.25, 0.5, 0.75) for y in (1.0, 2.0)}
    assert sorted(map(_key, calls)) == sorted(grid)  # each point exactly once
    ts.run_study(_study(db, "grid"), "grid", SPACE, _objective(calls), n_trials=100)
    assert len(calls) == 8  # a finished grid runs nothing more


def test_a_tpe_study_resumes_to_its_trial_count(tmp_path: Path) -> None:
    db = tmp_path / "tune.db"
    calls: list[dict[str, float]] = []
    ts.run_study(_study(db, "tpe"), "tpe", SPACE, _objective(calls), n_trials=4)
    ts.run_study(_study(db, "tpe"), "tpe", SPACE, _objective(calls), n_trials=7)
    trials = ts.completed(_study(db, "tpe"))
    assert len(calls) == len(trials) == 7
    assert [ts.trial_params(t) for t in trials] == calls
    for p in calls:  # the ranges the grid values span
        assert 0.0 <= p["x"] <= 0.75 and 1.0 <= p["y"] <= 2.0


def test_a_trial_cut_short_by_ctrl_c_is_run_again_on_resume(tmp_path: Path) -> None:
    """If this fails, the grid point whose trial was interrupted is never evaluated (the
    grid sampler counts a failed trial as visited)."""
    db = tmp_path / "tune.db"
    calls: list[dict[str, float]] = []
    with pytest.raises(KeyboardInterrupt):
        ts.run_study(_study(db, "grid"), "grid", SPACE, _objective(calls, 2), n_trials=100)
    cut = calls[1]
    ts.run_study(_study(db, "grid"), "grid", SPACE, _objective(calls), n_trials=100)
    done = [_key(ts.trial_params(t)) for t in ts.completed(_study(db, "grid"))]
    assert len(done) == 8 and len(set(done)) == 8
    assert _key(cut) in done


def test_the_best_is_the_best_admissible_trial(tmp_path: Path) -> None:
    """If this fails, the printed parameters are a candidate the constraints reject."""
    db = tmp_path / "tune.db"
    study = _study(db, "grid")
    ts.run_study(study, "grid", SPACE, _objective([]), n_trials=100)
    trials = ts.completed(study)
    best = ts.best_admissible(trials)
    assert ts.trial_params(best) == {"x": 0.75, "y": 1.0}
    # Optuna's own best agrees: inadmissible values are pushed below every admissible one.
    assert study.best_trial.number == best.number
    # x = 0.75 with y = 2 has the same value but is rejected; reaching 0.75 admissibly took
    # as many trials as it took to meet (0.75, 1.0).
    order = [_key(ts.trial_params(t)) for t in trials]
    assert ts.trials_to_reach(trials, 0.75) == order.index((0.75, 1.0)) + 1
    assert ts.trials_to_reach(trials, 0.9) is None


def test_an_off_value_becomes_an_on_off_choice_plus_the_range(tmp_path: Path) -> None:
    """If this fails, TPE / CMA-ES never try "off" (inf) or sample outside the grid's range."""
    space = (Param("trigger", (0.06, 0.1, math.inf)),)
    seen: list[float] = []

    def objective(p: dict[str, float]) -> Outcome:
        seen.append(p["trigger"])
        return Outcome(value=0.5, admissible=True)

    study = ts.open_study("s", f"sqlite:///{tmp_path / 't.db'}", "random", space, {}, seed=0)
    ts.run_study(study, "random", space, objective, n_trials=20)
    finite = [v for v in seen if math.isfinite(v)]
    assert math.inf in seen and finite
    assert all(0.06 <= v <= 0.1 for v in finite)
    assert ts.trial_params(ts.completed(study)[seen.index(math.inf)]) == {"trigger": math.inf}
    block = ts.params_block({"ReflexParams": {"capture_trigger": math.inf, "step_gain": 0.15}})
    assert block == "ReflexParams(capture_trigger=math.inf, step_gain=0.15)"


def test_a_study_of_other_settings_is_refused(tmp_path: Path) -> None:
    db = tmp_path / "tune.db"
    _study(db, "grid", {"episodes": 30})
    with pytest.raises(ValueError, match=r"other settings \(episodes\); name another --study"):
        _study(db, "grid", {"episodes": 40})
    a = ts.study_name("tune-x", "tpe", {"episodes": 30})
    assert a == ts.study_name("tune-x", "tpe", {"episodes": 30})
    assert a != ts.study_name("tune-x", "tpe", {"episodes": 40})


@pytest.mark.parametrize(
    ("url", "message"),
    [
        ("tune.db", "must be an SQLAlchemy database URL"),
        ("nosuchdb://host/x", "must be an SQLAlchemy database URL"),
        ("sqlite:///no/such/folder/tune.db", "does not exist"),
        ("sqlite://", "in-memory"),
    ],
)
def test_bad_storage_urls_are_refused(url: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ts.check_storage(url)


@pytest.mark.parametrize("command", ["tune-reflex", "tune-classifier"])
def test_a_bad_storage_is_one_line_and_exit_2(command: str, capsys: Any) -> None:
    """If this fails, a mistyped --storage ends in a traceback or after the episodes ran."""
    from pushbench.scripts.cli import main

    assert main([command, "--storage", "postgres-ish:/x", "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"pushbench {command}: --storage must be an SQLAlchemy database URL")
    assert "\n" not in err


def test_best_params_file_round_trips(tmp_path: Path) -> None:
    db = tmp_path / "tune.db"
    study = _study(db, "grid")
    ts.run_study(study, "grid", SPACE, _objective([]), n_trials=100)
    best = ts.best_admissible(ts.completed(study))
    out = tmp_path / "best.json"
    ts.write_best(out, study, best, {"P": {"x": 0.75, "off": math.inf}})
    data = json.loads(out.read_text())
    assert data["P"] == {"x": 0.75, "off": "inf"} and data["trial"] == best.number
    assert data["value"] == 0.75 and data["info"] == {"y": 1.0}
