"""Training smoke tests: each algorithm trains a few hundred steps into a temporary run
folder with the zoo layout, and the result runs through the benchmark runner. They check
that the pipeline works end to end, not that anything is learnt."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

import yaml

from pushbench.baselines import training
from pushbench.baselines.evaluation import evaluate
from pushbench.baselines.policies import make_policy
from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs.registration import ENV_SPECS
from pushbench.scripts import plot_learning_curve
from pushbench.scripts import train as train_cli

ENV = "pushbench/Walk-v0"


def _tiny_suite(tmp: Path) -> Path:
    """2 episodes of 1 s in envs/suites.py's format: one pushed, one undisturbed."""
    push = {
        "type": "push", "force": 20.0, "duration": 0.1, "direction_deg": 0.0,
        "start_time": 0.3, "start_phase": None, "height": 0.05,
    }  # fmt: skip
    suite = {
        "name": "tiny-train-v0",
        "version": 0,
        "track": "both",
        "split": "eval",
        "description": "two 1 s walking episodes for the training smoke tests",
        "episode_duration_s": 1.0,
        "episodes": [
            {"id": "tiny-train-v0/0", "motion": "walk", "command": [0.1, 0.0, 0.0],
             "kick_leg": None, "seed": 11, "disturbances": [push], "tags": {}},
            {"id": "tiny-train-v0/1", "motion": "walk", "command": [0.1, 0.0, 0.0],
             "kick_leg": None, "seed": 12, "disturbances": [], "tags": {}},
        ],
    }  # fmt: skip
    path = tmp / "tiny-train-v0.json"
    path.write_text(json.dumps(suite), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory: pytest.TempPathFactory) -> training.TrainResult:
    """PPO, step mode, two envs (SubprocVecEnv), 256 steps with eval and checkpoints."""
    logs = tmp_path_factory.mktemp("logs")
    return training.train(
        "ppo",
        ENV,
        env_kwargs={"action_mode": "step"},
        seed=3,
        timesteps=256,
        n_envs=2,
        log_dir=logs,
        eval_freq=128,
        n_eval_episodes=1,
        save_freq=128,
        progress=False,
        hyperparams={"n_steps": 64, "batch_size": 64, "n_epochs": 1},
    )


def test_ppo_run_folder_layout(ppo_run: training.TrainResult) -> None:
    run = ppo_run.run_dir
    assert run.name == "pushbench-Walk-v0_1" and run.parent.name == "ppo"
    for name in ("config.yml", "model.zip", "best_model.zip", "evaluations.npz", "progress.csv"):
        assert (run / name).is_file(), name
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == [
        "rl_model_128_steps.zip",
        "rl_model_256_steps.zip",
    ]
    assert sorted(p.name for p in (run / "monitor").iterdir()) == [
        "0.monitor.csv",
        "1.monitor.csv",
    ]
    if training.tensorboard_available():
        assert list(run.glob("events.out.tfevents.*"))
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["algo"] == "ppo" and cfg["env_id"] == ENV and cfg["seed"] == 3
    assert cfg["env_kwargs"] == {"action_mode": "step", "obs_mode": "minimal"}
    assert cfg["vec_env"] == "SubprocVecEnv" and cfg["n_envs"] == 2
    assert cfg["hyperparams"]["n_steps"] == 64 and cfg["timesteps_done"] == 256
    assert cfg["seeds"]["eval_env"] >= 1_000_000
    assert {"stable_baselines3", "torch", "gymnasium", "mujoco"} <= set(cfg["versions"])
    assert cfg["command"].startswith("pushbench train --algo ppo --env pushbench/Walk-v0")
    z = np.load(run / "evaluations.npz")
    assert list(z["timesteps"]) == [128, 256]


def test_ppo_model_runs_through_the_benchmark_runner(
    ppo_run: training.TrainResult, tmp_path: Path
) -> None:
    summary = evaluate(
        f"ppo:{ppo_run.model_path}", _tiny_suite(tmp_path), tmp_path / "out", progress=False
    )
    assert summary.episodes == 2 and summary["complete"]
    assert (tmp_path / "out" / "episodes.jsonl").is_file()


def test_learning_curve_plot(ppo_run: training.TrainResult, tmp_path: Path) -> None:
    out = tmp_path / "curve.png"
    assert plot_learning_curve.main([str(ppo_run.run_dir), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plot_learning_curve.main([str(tmp_path / "none"), "--out", str(out)]) == 2


def test_sac_joint_residual_trains_and_evaluates(tmp_path: Path) -> None:
    kwargs = {"action_mode": "joint_residual", "obs_mode": "proprio"}
    res = training.train(
        "sac",
        ENV,
        env_kwargs=kwargs,
        timesteps=120,
        log_dir=tmp_path / "logs",
        eval_freq=100,
        n_eval_episodes=1,
        save_freq=100,
        progress=False,
        hyperparams={
            "buffer_size": 200,
            "learning_starts": 50,
            "batch_size": 16,
            "policy_kwargs": {"net_arch": [16, 16]},
        },
    )
    assert res.run_dir.name == "pushbench-Walk-v0_1"
    for name in ("config.yml", "model.zip", "best_model.zip", "checkpoints/rl_model_100_steps.zip"):
        assert (res.run_dir / name).is_file(), name
    assert res.vecnormalize_path is None
    summary = evaluate(
        f"sac:{res.model_path}", _tiny_suite(tmp_path), tmp_path / "out", progress=False,
        env_kwargs=kwargs,
    )  # fmt: skip
    assert summary.episodes == 2


def test_td3_trains_and_loads(tmp_path: Path) -> None:
    from stable_baselines3 import TD3

    res = training.train(
        "td3",
        ENV,
        timesteps=100,
        log_dir=tmp_path,
        eval_freq=0,
        save_freq=50,
        progress=False,
        hyperparams={"buffer_size": 100, "learning_starts": 20, "batch_size": 8,
                     "policy_kwargs": {"net_arch": [8]}},
    )  # fmt: skip
    assert res.best_model_path is None and (res.run_dir / "checkpoints").is_dir()
    model = TD3.load(res.model_path, device="cpu")
    assert model.action_space.shape == (20,)  # td3.yml: joint_residual on Walk-v0


def test_vecnormalize_statistics_are_saved(tmp_path: Path) -> None:
    res = training.train(
        "ppo", ENV, timesteps=64, n_envs=1, log_dir=tmp_path, eval_freq=64, n_eval_episodes=1,
        save_freq=64, progress=False,
        hyperparams={"normalize": {"norm_reward": False}, "n_steps": 64, "batch_size": 32,
                     "n_epochs": 1},
    )  # fmt: skip
    assert res.vecnormalize_path == res.run_dir / "vecnormalize.pkl"
    assert res.vecnormalize_path.is_file()
    assert (res.run_dir / "checkpoints" / "rl_model_vecnormalize_64_steps.pkl").is_file()


def test_corrupt_or_missing_checkpoint_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "corrupt_model.zip"
    bad.write_bytes(b"PK\x03\x04 definitely not a model")
    ctx = PolicyContext({"roll": 1, "pitch": 1}, "step", (3,))
    with pytest.raises(ValueError, match=r"corrupt_model\.zip"):
        make_policy(f"ppo:{bad}", ctx)
    with pytest.raises(ValueError, match=r"missing_model\.zip"):
        make_policy(f"sac:{tmp_path / 'missing_model.zip'}", ctx)
    with pytest.raises(ValueError, match=r"corrupt_model\.zip"):
        evaluate(f"ppo:{bad}", _tiny_suite(tmp_path), tmp_path / "out", progress=False)


# ----------------------------------------------------------------------------- config & CLI
def test_parse_values_like_the_user_typed_them() -> None:
    assert training.parse_key_values(
        ["action_mode=joint_residual", "obs_mode=proprio", "fall_penalty=5", "command=(0.2,0,0)",
         "upright_weight=1e-3", "disturbances=none"]
    ) == {"action_mode": "joint_residual", "obs_mode": "proprio", "fall_penalty": 5,
          "command": (0.2, 0, 0), "upright_weight": 1e-3, "disturbances": "none"}  # fmt: skip
    for bad in (["novalue"], ["=3"], ["a=1", "a=2"], ["1x=2"]):
        with pytest.raises(ValueError, match="--env-kwargs"):
            training.parse_key_values(bad)
    for v in ("joint_residual", (0.2, 0.0, 0.0), 5, 1e-3, "none", True):
        assert training.parse_value(training.format_value(v)) == v


def test_next_run_dir_numbers_per_env(tmp_path: Path) -> None:
    a = training.next_run_dir(tmp_path, "ppo", ENV)
    b = training.next_run_dir(tmp_path, "ppo", ENV)
    c = training.next_run_dir(tmp_path, "ppo", "pushbench/Stand-v0")
    assert (a.name, b.name, c.name) == (
        "pushbench-Walk-v0_1",
        "pushbench-Walk-v0_2",
        "pushbench-Stand-v0_1",
    )


@pytest.mark.parametrize("algo", training.ALGOS)
def test_packaged_hyperparams_are_valid_for_every_env(algo: str) -> None:
    for env_id in ENV_SPECS:
        hyper = training.load_hyperparams(algo, env_id)
        assert hyper["policy"] == "MlpPolicy"
        training.algorithm_kwargs(algo, hyper, n_actions=3)  # raises on an unknown key
        assert set(hyper["env_kwargs"]) <= {"action_mode", "obs_mode"}


def test_bad_arguments_fail_naming_the_value(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    def run(*args: str) -> str:
        assert train_cli.main([*args, "--log-dir", str(tmp_path), "--no-progress"]) == 2
        return capsys.readouterr().err

    assert "'a2c'" in run("--algo", "a2c")
    assert "'pushbench/Run-v0'" in run("--algo", "ppo", "--env", "pushbench/Run-v0")
    assert "'oops'" in run("--algo", "ppo", "--env-kwargs", "oops")
    assert "'walk'" in run("--algo", "ppo", "--env-kwargs", "action_mode=walk")
    assert "bogus" in run("--algo", "ppo", "--env-kwargs", "bogus=1")
    assert "-5" in run("--algo", "ppo", "--timesteps", "-5")
    assert "'warp_speed'" in run("--algo", "ppo", "--hyperparams", "warp_speed=9")
    assert not list(tmp_path.rglob("config.yml"))  # nothing was started
