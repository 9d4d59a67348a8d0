"""``pushbench train --vec-env native`` against the zoo's DummyVecEnv path.

If these fail, an agent trained by ``pushbench train`` on the native vector env is not the
agent the zoo trains on single envs with the same seed and hyperparameters, or it trained or
picked its best model on seeds outside the training range. The zoo runs in subprocesses:
importing rl_zoo3 patches gymnasium's TimeLimit for the whole test process.
"""

from __future__ import annotations

import importlib.util
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

if importlib.util.find_spec("rl_zoo3") is None:
    pytest.skip("rl_zoo3 is not installed (the rl extra)", allow_module_level=True)

from pushbench.baselines import zoo
from pushbench.baselines.zoo_native import conf_native_refusal, native_refusal, native_vec_env
from pushbench.envs.suites import MAX_SEED, TRAIN_SEED_START
from pushbench.scripts import train as train_cli

ENV = "pushbench/Walk-v1"
NAME = "pushbench-Walk-v1"
# PPO small enough for seconds: rollouts of 2 x 64 steps, one epoch; an evaluation every 128
# steps in all (the zoo divides --eval-freq by n_envs), so best_model.zip and evaluations.npz
# exist; 512 steps end a training episode.
TINY = ["--hyperparams", "n_steps:64", "batch_size:64", "n_epochs:1", "--eval-freq", "128",
        "--eval-episodes", "1", "--device", "cpu"]  # fmt: skip


# SAC: 100 random-action steps (the model's action space, seeded by the model) before it
# learns, a small buffer and batch, the same evaluation schedule.
TINY_SAC = ["--hyperparams", "learning_starts:100", "buffer_size:1000", "batch_size:32",
            "--eval-freq", "128", "--eval-episodes", "1", "--device", "cpu"]  # fmt: skip


def native_ppo_conf(folder: Path) -> Path:
    """``ppo.yml`` with ``TrainingSeeds`` as its only wrapper: the packaged file's
    ``TrainingMix`` wraps each single env, which the native vector env cannot (refused, see
    below); the PPO path itself is what these tests compare."""
    from pushbench.baselines.zoo_native import seeds_only_conf

    return seeds_only_conf(zoo.conf_file("ppo"), folder / "ppo_native.yml")


def _train(
    kind: str, logs: Path, capsys: pytest.CaptureFixture[str], algo: str = "ppo", steps: int = 512
) -> Path:
    """``pushbench train --algo ALGO --vec-env KIND`` for ``steps`` steps; the run folder."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    conf = ["--conf-file", str(native_ppo_conf(logs))] if algo == "ppo" else []
    argv = ["--algo", algo, "--seed", "3", "--timesteps", str(steps), "--log-dir", str(logs),
            *conf, "--vec-env", kind, "--", *(TINY if algo == "ppo" else TINY_SAC)]  # fmt: skip
    assert train_cli.main(argv) == 0, capsys.readouterr()
    return logs / algo / f"{NAME}_1"


def _weights(path: Path, algo: str = "ppo") -> dict[str, np.ndarray]:
    from stable_baselines3 import PPO, SAC

    model = {"ppo": PPO, "sac": SAC}[algo].load(path, device="cpu")
    return {k: v.numpy() for k, v in model.policy.state_dict().items()}


def _episodes(run: Path) -> list[tuple[int, str, float]]:
    """(length, is_success, return) of every training episode in the run's monitor files."""
    rows = []
    for path in sorted(run.glob("*.monitor.csv")):
        lines = path.read_text(encoding="utf-8").splitlines()
        assert lines[0].startswith("#") and lines[1] == "r,l,t,is_success", path
        for line in lines[2:]:
            r, length, _, ok = line.split(",")
            rows.append((int(length), ok, float(r)))
    return sorted(rows)


def test_native_run_trains_the_same_agent_as_the_dummy_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Same seed and hyperparameters: final and best weights, VecNormalize statistics and
    the evaluation record's timesteps, lengths and survival are identical; the returns
    (VecMonitor's float32 sums against Monitor's float64 ones) agree to float32 precision."""
    native = _train("native", tmp_path / "native", capsys)
    dummy = _train("dummy", tmp_path / "dummy", capsys)
    for name in (f"{NAME}.zip", "best_model.zip"):
        a, b = _weights(native / name), _weights(dummy / name)
        assert a.keys() == b.keys()
        for key in a:
            assert np.array_equal(a[key], b[key]), (name, key)
    vn = [pickle.loads((run / NAME / "vecnormalize.pkl").read_bytes()) for run in (native, dummy)]
    for rms in ("obs_rms", "ret_rms"):
        x, y = getattr(vn[0], rms), getattr(vn[1], rms)
        assert np.array_equal(x.mean, y.mean) and np.array_equal(x.var, y.var), rms
        assert x.count == y.count
    with np.load(native / "evaluations.npz") as za, np.load(dummy / "evaluations.npz") as zb:
        assert list(za["timesteps"]) == list(zb["timesteps"]) == [128, 256, 384, 512]
        assert np.array_equal(za["ep_lengths"], zb["ep_lengths"])
        assert np.array_equal(za["successes"], zb["successes"])
        # float32 sums over up to 1000 steps: ~1e-6 relative each way (1.1e-6 seen)
        np.testing.assert_allclose(za["results"], zb["results"], rtol=1e-5)
    # One VecMonitor file for both envs where each env had a Monitor file.
    assert [p.name for p in native.glob("*.monitor.csv")] == ["0.monitor.csv"]
    assert sorted(p.name for p in dummy.glob("*.monitor.csv")) == ["0.monitor.csv",
                                                                   "1.monitor.csv"]  # fmt: skip
    ea, eb = _episodes(native), _episodes(dummy)
    assert ea and [e[:2] for e in ea] == [e[:2] for e in eb]
    np.testing.assert_allclose([e[2] for e in ea], [e[2] for e in eb], rtol=1e-5)
    rec = zoo.run_record(native / "best_model.zip")
    assert rec is not None and rec["args"]["vec_env"] == "native"
    assert (
        "pushbench.baselines.zoo_train" in rec["command"] and "--vec-env native" in rec["command"]
    )
    assert zoo.run_record(dummy / "best_model.zip")["args"]["vec_env"] == "dummy"


def test_native_sac_run_trains_the_same_agent_as_the_dummy_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Off-policy on one env: the random warm-up actions, the replay buffer's terminal
    observations and the updates give the same SAC weights and observation statistics."""
    native = _train("native", tmp_path / "native", capsys, "sac", 256)
    dummy = _train("dummy", tmp_path / "dummy", capsys, "sac", 256)
    for name in (f"{NAME}.zip", "best_model.zip"):
        a, b = _weights(native / name, "sac"), _weights(dummy / name, "sac")
        assert a.keys() == b.keys()
        for key in a:
            assert np.array_equal(a[key], b[key]), (name, key)
    vn = [pickle.loads((run / NAME / "vecnormalize.pkl").read_bytes()) for run in (native, dummy)]
    assert np.array_equal(vn[0].obs_rms.mean, vn[1].obs_rms.mean)
    assert np.array_equal(vn[0].obs_rms.var, vn[1].obs_rms.var)


# Records every seeded reset of every pushbench env in the zoo's process, then trains.
_SEED_PROBE = """
import json, sys
from pushbench.envs.push_env import PushRecoveryEnv
seen = []
real = PushRecoveryEnv.reset
def reset(self, *, seed=None, options=None):
    if seed is not None:
        seen.append([id(self), seed])
    return real(self, seed=seed, options=options)
PushRecoveryEnv.reset = reset
from pushbench.baselines import zoo_train
try:
    zoo_train.main(sys.argv[1:])
finally:
    print("SEEDS " + json.dumps(seen), flush=True)
"""


@pytest.mark.parametrize("seed", [7, 2**32 - 1])
def test_native_run_resets_every_env_on_training_seeds(seed: int, tmp_path: Path) -> None:
    """Both training envs and both EvalCallback envs are seeded once, each with
    training_seed(zoo seed + i): in the training range, also where seed + i passes 2**32."""
    conf = native_ppo_conf(tmp_path / "conf")
    cmd = zoo.zoo_command("ppo", ENV, conf, seed, vec_env="native")[3:]
    cmd += zoo.env_kwargs_args(conf, ENV)
    cmd += ["-n", "128", "-f", str(tmp_path), "--num-threads", "1", "--n-eval-envs", "2", *TINY]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", _SEED_PROBE, *cmd], capture_output=True,
                          text=True, env=env, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    line = next(ln for ln in done.stdout.splitlines() if ln.startswith("SEEDS "))
    seen = json.loads(line[len("SEEDS ") :])
    assert len({env_id for env_id, _ in seen}) == 4 and len(seen) == 4, seen
    seeds = sorted(s for _, s in seen)
    want = sorted([zoo.training_seed(seed + i) for i in (0, 1)] * 2)
    assert seeds == want
    assert all(TRAIN_SEED_START <= s <= MAX_SEED for s in seeds)


def test_native_path_is_refused_for_per_env_wrappers(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """ResidualReflexWrapper configs keep the DummyVecEnv path (the default); naming
    --vec-env native for them is refused, by pushbench train and by the zoo entry point."""
    for name in ("sac", "td3"):
        assert conf_native_refusal(zoo.conf_file(name), ENV) is None, name
    for name in ("residual-reflex", "capture-step"):
        reason = conf_native_refusal(zoo.conf_file(name), ENV)
        assert reason is not None and "ResidualReflexWrapper" in reason
    reason = conf_native_refusal(zoo.conf_file("ppo"), ENV)  # its walking mix
    assert reason is not None and "['TrainingMix']" in reason
    assert "not 'CartPole-v1'" in (native_refusal("CartPole-v1", None) or "")
    conf = str(native_ppo_conf(tmp_path / "conf"))
    argv = ["--algo", "ppo", "--conf-file", conf, "--vec-env", "native", "--dry-run"]
    assert train_cli.main(argv) == 0
    out = capsys.readouterr().out
    assert " -m pushbench.baselines.zoo_train --algo ppo " in out and out.strip().endswith(
        "--vec-env native"
    )
    assert train_cli.main(["--algo", "ppo", "--vec-env", "native", "--dry-run"]) == 2
    assert "--vec-env native: env_wrapper ['TrainingMix']" in capsys.readouterr().err
    for default in ([], ["--vec-env", "dummy"]):  # the default is the zoo's own command
        assert train_cli.main(["--algo", "ppo", *default, "--dry-run"]) == 0
        out = capsys.readouterr().out
        assert " -m rl_zoo3.train --algo ppo " in out and "--vec-env" not in out
    assert train_cli.main(["--algo", "capture-step", "--dry-run"]) == 0
    got = capsys.readouterr()
    assert " -m rl_zoo3.train " in got.out and got.err == ""
    assert train_cli.main(["--algo", "residual-reflex", "--vec-env", "native", "--dry-run"]) == 2
    err = capsys.readouterr().err
    # the packaged config's per-env wrappers are named (TrainingMix and the reflex's)
    assert "--vec-env native: env_wrapper ['TrainingMix', 'ResidualReflexWrapper']" in err
    twice = ["--vec-env", "dummy", "--", "--vec-env", "subproc"]
    for bad, msg in ((["--vec-env", "x"], "--vec-env must be one of"),
                     (twice, "give --vec-env once")):  # fmt: skip
        assert train_cli.main(["--algo", "ppo", *bad, "--dry-run"]) == 2
        assert msg in capsys.readouterr().err
    conf = zoo.conf_file("residual-reflex")
    cmd = zoo.zoo_command("ppo", ENV, conf, 0, ["-n", "64", "-f", str(tmp_path)], vec_env="native")
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode != 0
    wrappers = "['TrainingMix', 'ResidualReflexWrapper']"
    assert f"ValueError: --vec-env native: env_wrapper {wrappers}" in done.stderr


def test_native_vec_env_refuses_what_vecmonitor_cannot_record() -> None:
    with pytest.raises(ValueError, match="monitor_kwargs"):
        native_vec_env([gym.Env], env_id=ENV, monitor_kwargs={"reset_keywords": ("x",)})
    with pytest.raises(ValueError, match="env_fns"):
        native_vec_env([], env_id=ENV)


def test_bench_train_refuses_bad_arguments(capsys: pytest.CaptureFixture[str]) -> None:
    """pushbench bench-train names the bad argument and exits 2 before running anything."""
    from pushbench.scripts import bench_train

    for bad, msg in ((["--algo", "a2c"], "--algo must be"), (["--timesteps", "0"], "--timesteps"),
                     (["--rounds", "0"], "--rounds"), (["--n-envs", "0"], "--n-envs"),
                     (["--vec-only", "--sizes", "0"], "--sizes")):  # fmt: skip
        assert bench_train.main(bad) == 2
        assert msg in capsys.readouterr().err
