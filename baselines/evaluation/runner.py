"""The runner: a policy over a suite into a results folder, then its summary and plots.

Episodes are seeded and independent, so the records do not depend on the worker count, the
backend they run on (:mod:`~pushbench.baselines.evaluation.backends`) or the order episodes
finish in; the summary sorts them by suite index.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import pushbench
from pushbench.baselines.evaluation import metrics
from pushbench.baselines.evaluation.backends import check_backend, make_executor
from pushbench.baselines.evaluation.bisection import (
    BISECT_REL_TOL,
    BISECT_SAMPLES,
    BisectionTask,
    bisection_configs,
    bisection_key,
    bisection_values,
    capturability_summary,
    run_bisection,
)
from pushbench.baselines.evaluation.episode import run_episode
from pushbench.baselines.evaluation.protocol import (
    RECORD_VERSION,
    EpisodeSpec,
    EpisodeTask,
    canonical_env_kwargs,
    make_env,
    resolve_env_kwargs,
    with_suite_robot,
)
from pushbench.baselines.evaluation.report import Summary, interval_values, write_summary_files
from pushbench.baselines.evaluation.store import (
    BISECTION_FILE,
    EPISODES_FILE,
    append_record,
    check_identity,
    policy_file_hash,
    prepare_out,
    read_jsonl,
)
from pushbench.baselines.policies import (
    PolicySpec,
    make_policy,
    parse_policy,
    training_env_values,
)
from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs.suites import Suite, content_hash, load_suite


class EvaluationInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`evaluate`: what is saved stays saved; rerun to resume. A
    ``KeyboardInterrupt``, so nothing that catches ``Exception`` swallows it."""

    def __init__(
        self, saved: int, total: int, out: Path, bisections: tuple[int, int] = (0, 0)
    ) -> None:
        self.saved, self.total, self.out, self.bisections = saved, total, out, bisections
        extra = f" (and {bisections[0]} of {bisections[1]} bisections)" if bisections[1] else ""
        super().__init__(
            f"interrupted: {saved} of {total} episodes{extra} saved in {out}; "
            "rerun the same command to resume"
        )


def evaluate(
    policy: str | PolicySpec,
    suite: str | Suite,
    out: Path | str,
    workers: int = 1,
    episodes: int | None = None,
    detection: bool = False,
    progress: bool = True,
    env_kwargs: Mapping[str, Any] | None = None,
    bisect: bool = False,
    bisect_range: tuple[float, float] = (0.0, 8.0),
    bisect_samples: int = BISECT_SAMPLES,
    bisect_rel_tol: float = BISECT_REL_TOL,
    backend: str = "process",
    address: str | None = None,
) -> Summary:
    """Evaluate ``policy`` on ``suite`` (name, file path or :class:`Suite`) into ``out``.

    ``policy`` is a name or the :class:`~pushbench.baselines.policies.PolicySpec` of one
    (:func:`~pushbench.baselines.policies.check_policy_name`); a name is parsed once, here,
    and the spec goes to every episode and bisection (the records keep the name).

    ``episodes`` runs only the suite's first N episodes (file order); ``detection`` selects
    the detection track (zero actions to the env, detector still run); ``bisect`` adds the
    8-direction bisection (recovery track only), ``bisect_samples`` gait phases / seeds per
    direction, each to a resolution of ``bisect_rel_tol`` of its value. ``env_kwargs``
    default to the checkpoint's training record (:func:`resolve_env_kwargs`). Writes
    ``episodes.jsonl`` (resumable), ``summary.json/.md/.csv`` and the plots; returns the
    :class:`Summary`. Ctrl-C raises :class:`EvaluationInterrupted` (nothing saved is lost).
    ``backend`` runs the episodes and bisections in a process pool of ``workers`` or as Ray
    tasks (:mod:`pushbench.baselines.evaluation.backends`; ``address``: join that Ray cluster); the
    records are the same either way.
    """
    check_backend(backend, workers, address)
    _check_arguments(episodes, detection, bisect, bisect_rel_tol)
    suite_obj = suite if isinstance(suite, Suite) else load_suite(suite)
    policy_spec = parse_policy(policy)
    kwargs = canonical_env_kwargs(
        with_suite_robot(suite_obj, resolve_env_kwargs(policy_spec, env_kwargs))
    )
    identity = _identity(suite_obj, policy_spec, "detection" if detection else "recovery", kwargs)
    selected = list(enumerate(suite_obj.episodes))[: episodes or len(suite_obj)]
    tasks = [
        EpisodeTask(
            index=i,
            episode_id=ep.id,
            tags=dict(ep.tags),
            identity=identity,
            spec=EpisodeSpec.from_suite(suite_obj, i, policy_spec, detection, kwargs),
        )
        for i, ep in selected
    ]
    bis_configs = (
        bisection_configs(suite_obj, *bisect_range, bisect_samples, bisect_rel_tol)
        if bisect
        else []
    )
    _probe_policy(policy_spec, tasks[0].spec)

    out = prepare_out(out)
    saved = _Saved.read(out, identity, bisect, bis_configs)
    todo = [t for t in tasks if t.episode_id not in saved.done]
    bis_todo = [c for c in bis_configs if bisection_key(c) not in saved.bis_done]
    jobs: list[tuple[Callable[[Any], dict[str, Any]], Any]] = [(run_episode, t) for t in todo]
    jobs += [(run_bisection, BisectionTask(identity, c, policy_spec)) for c in bis_todo]
    wanted = {t.episode_id for t in tasks}
    what = f"{len(tasks)} episodes" + (f" + {len(bis_configs)} bisections" if bisect else "")
    _run_jobs(
        jobs,
        len(todo),
        saved,
        wanted,
        (len(tasks), len(bis_configs)),
        out,
        desc=f"{policy_spec.name} on {suite_obj.name} ({what})",
        progress=progress,
        executor_args=(backend, workers, address),
    )

    records = sorted(
        (r for r in saved.done.values() if r["id"] in wanted), key=lambda r: r["index"]
    )
    values = _summary_values(identity, records, len(tasks), bisect, bis_configs, saved, kwargs)
    values.update(training_env_values(policy_spec, suite_obj.env_ids))
    write_summary_files(out, values)
    # matplotlib only where a summary is plotted (pool workers import this package too)
    from pushbench.baselines.evaluation.plots import plot_summary

    plot_summary(out)
    return Summary(values=values, out=out, records=tuple(records))


def _check_arguments(
    episodes: int | None, detection: bool, bisect: bool, bisect_rel_tol: float
) -> None:
    """:func:`evaluate`'s ValueErrors for its arguments (the backend's are its own)."""
    if episodes is not None and not (isinstance(episodes, int) and episodes >= 1):
        raise ValueError(f"episodes must be an int >= 1 or None, got {episodes!r}")
    if bisect and detection:
        raise ValueError("bisection measures recovery; it cannot run on the detection track")
    if not (math.isfinite(bisect_rel_tol) and 0.0 < bisect_rel_tol < 1.0):
        raise ValueError(f"bisect_rel_tol must be in (0, 1), got {bisect_rel_tol!r}")


def _identity(
    suite_obj: Suite, policy_spec: PolicySpec, track: str, kwargs: dict[str, Any]
) -> dict[str, Any]:
    """What every record of the run carries: a results folder holds one identity."""
    return {
        "record_version": RECORD_VERSION,
        "suite": suite_obj.name,
        "suite_hash": content_hash(suite_obj),
        "env_ids": list(suite_obj.env_ids),
        "policy": policy_spec.name,
        "policy_sha256": policy_file_hash(policy_spec),
        "track": track,
        "env_kwargs": kwargs,
        "pushbench_version": pushbench.__version__,
    }


def _probe_policy(policy_spec: PolicySpec, spec: EpisodeSpec) -> None:
    """Fail fast (before any pool or file) on a policy that cannot be built for this env.
    One prediction too: a user policy's wrong action shape stops here, not in a worker."""
    probe = make_env(spec)
    try:
        probe_policy = make_policy(policy_spec, PolicyContext.from_env(probe))
        obs, _ = probe.reset(seed=spec.seed)
        probe_policy.predict(obs, state=None, episode_start=np.array([True]), deterministic=True)
    finally:
        probe.close()


@dataclass
class _Saved:
    """The records already in the results folder (a rerun resumes from them), by episode id
    and by bisection key, and the files the new ones are appended to."""

    ep_path: Path
    bis_path: Path
    done: dict[str, dict[str, Any]]
    bis_done: dict[tuple[str, int], dict[str, Any]]

    @classmethod
    def read(
        cls, out: Path, identity: dict[str, Any], bisect: bool, bis_configs: list[Any]
    ) -> _Saved:
        ep_path = out / EPISODES_FILE
        existing = read_jsonl(ep_path)
        check_identity(ep_path, existing, identity)
        done = {r["id"]: r for r in existing}
        bis_path = out / BISECTION_FILE
        bis_done: dict[tuple[str, int], dict[str, Any]] = {}
        if bisect:
            old = read_jsonl(bis_path)
            check_identity(bis_path, old, identity)
            for rec in old:
                if rec.get("config") in bis_configs:
                    bis_done[bisection_key(rec["config"])] = rec
        return cls(ep_path, bis_path, done, bis_done)


def _run_jobs(
    jobs: list[tuple[Callable[[Any], dict[str, Any]], Any]],
    n_episode_jobs: int,
    saved: _Saved,
    wanted: set[str],
    totals: tuple[int, int],
    out: Path,
    desc: str,
    progress: bool,
    executor_args: tuple[str, int, str | None],
) -> None:
    """Run the episode jobs (the first ``n_episode_jobs``) and the bisections, each record
    appended to its file as it comes; a progress bar over ``totals`` (episodes, bisections).
    Ctrl-C raises :class:`EvaluationInterrupted`."""
    from tqdm import tqdm

    n_tasks, n_bisections = totals
    done, bis_done = saved.done, saved.bis_done

    def n_saved() -> int:
        return sum(1 for i in done if i in wanted) + len(bis_done)

    def n_episodes_saved() -> int:
        return sum(1 for i in done if i in wanted)

    bar = tqdm(
        total=n_tasks + n_bisections,
        initial=n_saved(),
        disable=not progress,
        desc=desc,
        unit="run",
    )

    def on_result(i: int, rec: dict[str, Any]) -> None:
        if i < n_episode_jobs:
            append_record(saved.ep_path, rec)
            done[rec["id"]] = rec
        else:
            append_record(saved.bis_path, rec)
            bis_done[bisection_key(rec["config"])] = rec
        bar.update(1)

    try:
        with make_executor(*executor_args) as executor:
            executor.run(jobs, on_result)
    except KeyboardInterrupt:
        bar.close()
        raise EvaluationInterrupted(
            n_episodes_saved(), n_tasks, out, (len(bis_done), n_bisections)
        ) from None
    finally:
        bar.close()


def _summary_values(
    identity: dict[str, Any],
    records: list[dict[str, Any]],
    n_tasks: int,
    bisect: bool,
    bis_configs: list[Any],
    saved: _Saved,
    kwargs: dict[str, Any],
) -> dict[str, Any]:
    """``summary.json``'s values: the identity, the metrics, the intervals, the bisection's."""
    values: dict[str, Any] = {
        **identity,
        "episodes_requested": n_tasks,
        "complete": len(records) == n_tasks,
        **metrics.summarize(records),
        **interval_values(records),
        "max_impulse_bisection_mean": None,
        "max_impulse_bisection_mean_ci95": None,
    }
    if bisect:
        values.update(bisection_values(bis_configs, saved.bis_done))
        values.update(
            capturability_summary(
                values["max_impulse_bisection_by_direction"], kwargs.get("robot", "kidsize")
            )
        )
    return values


__all__ = ["EvaluationInterrupted", "evaluate"]
