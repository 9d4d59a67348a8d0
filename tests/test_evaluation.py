"""The evaluation runner, registry and CLI on a tiny custom suite (a few 1 s episodes)."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import Any

import pytest

from pushbench.baselines import evaluation
from pushbench.baselines.evaluation import evaluate, read_jsonl, runner, strip_timing
from pushbench.baselines.policies import POLICY_NAMES, make_policy
from pushbench.baselines.policy_api import PolicyContext

SUITE = "tiny-eval-v0"
PUBLIC_KEYS = (
    "episodes",
    "falls",
    "survival_rate",
    "tpr",
    "false_alarms_per_min",
    "lead_time_median_s",
    "max_impulse_by_direction",
)


def _push(force: float, direction: float) -> dict[str, Any]:
    return {"type": "push", "force": force, "duration": 0.1, "direction_deg": direction,
            "start_time": 0.3}  # fmt: skip


def write_suite(folder: Path) -> Path:
    episodes = [
        ("stand", [0, 0, 0], [], {}),
        ("stand", [0, 0, 0], [_push(60.0, 0.0)], {"direction_deg": 0.0, "impulse": 6.0}),
        ("walk", [0.1, 0, 0], [_push(5.0, 90.0)], {"direction_deg": 90.0, "impulse": 0.5}),
    ]
    data = {
        "name": SUITE,
        "version": 0,
        "track": "both",
        "split": "eval",
        "description": "three 1 s test episodes",
        "episode_duration_s": 1.0,
        "episodes": [
            {
                "id": f"{SUITE}/{i}",
                "motion": m,
                "command": c,
                "kick_leg": None,
                "seed": 10 + i,
                "disturbances": d,
                "tags": t,
            }
            for i, (m, c, d, t) in enumerate(episodes)
        ],
    }
    path = folder / f"{SUITE}.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_suite(tmp_path_factory.mktemp("suite"))


@pytest.fixture(scope="module")
def baseline(suite_file: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One workers=1 run that the other tests copy or compare against."""
    out = tmp_path_factory.mktemp("run") / "no-reflex"
    evaluate("no-reflex", str(suite_file), out, workers=1, progress=False)
    return out


def _summary(out: Path) -> dict[str, Any]:
    return json.loads((out / "summary.json").read_text(encoding="utf-8"))


def test_one_line_per_episode_and_public_summary_keys(baseline: Path) -> None:
    """If this fails, a run does not leave one record per episode or the summary misses a
    key that users' scripts and published results read."""
    lines = (baseline / "episodes.jsonl").read_text(encoding="utf-8").splitlines()
    assert len(lines) == 3
    records = [json.loads(line) for line in lines]
    assert sorted(r["index"] for r in records) == [0, 1, 2]
    summary = _summary(baseline)
    for key in PUBLIC_KEYS:
        assert key in summary, key
    assert summary["episodes"] == 3 and summary["complete"]
    assert summary["falls"] == 1  # the 6 N·s push fells the robot, the others do not
    assert summary["tpr"] is None  # no-reflex has no detector
    for name in ("summary.md", "summary.csv", "survival_polar.png"):
        assert (baseline / name).is_file(), name
    fallen = next(r for r in records if r["fell"])
    assert fallen["push_impulse"] == pytest.approx(6.0) and fallen["fall_time"] > 0.3


def test_resume_reruns_only_the_missing_episode(
    baseline: Path, suite_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """If this fails, an interrupted run either repeats finished episodes (wasting hours on
    a full suite) or loses/changes results when it is resumed."""
    out = tmp_path / "run"
    shutil.copytree(baseline, out)
    path = out / "episodes.jsonl"
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    path.write_text("".join(lines[:-1]), encoding="utf-8")
    dropped = json.loads(lines[-1])["id"]
    ran: list[str] = []
    real = evaluation.run_episode

    def counting(task: evaluation.EpisodeTask) -> dict[str, Any]:
        ran.append(task.episode_id)
        return real(task)

    monkeypatch.setattr(runner, "run_episode", counting)
    evaluate("no-reflex", str(suite_file), out, workers=1, progress=False)
    assert ran == [dropped]
    assert _summary(out) == _summary(baseline)
    assert len(read_jsonl(path)) == 3


def test_a_corrupt_trailing_line_is_ignored_and_rewritten(
    baseline: Path, suite_file: Path, tmp_path: Path
) -> None:
    """If this fails, a run killed mid-write leaves a folder that can never be resumed, or
    the half line is glued to the next record and corrupts the file."""
    out = tmp_path / "run"
    shutil.copytree(baseline, out)
    path = out / "episodes.jsonl"
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    path.write_text("".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2], encoding="utf-8")
    evaluate("no-reflex", str(suite_file), out, workers=1, progress=False)
    text = path.read_text(encoding="utf-8")
    assert text.endswith("\n")
    assert [json.loads(line)["id"] for line in text.splitlines()][-1] == json.loads(lines[-1])["id"]
    assert len(text.splitlines()) == 3
    assert _summary(out) == _summary(baseline)


def test_a_folder_of_another_policy_is_refused(
    baseline: Path, suite_file: Path, tmp_path: Path
) -> None:
    """If this fails, results of two policies (or tracks) mix in one episodes.jsonl and the
    summary silently averages them."""
    out = tmp_path / "run"
    shutil.copytree(baseline, out)
    path = out / "episodes.jsonl"
    records = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    path.write_text(
        "".join(json.dumps({**r, "policy": "paper-reflex"}) + "\n" for r in records[:1]),
        encoding="utf-8",
    )
    with pytest.raises(ValueError, match=r"paper-reflex.*no-reflex"):
        evaluate("no-reflex", str(suite_file), out, workers=1, progress=False)
    shutil.copytree(baseline, tmp_path / "run2")
    with pytest.raises(ValueError, match="track"):
        evaluate("no-reflex", str(suite_file), tmp_path / "run2", detection=True, progress=False)


def test_worker_count_does_not_change_the_records(
    baseline: Path, suite_file: Path, tmp_path: Path
) -> None:
    """If this fails, episodes are not independent of the process that runs them (shared
    state, unseeded randomness) and published numbers depend on --workers."""
    out = tmp_path / "w2"
    evaluate("no-reflex", str(suite_file), out, workers=2, progress=False)

    def by_id(folder: Path) -> dict[str, dict[str, Any]]:
        return {r["id"]: strip_timing(r) for r in read_jsonl(folder / "episodes.jsonl")}

    assert by_id(out) == by_id(baseline)
    assert _summary(out) == _summary(baseline)


def test_bad_policy_names_are_explained(suite_file: Path, tmp_path: Path) -> None:
    """If this fails, a typo or a missing checkpoint surfaces as a traceback deep in a
    worker (or after hours of simulation) instead of an error naming the value."""
    context = PolicyContext({"roll": 1}, "step", (3,))
    with pytest.raises(ValueError, match=re.escape("/nonexistent.zip")):
        make_policy("ppo:/nonexistent.zip", context)
    with pytest.raises(ValueError, match="no-reflex"):
        make_policy("paper_reflex", context)
    assert "ppo:PATH" in POLICY_NAMES
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    pytest.importorskip("stable_baselines3")
    with pytest.raises(ValueError, match=re.escape(str(bad))):
        make_policy(f"sac:{bad}", context)
    with pytest.raises(ValueError, match="nonexistent"):
        evaluate("ppo:/nonexistent.zip", str(suite_file), tmp_path / "x", progress=False)


def test_bisection_stays_in_range_and_reaches_its_resolution() -> None:
    """If this fails, the bisection returns a value it did not test, or stops coarser than
    its relative resolution: the reported max impulse is not what was measured."""
    value, trials = evaluation.bisect_impulse(
        "no-reflex", "stand", 0.0, seed=0, hi=8.0, rel_tol=0.1, push_at=0.2,
        episode_duration_s=1.0,
    )  # fmt: skip
    assert trials[0] == (8.0, False)  # 8 N·s in 0.1 s fells the unprotected robot
    survived = [imp for imp, ok in trials if ok]
    failed = [imp for imp, ok in trials if not ok]
    assert value == max(survived) and 0.0 < value < 8.0
    above = min(f for f in failed if f > value)
    assert above - value <= 0.1 * value  # the bracket closed to 10 % of the value
    with pytest.raises(ValueError, match="rel_tol"):
        evaluation.bisect_impulse("no-reflex", "stand", 0.0, seed=0, rel_tol=0.0)


def test_bisection_configs_cover_gait_phases_with_distinct_seeds() -> None:
    """If this fails, the bisection pushes every direction at one gait phase (the same
    stance foot, so a symmetric robot looks lopsided) or reuses seeds across samples."""
    from pushbench.envs.suites import load_suite

    configs = evaluation.bisection_configs(load_suite("walk-push-v0"), samples=4)
    assert len(configs) == 8 * 4
    assert sorted({c["push_phase"] for c in configs}) == [0.0, 0.25, 0.5, 0.75]
    assert len({c["seed"] for c in configs}) == len(configs)
    assert all(c["rel_tol"] == evaluation.BISECT_REL_TOL <= 0.02 for c in configs)


def test_cli_evaluate_end_to_end(suite_file: Path, tmp_path: Path, capsys: Any) -> None:
    """If this fails, the public command line (`pushbench evaluate ...`) is broken or stops
    writing the files the benchmark's users rely on."""
    from pushbench.scripts.evaluate import main

    out = tmp_path / "cli"
    argv = ["--policy", "no-reflex", "--suite", str(suite_file), "--out", str(out)]
    assert main([*argv, "--episodes", "2", "--no-progress"]) == 0
    assert len(read_jsonl(out / "episodes.jsonl")) == 2
    for name in ("summary.json", "summary.md", "summary.csv"):
        assert (out / name).is_file()
    assert "survival" in capsys.readouterr().out
    assert main(["--policy", "nope", "--suite", str(suite_file), "--out", str(out)]) == 2
    assert "paper-reflex" in capsys.readouterr().err
    assert main(["--policy", "no-reflex", "--suite", "no-such-v0", "--out", str(out)]) == 2
    assert "stand-push-v0" in capsys.readouterr().err
    assert main([*argv, "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err


def test_cli_compare(baseline: Path, tmp_path: Path) -> None:
    """If this fails, `pushbench compare` cannot put runs side by side."""
    from pushbench.scripts.compare import main

    assert main([str(baseline), str(baseline), "--out", str(tmp_path / "cmp")]) == 0
    table = (tmp_path / "cmp" / "comparison.md").read_text(encoding="utf-8")
    assert table.count("no-reflex") == 2
    assert (tmp_path / "cmp" / "comparison_polar.png").is_file()
    assert main([str(tmp_path), "--out", str(tmp_path / "cmp")]) == 2


def test_policy_file_hash_tells_retrained_checkpoints_apart(tmp_path) -> None:
    """A checkpoint retrained at the same path is another policy: its records must not be
    resumed into the old run (the runner refuses a folder whose identity differs)."""
    from pushbench.baselines.evaluation import policy_file_hash

    ckpt = tmp_path / "model.zip"
    ckpt.write_bytes(b"first")
    first = policy_file_hash(f"ppo:{ckpt}")
    ckpt.write_bytes(b"second")
    assert first is not None and policy_file_hash(f"ppo:{ckpt}") != first
    assert policy_file_hash(f"ppo:{tmp_path / 'model'}") == policy_file_hash(f"ppo:{ckpt}")
    assert policy_file_hash("paper-reflex") is None


def test_policy_file_hash_covers_the_vecnormalize_statistics(tmp_path) -> None:
    """The loaders normalise observations with the run's VecNormalize statistics: re-fitted
    statistics beside the same checkpoint act differently, so they are another policy."""
    from pushbench.baselines.evaluation import policy_file_hash

    ckpt = tmp_path / "agent.zip"
    ckpt.write_bytes(b"weights")
    bare = policy_file_hash(f"ppo:{ckpt}")
    stats = tmp_path / "agent_vecnormalize.pkl"  # the shipped checkpoints' naming
    stats.write_bytes(b"statistics 1")
    first = policy_file_hash(f"residual-reflex:{ckpt}")
    stats.write_bytes(b"statistics 2")
    second = policy_file_hash(f"residual-reflex:{ckpt}")
    assert len({bare, first, second}) == 3
    stats.unlink()
    assert policy_file_hash(f"ppo:{ckpt}") == bare


def test_reference_main_job_writes_the_comparison(tmp_path) -> None:
    """The README's main job (``pushbench reference``), cut to 2 episodes: both policies'
    run folders and the comparison table and polar plot are written. A failure means the
    quick start's first command is broken."""
    from pushbench.scripts import reference

    out = tmp_path / "ref"
    assert (
        reference.main(["--out", str(out), "--episodes", "2", "--no-bisect", "--no-progress"]) == 0
    )
    for policy in reference.POLICIES:
        assert (out / policy / "summary.json").is_file()
    table = (out / "comparison.md").read_text()
    assert "no-reflex" in table and "paper-reflex" in table
    assert (out / "comparison_polar.png").stat().st_size > 10_000
    headline = (out / "headline.txt").read_text().splitlines()
    assert headline[0].startswith("policy") and "vs no reflex" in headline[0]
    assert max(len(line) for line in headline) <= 110


def test_results_block_replaces_only_the_marked_readme_region(tmp_path) -> None:
    """``pushbench results --readme`` must rewrite the marked block and nothing else, and
    refuse a README without the markers (instead of appending somewhere)."""
    from pushbench.scripts.results import BEGIN, END, update_readme

    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{BEGIN}\nold\n{END}\noutro\n")
    update_readme(readme, "| new |\n")
    assert readme.read_text() == f"intro\n{BEGIN}\n| new |\n{END}\noutro\n"
    bare = tmp_path / "BARE.md"
    bare.write_text("no markers\n")
    with pytest.raises(ValueError, match=r"BARE\.md"):
        update_readme(bare, "x")


def test_summary_carries_intervals_and_the_bisection_mean(suite_file: Path, tmp_path) -> None:
    """If this fails, a headline figure of summary.json comes without its 95 % interval, the
    bisection mean is not the mean over directions of the per-direction means, or the
    per-direction samples are lost."""
    s = evaluate(
        "no-reflex", str(suite_file), tmp_path / "bis", progress=False, bisect=True,
        bisect_range=(0.0, 2.0), bisect_samples=2, bisect_rel_tol=0.25,
    ).values  # fmt: skip
    for key in evaluation.CI_KEYS:
        assert f"{key}_ci95" in s, key
    low, high = s["survival_rate_ci95"]
    assert low < s["survival_rate"] < high
    assert s["tpr_ci95"] is None and s["false_alarms_per_min_ci95"] is None  # no detector
    samples = s["max_impulse_bisection_samples"]
    assert sorted(samples, key=float) == [f"{45 * k}" for k in range(8)]
    assert all(len(v) == 2 for v in samples.values())
    per_dir = {d: sum(v) / 2 for d, v in samples.items()}
    assert s["max_impulse_bisection_by_direction"] == pytest.approx(per_dir)
    assert s["max_impulse_bisection_mean"] == pytest.approx(sum(per_dir.values()) / 8)
    ci = s["max_impulse_bisection_mean_ci95"]
    assert ci[0] <= s["max_impulse_bisection_mean"] <= ci[1]
    assert len(read_jsonl(tmp_path / "bis" / "bisection.jsonl")) == 16


def test_a_folder_of_an_older_record_version_is_refused(
    baseline: Path, suite_file: Path, tmp_path: Path
) -> None:
    """If this fails, records written under another episode definition (no lunge onsets,
    single-phase bisection) are resumed into a new run and silently mixed with it."""
    out = tmp_path / "old"
    shutil.copytree(baseline, out)
    path = out / "episodes.jsonl"
    records = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    old = [{k: v for k, v in r.items() if k != "record_version"} for r in records[:2]]
    path.write_text("".join(json.dumps(r) + "\n" for r in old), encoding="utf-8")
    with pytest.raises(ValueError, match=r"record_version: folder has None, this run 2"):
        evaluate("no-reflex", str(suite_file), out, workers=1, progress=False)


def test_the_policy_name_is_parsed_once_per_run(
    suite_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """If this fails, the runner hands the policy's name string down again and every episode,
    bisection and bisection trial reparses it (about four parses per trial before, 67 over
    this run for a user policy): slow on a user policy, and a worker could read the name
    otherwise than the command line did. The results still record the name string."""
    from pushbench.baselines import policies
    from pushbench.baselines.evaluation import backends

    calls: list[str] = []
    real = policies._parse

    def counting(name: str) -> policies.PolicySpec | None:
        calls.append(name)
        return real(name)

    monkeypatch.setattr(policies, "_parse", counting)
    jobs_seen: list[Any] = []
    real_run = backends.Executor.run

    def run(self: Any, jobs: Any, on_result: Any) -> None:
        jobs_seen.extend(arg for _fn, arg in jobs)
        real_run(self, jobs, on_result)

    monkeypatch.setattr(backends.Executor, "run", run)
    s = evaluate(
        "no-reflex", str(suite_file), tmp_path / "once", episodes=1, progress=False,
        bisect=True, bisect_range=(0.0, 2.0), bisect_samples=1, bisect_rel_tol=0.5,
    ).values  # fmt: skip
    assert calls == ["no-reflex"]
    assert len(jobs_seen) == 1 + 8
    for job in jobs_seen:
        spec = job.spec.policy if isinstance(job, evaluation.EpisodeTask) else job.policy
        assert spec == policies.PolicySpec("no-reflex", "no-reflex")
    assert s["policy"] == "no-reflex"
    records = read_jsonl(tmp_path / "once" / "episodes.jsonl")
    assert [r["policy"] for r in records] == ["no-reflex"]
    bisections = read_jsonl(tmp_path / "once" / "bisection.jsonl")
    assert {r["policy"] for r in bisections} == {"no-reflex"}


def test_policy_specs_parse_every_name_form_and_explain_a_bad_one(tmp_path: Path) -> None:
    """If this fails, a policy name parses into the wrong kind (a checkpoint run as a user
    factory, a reflex with the wrong detector), or a typo's error does not say which option,
    which value and what is allowed, or spans several lines."""
    from pushbench.baselines.policies import PolicySpec, check_policy_name, parse_policy

    assert parse_policy("paper-lunge") == PolicySpec("paper-lunge", "reflex", detector="paper")
    assert parse_policy("threshold").detector == "threshold"
    assert parse_policy("PPO:runs/a.zip") == PolicySpec(
        "PPO:runs/a.zip", "sb3", algo="ppo", path="runs/a.zip"
    )
    rr = parse_policy("residual-reflex:m.zip")
    assert (rr.kind, rr.algo, rr.path) == ("residual-reflex", "residual-reflex", "m.zip")
    assert parse_policy("learned-detector:d.npz").path == "d.npz"
    user = parse_policy("dir/mine.py:make(gain=0.4)")
    assert user.kind == "user" and user.user is not None and user.user.kwargs == {"gain": 0.4}
    assert parse_policy(user) is user and str(user) == "dir/mine.py:make(gain=0.4)"
    for bad, why in (
        ("paper_reflex", "unknown policy 'paper_reflex'; choose from ['no-reflex'"),
        ("sac:", "names no checkpoint"),
        ("residual-reflex", "names no checkpoint"),
        ("learned-detector:", "names no file"),
    ):
        with pytest.raises(ValueError) as err:
            parse_policy(bad, "--policy")
        msg = str(err.value)
        assert msg.startswith("--policy: ") and why in msg and "\n" not in msg, msg
    with pytest.raises(ValueError, match=r"^--beside: .*nothere\.zip.*does not exist"):
        check_policy_name(f"ppo:{tmp_path / 'nothere.zip'}", "--beside")
    with pytest.raises(ValueError, match="a policy is a name"):
        parse_policy(3)  # type: ignore[arg-type]
