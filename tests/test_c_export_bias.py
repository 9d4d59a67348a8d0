"""``pushbench export-c --filter fixed_point_bias``: the C module with the gyro-bias filter.

The Python integer path of :class:`IntegerDetector(filter="fixed_point_bias")` is first held
to the bias filter's own integer arithmetic (``FixedPointBiasKalmanFilter._step`` through its
``update``, and its int64 checked mode), then the compiled C to that path, every output and
the raw bias state, bit for bit: on the shipped log, on IMU signals with a gyro bias that
drifts (long runs in which the bias state moves far from zero), and on raw counts at and
next to the ADC rails. The paper filter's export is pinned byte for byte in
``tests/test_c_export.py``.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pushbench.baselines.c_export import (
    BIAS_OUTPUT_FIELDS,
    HEADER_NAME,
    SOURCE_NAME,
    build_detector,
    compile_driver,
    export_c,
    find_c_compiler,
    generate_c,
    load_params,
    params_hash,
    replay_c,
)
from pushbench.baselines.imu_log import read_log, sample_log_path
from pushbench.baselines.integer_bias_step import BiasFilterStepper
from pushbench.baselines.integer_classifier import IntegerDetector
from pushbench.envs.sensing.bias_filter import FixedPointBiasKalmanFilter
from pushbench.envs.sensing.imu import ImuModel, ImuParams

CC = find_c_compiler()
needs_cc = pytest.mark.skipif(
    CC is None,
    reason="no C compiler (cc/gcc/clang) on PATH: the C export cannot be compiled here "
    "(.ci/run installs gcc)",
)
BIAS = {"filter": "fixed_point_bias"}
DT, G = 0.01, 9.81
COL = {name: i for i, name in enumerate(BIAS_OUTPUT_FIELDS)}


def _drifting_bias_counts(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 6) counts of a robot that stands, sways, walks and is pushed, seen by a gyro with
    a large initial bias (0.05 rad/s ≈ 7 counts) that drifts as a random walk."""
    params = ImuParams(
        gyro_bias_radps=(0.05, -0.04, 0.0), gyro_bias_random_walk=0.01, acc_full_scale_mps2=None
    )
    imu = ImuModel(params, rng)
    t = np.arange(n) * DT
    roll = 0.05 * np.sin(2 * np.pi * 0.3 * t) + 0.04 * np.sin(2 * np.pi * 1.7 * t)
    pitch = 0.03 * np.sin(2 * np.pi * 0.2 * t + 1.0)
    for t0 in rng.uniform(10, t[-1] - 10, size=8):  # pushes of up to 0.5 rad
        bump = rng.uniform(0.1, 0.5) * np.exp(-(((t - t0) / 0.3) ** 2))
        d = rng.uniform(0, 2 * np.pi)
        roll, pitch = roll + bump * np.sin(d), pitch + bump * np.cos(d)
    acc = np.column_stack(
        [-G * np.sin(pitch), G * np.cos(pitch) * np.sin(roll), G * np.cos(pitch) * np.cos(roll)]
    )
    gyro = np.column_stack([np.gradient(roll, DT), np.gradient(pitch, DT), np.zeros(n)])
    seq = imu.sample_sequence(acc, gyro)
    return np.hstack([seq.acc_counts, seq.gyro_counts]).astype(np.int64)


def _rail_counts(rng: np.random.Generator) -> np.ndarray:
    """Raw counts at and next to the ADC limits: held rails, rail-to-rail every sample (the
    largest innovations), {0, 1, 1022, 1023} at random, and uniform counts."""
    held = np.repeat(rng.integers(0, 2, size=(200, 6)) * 1023, 25, axis=0)
    flip = np.tile([[0] * 6, [1023] * 6], (2000, 1))
    flip[::2, 3:] = 1023  # acc low while gyro high, then the reverse
    flip[1::2, 3:] = 0
    edge = rng.choice([0, 1, 1022, 1023], size=(4000, 6))
    uniform = rng.integers(0, 1024, size=(4000, 6))
    return np.vstack([held, flip, edge, uniform])


@pytest.fixture(scope="module")
def bias_counts() -> np.ndarray:
    """≈ 60 000 samples: the shipped log, 5 min of a drifting gyro bias, the ADC rails, and a
    10 min still robot with a 6-count gyro offset on x and −4 on y (the bias converges)."""
    rng = np.random.default_rng(20240601)
    still = np.tile([512, 512, 612, 518, 508, 512], (60_000, 1))
    still[:, 3:5] += rng.integers(-1, 2, size=(60_000, 2))  # one count of noise
    return np.vstack(
        [
            read_log(sample_log_path()).counts,
            _drifting_bias_counts(rng, 30_000),
            _rail_counts(rng),
            still,
        ]
    )


@pytest.fixture(scope="module")
def bias_driver(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if CC is None:
        pytest.skip("no C compiler on PATH (.ci/run installs gcc)")
    src = tmp_path_factory.mktemp("cbias")
    export_c(src, filter="fixed_point_bias")
    return compile_driver(src, src / "build")


def test_python_path_equals_the_bias_filters_integer_arithmetic() -> None:
    """The stepper (Python ints, what the C is compared with) against the filter's own
    ``_step`` in int32 and in checked int64, rail to rail. If this failed, the detector
    (and so the C) would not run the filter the benchmark evaluates; the checked filter
    would also say if an intermediate left the proof's bounds."""
    rng = np.random.default_rng(7)
    counts = np.vstack([_rail_counts(rng)[::3], _drifting_bias_counts(rng, 3000)])
    fast = FixedPointBiasKalmanFilter(1, gain="integer")
    checked = FixedPointBiasKalmanFilter(1, gain="integer", checked=True)
    stepper = BiasFilterStepper(FixedPointBiasKalmanFilter(1, gain="integer"))
    bias_seen = []
    for row in counts:
        phi, omega = stepper.update_one_raw(row[:3].tolist(), row[3:].tolist())
        for f in (fast, checked):
            f.update(row[None, :3], row[None, 3:])
            st = f.raw_state
            assert (phi, omega, list(stepper.bias)) == (
                st.angle[0].tolist(),
                st.rate[0].tolist(),
                st.bias[0].tolist(),
            ), row
        bias_seen.append(stepper.bias)
    assert np.ptp(np.array(bias_seen), axis=0).min() > 1e5  # the bias state did move
    wc = checked.worst_case
    assert all(v <= wc[name] for name, v in checked.max_abs_seen.items())


@needs_cc
def test_bias_c_equals_python_bit_for_bit(bias_counts: np.ndarray, bias_driver: Path) -> None:
    """Every output and the raw bias, every sample: if any differed, a firmware built from
    the bias export would not be the detector the Python path (the benchmark's) is."""
    det = build_detector(BIAS)
    py = det.replay(bias_counts)
    c = replay_c(bias_driver, bias_counts)
    assert c.shape == py.shape == (len(bias_counts), len(BIAS_OUTPUT_FIELDS))
    diff = np.argwhere(c != py)
    assert diff.size == 0, (
        f"{len(np.unique(diff[:, 0]))} samples differ; first at sample {diff[0, 0]}, "
        f"field {BIAS_OUTPUT_FIELDS[diff[0, 1]]}: C {c[diff[0, 0]]}, Python {py[diff[0, 0]]}"
    )
    # What the comparison covered: alarms and quiet, states far out, a bias that moved.
    assert 0.01 < py[:, COL["unstable"]].mean() < 0.9
    wc = det.filter.worst_case
    for name in ("phi", "omega", "bias"):
        peak = np.abs(py[:, [COL[f"{name}_roll"], COL[f"{name}_pitch"]]]).max()
        assert 0 < peak <= wc[name], name


@needs_cc
def test_long_still_run_bias_converges_in_c_and_python(
    bias_counts: np.ndarray, bias_driver: Path
) -> None:
    """10 min still with gyro offsets of +6 / −4 counts: the bias state must end near them
    (6 × omega_scale × 2^sb raw) in both paths, and the bias-corrected rate near 0. If the C
    mishandled the bias shift (a plain >> of a negative bias, the rounding), the roll and
    pitch biases, of opposite signs, would part from Python over the run."""
    tail = bias_counts[-60_000:]
    py = build_detector(BIAS).replay(tail)
    np.testing.assert_array_equal(replay_c(bias_driver, tail), py)
    k = IntegerDetector(filter="fixed_point_bias").filter.integer_constants
    unit = k["omega_scale"] << k["sb"]  # raw bias per count of gyro offset
    end = py[-1000:]
    assert np.allclose(end[:, COL["bias_roll"]] / unit, 6, atol=0.5)
    assert np.allclose(end[:, COL["bias_pitch"]] / unit, -4, atol=0.5)
    assert np.abs(end[:, [COL["omega_roll"], COL["omega_pitch"]]]).max() < 2 * k["omega_scale"]


@needs_cc
def test_bias_out_of_range_counts_are_refused_and_leave_the_state(bias_driver: Path) -> None:
    """Counts just outside [0, 1023] are refused by both paths with the state (bias too)
    untouched: the overflow proof holds only inside the ADC range."""
    counts = np.array(
        [[1023, 0, 1023, 0, 1023, 0], [1024, 0, 1023, 0, 1023, 0], [0, 0, 0, -1, 0, 0]]
        + [[1023, 0, 1023, 0, 1023, 0], [1, 1022, 1, 1022, 1, 1022]] * 3
    )
    det = build_detector(BIAS)
    py, c = det.replay(counts), replay_c(bias_driver, counts)
    np.testing.assert_array_equal(c, py)
    assert c[:, 0].tolist() == [0, 1, 1] + [0] * 6
    assert not c[1:3, 1:].any()
    np.testing.assert_array_equal(c[3:], det.replay(np.delete(counts, [1, 2], axis=0))[1:])


@needs_cc
def test_bias_params_file_reaches_the_c(tmp_path: Path) -> None:
    """Another Q (3×3), R, state and bias shifts, calibration and classifier through the
    parameters file: still bit-exact, and different from the defaults, so the template reads
    the bias filter's constants from the object instead of fixing them."""
    params = {
        "filter": {
            "kind": "fixed_point_bias",
            "Q": [[1e-6, 0, 0], [0, 5e-2, 0], [0, 0, 1e-8]],
            "R": [[2e-2, 0], [0, 1e-3]],
            "state_shift": 3,
            "bias_shift": 6,
            "calibration": {"acc_zero": [500, 520, 512], "gyro_zero": 505},
        },
        "classifier": {"beta": 0.03, "lateral_bound": 0.4, "memory": True},
    }
    pfile = tmp_path / "p.json"
    pfile.write_text(json.dumps(params))
    _, digest = export_c(tmp_path / "c", pfile)
    assert digest != params_hash(build_detector(BIAS))
    det = build_detector(*load_params(pfile))
    assert det.filter_kind == "fixed_point_bias" and det.filter.bias_shift == 6
    exe = compile_driver(tmp_path / "c", tmp_path / "build")
    rng = np.random.default_rng(11)
    counts = np.vstack([_drifting_bias_counts(rng, 8000), _rail_counts(rng)[::4]])
    py = det.replay(counts)
    np.testing.assert_array_equal(replay_c(exe, counts), py)
    assert not np.array_equal(py, build_detector(BIAS).replay(counts))


def test_bias_module_is_integer_only_and_names_its_filter() -> None:
    """No float, libm or heap in the bias module either, and it says which filter it is
    (PUSHBENCH_HAS_BIAS, the bias shift, the kind in the hashed spec)."""
    det = build_detector(BIAS)
    files = generate_c(det)
    text = files[HEADER_NAME] + files[SOURCE_NAME]
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    for word in ("float", "double", "malloc", "calloc", "realloc", "free", "math.h", "sqrt"):
        assert not re.search(rf"\b{re.escape(word)}\b", code), word
    assert set(re.findall(r"#include\s+[<\"]([^>\"]+)", code)) == {"stdint.h", HEADER_NAME}
    assert "#define PUSHBENCH_HAS_BIAS 1" in code
    assert f"#define PUSHBENCH_BIAS_SHIFT {det.filter.bias_shift}" in code
    assert "fixed_point_bias" in files[HEADER_NAME]
    assert params_hash(det) != params_hash(build_detector())


@needs_cc
def test_bias_state_struct_size(tmp_path: Path) -> None:
    """48 bytes: 6 int32 filter states (angle, rate, bias × 2), the int64 neutral × 2 that
    the bias filter's larger bounds need, the int64 memory."""
    export_c(tmp_path, filter="fixed_point_bias")
    exe = compile_driver(tmp_path, tmp_path / "build")
    out = subprocess.run([str(exe), "sizeof"], capture_output=True, text=True, check=True)
    assert int(out.stdout) == 6 * 4 + 2 * 8 + 8


def test_filter_choice_in_params_and_detector_errors(tmp_path: Path) -> None:
    """A bad filter kind is one line naming the field, the value and the allowed values;
    the bias filter's own keys stay unknown to the paper filter."""
    bad = tmp_path / "bad.json"
    bad.write_text('{"filter": {"kind": "kalman"}}')
    with pytest.raises(
        ValueError, match=r"filter\.kind='kalman' is not one of the allowed values \('fixed_point'"
    ):
        load_params(bad)
    bad.write_text('{"filter": {"bias_shift": 4}}')
    with pytest.raises(ValueError, match=r"unknown filter keys \['bias_shift'\]"):
        load_params(bad)
    bad.write_text('{"filter": {"kind": "fixed_point_bias", "bias_shift": 4}}')
    assert load_params(bad)[0] == {"filter": "fixed_point_bias", "bias_shift": 4}
    with pytest.raises(ValueError, match=r"filter='float' is not one of the allowed values"):
        IntegerDetector(filter="float")
    with pytest.raises(ValueError, match="gain='paper'"):
        IntegerDetector(filter="fixed_point_bias", gain="paper")


def test_export_c_cli_filter_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--filter fixed_point_bias`` writes the bias module (over the params file's kind),
    ``--filter fixed_point`` the default one, and a bad value is refused by argparse."""
    from pushbench.scripts.export_c import main

    assert main(["--out", str(tmp_path / "b"), "--filter", "fixed_point_bias"]) == 0
    digest = params_hash(build_detector(BIAS))
    assert f"params sha256 {digest}" in capsys.readouterr().out
    assert (tmp_path / "b" / SOURCE_NAME).read_text() == generate_c(build_detector(BIAS))[
        SOURCE_NAME
    ]
    pfile = tmp_path / "p.json"
    pfile.write_text('{"filter": {"kind": "fixed_point_bias"}}')
    argv = ["--out", str(tmp_path / "p"), "--params", str(pfile), "--filter", "fixed_point"]
    assert main(argv) == 0
    assert main(["--out", str(tmp_path / "d"), "--filter", "fixed_point"]) == 0
    export_c(tmp_path / "plain")
    for name in (HEADER_NAME, SOURCE_NAME):
        plain = (tmp_path / "plain" / name).read_bytes()
        assert (tmp_path / "d" / name).read_bytes() == plain
        assert (tmp_path / "p" / name).read_bytes() == plain
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path / "x"), "--filter", "float"])


@needs_cc
def test_bench_detector_filter_option(capsys: pytest.CaptureFixture[str]) -> None:
    """bench-detector times the bias module and the bias filter when asked."""
    from pushbench.scripts.bench_detector import main

    assert (
        main(["--c-updates", "20000", "--py-updates", "200", "--filter", "fixed_point_bias"]) == 0
    )
    out = capsys.readouterr().out
    assert "Python update_one, gain='integer' (bias filter)" in out
    assert "sizeof(pushbench_state) = 48 bytes" in out
