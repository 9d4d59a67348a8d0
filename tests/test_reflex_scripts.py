"""The reflex's tuning and oracle commands run end to end and refuse bad arguments."""

from __future__ import annotations

import pytest

from pushbench.scripts import bench_lunge, tune_reflex


@pytest.mark.parametrize("executor", ["capture", "lunge"])
def test_bench_lunge_prints_both_columns_for_each_impulse(
    executor: str, capsys: pytest.CaptureFixture
) -> None:
    """If this fails the oracle benchmark does not run the executor or mislabels its table."""
    argv = ["--motion", "walk", "--impulses", "0.5", "--workers", "1", "--executor", executor]
    assert bench_lunge.main(argv) == 0
    out = capsys.readouterr().out
    assert f"executor {executor!r}" in out
    assert "| impulse (N·s) | survived, no step | survived, oracle step |" in out
    row = next(line for line in out.splitlines() if line.startswith("| 0.5 |"))
    plain, oracle = (int(cell.split("/")[0]) for cell in row.strip("|").split("|")[1:3])
    # A 0.5 N·s push is far below what the walking robot survives without any step, and the
    # oracle's 1.5 cm step on top of it must not topple it either.
    assert plain == 8
    assert oracle == 8
    # The per-direction table adds up to the per-impulse one (one impulse: 1 of 1 each).
    rows = [line for line in out.splitlines() if line.startswith("| ") and "/1 |" in line]
    assert [int(r.strip("|").split("|")[0]) for r in rows] == list(range(0, 360, 45))
    assert all(r.endswith("| 1/1 | 1/1 |") for r in rows)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--delay", "-0.1"], "--delay"),
        (["--gain", "0"], "--gain"),
        (["--impulses", "1", "-2"], "--impulses"),
        (["--workers", "0"], "--workers"),
    ],
)
def test_bench_lunge_rejects_bad_arguments(argv, message, capsys) -> None:
    with pytest.raises(SystemExit):
        bench_lunge.main(argv)
    assert message in capsys.readouterr().err


def test_tune_reflex_scores_every_candidate_against_no_reflex(capsys, tmp_path) -> None:
    """On one pushed and one undisturbed training episode: the no-reflex reference, one line
    per grid trial, then the best admissible one; a rerun resumes the study from its file
    and runs nothing again. If this fails the tuning command behind ReflexParams' defaults
    cannot be rerun, or it calls a candidate admissible that fell or stepped undisturbed."""
    argv = ["--episodes", "1", "--trigger-scales", "0.6", "--step-gains", "0.25"]
    argv += ["--capture-triggers", "0.06", "inf", "--level-gains", "0.5", "--workers", "1"]
    argv += ["--sampler", "grid", "--storage", f"sqlite:///{tmp_path / 'tune.db'}"]
    assert tune_reflex.main(argv) == 0
    out = capsys.readouterr().out
    lines = [line.strip() for line in out.splitlines()]
    assert any(line.startswith("no-reflex: survival") for line in lines)
    grid = {"trigger_scale": 0.6, "step_gain": 0.25, "walk_capture_trigger": 0.06}
    grid["level_gain"] = 0.5
    trials = [line for line in lines if line.startswith("trial ")]
    assert len(trials) == 2
    for params in (grid, grid | {"walk_capture_trigger": float("inf")}):
        assert any(f"paper-reflex {params}: survival" in line for line in trials)
    assert all("lunges/min" in line for line in trials)
    # A trigger at 0.6 x the alarm (the default is 0.9) fires on the gait's own sway: on the
    # undisturbed episode both trials step 18 times a minute and fall, so both are rejected
    # and none is admissible (an admissible one would mean the undisturbed fall or the
    # lunge limit is no longer checked).
    assert all(" (rejected) (" in line for line in trials)
    best = next(line for line in lines if line.startswith("best: "))
    assert best == "best: none admissible"
    assert tune_reflex.main(argv) == 0
    rerun = capsys.readouterr().out.splitlines()
    assert not any(line.strip().startswith("trial ") for line in rerun)


def test_tune_reflex_rejects_bad_arguments(capsys) -> None:
    for argv in (
        ["--workers", "0"],
        ["--episodes", "0"],
        ["--max-lunges-per-min", "-1"],
        ["--trigger-scales", "0"],
        ["--step-gains", "nan"],
        ["--capture-triggers", "0"],
        ["--level-gains", "-1"],
        ["--capture-trigger-slopes", "-0.1"],
        ["--capture-trigger-slopes", "0.3", "--motion", "stand"],
        ["--walk-steer-steps", "-1"],
        ["--walk-steer-steps", "8", "--motion", "stand"],
        ["--walk-steer-steps", "8", "--executor", "lunge"],
        ["--walk-hip-gains", "-1"],
        ["--walk-hip-gains", "0.25", "--motion", "kick"],
        ["--level-pitch-gains", "-1"],
        ["--level-pitch-gains", "2"],
        ["--level-pitch-gains", "0.75", "--executor", "lunge"],
        ["--ankle-gains", "-1"],
        ["--ankle-gains", "0.5", "--executor", "lunge"],
    ):
        with pytest.raises(SystemExit):
            tune_reflex.main(argv)
        assert argv[0] in capsys.readouterr().err


def test_tune_reflex_searches_walk_steer_steps_as_a_capture_step_field(
    capsys, tmp_path, monkeypatch
) -> None:
    """``--walk-steer-steps`` values reach each trial's env as ``CaptureStepConfig`` ints (a
    sampler's float rounded), ``--level-pitch-gains`` and ``--ankle-gains`` as its floats, not
    ``ReflexParams``, and the best block names them so. If this fails the search behind the
    defaults cannot be rerun, or crashes on ReflexParams."""
    seen = []
    real = tune_reflex._capture_fields

    def spy(params):
        out = real(params)
        seen.append(out)
        return out

    monkeypatch.setattr(tune_reflex, "_capture_fields", spy)
    argv = ["--episodes", "1", "--trigger-scales", "0.9", "--step-gains", "0.15"]
    argv += ["--capture-triggers", "0.1", "--level-gains", "0.5", "--walk-steer-steps", "0", "3"]
    argv += ["--level-pitch-gains", "0.6", "--ankle-gains", "0.4"]
    argv += ["--workers", "1", "--sampler", "grid", "--storage", f"sqlite:///{tmp_path / 's.db'}"]
    assert tune_reflex.main(argv) == 0
    out = capsys.readouterr().out
    steps = {c["walk_steer_steps"] for c in seen if "walk_steer_steps" in c}
    assert steps == {0, 3} and all(type(c["walk_steer_steps"]) is int for c in seen if c)
    assert sum(line.strip().startswith("trial ") for line in out.splitlines()) == 2
    assert all(c["level_pitch_gain"] == 0.6 and c["ankle_gain"] == 0.4 for c in seen if c)
    assert "CaptureStepConfig(level_gain=0.5, level_pitch_gain=0.6, walk_steer_steps=" in out
    assert "ankle_gain=0.4)" in out


def test_tune_reflex_env_kwargs_reach_every_episode(capsys, tmp_path, monkeypatch) -> None:
    """``--env-kwargs imu_filter=fixed_point_bias`` runs every episode, the no-reflex
    reference's included, with the bias filter, in a study of its own; the keys the command
    sets itself and a bad value are one-line errors. If this fails the reflex's triggers for
    another filter are chosen on the default filter's episodes, or mixed into its study."""
    from pushbench.baselines import evaluation

    seen = []
    real = evaluation.simulate

    def spy(spec, *args, **kwargs):
        seen.append((spec.policy, spec.env_kwargs.get("imu_filter")))
        return real(spec, *args, **kwargs)

    monkeypatch.setattr(evaluation, "simulate", spy)
    db = f"sqlite:///{tmp_path / 'e.db'}"
    argv = ["--episodes", "1", "--trigger-scales", "0.9", "--step-gains", "0.15"]
    argv += ["--capture-triggers", "0.06", "--level-gains", "0.5", "--workers", "1"]
    argv += ["--sampler", "grid", "--storage", db]
    assert tune_reflex.main([*argv, "--env-kwargs", "imu_filter=fixed_point_bias"]) == 0
    names = {str(p) for p, _ in seen}
    assert len(seen) == 4 and {f for _, f in seen} == {"fixed_point_bias"}, seen
    assert any("no-reflex" in n for n in names) and any("paper-reflex" in n for n in names)
    bias_study = next(x for x in capsys.readouterr().out.split() if "tune-reflex-" in x)
    seen.clear()
    assert tune_reflex.main(argv) == 0  # the default filter: another study, run again
    assert len(seen) == 4 and {f for _, f in seen} == {None}
    assert bias_study not in capsys.readouterr().out
    for bad, message in (
        ("step_executor=lunge", "--env-kwargs may not set ['step_executor']"),
        ("imu_filter=kalman", "imu_filter"),
    ):
        assert tune_reflex.main([*argv, "--env-kwargs", bad]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and message in err, err


def test_tune_reflex_runs_on_the_teensize_training_suites(capsys, tmp_path) -> None:
    """``--robot teensize`` tunes on that robot's own training suites (the kid-size ones
    would run the kid-size robot). If this fails the tuning command works for one robot."""
    argv = ["--robot", "teensize", "--episodes", "1", "--trigger-scales", "0.9"]
    argv += ["--step-gains", "0.15", "--capture-triggers", "0.185", "--level-gains", "0.5"]
    argv += ["--workers", "1", "--sampler", "grid", "--storage", f"sqlite:///{tmp_path / 't.db'}"]
    assert tune_reflex.main(argv) == 0
    out = capsys.readouterr().out
    assert out.startswith("teensize-train-push-v0: 1 walk episodes; teensize-train-undisturbed-v0")
    assert sum(line.strip().startswith("trial ") for line in out.splitlines()) == 1


def test_tune_motion_scores_walks_and_prints_the_best(capsys, tmp_path) -> None:
    """tune-motion runs bench-motion's walking scenarios per candidate on the named robot
    and prints one line per trial and the best admissible WalkConfig (or says there is
    none); a wrong spread is refused by name."""
    from pushbench.scripts import tune_motion

    argv = ["--robot", "teensize", "--fields", "foot_lift", "--spread", "0.1", "--duration"]
    argv += ["3", "--sampler", "grid", "--trials", "2", "--storage"]
    argv += [f"sqlite:///{tmp_path / 'm.db'}"]
    code = tune_motion.main(argv)
    out = capsys.readouterr().out
    trials = [line for line in out.splitlines() if line.startswith("trial ")]
    assert len(trials) == 2 and all(" falls " in t and "/7 " in t for t in trials)
    if code == 0:
        assert "WalkConfig(foot_lift=" in out
    else:
        assert "no admissible walk found" in out
    with pytest.raises(SystemExit):
        tune_motion.main(["--spread", "1.5"])
    assert "--spread" in capsys.readouterr().err


def test_motion_scenarios_measure_the_walk_and_scale_the_commands() -> None:
    """If this fails, :func:`~pushbench.envs.motion_scenarios.run_scenario` (what
    bench-motion tabulates and tune-motion scores) reports a fall that did not happen, measures
    the velocity before the start transition is over or in the world frame instead of the
    heading frame, or the teen-size robot is commanded the kid-size speeds."""
    from pushbench.envs import motion_scenarios as ms
    from pushbench.envs.robots import get_robot

    walk = next(s for s in ms.SCENARIOS if s.name == "walk vx=0.1")
    out = ms.run_scenario(walk, seed=0, duration=ms.SETTLE_S + 2.0)
    assert out.fell_at is None and out.cause is None
    vx, vy, _ = out.velocity
    assert abs(vx - 0.1) <= ms.VELOCITY_TOLERANCE * 0.1 and abs(vy) < 0.05
    assert ms.robot_scenarios(get_robot("kidsize")) == ms.SCENARIOS
    teen = get_robot("teensize")
    k = teen.walk_command[0] / ms.KID_WALK_SPEED
    scaled = {s.name: s.command for s in ms.robot_scenarios(teen)}
    assert k > 1 and scaled["walk vx=0.1"][0] == pytest.approx(round(0.1 * k, 4))
    assert scaled["walk yaw=0.5"][2] == pytest.approx(round(0.5 / k, 4))
