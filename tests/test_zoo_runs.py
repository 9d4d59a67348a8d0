"""Training runs that survive interruption (baselines/zoo_runs.py), through the zoo itself in
a subprocess: the checkpoint holds what a continued run needs, a resumed run is the same run
in its record, and the fixed evaluation is the same episodes every time."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

if importlib.util.find_spec("rl_zoo3") is None:
    pytest.skip("rl_zoo3 is not installed (the rl extra)", allow_module_level=True)

from pushbench.baselines import zoo
from pushbench.baselines.zoo_runs import (
    RunOptions,
    fixed_episode_specs,
    read_fixed_evaluations,
    read_state,
)

ENV = "pushbench/Walk-v1"
CONF = "residual-reflex"


def _train(*argv: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "pushbench.baselines.zoo_train", *argv]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return done


@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run of one PPO rollout (2 envs x 512 steps: -params n_steps:512) whose record says
    two were asked for: a run stopped half-way."""
    logs = tmp_path_factory.mktemp("runs")
    conf = zoo.conf_file(CONF)
    _train(
        "--algo", "ppo", "--env", ENV, "--gym-packages", "pushbench", "--conf-file", str(conf),
        "--seed", "3", "-n", "1024", "-params", "n_steps:512", "--eval-freq", "-1",
        "--num-threads", "1", "-f", str(logs),
        *zoo.env_kwargs_args(conf, ENV), "max_episode_steps:200",  # episodes end in a segment
        "--checkpoint-freq", "512", "--fixed-eval-freq", "1024", "--fixed-eval-episodes", "2",
        "--fixed-eval-pushes", "boundary",
    )  # fmt: skip
    run = logs / "ppo" / "pushbench-Walk-v1_1"
    state_file = run / "checkpoint" / "state.json"
    state = json.loads(state_file.read_text())
    state.update(target_timesteps=2048, finished=False)
    state_file.write_text(json.dumps(state))
    return run


def test_the_checkpoint_holds_what_a_continued_run_needs(stopped_run: Path) -> None:
    """Model, VecNormalize statistics and the record: without the statistics a continued
    run would restart its normalisation and unlearn."""
    ck = stopped_run / "checkpoint"
    assert (ck / "model.zip").is_file()
    assert (ck / "pushbench-Walk-v1" / "vecnormalize.pkl").is_file()
    state = read_state(stopped_run)
    assert state["timesteps_done"] == 1024 and state["wall_time_s"] > 0
    assert len(state["segments"]) == 1
    assert json.loads((stopped_run / "command.txt").read_text())[:2] == ["--algo", "ppo"]


def test_a_resumed_run_is_the_same_run_in_its_record(stopped_run: Path) -> None:
    """--resume continues into the same folder: steps from 1024 to 2048 (not a fresh count),
    wall time summed over both segments, the curve and the Monitor files appended."""
    before = read_state(stopped_run)
    curve_before = read_fixed_evaluations(stopped_run)
    monitor_before = (stopped_run / "0.monitor.csv").read_text().splitlines()
    _train("--resume", str(stopped_run))
    after = read_state(stopped_run)
    assert after["timesteps_done"] == 2048 and after["finished"]
    assert after["wall_time_s"] > before["wall_time_s"]
    assert len(after["segments"]) == 2 and "--resume" in after["segments"][1]
    curve = read_fixed_evaluations(stopped_run)
    assert curve[: len(curve_before)] == curve_before
    assert [r["timesteps"] for r in curve] == [0, 1024, 2048]
    monitor = (stopped_run / "0.monitor.csv").read_text().splitlines()
    assert monitor[: len(monitor_before)] == monitor_before and len(monitor) > len(monitor_before)
    assert not list(stopped_run.parent.glob("pushbench-Walk-v1_2"))  # no second run folder


def test_the_fixed_evaluation_is_the_same_episodes_each_time(stopped_run: Path) -> None:
    """Same pushes and seeds in every evaluation, so a curve's changes are the policy's."""
    a = fixed_episode_specs(ENV, 3, {"step_cost": 0.3}, "boundary")
    b = fixed_episode_specs(ENV, 3, {"step_cost": 0.3}, "boundary")
    assert a == b and len({s.seed for s in a}) == 3
    assert all(s.env_kwargs == {"step_cost": 0.3} for s in a)
    suite = fixed_episode_specs(ENV, 2, {"disturbances": "boundary"})
    assert all("disturbances" not in s.env_kwargs for s in suite)  # the episode's own pushes
    for rec in read_fixed_evaluations(stopped_run):
        assert len(rec["episodes"]) == 2 and 0 <= rec["eval_share"] <= 1


def test_bad_run_options_are_refused_by_name() -> None:
    for argv, message in (
        (["--checkpoint-freq", "0"], "--checkpoint-freq must be >= 1"),
        (["--fixed-eval-freq", "x"], "--fixed-eval-freq must be an integer"),
        (["--resume"], "--resume needs a value"),
    ):
        with pytest.raises(ValueError, match=message):
            RunOptions.take(argv)
    with pytest.raises(ValueError, match="--fixed-eval-pushes must be one of"):
        fixed_episode_specs(ENV, 2, {}, "everything")


def test_a_shipped_agent_records_its_whole_run(stopped_run: Path, tmp_path: Path) -> None:
    """ship() writes the steps done over every segment, the wall time and the fixed
    evaluation curve into the agent's .json (what the README's tables cite)."""
    if not read_state(stopped_run)["finished"]:  # run alone, without the resume test
        _train("--resume", str(stopped_run))
    dest = zoo.ship(
        stopped_run / "pushbench-Walk-v1.zip", tmp_path / "agent_v1_s3", "residual-reflex"
    )
    meta = json.loads(dest.with_suffix(".json").read_text())
    assert meta["timesteps_done"] == 2048 and len(meta["segments"]) == 2
    assert meta["eval_curve"]["kind"] == "fixed episodes"
    assert meta["eval_curve"]["timesteps"] == [0, 1024, 2048]
    assert (tmp_path / "agent_v1_s3_vecnormalize.pkl").is_file()


def test_sigterm_stops_a_run_with_its_checkpoint_written(tmp_path: Path) -> None:
    """A job killed by its time limit (SIGTERM) keeps what it trained: the checkpoint is
    written on the way out, not only every --checkpoint-freq steps."""
    import signal
    import time

    conf = zoo.conf_file(CONF)
    cmd = [
        sys.executable, "-m", "pushbench.baselines.zoo_train", "--algo", "ppo", "--env", ENV,
        "--gym-packages", "pushbench", "--conf-file", str(conf), "--seed", "4",
        "-n", "1000000", "-params", "n_steps:256", "--eval-freq", "-1", "--num-threads", "1",
        "-f", str(tmp_path), *zoo.env_kwargs_args(conf, ENV), "--checkpoint-freq", "10000000",
    ]  # fmt: skip
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)
    run = tmp_path / "ppo" / "pushbench-Walk-v1_1"
    deadline = time.monotonic() + 300
    while not list(run.glob("*.monitor.csv")) or (run / "0.monitor.csv").stat().st_size < 200:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read()[-2000:]
        time.sleep(1)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=120)
    state = read_state(run)
    assert 0 < state["timesteps_done"] < 1_000_000 and not state["finished"]


def test_training_mix_draws_commands_and_quiet_episodes_from_the_reset_seed() -> None:
    """TrainingMix: the same seed gives the same command, pushes and episode (so training
    stays reproducible); across seeds every command appears and about a quarter of the
    episodes have no push (what teaches a step agent not to step)."""
    import gymnasium as gym
    import numpy as np

    from pushbench.baselines.zoo import UNDISTURBED_WALK_COMMANDS, TrainingMix

    def episode(env: gym.Env, seed: int) -> tuple:
        obs, _ = env.reset(seed=seed)
        for _ in range(350):  # the boundary family's first push comes within 1-3 s
            obs, _, terminated, truncated, info = env.step(np.zeros(3, np.float32))
            if terminated or truncated:
                break
        return env.unwrapped.command, len(info["disturbances"]), obs.tobytes()

    make = lambda: TrainingMix(gym.make(ENV, disturbances="boundary"))  # noqa: E731
    a, b = make(), make()
    assert episode(a, 7) == episode(b, 7)
    draws = [(c, n) for c, n, _ in (episode(a, s) for s in range(40))]
    assert {c for c, _ in draws} == set(UNDISTURBED_WALK_COMMANDS)
    quiet = sum(n == 0 for _, n in draws)
    assert 4 <= quiet <= 18, quiet  # 25 % of 40, binomial 99 % range
    with pytest.raises(ValueError, match="undisturbed_probability"):
        TrainingMix(gym.make(ENV), undisturbed_probability=1.5)


def _mix_resets(motion_env: str, seeds: range) -> list[tuple[int, dict]]:
    """The reset options TrainingMix asks of its env, per seed."""
    import gymnasium as gym

    from pushbench.baselines.zoo import TrainingMix

    seen: list[tuple[int, dict]] = []

    class Spy(gym.Wrapper):
        def reset(self, *, seed=None, options=None):  # type: ignore[override]
            seen.append((seed, dict(options or {})))
            return self.env.reset(seed=seed, options=options)

    mix = TrainingMix(Spy(gym.make(motion_env, disturbances="boundary")))
    for seed in seeds:
        mix.reset(seed=seed)
    return seen


def test_training_mix_walking_draws_are_the_ones_the_agents_trained_on() -> None:
    """The walking draws of seeds 0-11, as the shipped -v1 agents' training saw them
    (TrainingMix at commit adcd18b, before it learned standing and kicking). If this fails,
    the mix of a continued or re-run training is no longer the one its checkpoints had."""
    quiet = {3, 10}
    commands = [(0.0, 0.0, 0.5), (0.0, 0.05, 0.0), (0.0, 0.0, 0.5), (0.0, 0.0, 0.5),
                (0.0, 0.0, 0.5), (0.0, -0.05, 0.0), (0.0, 0.05, 0.0), (0.0, 0.0, -0.5),
                (0.0, 0.0, 0.5), (-0.1, 0.0, 0.0), (0.0, 0.0, 0.5), (0.1, 0.0, 0.0)]  # fmt: skip
    expected = [
        (s, {"command": c, **({"disturbances": "none"} if s in quiet else {})})
        for s, c in enumerate(commands)
    ]
    assert _mix_resets(ENV, range(12)) == expected


@pytest.mark.parametrize("env_id", ["pushbench/Stand-v1", "pushbench/Kick-v1"])
def test_training_mix_standing_and_kicking_mix_only_unpushed_episodes(env_id: str) -> None:
    """Standing or kicking there is no command to draw: TrainingMix asks for none and leaves
    about a quarter of the episodes unpushed, the same ones for the same seeds. If this
    fails, the packaged YAMLs' Stand-v1 / Kick-v1 entries (which share the walking entry's
    wrappers) cannot train, or train with a walking command on a standing robot."""
    resets = _mix_resets(env_id, range(40))
    assert all(set(o) <= {"disturbances"} for _, o in resets)
    quiet = [s for s, o in resets if o.get("disturbances") == "none"]
    assert 4 <= len(quiet) <= 18, quiet  # 25 % of 40, binomial 99 % range
    assert [s for s, o in _mix_resets(env_id, range(40)) if o] == quiet


def test_the_fixed_evaluation_leaves_out_the_wrappers_that_change_episodes() -> None:
    """TrainingSeeds and TrainingMix choose a reset's seed, command and pushes; the fixed
    evaluation must not run through them, or its episodes are not the ones it names."""
    import gymnasium as gym

    from pushbench.baselines.residual_reflex import ResidualReflexWrapper
    from pushbench.baselines.zoo_runs import eval_wrapper

    chain = [
        "pushbench.baselines.zoo.TrainingSeeds",
        {"pushbench.baselines.zoo.TrainingMix": {"undisturbed_probability": 0.25}},
        {"pushbench.baselines.residual_reflex.ResidualReflexWrapper": {"mode": "residual"}},
    ]
    wrap = eval_wrapper(chain)
    env = wrap(gym.make(ENV))
    assert isinstance(env, ResidualReflexWrapper)
    assert type(env.env).__name__.endswith("TimeLimit")  # gym.make's env (the zoo patches it)
