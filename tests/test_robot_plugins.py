"""Robots from installed packages (entry-point group ``pushbench.robots``) and Robot objects
given to the env directly: they must reach worker processes and the policies, or a team's own
robot works in ``gym.make`` and fails in ``evaluate --workers 2`` and in ``paper-reflex``."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from pushbench.baselines.evaluation import evaluate
from pushbench.baselines.policies import make_policy
from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs import robots
from pushbench.envs.robots import get_robot, robot_names
from pushbench.tests.test_evaluation import write_suite

# A plugin robot: the kid-size entry under another name (its own spec name), as a package
# would ship it (module with ROBOT).
PLUGIN_SRC = """
import dataclasses
from pushbench.envs.robots.kidsize import ROBOT as KID

ROBOT = dataclasses.replace(
    KID, spec=dataclasses.replace(KID.spec, name="kidclone"), seed_block=7
)
"""


def _install(site: Path, monkeypatch: pytest.MonkeyPatch, value: str = "kidclone_robot") -> None:
    site.mkdir(parents=True, exist_ok=True)
    (site / "kidclone_robot.py").write_text(PLUGIN_SRC)
    info = site / "kidclone_robot-0.1.dist-info"
    info.mkdir(exist_ok=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: kidclone-robot\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[pushbench.robots]\nkidclone = {value}\n")
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.setenv("PYTHONPATH", str(site))  # spawned workers read the same entry point
    robots._plugin_robots.cache_clear()


@pytest.fixture
def plugin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    _install(tmp_path / "site", monkeypatch)
    yield
    monkeypatch.undo()
    robots._plugin_robots.cache_clear()


def _robot_suite(folder: Path, robot: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = write_suite(folder)
    data = json.loads(path.read_text())
    data["robot"] = robot
    path.write_text(json.dumps(data))
    return path


def test_a_plugin_robot_is_registered_everywhere(plugin: None, tmp_path: Path) -> None:
    """Its name is among the robots (so every --robot choice offers it), gym.make builds it,
    and the paper reflex evaluates on it in two spawned workers."""
    assert "kidclone" in robot_names()
    assert get_robot("kidclone").spec.name == "kidclone"
    env = gym.make("pushbench/Stand-v1", robot="kidclone")
    assert env.unwrapped.robot == "kidclone"
    env.close()
    suite = _robot_suite(tmp_path, "kidclone")
    summary = evaluate("paper-reflex", suite, tmp_path / "out", workers=2, progress=False)
    assert summary["episodes"] == 3
    assert summary["env_kwargs"] == {"robot": "kidclone"}


def test_a_plugin_robot_runs_the_same_episodes_as_the_robot_it_copies(
    plugin: None, tmp_path: Path
) -> None:
    """The plugin is the kid-size robot renamed: its episodes must be the kid-size ones (the
    entry point hands over the robot itself, nothing is rebuilt or defaulted on the way)."""
    a = evaluate(
        "paper-reflex", _robot_suite(tmp_path / "a", "kidclone"), tmp_path / "ra", progress=False
    )
    b = evaluate("paper-reflex", write_suite(tmp_path), tmp_path / "rb", progress=False)
    assert a["survival_rate"] == b["survival_rate"]
    ra = [json.loads(x) for x in (tmp_path / "ra" / "episodes.jsonl").read_text().splitlines()]
    rb = [json.loads(x) for x in (tmp_path / "rb" / "episodes.jsonl").read_text().splitlines()]
    key = lambda r: (r["index"], r["fell"], r["fall_time"], r["steps"], r["effort"])  # noqa: E731
    assert sorted(map(key, ra)) == sorted(map(key, rb))


def test_a_broken_plugin_is_one_clear_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _install(tmp_path / "site", monkeypatch, value="no_such_module_xyz")
    try:
        with pytest.raises(ValueError, match="robot 'kidclone': loading entry point") as err:
            get_robot("kidclone")
        assert "\n" not in str(err.value)
    finally:
        monkeypatch.undo()
        robots._plugin_robots.cache_clear()


def test_an_unregistered_robot_object_reaches_the_policy() -> None:
    """gym.make(robot=<Robot>) of a robot no registry knows: the reflex takes its parameters
    from the entry the env hands over (PolicyContext.robot_entry), not from a name lookup."""
    kid = get_robot("kidsize")
    custom = dataclasses.replace(
        kid, spec=dataclasses.replace(kid.spec, name="nowhere"), reflex={"min_step": 0.031}
    )
    env = gym.make("pushbench/Walk-v1", robot=custom, disturbances="none")
    ctx = PolicyContext.from_env(env)
    assert ctx.robot == "nowhere" and ctx.robot_entry is custom
    policy = make_policy("paper-reflex", ctx)
    assert policy.params.min_step == 0.031
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        action, _ = policy.predict(obs)
        obs, *_ = env.step(action)
    assert np.all(np.isfinite(obs))
    env.close()


def test_make_suites_writes_a_plugin_robots_suites_into_the_users_folder(
    plugin: None, tmp_path: Path
) -> None:
    """``pushbench make-suites --robot NAME --out DIR``: its four suites and a manifest of
    their content hashes in the user's folder (no project test to edit); --check holds the
    folder to both, and the suites evaluate by path."""
    from pushbench.scripts import make_suites

    out = tmp_path / "suites"
    assert make_suites.main(["--robot", "kidclone", "--out", str(out)]) == 0
    files = sorted(p.name for p in out.glob("*.json"))
    assert files == [
        "kidclone-stand-push-v0.json",
        "kidclone-train-push-v0.json",
        "kidclone-train-undisturbed-v0.json",
        "kidclone-walk-push-v0.json",
    ]
    assert len((out / make_suites.MANIFEST).read_text().splitlines()) == 4
    assert make_suites.main(["--robot", "kidclone", "--out", str(out), "--check"]) == 0
    summary = evaluate(
        "no-reflex", out / "kidclone-walk-push-v0.json", tmp_path / "o", episodes=1,
        progress=False,
    )  # fmt: skip
    assert summary["env_kwargs"] == {"robot": "kidclone"}
    # A changed file is caught by the generator and by the manifest.
    path = out / "kidclone-stand-push-v0.json"
    path.write_text(path.read_text().replace('"seed": ', '"seed": 1', 1))
    assert make_suites.main(["--robot", "kidclone", "--out", str(out), "--check"]) == 1


def test_the_example_plugin_package_builds_its_robot_and_reflex(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """examples/plugin (the README's plugin): its robot module builds the scaled MJCF and a
    Robot entry at import, and its reflex drives that robot in an env made from the entry."""
    root = Path(__file__).resolve().parents[1] / "examples" / "plugin"
    if not root.is_dir():
        pytest.skip("examples/ is part of the source checkout")
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # its model folder
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    import importlib

    robot_mod = importlib.import_module("pushbench_example_plugin.robot")
    reflex_mod = importlib.import_module("pushbench_example_plugin.reflex")
    robot = robot_mod.ROBOT
    assert robot.name == "kidlarge" and Path(robot.spec.scene_xml).is_file()
    assert robot.walk_command[0] == pytest.approx(0.1 * 1.2**0.5)
    env = gym.make("pushbench/Walk-v1", robot=robot, disturbances="none")
    policy = reflex_mod.make(PolicyContext.from_env(env))
    obs, _ = env.reset(seed=1)
    for _ in range(300):
        action, _ = policy.predict(obs)
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated
    env.close()
