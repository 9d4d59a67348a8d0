"""The cloned reference a raw step agent trains from (``pushbench clone-reference``)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.signal import lfilter

# Looked up, not imported: importing rl_zoo3 patches gymnasium's TimeLimit for the whole
# test process (the later tests' episodes would carry its info keys).
if importlib.util.find_spec("stable_baselines3") is None:
    pytest.skip("stable-baselines3 is not installed (the rl extra)", allow_module_level=True)

from pushbench.baselines.policies import make_policy
from pushbench.baselines.policy_api import PolicyContext
from pushbench.baselines.reference_cloning import (
    NO_STEP,
    CloneSettings,
    clone_start,
    discounted_returns,
    make_training_env,
    record_reference,
    write_start,
)
from pushbench.baselines.zoo import conf_file, find_vecnormalize

ENV_ID = "pushbench/Walk-v1"


@pytest.fixture(scope="module")
def hyper() -> dict:
    return yaml.safe_load(Path(conf_file("ppo")).read_text())[ENV_ID]


@pytest.fixture(scope="module")
def recorded(hyper: dict):
    env = make_training_env(ENV_ID, hyper)
    return env, record_reference(env, 2500, seed=7)


def test_discounted_returns_match_an_iir_filter_per_episode() -> None:
    """The value targets: sum_k gamma^k r_(t+k) to the episode's end, which is the reversed
    IIR filter 1 / (1 - gamma z^-1) on each episode alone; a return leaking across an episode
    end (or a wrong power of gamma) would make the critic's start wrong."""
    rng = np.random.default_rng(0)
    rewards = rng.normal(size=40)
    ends = np.zeros(40, dtype=bool)
    ends[[12, 29, 39]] = True
    got = discounted_returns(rewards, ends, 0.9)
    start = 0
    for stop in (13, 30, 40):
        seg = rewards[start:stop]
        want = lfilter([1.0], [1.0, -0.9], seg[::-1])[::-1]
        np.testing.assert_allclose(got[start:stop], want, rtol=1e-12)
        start = stop


def test_the_recording_is_the_reflex_s_own_decisions(hyper: dict, recorded) -> None:
    """Replaying the recorded observations through a fresh paper reflex gives back every
    recorded trigger (+1 exactly where the reflex requests a step) and its proposed step:
    a clone fitted to anything else would not start at the reference."""
    env, rollouts = recorded
    assert rollouts.obs.shape == (2500, env.observation_space.shape[0])
    assert set(np.unique(rollouts.actions[:, 0])) <= {1.0, NO_STEP}
    assert (rollouts.actions[:, 0] > 0).any(), "the boundary pushes must make it step"
    context = PolicyContext.from_env(env)
    reflex = make_policy("paper-reflex", context)
    ends = np.flatnonzero(rollouts.episode_end)
    first_end = int(ends[0]) if len(ends) else len(rollouts.obs) - 1
    for k in range(first_end + 1):  # the first episode: one reflex state from its reset
        action, _ = reflex.predict(rollouts.obs[k])
        assert (float(action[0]) > 0.0) == (rollouts.actions[k, 0] > 0.0), k
        dx, dy = reflex.proposed_step
        m = context.max_step_offset
        np.testing.assert_allclose(
            rollouts.actions[k, 1:], np.clip([dx / m, dy / m], -1, 1), rtol=1e-6, atol=1e-7
        )


def test_the_clone_agrees_with_the_reference_and_loads_where_the_zoo_looks(
    hyper: dict, recorded, tmp_path: Path
) -> None:
    """Fitted, the policy's mean trigger has the reference's sign on held-out periods (an
    unfitted one sits at 0 and agrees on about half); the start is where rl-baselines3-zoo's
    ``-i`` and the ``ppo:PATH`` loader look for it and its statistics."""
    from stable_baselines3 import PPO

    env, rollouts = recorded
    model, venv, figures = clone_start(rollouts, env, hyper, CloneSettings(epochs=30, seed=1))
    assert figures["holdout_agreement"] >= 0.9, figures
    assert figures["holdout_steps_kept"] >= 0.8, figures
    np.testing.assert_allclose(venv.obs_rms.mean, rollouts.obs.mean(axis=0), rtol=1e-6)
    path = write_start(model, venv, ENV_ID, tmp_path / "start")
    assert (tmp_path / "start" / "pushbench-Walk-v1" / "vecnormalize.pkl").is_file()
    assert find_vecnormalize(path) is not None
    loaded = PPO.load(path, device="cpu")
    x = venv.normalize_obs(rollouts.obs[:50])
    np.testing.assert_array_equal(
        loaded.predict(x, deterministic=True)[0], model.predict(x, deterministic=True)[0]
    )


def test_bad_clone_settings_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"CloneSettings\.epochs must be an int >= 1, got 0"):
        CloneSettings(epochs=0)
    with pytest.raises(ValueError, match=r"CloneSettings.holdout must be in \(0, 1\), got 1.0"):
        CloneSettings(holdout=1.0)


def test_cloning_leaves_the_zoo_unimported() -> None:
    """make_training_env and the fixed evaluation's wrapper chain (zoo_runs.eval_wrapper)
    build the zoo's wrappers themselves: importing rl_zoo3 would patch gymnasium's TimeLimit
    for every later env of the process (a test run in another order saw the -v1 digests
    change)."""
    code = (
        "import sys, yaml; import gymnasium as gym; from pathlib import Path\n"
        "from pushbench.baselines.zoo import conf_file\n"
        "from pushbench.baselines.reference_cloning import make_training_env\n"
        "from pushbench.baselines.zoo_runs import eval_wrapper\n"
        f"hyper = yaml.safe_load(Path(conf_file('residual-reflex')).read_text())[{ENV_ID!r}]\n"
        "make_training_env(" + repr(ENV_ID) + ", hyper).reset(seed=0)\n"
        "eval_wrapper(hyper['env_wrapper'])(gym.make(" + repr(ENV_ID) + ")).reset(seed=0)\n"
        "assert 'rl_zoo3' not in sys.modules, 'rl_zoo3 was imported'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.fixture(scope="module")
def joint_hyper() -> dict:
    return yaml.safe_load(Path(conf_file("ppo-joint")).read_text())[ENV_ID]


def test_a_joint_clone_is_the_reflex_s_own_offsets_fitted(joint_hyper: dict) -> None:
    """In joint_residual mode the recording is the paper reflex's joint offsets (its own
    stepping, residual_lunge), zero exactly where it does not step, and a fresh reflex fed
    the recorded observations writes them again; fitted, the clone's offsets on held-out
    stepping periods are closer to the reference's than PPO's own start (offsets near 0,
    i.e. no reflex), and near 0 where the reference does not step. If this fails, the joint
    agent starts at something other than the reference."""
    env = make_training_env(ENV_ID, joint_hyper)
    rollouts = record_reference(env, 3000, seed=7)
    n_joints = env.action_space.shape[0]
    assert rollouts.action_mode == "joint_residual"
    assert rollouts.actions.shape == (3000, n_joints)
    assert np.abs(rollouts.actions).max() <= 1.0
    assert rollouts.stepping.any() and not rollouts.stepping.all(), "boundary pushes must step"
    # the first episode again, its reflex's engines at that episode's command (TrainingMix)
    env.reset(seed=7)
    reflex = make_policy("paper-reflex", PolicyContext.from_env(env))
    ends = np.flatnonzero(rollouts.episode_end)
    first_end = int(ends[0]) if len(ends) else len(rollouts.obs) - 1
    for k in range(first_end + 1):
        action, _ = reflex.predict(rollouts.obs[k])
        np.testing.assert_allclose(np.clip(action, -1, 1), rollouts.actions[k], atol=1e-6)
    _, _, figures = clone_start(rollouts, env, joint_hyper, CloneSettings(epochs=30))
    steps = rollouts.stepping
    zero_start_rmse = float(np.sqrt(np.mean(rollouts.actions[steps] ** 2)))
    assert figures["holdout_stepping_rmse"] < 0.7 * zero_start_rmse, (figures, zero_start_rmse)
    assert figures["holdout_quiet_rmse"] < 0.1, figures


def test_clone_reference_command_errors_name_the_argument(tmp_path: Path, capsys) -> None:
    from pushbench.scripts import clone_reference

    assert clone_reference.main(["--out", str(tmp_path), "--periods", "0"]) == 2
    assert "--periods must be >= 1, got 0" in capsys.readouterr().err
    conf = tmp_path / "c.yml"
    conf.write_text("pushbench/Stand-v1: {policy: MlpPolicy}\n")
    args = ["--out", str(tmp_path), "--conf-file", str(conf), "--periods", "5"]
    assert clone_reference.main(args) == 2
    assert "has no entry for --env 'pushbench/Walk-v1'" in capsys.readouterr().err


def test_train_start_reference_adds_the_start_to_the_zoo_command(tmp_path: Path, capsys) -> None:
    from pushbench.scripts import train

    argv = ["--algo", "ppo", "--start", "reference", "--log-dir", str(tmp_path), "--dry-run"]
    assert train.main(argv) == 0
    out = capsys.readouterr().out
    assert f"-i {tmp_path}/starts/pushbench-Walk-v1_s0/start.zip" in out
    assert train.main(["--algo", "td3", "--start", "reference", "--dry-run"]) == 2
    assert "--algo ppo or ppo-joint, got 'td3'" in capsys.readouterr().err
    joint = ["--algo", "ppo-joint", "--start", "reference", "--log-dir", str(tmp_path / "j")]
    assert train.main([*joint, "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "ppo_joint.yml" in out and f"-i {tmp_path}/j/starts/pushbench-Walk-v1_s0" in out
