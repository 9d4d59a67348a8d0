"""A first run without stumbles: what a new user meets at the command line.

Each test is one fix found by trying the commands as a new user would: bad ``--out``
folders, Ctrl-C, checkpoints that know their env, ``--version``, help text, install hints.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path
from typing import Any

import pytest

import pushbench
from pushbench.baselines import evaluation
from pushbench.baselines.evaluation import read_jsonl, runner, strip_timing
from pushbench.baselines.imu_log import sample_log_path
from pushbench.scripts.cli import COMMANDS, main
from pushbench.tests.test_evaluation import write_suite

REST_MARKUP = re.compile(r"``|:(func|class|mod|meth|attr|data|obj|exc):`")


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_suite(tmp_path_factory.mktemp("suite"))


def _one_error_line(capsys: Any, path: Path) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err
    assert len(lines) == 1, err
    assert str(path) in lines[0]
    return lines[0]


# A command line per command that takes --out; OUT is replaced by the bad path.
OUT_COMMANDS: dict[str, list[str]] = {
    "evaluate": ["--policy", "no-reflex", "--suite", "SUITE", "--out", "OUT"],
    "reference": ["--out", "OUT", "--episodes", "1", "--no-bisect", "--no-progress"],
    "results": ["--out", "OUT"],
    "compare": ["RUN", "--out", "OUT"],
    "plot-fig2": ["--out", "OUT"],
    "plot-fig3": ["--out", "OUT"],
    "plot-fig4": ["--out", "OUT"],
    "plot-learning-curve": ["RUN", "--out", "OUT/curve.png"],
    "seed-report": ["RUN", "RUN", "--out", "OUT/seeds.json"],
    "train-detector": ["--out", "OUT/detector.npz"],
    "export-c": ["--out", "OUT"],
    "detect": ["--log", "LOG", "--out", "OUT"],
    "record-log": ["--suite", "walk-push-v0", "--episode", "0", "--out", "OUT/log.csv"],
}


@pytest.mark.parametrize("command", sorted(OUT_COMMANDS))
def test_an_unusable_out_is_one_line_and_exit_2(
    command: str, suite_file: Path, tmp_path: Path, capsys: Any
) -> None:
    """If this fails, a mistyped --out (an existing file, a path below a file) ends in a
    traceback, or only after the work is done, instead of one line naming the path."""
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text("{}")
    for bad in (blocker, blocker / "below"):
        argv = [
            a.replace("OUT", str(bad))
            .replace("SUITE", str(suite_file))
            .replace("RUN", str(run))
            .replace("LOG", str(sample_log_path()))
            for a in OUT_COMMANDS[command]
        ]
        assert main([command, *argv]) == 2, (command, bad)
        line = _one_error_line(
            capsys, bad if "OUT/" not in " ".join(OUT_COMMANDS[command]) else blocker
        )
        assert "--out" in line


def test_an_out_under_a_read_only_place_is_refused(suite_file: Path, capsys: Any) -> None:
    """If this fails, a results folder under a read-only file system (/proc, where even root
    cannot create folders) fails with a traceback instead of one line."""
    bad = Path("/proc/pushbench-no-such-folder/run")
    argv = ["--policy", "no-reflex", "--suite", str(suite_file), "--out", str(bad)]
    assert main(["evaluate", *argv]) == 2
    assert "cannot create" in _one_error_line(capsys, bad)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_out_is_refused(suite_file: Path, tmp_path: Path, capsys: Any) -> None:
    """If this fails, a results folder under a read-only folder fails with a traceback."""
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        argv = ["--policy", "no-reflex", "--suite", str(suite_file), "--out", str(locked / "x")]
        assert main(["evaluate", *argv]) == 2
        assert "ermission" in _one_error_line(capsys, locked / "x")
    finally:
        locked.chmod(0o700)


def test_ctrl_c_exits_130_and_the_run_resumes(
    suite_file: Path, tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """If this fails, Ctrl-C prints a traceback, exits with another code, does not say how
    much was saved, or leaves a folder the same command cannot resume to the same result."""
    out = tmp_path / "run"
    argv = ["evaluate", "--policy", "no-reflex", "--suite", str(suite_file), "--out", str(out)]
    argv += ["--no-progress"]
    real = evaluation.run_episode
    calls = {"n": 0}

    def interrupted_on_second(task: evaluation.EpisodeTask) -> dict[str, Any]:
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(runner, "run_episode", interrupted_on_second)
    assert main(argv) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.strip() == (
        f"pushbench evaluate: interrupted: 1 of 3 episodes saved in {out}; "
        "rerun the same command to resume"
    )
    assert len(read_jsonl(out / "episodes.jsonl")) == 1
    monkeypatch.setattr(runner, "run_episode", real)
    assert main(argv) == 0
    resumed = {r["id"]: strip_timing(r) for r in read_jsonl(out / "episodes.jsonl")}
    fresh = tmp_path / "fresh"
    evaluation.evaluate("no-reflex", str(suite_file), fresh, progress=False)
    assert resumed == {r["id"]: strip_timing(r) for r in read_jsonl(fresh / "episodes.jsonl")}
    assert json.loads((out / "summary.json").read_text()) == json.loads(
        (fresh / "summary.json").read_text()
    )


def test_checkpoints_bring_their_env_kwargs(suite_file: Path, tmp_path: Path) -> None:
    """If this fails, a shipped SB3 agent is evaluated in the default env (a shape error)
    unless the user finds its training record; an explicit --env-kwargs no longer wins; or
    the shape error does not say which kwargs would fit."""
    pytest.importorskip("stable_baselines3")
    from pushbench.baselines.policies import checkpoint_env_kwargs
    from pushbench.scripts.results import CHECKPOINTS

    for name in ("sac_residual_v0.zip", "sac_residual_v0.json"):
        shutil.copy(CHECKPOINTS / name, tmp_path / name)
    record = json.loads((tmp_path / "sac_residual_v0.json").read_text())["env_kwargs"]
    policy = f"sac:{tmp_path / 'sac_residual_v0.zip'}"
    assert checkpoint_env_kwargs(policy) == record
    summary = evaluation.evaluate(policy, str(suite_file), tmp_path / "run", episodes=1,
                                  progress=False)  # fmt: skip
    assert summary["env_kwargs"] == record
    with pytest.raises(ValueError, match=r"obs_mode=proprio") as err:
        evaluation.evaluate(policy, str(suite_file), tmp_path / "run2", episodes=1,
                            progress=False, env_kwargs={"obs_mode": "minimal"})  # fmt: skip
    assert "training record" in str(err.value)
    (tmp_path / "sac_residual_v0.json").unlink()
    with pytest.raises(ValueError, match=r"obs_mode=proprio action_mode=joint_residual"):
        evaluation.evaluate(policy, str(suite_file), tmp_path / "run3", episodes=1,
                            progress=False)  # fmt: skip


def test_agent_trained_in_another_env_version_is_flagged(
    suite_file: Path, tmp_path: Path, capsys: Any
) -> None:
    """If this fails, an agent trained in pushbench/Walk-v0 (other physics, sensors or
    rewards than the suite's -v1 env) is reported like one trained where it is evaluated:
    its summary, its headline row and `pushbench evaluate` say nothing."""
    pytest.importorskip("stable_baselines3")
    from pushbench.baselines import comparison
    from pushbench.baselines.policies import training_env_values
    from pushbench.scripts.results import CHECKPOINTS

    for name in ("sac_residual_v0.zip", "sac_residual_v0.json"):
        shutil.copy(CHECKPOINTS / name, tmp_path / name)
    policy = f"sac:{tmp_path / 'sac_residual_v0.zip'}"
    out = tmp_path / "run"
    assert main(["evaluate", "--policy", policy, "--suite", str(suite_file), "--out", str(out),
                 "--episodes", "1"]) == 0  # fmt: skip
    err = capsys.readouterr().err
    assert "warning" in err and "trained in pushbench/Walk-v0, evaluated in pushbench/" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["trained_env_id"] == "pushbench/Walk-v0" and summary["trained_env_mismatch"]
    assert "trained in pushbench/Walk-v0" in (out / "summary.md").read_text()
    rows = comparison.headline_rows([comparison.load_run(out)], baseline=None)
    assert rows[0]["policy"].endswith(" †")
    assert comparison.OTHER_ENV_LEGEND in comparison.headline_text(rows)
    # Trained in the version it is evaluated in, or not a checkpoint: no flag.
    record = json.loads((tmp_path / "sac_residual_v0.json").read_text())
    (tmp_path / "sac_residual_v0.json").write_text(
        json.dumps({**record, "env_id": "pushbench/Walk-v1"})
    )
    assert training_env_values(policy, ["pushbench/Walk-v1"]) == {
        "trained_env_id": "pushbench/Walk-v1", "trained_env_mismatch": False}  # fmt: skip
    assert training_env_values(policy, ["pushbench/Stand-v1", "pushbench/Walk-v2"])[
        "trained_env_mismatch"
    ]
    assert training_env_values("paper-reflex", ["pushbench/Walk-v1"]) == {
        "trained_env_id": None, "trained_env_mismatch": None}  # fmt: skip
    clean = comparison.headline_rows([comparison.load_run(out)], labels=["x"], baseline=None)
    assert clean[0]["policy"] == "x †"  # the run itself still says where it was trained


def test_version(capsys: Any) -> None:
    """If this fails, `pushbench --version` does not say which pushbench is installed."""
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"pushbench {pushbench.__version__}"


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_help_is_plain_text(command: str, capsys: Any) -> None:
    """If this fails, `pushbench COMMAND --help` shows reStructuredText markup (````x````,
    ``:func:``) or crashes."""
    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: pushbench") or text.startswith("usage: ")
    assert not REST_MARKUP.search(text), REST_MARKUP.search(text)


@pytest.mark.parametrize("command", ["reference", "demo"])
def test_every_option_of_the_quick_start_commands_is_explained(command: str) -> None:
    """If this fails, an option of the README's first commands has no help or no default
    in --help."""
    import importlib

    from pushbench.scripts import cli_support

    built: list[cli_support.ArgumentParser] = []
    real = cli_support.ArgumentParser.parse_args

    def capture(self: cli_support.ArgumentParser, *a: Any, **k: Any) -> Any:
        built.append(self)
        raise SystemExit(0)

    module = importlib.import_module(COMMANDS[command][0])
    cli_support.ArgumentParser.parse_args = capture  # type: ignore[method-assign]
    try:
        with pytest.raises(SystemExit):
            module.main([])
    finally:
        cli_support.ArgumentParser.parse_args = real  # type: ignore[method-assign]
    options = [a for a in built[0]._actions if a.option_strings and a.dest != "help"]
    assert options
    for action in options:
        assert action.help, action.option_strings
    text = built[0].format_help()
    assert text.count("(default:") == len(options)


def test_missing_extra_hint_fits_checkout_and_wheel(monkeypatch: pytest.MonkeyPatch) -> None:
    """If this fails, a user without the rl extra is told to `pip install 'pushbench[rl]'`
    from a checkout (which fetches another copy) or `pip install -e` from a wheel."""
    from pushbench.baselines import extras, policies
    from pushbench.baselines.policy_api import PolicyContext

    root = Path(pushbench.__file__).resolve().parent
    monkeypatch.chdir(root)
    assert extras.install_hint("rl") == "python -m pip install -e '.[rl]'"
    monkeypatch.chdir(root.parent)
    assert extras.install_hint("rl") == f"python -m pip install -e '{root}[rl]'"
    monkeypatch.setattr(extras, "checkout_root", lambda: None)
    assert extras.install_hint("rl") == "python -m pip install 'pushbench[rl]'"
    monkeypatch.setitem(__import__("sys").modules, "stable_baselines3", None)  # not installed
    policies._load_sb3.cache_clear()
    ckpt = root / "baselines" / "checkpoints" / "ppo_step_v0.zip"
    with pytest.raises(ValueError, match=re.escape("pip install 'pushbench[rl]'")):
        policies.make_policy(f"ppo:{ckpt}", PolicyContext({"roll": 1}, "step", (3,)))
    policies._load_sb3.cache_clear()


def test_readme_commands_run_in_order() -> None:
    """If this fails, a README `pushbench compare` reads a folder no command above it
    writes, or pairs runs of different suites or tracks (the new user's first compare
    fails or compares nothing comparable)."""
    import shlex

    readme = (Path(pushbench.__file__).resolve().parent / "README.md").read_text()
    written: dict[str, tuple[str, bool]] = {}
    compares = 0
    for line in readme.splitlines():
        if not line.startswith("pushbench "):
            continue
        words = shlex.split(line.split("#")[0])
        if words[1] == "evaluate":
            suite = words[words.index("--suite") + 1]
            written[words[words.index("--out") + 1]] = (suite, "--detection" in words)
        elif words[1] == "compare":
            compares += 1
            runs = words[2 : words.index("--out")]
            assert all(r in written for r in runs), (runs, sorted(written))
            assert len({written[r] for r in runs}) == 1, [written[r] for r in runs]
    assert compares >= 1


def test_results_block_uses_the_headline_table(
    suite_file: Path, tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """If this fails, `pushbench results` (cut here to a tiny suite, two policies and one
    bisection per direction) no longer writes the README block in the headline table's
    format, prints wider than a terminal, or Ctrl-C in it is not the one-line exit 130."""
    from pushbench.scripts import results

    monkeypatch.setattr(results, "RECOVERY_SUITE", str(suite_file))
    monkeypatch.setattr(results, "DETECTION_SUITES", (str(suite_file), str(suite_file)))
    monkeypatch.setattr(
        results, "RECOVERY_POLICIES", (("no reflex", "no-reflex"), ("paper", "paper-reflex"))
    )
    monkeypatch.setattr(results, "shipped_agents", lambda: [])
    monkeypatch.setattr(results, "learned_detector", lambda: None)
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{results.BEGIN}\nold\n{results.END}\n")
    out = tmp_path / "res"
    argv = ["results", "--out", str(out), "--readme", str(readme), "--bisect-samples", "1"]
    argv += ["--bisect-rel-tol", "0.5", "--workers", "1"]

    def interrupt(task: Any) -> Any:
        raise KeyboardInterrupt

    real = evaluation.run_episode
    monkeypatch.setattr(runner, "run_episode", interrupt)
    assert main(argv) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "interrupted: 0 of 3 episodes (and 0 of 8 bisections) saved" in err
    monkeypatch.setattr(runner, "run_episode", real)
    assert main(argv) == 0
    printed = capsys.readouterr().out
    table = printed[printed.index("policy") : printed.index("Significant")]
    assert max(len(line) for line in table.splitlines()) <= 110
    block = readme.read_text().split(results.BEGIN)[1].split(results.END)[0]
    assert "| policy | survival [95 % CI] | max impulse N·s [CI] | vs no reflex N·s [CI] |" in block
    assert "Significant max-impulse differences to no reflex" in block
    assert "| detector | falls detected [95 % CI] |" in block


def test_results_and_reference_take_a_users_policy_as_one_more_row(
    suite_file: Path, tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`results --policy` / `reference --policy`: a user's file policy runs beside the
    built-in rows (its own folder, its row in the table); a broken one stops first, exit 2."""
    from pushbench.scripts import reference, results

    user = tmp_path / "still.py"
    user.write_text(
        "import numpy as np\n"
        "class P:\n"
        "    def __init__(self, c): self.s = c.action_shape\n"
        "    def predict(self, o, state=None, episode_start=None, deterministic=True):\n"
        "        return np.zeros(self.s, np.float32), state\n"
        "def make(context): return P(context)\n"
    )
    name = f"{user}:make"
    monkeypatch.setattr(results, "RECOVERY_SUITE", str(suite_file))
    monkeypatch.setattr(results, "DETECTION_SUITES", (str(suite_file), str(suite_file)))
    monkeypatch.setattr(results, "RECOVERY_POLICIES", (("no reflex", "no-reflex"),))
    monkeypatch.setattr(results, "shipped_agents", lambda: [])
    monkeypatch.setattr(results, "learned_detector", lambda: None)
    common = ["--bisect-samples", "1", "--bisect-rel-tol", "0.5", "--workers", "1"]
    out = tmp_path / "res"
    assert main(["results", "--out", str(out), "--policy", name, *common]) == 0
    assert "still:make" in capsys.readouterr().out
    assert main(["results", "--out", str(out), "--policy", f"{user}:nope", *common]) == 2
    assert "has no 'nope'" in capsys.readouterr().err
    ref = tmp_path / "ref"
    argv = ["--out", str(ref), "--suite", str(suite_file), "--no-bisect", "--policy", name]
    assert reference.main([*argv, "--workers", "1", "--no-progress"]) == 0
    assert (ref / reference.run_folder_name(name) / "summary.json").is_file()
