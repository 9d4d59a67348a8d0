"""Users' own policies (baselines/user_policies.py) through the benchmark's real paths: a file,
a module and an installed entry point, each evaluated in spawned worker processes, pinned to
their source, and refused with one line naming what is wrong."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from pushbench.baselines import user_policies
from pushbench.baselines.evaluation import evaluate
from pushbench.baselines.evaluation.store import policy_file_hash
from pushbench.baselines.policies import check_policy_name, make_policy, policy_env_kwargs
from pushbench.baselines.policy_api import PolicyContext
from pushbench.scripts import evaluate as evaluate_cli
from pushbench.scripts import list_policies
from pushbench.tests.test_evaluation import write_suite

# A user's policy that behaves like no-reflex except it counts its calls (so the test can
# tell it ran) and asks for nothing. ZERO_SHAPE lets a test break its action's shape.
POLICY_SRC = """
import numpy as np
from pushbench.baselines.user_policies import policy_factory

class Still:
    def __init__(self, context, scale):
        self.shape, self.scale = context.action_shape, scale
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(self.shape, dtype=np.float32) * self.scale, state

@policy_factory(description="stands still (a test policy)")
def make(context, scale=1.0):
    return Still(context, scale)

def wrong_shape(context):
    class Bad:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.zeros(7, dtype=np.float32), state
    return Bad()

def no_predict(context):
    return object()

@policy_factory(env_kwargs={"step_executor": "lunge"})
def lunger(context):
    assert context.step_executor == "lunge"
    return Still(context, 1.0)
"""


@pytest.fixture
def policy_file(tmp_path: Path) -> Path:
    path = tmp_path / "my_policy.py"
    path.write_text(POLICY_SRC, encoding="utf-8")
    return path


@pytest.fixture
def context() -> PolicyContext:
    import gymnasium as gym

    env = gym.make("pushbench/Stand-v1")
    ctx = PolicyContext.from_env(env)
    env.close()
    return ctx


def _summary_records(out: Path) -> list[dict]:
    return [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]


def test_a_file_policy_runs_in_two_workers_and_equals_no_reflex(
    tmp_path: Path, policy_file: Path
) -> None:
    """A policy from a file is evaluated by spawned workers like a built-in; standing still,
    it must give no-reflex's episodes exactly (else the user path changes the protocol)."""
    suite = write_suite(tmp_path)
    name = f"{policy_file}:make(scale=2.0)"
    mine = evaluate(name, suite, tmp_path / "mine", workers=2, progress=False)
    ref = evaluate("no-reflex", suite, tmp_path / "ref", workers=1, progress=False)
    assert mine["episodes"] == ref["episodes"] == 3
    a, b = _summary_records(tmp_path / "mine"), _summary_records(tmp_path / "ref")
    keep = ("id", "fell", "fall_time", "steps", "effort", "final_motion", "disturbances")
    assert [{k: r.get(k) for k in keep} for r in sorted(a, key=lambda r: r["id"])] == [
        {k: r.get(k) for k in keep} for r in sorted(b, key=lambda r: r["id"])
    ]
    assert {r["policy"] for r in a} == {name}
    assert {r["policy_sha256"] for r in a} == {policy_file_hash(name)}
    assert policy_file_hash(name).startswith("sha256:")


def test_a_changed_policy_file_is_refused_in_its_old_folder(
    tmp_path: Path, policy_file: Path
) -> None:
    """Results are pinned to the file that ran: an edited file is another policy."""
    suite = write_suite(tmp_path)
    name = f"{policy_file}:make"
    evaluate(name, suite, tmp_path / "run", episodes=1, progress=False)
    policy_file.write_text(POLICY_SRC + "\n# edited\n", encoding="utf-8")
    with pytest.raises(ValueError, match="policy_sha256"):
        evaluate(name, suite, tmp_path / "run", episodes=2, progress=False)


def test_a_module_policy_reaches_spawned_workers(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """package.module:factory imports in the workers too (they inherit PYTHONPATH)."""
    pkg = tmp_path / "site" / "userpkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "reflexes.py").write_text(POLICY_SRC)
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path / "site"))
    suite = write_suite(tmp_path)
    summary = evaluate("userpkg.reflexes:make", suite, tmp_path / "out", workers=2, progress=False)
    assert summary["episodes"] == 3
    assert policy_file_hash("userpkg.reflexes:make").startswith("sha256:")


def _install_entry_point(site: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A minimal installed distribution (dist-info with entry_points.txt) on the path, as
    pip leaves one: importlib.metadata finds it the same way."""
    pkg = site / "userplug"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(POLICY_SRC)
    info = site / "userplug-1.2.3.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: userplug\nVersion: 1.2.3\n")
    (info / "entry_points.txt").write_text("[pushbench.policies]\nstill = userplug:make\n")
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.setenv("PYTHONPATH", str(site))
    user_policies._entry_points.cache_clear()


def test_an_entry_point_policy_is_listed_named_and_pinned_to_its_release(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """An installed package's policy appears in ``pushbench policies``, evaluates by its name
    in two workers, and its results carry the distribution's name and version."""
    _install_entry_point(tmp_path / "site", monkeypatch)
    try:
        assert list_policies.main([]) == 0
        assert (
            "| still | pushbench.policies: userplug:make | stands still" in capsys.readouterr().out
        )
        summary = evaluate(
            "still", write_suite(tmp_path), tmp_path / "o", workers=2, progress=False
        )
        assert summary["episodes"] == 3
        assert policy_file_hash("still").startswith("userplug==1.2.3 sha256:")
    finally:
        monkeypatch.undo()
        user_policies._entry_points.cache_clear()
    with pytest.raises(ValueError, match="unknown policy 'still'"):
        check_policy_name("still")


def test_factory_arguments_are_literals(policy_file: Path, context: PolicyContext) -> None:
    """The arguments in a name reach the factory; anything but a keyword literal is refused
    (a name is data in a results file, never code that runs)."""
    policy = make_policy(f"{policy_file}:make(scale=3.0)", context)
    assert policy._inner.scale == 3.0
    for bad in ("make(1.0)", "make(scale=__import__('os'))", "make(**{'a': 1})", "make(scale="):
        with pytest.raises(ValueError, match=r"policy .*argument"):
            check_policy_name(f"{policy_file}:{bad}")


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("missing.py:make", "file 'missing.py' does not exist"),
        ("{file}:nothing", "has no 'nothing'"),
        ("no_such_pkg_xyz.mod:make", "importing module no_such_pkg_xyz.mod failed"),
        ("{broken}:make", "importing .*broken.py failed: ZeroDivisionError"),
    ],
)
def test_a_policy_that_cannot_be_loaded_is_one_clear_line(
    tmp_path: Path, policy_file: Path, target: str, message: str
) -> None:
    broken = tmp_path / "broken.py"
    broken.write_text("1 / 0\n")
    name = target.format(file=policy_file, broken=broken)
    with pytest.raises(ValueError, match=message) as err:
        check_policy_name(name)
    assert "\n" not in str(err.value)


def test_a_bad_policy_object_or_action_is_refused(
    policy_file: Path, context: PolicyContext
) -> None:
    """No predict, or an action of another shape: a ValueError naming the policy, not a
    silent broadcast into the env."""
    with pytest.raises(ValueError, match="no predict"):
        make_policy(f"{policy_file}:no_predict", context)
    policy = make_policy(f"{policy_file}:wrong_shape", context)
    with pytest.raises(ValueError, match=r"action of shape \(7,\), the env takes \(3,\)"):
        policy.predict(np.zeros(10, dtype=np.float32))


def test_the_cli_exits_2_on_a_bad_user_policy(
    tmp_path: Path, policy_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Both the load error and the probe's action check reach the user as exit 2 + a line."""
    suite = write_suite(tmp_path)
    for name, message in (
        (f"{policy_file}:nothing", "has no 'nothing'"),
        (f"{policy_file}:wrong_shape", "action of shape"),
    ):
        code = evaluate_cli.main(
            ["--policy", name, "--suite", str(suite), "--out", str(tmp_path / "x"), "--no-progress"]
        )
        assert code == 2
        assert message in capsys.readouterr().err


def test_a_policy_asks_for_env_kwargs(tmp_path: Path, policy_file: Path) -> None:
    """policy_factory(env_kwargs=...) is added to every episode's env, as paper-lunge's are;
    a contradicting setting is refused, not overridden."""
    name = f"{policy_file}:lunger"
    assert policy_env_kwargs(name, {}) == {"step_executor": "lunge"}
    with pytest.raises(ValueError, match="needs env kwarg step_executor='lunge'"):
        policy_env_kwargs(name, {"step_executor": "capture"})
    summary = evaluate(name, write_suite(tmp_path), tmp_path / "o", episodes=1, progress=False)
    assert summary["episodes"] == 1


def test_the_example_reflex_is_a_user_policy(context: PolicyContext) -> None:
    """examples/capture_point_reflex.py (the README's worked example) loads and acts."""
    example = Path(__file__).resolve().parents[1] / "examples" / "capture_point_reflex.py"
    if not example.is_file():  # an installed wheel has no examples/
        pytest.skip("examples/ is part of the source checkout")
    policy = make_policy(f"{example}:make(trigger=0.1)", context)
    action, _ = policy.predict(np.zeros(sum(context.observation_structure.values())))
    assert action.shape == context.action_shape
    assert str(example.parent) not in sys.path  # loaded from its file, sys.path untouched


def test_the_example_reflex_evaluates_in_two_workers(tmp_path: Path) -> None:
    """The README's worked example through the real path: a file policy in spawned workers."""
    example = Path(__file__).resolve().parents[1] / "examples" / "capture_point_reflex.py"
    if not example.is_file():
        pytest.skip("examples/ is part of the source checkout")
    summary = evaluate(f"{example}:make", write_suite(tmp_path), tmp_path / "o", workers=2,
                       progress=False)  # fmt: skip
    assert summary["episodes"] == 3
