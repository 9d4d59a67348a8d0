"""Tuning as an Optuna study in a database: one objective, its admissibility, a sampler.

A tuning command defines its search :class:`Param` s (each with the values of its baseline
grid), an objective from a parameter dict to an :class:`Outcome` (a value in [0, 1] to
maximise, whether the candidate is admissible, and by how much it violates each constraint),
and hands them to :func:`run_study`. The sampler searches the parameters:

* ``tpe`` (default) and ``random``: each parameter over the range of its grid values (a grid
  with ``inf`` in it, "off", becomes an on/off choice plus that range); TPE is told the
  constraint violations and so learns where the admissible region is;
* ``cmaes``: CMA-ES over the same ranges (an on/off choice is sampled independently);
* ``grid``: exactly the grid, every point once: the baseline the others are measured against.

Optuna sees the value of an inadmissible candidate lowered below every admissible one
(``value - 1 - Σ violations``), so samplers that know nothing of constraints avoid them too;
the value itself is kept in the trial's ``value`` attribute and the best admissible trial is
picked from those (:func:`best_admissible`).

Trials live in an SQLAlchemy database (``sqlite:///tune.db`` by default; any URL, e.g.
PostgreSQL, so several machines can run trials of one study at once). A study is named for its
settings (``name-<sampler>-<hash of the settings>``), and a study of the same name with other
settings is refused. Rerunning resumes: completed trials are not repeated, the study runs
until it has ``n_trials`` of them, and a trial cut short (Ctrl-C: failed; a crash: failed once
its heartbeat stops) is run again with the same parameters.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

SAMPLERS: tuple[str, ...] = ("tpe", "cmaes", "random", "grid")
DEFAULT_STORAGE = "sqlite:///tune.db"
HEARTBEAT_S = 60
"""A running trial's heartbeat: a trial whose worker stopped beating (a crash) is failed
after twice this and run again."""


@dataclass(frozen=True)
class Param:
    """One searched parameter: its baseline grid's values (``inf`` allowed: "off")."""

    name: str
    grid: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.grid:
            raise ValueError(f"parameter {self.name!r} needs at least one grid value")
        bad = [v for v in self.grid if not isinstance(v, (int, float)) or math.isnan(v)]
        if bad:
            raise ValueError(f"parameter {self.name!r}: grid values must be numbers, got {bad}")

    @property
    def finite(self) -> tuple[float, ...]:
        return tuple(sorted({float(v) for v in self.grid if math.isfinite(v)}))

    def suggest(self, trial: Any, sampler: str) -> float:
        """This parameter's value for ``trial`` (see the module docstring)."""
        values = sorted({float(v) for v in self.grid})
        if sampler == "grid":
            return float(trial.suggest_categorical(self.name, values))
        if len(values) == 1:
            return values[0]
        finite = self.finite
        if len(finite) < len(values) and (
            not finite or not trial.suggest_categorical(f"{self.name}_on", [True, False])
        ):
            return math.inf
        if len(finite) == 1:
            return finite[0]
        return float(trial.suggest_float(self.name, finite[0], finite[-1]))


@dataclass(frozen=True)
class Outcome:
    """What the objective says of one candidate."""

    value: float  # in [0, 1], maximised
    admissible: bool
    violations: tuple[float, ...] = ()  # > 0: by how much a constraint is broken
    tiebreak: tuple[float, ...] = ()  # among equal values, larger is better
    info: Mapping[str, Any] = field(default_factory=dict)  # JSON data, kept with the trial

    def __post_init__(self) -> None:
        if not (math.isfinite(self.value) and 0.0 <= self.value <= 1.0):
            raise ValueError(f"Outcome.value must be in [0, 1], got {self.value!r}")


def check_storage(url: str) -> str:
    """``url`` if it is an SQLAlchemy database URL this machine can open, else a ValueError
    naming it and why (an SQLite file's folder must exist)."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError, NoSuchModuleError

    try:
        parsed = make_url(url)
        parsed.get_dialect()
    except (ArgumentError, NoSuchModuleError, ValueError) as exc:
        raise ValueError(
            f"--storage must be an SQLAlchemy database URL such as {DEFAULT_STORAGE} or "
            f"postgresql://user@host/db, got {url!r} ({exc})"
        ) from None
    if parsed.get_backend_name() == "sqlite":
        db = parsed.database
        if not db or db == ":memory:":
            raise ValueError(
                f"--storage {url!r}: an in-memory database cannot be resumed; name a file"
            )
        folder = Path(db).parent
        if not folder.is_dir():
            raise ValueError(f"--storage {url!r}: folder {str(folder)!r} does not exist")
    return url


def study_name(prefix: str, sampler: str, settings: Mapping[str, Any]) -> str:
    """``prefix-sampler-<12 hex digits of the settings>``: same settings, same study."""
    key = json.dumps(settings, sort_keys=True, default=str)
    return f"{prefix}-{sampler}-{hashlib.sha256(key.encode()).hexdigest()[:12]}"


@functools.cache
def _set_constraint() -> bool:
    """Optuna >= 5 keeps a trial's constraints on the trial (``set_constraint``); older ones
    take them from the sampler's ``constraints_func``."""
    import optuna

    return hasattr(optuna.trial.Trial, "set_constraint")


def _sampler(name: str, space: Sequence[Param], seed: int) -> Any:
    import optuna

    if name == "tpe":
        if _set_constraint():  # Optuna 5: the trial carries its constraints (run_study sets them)
            return optuna.samplers.TPESampler(seed=seed)
        return optuna.samplers.TPESampler(
            seed=seed, constraints_func=lambda t: list(t.user_attrs.get("violations", [0.0]))
        )
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "grid":
        grid = {p.name: sorted({float(v) for v in p.grid}) for p in space}
        return optuna.samplers.GridSampler(grid, seed=seed)
    raise ValueError(f"sampler must be one of {SAMPLERS}, got {name!r}")


def grid_size(space: Sequence[Param]) -> int:
    return math.prod(len({float(v) for v in p.grid}) for p in space)


def open_study(
    name: str, storage: str, sampler: str, space: Sequence[Param], settings: Mapping[str, Any],
    seed: int = 0,
) -> Any:  # fmt: skip
    """The study ``name`` in ``storage`` (created if new), refusing one of other settings."""
    import inspect
    import warnings

    import optuna
    from optuna.storages import RDBStorage

    if sampler not in SAMPLERS:
        raise ValueError(f"sampler must be one of {SAMPLERS}, got {sampler!r}")
    check_storage(storage)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # A crashed worker's trial is failed once its heartbeat stops, and its parameters are run
    # again (the callback was renamed in Optuna 4.9).
    retry = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None)
    retry = retry or optuna.storages.RetryFailedTrialCallback
    key = "heartbeat_stale_trial_callback"
    if key not in inspect.signature(RDBStorage).parameters:
        key = "failed_trial_callback"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            rdb = RDBStorage(
                storage,
                heartbeat_interval=HEARTBEAT_S,
                grace_period=2 * HEARTBEAT_S,
                **{key: retry(max_retry=None)},
            )
    except Exception as exc:  # SQLAlchemy's many errors (driver, server, permissions)
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"--storage {storage!r}: cannot open the database ({first})") from None
    study = optuna.create_study(
        study_name=name,
        storage=rdb,
        sampler=_sampler(sampler, space, seed),
        direction="maximize",
        load_if_exists=True,
    )
    wanted = json.loads(json.dumps({**settings, "sampler": sampler}, default=str))
    have = study.user_attrs.get("settings")
    if have is None:
        study.set_user_attr("settings", wanted)
    elif have != wanted:
        diff = sorted(k for k in set(have) | set(wanted) if have.get(k) != wanted.get(k))
        raise ValueError(
            f"study {name!r} in {storage} was run with other settings ({', '.join(diff)}); "
            "name another --study"
        )
    return study


def _requeue_failed(study: Any) -> int:
    """Enqueue again the parameters of failed trials (Ctrl-C) not completed or queued since."""
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    alive = (TrialState.COMPLETE, TrialState.WAITING, TrialState.RUNNING)
    seen = [t.params for t in trials if t.state in alive]
    n = 0
    for t in trials:
        if t.state == TrialState.FAIL and t.params and t.params not in seen:
            study.enqueue_trial(t.params, user_attrs={"retry_of": t.number})
            seen.append(t.params)
            n += 1
    return n


def completed(study: Any) -> list[Any]:
    """The completed trials, in the order they were started."""
    from optuna.trial import TrialState

    return sorted(study.get_trials(states=(TrialState.COMPLETE,)), key=lambda t: t.number)


def run_study(
    study: Any,
    sampler: str,
    space: Sequence[Param],
    objective: Callable[[dict[str, float]], Outcome],
    n_trials: int,
    on_trial: Callable[[int, dict[str, float], Outcome], None] | None = None,
) -> None:
    """Run trials until ``study`` has ``n_trials`` completed ones (or the grid is done)."""
    import optuna
    from optuna.study import MaxTrialsCallback
    from optuna.trial import TrialState

    if not (isinstance(n_trials, int) and n_trials >= 1):
        raise ValueError(f"n_trials must be an int >= 1, got {n_trials!r}")
    if sampler == "grid" and len(completed(study)) >= grid_size(space):
        return
    if len(completed(study)) >= n_trials:
        return
    _requeue_failed(study)

    def optuna_objective(trial: optuna.Trial) -> float:
        params = {p.name: p.suggest(trial, sampler) for p in space}
        out = objective(dict(params))
        trial.set_user_attr("value", out.value)
        trial.set_user_attr("admissible", bool(out.admissible))
        violations = [float(max(v, 0.0)) for v in out.violations] or [0.0]
        trial.set_user_attr("violations", violations)
        if _set_constraint():
            for k, v in enumerate(violations):
                trial.set_constraint(f"c{k}", v)
        trial.set_user_attr("tiebreak", [float(v) for v in out.tiebreak])
        trial.set_user_attr("params", {k: _json_float(v) for k, v in params.items()})
        trial.set_user_attr("info", json.loads(json.dumps(out.info, default=str)))
        if on_trial is not None:
            on_trial(trial.number, params, out)
        if out.admissible:
            return out.value
        return out.value - 1.0 - sum(max(v, 0.0) for v in out.violations)

    study.optimize(
        optuna_objective,
        callbacks=[MaxTrialsCallback(n_trials, states=(TrialState.COMPLETE,))],
        catch=(),
    )


def _json_float(v: float) -> float | str:
    return v if math.isfinite(v) else "inf"


def trial_params(trial: Any) -> dict[str, float]:
    """The objective's parameters of a completed trial (``inf`` restored)."""
    return {k: math.inf if v == "inf" else float(v) for k, v in trial.user_attrs["params"].items()}


def best_admissible(trials: Sequence[Any]) -> Any | None:
    """The admissible trial of the largest value (then tiebreak, then the earliest)."""
    ok = [t for t in trials if t.user_attrs.get("admissible")]
    if not ok:
        return None
    return max(ok, key=lambda t: (t.user_attrs["value"], *t.user_attrs["tiebreak"], -t.number))


def trials_to_reach(trials: Sequence[Any], target: float) -> int | None:
    """How many completed trials (in order) until an admissible one reaches ``target``."""
    for k, t in enumerate(trials, start=1):
        if t.user_attrs.get("admissible") and t.user_attrs["value"] >= target - 1e-12:
            return k
    return None


def params_block(groups: Mapping[str, Mapping[str, float]]) -> str:
    """``Name(key=value, ...)`` lines to paste (``math.inf`` for off)."""

    def lit(v: float) -> str:
        if isinstance(v, int):
            return repr(v)
        return "math.inf" if v == math.inf else repr(round(float(v), 6))

    return "\n".join(
        f"{name}({', '.join(f'{k}={lit(v)}' for k, v in values.items())})"
        for name, values in groups.items()
        if values
    )


def write_best(path: Path, study: Any, trial: Any, groups: Mapping[str, Any]) -> None:
    """The best admissible trial as a JSON params file (``inf`` as the string "inf")."""
    data = {
        "study": study.study_name,
        "trial": trial.number,
        "value": trial.user_attrs["value"],
        "info": trial.user_attrs["info"],
        **{name: {k: _json_float(v) for k, v in values.items()} for name, values in groups.items()},
    }
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")


__all__ = [
    "DEFAULT_STORAGE",
    "SAMPLERS",
    "Outcome",
    "Param",
    "best_admissible",
    "check_storage",
    "completed",
    "grid_size",
    "open_study",
    "params_block",
    "run_study",
    "study_name",
    "trial_params",
    "trials_to_reach",
    "write_best",
]
