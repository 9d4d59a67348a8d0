"""The IMU log format, ``pushbench detect`` and ``pushbench record-log``.

A log from the benchmark and a log from a robot go through the same reader; if it
accepted a malformed row, a gap or a clipped value silently, a replay would run the filter
on data that is not what the robot saw, at the wrong rate.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from pushbench.baselines.imu_log import (
    COUNT_COLUMNS,
    ImuLog,
    parse_column_map,
    read_log,
    sample_log_path,
    write_log,
)
from pushbench.baselines.integer_classifier import OUTPUT_FIELDS, IntegerDetector
from pushbench.envs.sensing.imu_calibration import ImuCalibration
from pushbench.scripts import cli
from pushbench.scripts.detect import main as detect_main
from pushbench.scripts.record_log import record_episode


def _write(path: Path, lines: list[str]) -> Path:
    path.write_text("\n".join(lines) + "\n")
    return path


HEADER = "time,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z"


def test_round_trip_keeps_counts_time_extras_and_comments(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    log = ImuLog(
        time=np.arange(50) * 0.01,
        counts=rng.integers(0, 1024, size=(50, 6)),
        extra={"true_pitch": rng.normal(size=50), "dropped": np.zeros(50)},
        comments=("seed: 3",),
    )
    back = read_log(write_log(tmp_path / "a.csv", log))
    np.testing.assert_array_equal(back.counts, log.counts)
    np.testing.assert_allclose(back.time, log.time, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(back.extra["true_pitch"], log.extra["true_pitch"])
    assert back.comments[-1] == "seed: 3" and back.comments[0].startswith("pushbench-imu-log")


@pytest.mark.parametrize(
    ("row", "match"),
    [
        ("0.02,512,5x2,512,512,512,512", r"line 4, column 'acc_y': '5x2' is not an integer"),
        ("0.02,512,512,512,512,512", r"line 4: 6 fields, the header has 7"),
        ("0.02,512,512,512,512,1024,512", r"line 4, column 'gyro_y'.*outside the ADC range"),
        ("0.01,512,512,512,512,512,512", r"line 4: time 0.01 s does not increase"),
        ("0.05,512,512,512,512,512,512", r"line 4: gap of 0.04 s after 0.01 s"),
        ("nan,512,512,512,512,512,512", r"line 4, column 'time': 'nan' is not finite"),
    ],
)
def test_malformed_rows_name_line_and_column(tmp_path: Path, row: str, match: str) -> None:
    good = ["0.0,512,512,600,512,512,512", "0.01,512,512,600,512,512,512"]
    path = _write(tmp_path / "bad.csv", [HEADER, *good, row])
    with pytest.raises(ValueError, match=match):
        read_log(path)


def test_missing_columns_and_bad_options_are_refused(tmp_path: Path) -> None:
    path = _write(tmp_path / "m.csv", ["time,acc_x,acc_y", "0,1,2"])
    with pytest.raises(ValueError, match=r"lacks the columns acc_z \(CSV column .acc_z.\), gyro_x"):
        read_log(path)
    with pytest.raises(ValueError, match="units="):
        read_log(path, units="volts")
    with pytest.raises(ValueError, match="is not one of"):
        parse_column_map("accel_x=ax")
    with pytest.raises(ValueError, match="NAME=HEADER"):
        parse_column_map("acc_x")
    with pytest.raises(ValueError, match="cannot read"):
        read_log(tmp_path / "nope.csv")


def test_si_log_with_a_column_map_gives_the_same_counts(tmp_path: Path) -> None:
    """SI values are (count − zero)/sensitivity of the calibration: reading them back
    through the same calibration must give the counts exactly (no clipping, no drift)."""
    src = read_log(sample_log_path())
    cal = ImuCalibration(acc_zero=(510, 515, 500), gyro_zero=508, acc_counts_per_mps2=9.3)
    zeros = np.array([*cal.acc_zero, *cal.gyro_zero])
    sens = np.array([cal.acc_counts_per_mps2] * 3 + [cal.gyro_counts_per_radps] * 3)
    si = (src.counts - zeros) / sens
    names = ["t_s", "ax", "ay", "az", "wx", "wy", "wz"]
    with (tmp_path / "si.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for t, row in zip(src.time, si, strict=True):
            w.writerow([repr(float(t)), *(repr(float(v)) for v in row)])
    cmap = dict(zip(("time", *COUNT_COLUMNS), names, strict=True))
    back = read_log(tmp_path / "si.csv", cal, units="si", columns=cmap)
    np.testing.assert_array_equal(back.counts, src.counts)
    # A value past the ADC range is an error, not a clipped count.
    with (tmp_path / "si.csv").open("a") as fh:
        fh.write(f"{float(src.time[-1]) + 0.01!r},0,1000.0,0,0,0,0\n")
    with pytest.raises(ValueError, match=r"column 'ay': '1000.0' is \d+ counts, outside"):
        read_log(tmp_path / "si.csv", cal, units="si", columns=cmap)


def test_detect_on_the_shipped_log_writes_the_detections_and_the_plot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = read_log(sample_log_path())
    fall = next(c for c in log.comments if c.startswith("fell:"))
    assert fall.startswith("fell: True at ")  # the shipped episode is a push and a fall
    fall_time = float(fall.split(" at ")[1].split()[0])
    assert cli.main(["detect", "--log", str(sample_log_path()), "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert str(tmp_path / "detections.png") in printed
    assert (tmp_path / "detections.png").stat().st_size > 20_000
    with (tmp_path / "detections.csv").open() as fh:
        rows = list(csv.reader(fh))
    header, data = rows[1], rows[2:]
    assert len(data) == len(log)
    ints = np.array([[int(r[header.index(n)]) for n in OUTPUT_FIELDS[1:]] for r in data])
    np.testing.assert_array_equal(ints, IntegerDetector().replay(log.counts)[:, 1:])
    unstable = ints[:, OUTPUT_FIELDS.index("unstable") - 1].astype(bool)
    first = log.time[np.flatnonzero(unstable)[0]]
    assert 0.1 <= fall_time - first <= 1.0  # alarms ahead of the fall, not all along
    pitch = np.array([float(r[header.index("pitch")]) for r in data])
    assert pitch[-1] > 0.4  # it fell forward (pitch > 0 is nose down)


def test_detect_reports_a_bad_log_as_a_usage_error(tmp_path: Path) -> None:
    path = _write(tmp_path / "bad.csv", [HEADER, "0,512,512,600,512,512,512", "0.5,5,5,5,5,5,5"])
    with pytest.raises(SystemExit) as exc:
        detect_main(["--log", str(path), "--out", str(tmp_path / "o")])
    assert exc.value.code == 2


def test_record_log_is_what_the_env_fed_its_filter(tmp_path: Path) -> None:
    """The logged counts are the env's own IMU counts for that episode (same seed)."""
    from pushbench.baselines.evaluation import EpisodeSpec, make_env
    from pushbench.envs.suites import load_suite

    log = record_episode("stand-push-v0", "0", duration=0.5)
    assert len(log) == 51 and np.allclose(np.diff(log.time), 0.01)
    spec = EpisodeSpec.from_suite(load_suite("stand-push-v0"), 0, "no-reflex")
    env = make_env(spec)
    _, info = env.reset(seed=spec.seed)
    counts = [np.concatenate([info["imu_counts"]["acc"], info["imu_counts"]["gyro"]])]
    for _ in range(50):
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        counts.append(np.concatenate([info["imu_counts"]["acc"], info["imu_counts"]["gyro"]]))
    env.close()
    np.testing.assert_array_equal(log.counts, np.array(counts))
    path = write_log(tmp_path / "r.csv", log)
    assert read_log(path).comments[2].startswith("source: pushbench record-log --suite")
    with pytest.raises(ValueError, match="episode="):
        record_episode("stand-push-v0", "no-such-episode")


def test_commands_are_registered() -> None:
    for name in ("export-c", "detect", "record-log", "bench-detector", "classifier-agreement"):
        assert name in cli.COMMANDS
