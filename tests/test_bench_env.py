"""``pushbench bench-env``'s arithmetic: ratios paired within rounds, the phase split.

Its figures are speeds and are never asserted; what is tested is that the numbers it
prints are the ones it claims to print.
"""

from __future__ import annotations

import re

import pytest

from pushbench.scripts import bench_env


def test_ratios_are_formed_within_rounds_not_from_medians() -> None:
    # The machine slows down between rounds; env and bare slow down together, so the true
    # ratio is 0.5 in every round. A ratio of the two medians would say 0.444.
    runs = iter(
        [
            {"env": 10.0, "bare": 20.0},
            {"env": 40.0, "bare": 80.0},
            {"env": 20.0, "bare": 40.0},
        ]
    )

    def measure() -> dict[str, float]:
        r = next(runs)
        return {**r, "ratio": r["env"] / r["bare"]}

    r = bench_env.median_rounds(3, measure)
    assert r["ratio"] == 0.5
    assert r.span["ratio"] == (0.5, 0.5)
    assert r["env"] == 20.0 and r.span["env"] == (10.0, 40.0)
    assert bench_env._with_span(r, "env") == "20.00 [10.00, 40.00]"


def test_phase_split_recovers_a_cost_per_step_and_per_robot(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Synthetic costs (s per vector-env step): part k costs fixed[k] + per_robot[k] * n.
    fixed = dict(zip(bench_env.PHASES, (100e-6, 0.0, 200e-6, 50e-6), strict=True))
    per_robot = dict(zip(bench_env.PHASES, (10e-6, 90e-6, 5e-6, 2e-6), strict=True))

    def costs(sizes: list[int], steps: int) -> dict[int, dict[str, float]]:
        return {n: {k: fixed[k] + per_robot[k] * n for k in bench_env.PHASES} for n in sizes}

    monkeypatch.setattr(bench_env, "phase_costs", costs)
    bench_env.print_phases([8, 64, 256], steps=10)
    out = capsys.readouterr().out
    rows = {}
    for line in out.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 6 and cells[0] in (*bench_env.PHASES, "all"):
            rows[cells[0]] = [float(c) for c in cells[1:]]
    assert set(rows) == {*bench_env.PHASES, "all"}
    for key in bench_env.PHASES:
        *at_sizes, step_us, robot_us = rows[key]
        for n, at in zip((8, 64, 256), at_sizes, strict=True):
            assert at == pytest.approx(
                (fixed[key] / n + per_robot[key]) * 1e6, abs=0.051
            )  # 1 decimal
        assert step_us == pytest.approx(fixed[key] * 1e6, abs=0.5)
        assert robot_us == pytest.approx(per_robot[key] * 1e6, abs=0.05)
    assert rows["all"][3] == pytest.approx(350.0, abs=0.5)
    assert rows["all"][4] == pytest.approx(107.0, abs=0.05)
    share = 90e-6 * 256 / sum(fixed[k] + per_robot[k] * 256 for k in bench_env.PHASES)
    assert f"physics {share:.1%} of the step" in out


def test_phases_of_real_robots(capsys: pytest.CaptureFixture[str]) -> None:
    assert bench_env.main(["--phases", "2,3", "--steps", "4"]) == 0
    out = capsys.readouterr().out
    for key in (*bench_env.PHASES, "all"):
        line = next(x for x in out.splitlines() if x.startswith(f"| {key} |"))
        values = [float(c) for c in line.strip("|").split("|")[1:]]
        assert len(values) == 4, line
        assert min(values[:2]) > 0.0, line  # every part takes time at each N
    assert re.search(r"at N=3: physics \d+\.\d% of the step", out)


@pytest.mark.parametrize("phases", ["0,64", "x", "-3"])
def test_bad_phase_sizes_are_refused(phases: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        bench_env.main(["--phases", phases])
    assert "--phases: expected" in capsys.readouterr().err


def test_phase_split_says_when_the_cost_per_robot_is_not_constant(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Past the caches every part slows down per robot: a straight line through such
    # points has a negative cost per step, which must not be printed as a finding alone.
    def costs(sizes: list[int], steps: int) -> dict[int, dict[str, float]]:
        return {n: {k: (10e-6 + 0.05e-6 * n) * n for k in bench_env.PHASES} for n in sizes}

    monkeypatch.setattr(bench_env, "phase_costs", costs)
    bench_env.print_phases([8, 64, 256], steps=10)
    assert "a negative cost per step" in capsys.readouterr().out
    monkeypatch.setattr(
        bench_env,
        "phase_costs",
        lambda sizes, steps: {n: dict.fromkeys(bench_env.PHASES, 1e-4 + 1e-5 * n) for n in sizes},
    )
    bench_env.print_phases([8, 64], steps=10)
    assert "negative" not in capsys.readouterr().out
