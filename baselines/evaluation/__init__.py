"""The benchmark runner: a policy over a suite, one JSON line per episode, then a summary.

Protocol: every suite episode is
``gym.make("pushbench/<Motion>-v0", command=…, kick_leg=…, disturbances=<the episode's
events>, max_episode_steps=round(duration / 10 ms))`` then ``reset(seed=episode.seed)`` and the
policy stepped to the end. Two tracks:

* ``recovery`` (closed loop): the policy's actions go to the env.
* ``detection`` (open loop): the env gets zero actions (the reaction is disabled) while the
  policy is still called every step so its detector runs; alarms are scored against the
  simulator's fall labels.

Results are written to ``out/episodes.jsonl`` as each episode finishes (append, flush,
fsync), so an interrupted run loses at most the episodes in flight; re-running with the same
``out`` resumes (episodes already there are skipped) and refuses a folder that holds another
suite, policy, track or env configuration. Episodes are seeded and independent, so the
records do not depend on the worker count, the backend they run on (a process pool or Ray
tasks, :mod:`~pushbench.baselines.evaluation.backends`) or the order episodes finish in; the
summary sorts them by suite index. Metric definitions live in
:mod:`~pushbench.baselines.evaluation.metrics` (and the README); the 95 % intervals and
paired comparisons in :mod:`pushbench.baselines.confidence`.

Ctrl-C (``KeyboardInterrupt``) stops the run cleanly: workers ignore SIGINT, the episodes
already saved stay saved, and :class:`EvaluationInterrupted` says how many; rerunning the
same call resumes.

The package, one module per part (this module re-exports their public names):

| module | what |
|---|---|
| ``protocol`` | the episode spec, the env it runs in, what a record's identity is |
| ``episode`` | one episode stepped to its end: its outcome record |
| ``bisection`` | the per-direction max-impulse bisection and its capturability bounds |
| ``store`` | the JSONL results files: append, read (cutting a torn line), identity checks |
| ``report`` | the summary values, Markdown and CSV |
| ``metrics`` | the benchmark metrics, pure functions of the records |
| ``backends`` | where jobs run: here, a process pool or Ray tasks |
| ``plots`` | the plots and comparison tables of run folders |
| ``runner`` | :func:`evaluate`: all of it over a suite, resumable |
"""

from pushbench.baselines.evaluation.bisection import (
    BISECT_ABS_TOL,
    BISECT_DIRECTIONS,
    BISECT_REL_TOL,
    BISECT_SAMPLES,
    BisectionTask,
    bisect_impulse,
    bisection_configs,
    bisection_key,
    bisection_values,
    capturability_summary,
    largest_survivable_impulse,
    push_spec,
    run_bisection,
)
from pushbench.baselines.evaluation.episode import run_episode, simulate
from pushbench.baselines.evaluation.protocol import (
    CONTROL_DT,
    ENV_IDS,
    IDENTITY_KEYS,
    RECORD_VERSION,
    TIMING_KEYS,
    TRACKS,
    EpisodeSpec,
    EpisodeTask,
    canonical_env_kwargs,
    make_env,
    resolve_env_kwargs,
    strip_timing,
)
from pushbench.baselines.evaluation.report import (
    CI_KEYS,
    SCALAR_COLUMNS,
    Summary,
    fmt_value,
    interval_values,
    summary_markdown,
    table_row,
    write_summary_files,
)
from pushbench.baselines.evaluation.runner import EvaluationInterrupted, evaluate
from pushbench.baselines.evaluation.store import (
    BISECTION_FILE,
    EPISODES_FILE,
    append_record,
    check_identity,
    policy_file_hash,
    prepare_out,
    read_jsonl,
)

__all__ = [
    "BISECTION_FILE",
    "BISECT_ABS_TOL",
    "BISECT_DIRECTIONS",
    "BISECT_REL_TOL",
    "BISECT_SAMPLES",
    "CI_KEYS",
    "CONTROL_DT",
    "ENV_IDS",
    "EPISODES_FILE",
    "IDENTITY_KEYS",
    "RECORD_VERSION",
    "SCALAR_COLUMNS",
    "TIMING_KEYS",
    "TRACKS",
    "BisectionTask",
    "EpisodeSpec",
    "EpisodeTask",
    "EvaluationInterrupted",
    "Summary",
    "append_record",
    "bisect_impulse",
    "bisection_configs",
    "bisection_key",
    "bisection_values",
    "canonical_env_kwargs",
    "capturability_summary",
    "check_identity",
    "evaluate",
    "fmt_value",
    "interval_values",
    "largest_survivable_impulse",
    "make_env",
    "policy_file_hash",
    "prepare_out",
    "push_spec",
    "read_jsonl",
    "resolve_env_kwargs",
    "run_bisection",
    "run_episode",
    "simulate",
    "strip_timing",
    "summary_markdown",
    "table_row",
    "write_summary_files",
]
