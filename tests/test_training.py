"""Training smoke tests through rl-baselines3-zoo: each algorithm trains a few hundred steps
with the packaged hyperparameter files (as a zoo user runs it), and the result runs through
the benchmark runner with its VecNormalize statistics. They check that the pipeline works
end to end, not that anything is learnt."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

# Not imported here: importing rl_zoo3 patches gymnasium's TimeLimit for the whole test
# process (the zoo runs in subprocesses).
if importlib.util.find_spec("rl_zoo3") is None:
    pytest.skip("rl_zoo3 is not installed (the rl extra)", allow_module_level=True)

from pushbench.baselines import zoo
from pushbench.baselines.evaluation import evaluate
from pushbench.baselines.policies import make_policy
from pushbench.baselines.policy_api import PolicyContext
from pushbench.baselines.residual_reflex import ResidualReflexParams, ResidualReflexPolicy
from pushbench.envs.registration import ENV_IDS
from pushbench.envs.suites import MAX_SEED, TRAIN_SEED_START
from pushbench.scripts import plot_learning_curve
from pushbench.scripts import train as train_cli

ENV = "pushbench/Walk-v1"
RUN = "pushbench-Walk-v1_1"
TINY_PPO = ["--hyperparams", "n_steps:64", "batch_size:64", "n_epochs:1"]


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


def _zoo(algo: str, conf: str, logs: Path, *extra: str) -> Path:
    """``python -m rl_zoo3.train`` exactly as the README gives it; returns the run folder."""
    cmd = zoo.zoo_command(algo, ENV, zoo.conf_file(conf), 3)
    cmd += zoo.env_kwargs_args(zoo.conf_file(conf), ENV)
    cmd += ["-n", "256", "--eval-freq", "256", "--eval-episodes", "1", "-f", str(logs)]
    cmd += ["--num-threads", "1", *extra]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return logs / algo / RUN


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _zoo("ppo", "ppo", tmp_path_factory.mktemp("logs"), *TINY_PPO)


@pytest.fixture(scope="module")
def residual_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _zoo("ppo", "residual-reflex", tmp_path_factory.mktemp("logs"), *TINY_PPO)


def test_zoo_run_folder_and_record(ppo_run: Path) -> None:
    """The zoo wrote its layout with pushbench's hyperparameters in it; the record reader
    finds the env kwargs the run used (else evaluation would run another env)."""
    for name in ("pushbench-Walk-v1.zip", "best_model.zip", "evaluations.npz", "0.monitor.csv"):
        assert (ppo_run / name).is_file(), name
    pdir = ppo_run / "pushbench-Walk-v1"
    assert (pdir / "vecnormalize.pkl").is_file()
    rec = zoo.run_record(ppo_run / "best_model.zip")
    assert rec is not None
    assert rec["env_kwargs"] == {
        "action_mode": "step", "obs_mode": "minimal", "step_cost": 0.3, "disturbances": "boundary"
    }  # fmt: skip
    assert rec["args"]["seed"] == 3 and rec["args"]["algo"] == "ppo"
    assert "rl_zoo3.train" in rec["command"]
    assert zoo.wrapper_kwargs(rec, "TrainingSeeds") == {}
    assert zoo.wrapper_kwargs(rec, "TrainingMix") == {"undisturbed_probability": 0.25}
    assert zoo.wrapper_kwargs(rec, "ResidualReflexWrapper") is None
    # Monitor's is_success is the env's survival flag: a column with True/False values.
    rows = (ppo_run / "0.monitor.csv").read_text().splitlines()
    assert rows[1] == "r,l,t,is_success"


def test_ppo_loader_applies_the_runs_vecnormalize(ppo_run: Path, tmp_path: Path) -> None:
    """ppo:PATH feeds the model the observation normalised with the run's statistics: the
    action equals the model's on VecNormalize.normalize_obs (SB3's own code)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    name = f"ppo:{ppo_run / 'best_model.zip'}"
    env = gym.make(ENV, action_mode="step", obs_mode="minimal")
    obs, _ = env.reset(seed=5)
    policy = make_policy(name, PolicyContext.from_env(env))
    assert policy.obs_normalizer is not None
    vn = VecNormalize.load(
        str(ppo_run / "pushbench-Walk-v1" / "vecnormalize.pkl"), DummyVecEnv([lambda: env])
    )
    model = PPO.load(ppo_run / "best_model.zip", device="cpu")
    want, _ = model.predict(vn.normalize_obs(obs), deterministic=True)
    got, _ = policy.predict(obs, episode_start=True)
    np.testing.assert_allclose(got, np.clip(want, -1, 1), rtol=0, atol=1e-6)
    summary = evaluate(name, _tiny_suite(tmp_path), tmp_path / "out", progress=False)
    assert summary.episodes == 2 and summary["complete"]


def test_residual_reflex_trains_and_evaluates(
    residual_run: Path, ppo_run: Path, tmp_path: Path
) -> None:
    """The zoo trains PPO on ResidualReflexWrapper (its kwargs from the YAML), and
    residual-reflex:PATH rebuilds the same wrapper settings from the run's record."""
    model = residual_run / "pushbench-Walk-v1.zip"
    rec = zoo.run_record(model)
    assert zoo.wrapper_kwargs(rec, "ResidualReflexWrapper") == {
        "mode": "residual",
        "timing_range": 1.0,
        "placement_range": 0.03,
        "earlier_only": True,
    }
    env = gym.make(ENV, action_mode="step", obs_mode="minimal")
    policy = make_policy(f"residual-reflex:{model}", PolicyContext.from_env(env))
    assert isinstance(policy, ResidualReflexPolicy) and policy.obs_normalizer is not None
    assert policy.core.params == ResidualReflexParams("residual", 1.0, 0.03, earlier_only=True)
    summary = evaluate(
        f"residual-reflex:{model}", _tiny_suite(tmp_path), tmp_path / "out", progress=False
    )
    assert summary.episodes == 2 and summary["complete"]
    # Shipped as a checkpoint (zip + statistics + .json record), it acts the same.
    shipped = zoo.ship(model, tmp_path / "ship" / "rr_v0.zip", "residual-reflex", 1.0)
    assert shipped.with_name("rr_v0_vecnormalize.pkl").is_file()
    copy = make_policy(f"residual-reflex:{shipped}", PolicyContext.from_env(env))
    obs, _ = env.reset(seed=9)
    np.testing.assert_array_equal(
        copy.predict(obs, episode_start=True)[0], policy.predict(obs, episode_start=True)[0]
    )
    meta = json.loads(shipped.with_suffix(".json").read_text())
    assert meta["seed"] == 3 and meta["residual_reflex"]["mode"] == "residual"
    assert meta["eval_curve"]["timesteps"] == [256]
    # A plain PPO run read as a residual one would guess the action's meaning: refused.
    with pytest.raises(ValueError, match="not trained with ResidualReflexWrapper"):
        make_policy(f"residual-reflex:{ppo_run / 'best_model.zip'}", PolicyContext.from_env(env))


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_trains_and_runs_through_the_runner(algo: str, tmp_path: Path) -> None:
    run = _zoo(
        algo,
        algo,
        tmp_path / "logs",
        "--hyperparams",
        "learning_starts:64",
        "buffer_size:1000",
        "batch_size:32",
    )
    name = f"{algo}:{run / 'pushbench-Walk-v1.zip'}"
    summary = evaluate(name, _tiny_suite(tmp_path), tmp_path / "out", progress=False)
    assert summary.episodes == 2 and summary["complete"]
    assert summary["env_kwargs"]["action_mode"] == "joint_residual"


def test_learning_curves_single_and_over_seeds(
    ppo_run: Path, residual_run: Path, tmp_path: Path
) -> None:
    out = tmp_path / "curve.png"
    assert plot_learning_curve.main([str(ppo_run), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    band = tmp_path / "band.png"
    assert plot_learning_curve.main([str(ppo_run), str(residual_run), "--seeds", "--out",
                                     str(band)]) == 0  # fmt: skip
    assert band.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plot_learning_curve.main([str(tmp_path / "none"), "--out", str(out)]) == 2


def test_training_seeds_stay_in_the_training_range() -> None:
    """Whatever seed the zoo resets with, the env is seeded at or above TRAIN_SEED_START
    (eval suites use seeds below it): the reset equals a direct reset at the mapped seed."""
    for s in (0, 1, 999_999, 2**31 - 1, 2**32 - 1, 123_456_789):
        mapped = zoo.training_seed(s)
        assert TRAIN_SEED_START <= mapped <= MAX_SEED
    wrapped = zoo.TrainingSeeds(gym.make(ENV))
    plain = gym.make(ENV)
    a, _ = wrapped.reset(seed=7)
    b, _ = plain.reset(seed=zoo.training_seed(7))
    np.testing.assert_array_equal(a, b)
    c, _ = plain.reset(seed=7)
    assert not np.array_equal(a, c)  # the mapping did change the episode


def test_train_shortcut_runs_the_zoo(capsys: pytest.CaptureFixture[str]) -> None:
    assert train_cli.main(["--algo", "residual-reflex", "--seed", "2", "--dry-run"]) == 0
    line = capsys.readouterr().out.strip()
    assert " -m rl_zoo3.train --algo ppo --env pushbench/Walk-v1 --gym-packages pushbench" in line
    assert "ppo_residual_reflex.yml --seed 2 --num-threads 1" in line
    assert train_cli.main(["--algo", "ppo", "--dry-run", "--", "--vec-env", "subproc"]) == 0
    assert capsys.readouterr().out.strip().endswith("--vec-env subproc")
    for bad, msg in (
        (["--algo", "a2c"], "--algo must be one of"),
        (["--algo", "ppo", "--env", "X-v0"], "--env must be one of"),
        (["--algo", "ppo", "--timesteps", "0"], "--timesteps must be >= 1"),
        (["--algo", "ppo", "--conf-file", "/nonexistent.yml"], "does not exist"),
    ):
        assert train_cli.main(bad) == 2
        assert msg in capsys.readouterr().err


@pytest.mark.parametrize("conf", sorted(zoo.CONF_FILES))
def test_packaged_hyperparams_have_a_complete_entry_per_env(conf: str) -> None:
    """The zoo reads an env's entry alone (no default inheritance): each must have the keys
    the zoo requires, or training fails with KeyError: 'n_timesteps'."""
    import yaml

    data = yaml.safe_load(zoo.conf_file(conf).read_text())
    assert set(data) == set(ENV_IDS.values())  # the current ids (the zoo keys by id)
    for env_id, entry in data.items():
        assert {"policy", "n_timesteps", "env_kwargs", "env_wrapper"} <= set(entry), env_id
        gym.make(env_id, **entry["env_kwargs"]).close()  # every kwarg is the env's


def test_seed_report_is_rliables_iqm(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """pushbench seed-report's IQM over seeds (the project's stratified bootstrap) against
    rliable's own IQM and interval on the same (seeds x directions) matrix: the point
    estimates agree exactly, the intervals to within bootstrap noise."""
    from pushbench.baselines.seed_intervals import rliable_iqm
    from pushbench.scripts import seed_report

    rng = np.random.default_rng(4)
    scores = rng.normal(1.5, 0.3, size=(3, 8))
    runs = []
    for i, row in enumerate(scores):
        run = tmp_path / f"s{i}"
        run.mkdir()
        summary = {
            "suite_hash": "h",
            "max_impulse_bisection_by_direction": {str(45 * j): v for j, v in enumerate(row)},
            "survival_rate": 0.3 + 0.1 * i,
        }
        (run / "summary.json").write_text(json.dumps(summary))
        runs.append(str(run))
    out = tmp_path / "seeds.json"
    assert seed_report.main([*runs, "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    ours = report["max_impulse_bisection_by_direction"]
    point, lo, hi = rliable_iqm(scores)
    assert ours["iqm"] == pytest.approx(point, abs=1e-12) and ours["runs"] == 3
    width = hi - lo
    assert abs(ours["ci95"][0] - lo) < 0.25 * width and abs(ours["ci95"][1] - hi) < 0.25 * width
    assert "IQM" in capsys.readouterr().out
    assert seed_report.main([runs[0], "--out", str(out)]) == 2  # one seed is no aggregate


def test_seed_report_pairs_seeds_with_a_baseline(tmp_path: Path) -> None:
    """--baseline: per seed and direction the mean difference on shared bisection samples;
    the IQM of that matrix equals scipy's 25 %-trimmed mean of the same differences, and a
    clear improvement in every seed is called better."""
    from scipy import stats

    from pushbench.scripts import seed_report

    def write(name: str, values: dict[tuple[int, int], float]) -> str:
        run = tmp_path / name
        run.mkdir()
        summary = {"suite_hash": "h", "max_impulse_bisection_samples": 2, "survival_rate": 0.5,
                   "max_impulse_bisection_by_direction": {"0": 1.0, "45": 1.0}}  # fmt: skip
        (run / "summary.json").write_text(json.dumps(summary))
        lines = [
            json.dumps(
                {
                    "config": {
                        "direction_deg": 45.0 * d,
                        "sample": j,
                        "seed": 2 * d + j,
                        "push_phase": j / 2,
                    },
                    "max_impulse": v,
                }
            )
            for (d, j), v in values.items()
        ]
        (run / "bisection.jsonl").write_text("\n".join(lines) + "\n")
        return str(run)

    base = {(d, j): 1.0 + 0.1 * d for d in range(2) for j in range(2)}
    gains = np.array([[0.2, 0.3], [0.25, 0.35], [0.15, 0.4]])  # seeds x directions
    seeds = [
        write(
            f"s{i}",
            {
                (d, j): base[d, j] + g[d] + (0.02 if j else -0.02)
                for d in range(2)
                for j in range(2)
            },
        )
        for i, g in enumerate(gains)
    ]
    out = tmp_path / "r.json"
    assert seed_report.main([*seeds, "--baseline", write("base", base), "--out", str(out)]) == 0
    vs = json.loads(out.read_text())["vs_baseline"]
    assert vs["iqm"] == pytest.approx(stats.trim_mean(gains.ravel(), 0.25))
    assert vs["runs"] == 3 and vs["directions"] == 2 and vs["verdict"] == "better"


def test_seed_summary_reports_the_ends_and_whether_the_curve_flattened() -> None:
    """Three seeds rising 100 per 100 k steps to 1 M: the last fifth gains 200 on every
    seed, so the summary must say "rising" with that gain; held flat over the last fifth it
    must say "flattened". A wrong slice (the whole curve, the first fifth) or a wrong sign
    would change the words or the figures."""
    t = np.arange(0, 1_000_001, 100_000, dtype=float)

    def curves(tail_flat: bool) -> list:
        out = []
        for s in range(3):
            m = 500.0 + t / 1000.0 + s
            if tail_flat:
                m[t >= 800_000] = m[t == 800_000]
            surv = np.full(len(t), 0.5)
            out.append(plot_learning_curve.Curves(
                f"s{s}", t, m, np.zeros(len(t)), surv, np.empty(0), np.empty(0), np.empty(0)
            ))  # fmt: skip
        return out

    rising = plot_learning_curve.seed_summary(curves(False))
    assert rising[0].startswith("evaluation return over 3 seeds: first 501.0")
    assert "last 1501.0" in rising[0] and "(800000 -> 1000000): 200.0" in rising[0]
    assert rising[0].endswith("rising")
    assert rising[1].endswith("flattened")  # survival 0.5 throughout
    assert plot_learning_curve.seed_summary(curves(True))[0].endswith("flattened")
