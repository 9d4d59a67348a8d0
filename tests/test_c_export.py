"""The exported C module equals the Python integer path bit for bit, and is what it claims.

The C is compiled with the system compiler (``cc -std=c99 -Wall -Wextra -Werror -O2``) and
run by a small driver on a recorded log of > 100 000 samples: the shipped simulated episode
(walking, a push, a fall), synthetic IMU signals through the benchmark's
:class:`~pushbench.envs.sensing.imu.ImuModel` (walking sway, pushes, falls onto the ground with gyro
and accelerometer saturation at the ADC rails, every sensor fault kind) and adversarial raw
counts (uniform over the ADC range, rail to rail). If any output differed, a firmware built
from the export would not be the detector the benchmark measured.
"""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pushbench.baselines.c_export import (
    CFLAGS,
    DRIVER_SOURCE,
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
from pushbench.baselines.classifier import ClassifierParams
from pushbench.baselines.imu_log import ImuLog, read_log, sample_log_path, write_log
from pushbench.baselines.integer_classifier import OUTPUT_FIELDS
from pushbench.envs.sensing.imu import ImuModel, ImuParams

CC = find_c_compiler()
needs_cc = pytest.mark.skipif(
    CC is None,
    reason="no C compiler (cc/gcc/clang) on PATH: the C export cannot be compiled here "
    "(.ci/run installs gcc)",
)
DT = 0.01
G = 9.81
SEGMENT = 2000  # samples per synthetic segment (20 s)
N_SEGMENTS = 50


def _synthetic_counts(rng: np.random.Generator) -> tuple[np.ndarray, dict[str, int]]:
    """(n, 6) counts from ImuModel on synthetic attitude trajectories, and what they cover."""
    # No analog clip, so violent motion reaches the ADC rails (saturation of the counts).
    imu = ImuModel(ImuParams(acc_full_scale_mps2=None), rng)
    t = np.arange(SEGMENT) * DT
    out, cover = [], {"push": 0, "fall": 0, "fault": 0, "violent": 0}
    faults = (("acc_offset", 3.0), ("gyro_drift", 0.4), ("noise", 6.0), ("dropout", 0.4))
    for k in range(N_SEGMENTS):
        f_step = rng.uniform(1.0, 2.5)
        roll = 0.06 * np.sin(2 * np.pi * f_step * t + rng.uniform(0, 6.3))
        pitch = 0.03 * np.sin(4 * np.pi * f_step * t) + rng.uniform(-0.08, 0.08)
        kind = k % 5
        impacts = np.zeros((SEGMENT, 3))
        if kind == 1:  # pushes: a bump of 0.1-0.5 rad in a random direction, then recovery
            cover["push"] += 1
            for t0 in rng.uniform(2, 18, size=3):
                a, d = rng.uniform(0.1, 0.5), rng.uniform(0, 2 * np.pi)
                bump = a * np.exp(-(((t - t0) / 0.25) ** 2))
                roll, pitch = roll + bump * np.sin(d), pitch + bump * np.cos(d)
        elif kind == 2:  # fall: the tilt accelerates to ±90° and the robot lies there
            cover["fall"] += 1
            t0, d = rng.uniform(5, 15), rng.uniform(0, 2 * np.pi)
            tilt = np.clip(0.5 * 12.0 * np.clip(t - t0, 0, None) ** 2, 0, np.pi / 2)
            roll, pitch = roll + tilt * np.sin(d), pitch + tilt * np.cos(d)
            hit = (np.abs(tilt - np.pi / 2) < 1e-9) & (np.abs(np.roll(tilt, 1) - np.pi / 2) > 1e-9)
            impacts[hit] = rng.uniform(-80, 80, size=(int(hit.sum()), 3))  # ground impact
        elif kind == 3:  # violent shaking: rates and accelerations past the ADC range
            cover["violent"] += 1
            roll = roll + 0.6 * np.sin(2 * np.pi * 3.0 * t)
            impacts += rng.normal(0, 30, size=(SEGMENT, 3))
        roll_rate, pitch_rate = np.gradient(roll, DT), np.gradient(pitch, DT)
        acc = np.column_stack(
            [-G * np.sin(pitch), G * np.cos(pitch) * np.sin(roll), G * np.cos(pitch) * np.cos(roll)]
        )
        gyro = np.column_stack([roll_rate, pitch_rate, rng.normal(0, 0.1, SEGMENT)])
        if kind == 4:  # every sensor fault kind, each for one segment at a time
            cover["fault"] += 1
            name, mag = faults[(k // 5) % len(faults)]
            imu.set_fault(name, mag)
        seq = imu.sample_sequence(acc + impacts, gyro)
        if kind == 4:
            imu.clear_fault(name)
        out.append(np.hstack([seq.acc_counts, seq.gyro_counts]))
    return np.vstack(out).astype(np.int64), cover


@pytest.fixture(scope="module")
def stress_log(tmp_path_factory: pytest.TempPathFactory) -> ImuLog:
    """The ≥ 100 000-sample test log, written as a log CSV and read back."""
    rng = np.random.default_rng(20100601)
    real = read_log(sample_log_path()).counts
    synth, cover = _synthetic_counts(rng)
    uniform = rng.integers(0, 1024, size=(3000, 6))
    rails = np.repeat(rng.integers(0, 2, size=(300, 6)) * 1023, 10, axis=0)  # held 100 ms
    counts = np.vstack([real, synth, uniform, rails, real])
    log = ImuLog(time=np.arange(len(counts)) * DT, counts=counts, comments=(json.dumps(cover),))
    path = write_log(tmp_path_factory.mktemp("log") / "stress.csv", log)
    return read_log(path)


@pytest.fixture(scope="module")
def driver(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if CC is None:
        pytest.skip("no C compiler on PATH (.ci/run installs gcc)")
    src = tmp_path_factory.mktemp("c")
    export_c(src)
    return compile_driver(src, src / "build")


def test_stress_log_covers_pushes_falls_saturation_and_faults(stress_log: ImuLog) -> None:
    """Without these the bit-exactness below would leave the extreme paths untested."""
    assert len(stress_log) >= 100_000
    cover = json.loads(stress_log.comments[-1])
    assert min(cover.values()) >= 10, cover
    c = stress_log.counts
    for ch in range(6):  # every channel reaches both ADC rails somewhere
        assert (c[:, ch] == 0).any() and (c[:, ch] == 1023).any(), ch


@needs_cc
def test_c_equals_python_integer_path_bit_for_bit(stress_log: ImuLog, driver: Path) -> None:
    det = build_detector()
    py = det.replay(stress_log.counts)
    c = replay_c(driver, stress_log.counts)
    assert c.shape == py.shape == (len(stress_log), len(OUTPUT_FIELDS))
    diff = np.argwhere(c != py)
    assert diff.size == 0, (
        f"{len(np.unique(diff[:, 0]))} samples differ; first at sample {diff[0, 0]}, "
        f"field {OUTPUT_FIELDS[diff[0, 1]]}: C {c[diff[0, 0]]}, Python {py[diff[0, 0]]}"
    )
    # The log exercises the classifier's whole output range, not just a quiet robot.
    col = {name: py[:, i] for i, name in enumerate(OUTPUT_FIELDS)}
    assert 0.05 < col["unstable"].mean() < 0.95
    assert (col["direction_cdeg"] == -1).sum() < len(py)
    for q in range(4):  # fall directions in every quadrant
        assert ((col["direction_cdeg"] // 9000) == q).any()
    # Filter states reach far beyond a standing robot (falls to ±90°: S·π/2 ≈ 2.2e5).
    assert np.abs(col["phi_pitch"]).max() > 1.5e5
    for name, bound in det.filter.worst_case.items():
        if name in ("phi", "omega"):
            key = f"{name}_roll", f"{name}_pitch"
            assert np.abs(py[:, [OUTPUT_FIELDS.index(k) for k in key]]).max() <= bound


@needs_cc
def test_out_of_range_counts_are_refused_and_leave_the_state(driver: Path) -> None:
    """The overflow proof holds only inside the ADC range: C and Python refuse the rest."""
    counts = np.array(
        [[512, 512, 600, 512, 512, 512], [512, 1024, 600, 512, 512, 512]]
        + [[-1, 512, 600, 512, 512, 512]]
        + [[500, 530, 600, 520, 505, 512]] * 3
    )
    det = build_detector()
    py, c = det.replay(counts), replay_c(driver, counts)
    np.testing.assert_array_equal(c, py)
    assert c[:, 0].tolist() == [0, 1, 1, 0, 0, 0]
    assert not c[1:3, 1:].any()
    # Refused samples leave no trace: same outputs as the log without them.
    np.testing.assert_array_equal(c[3:], det.replay(np.delete(counts, [1, 2], axis=0))[1:])


@needs_cc
def test_params_file_changes_the_constants_and_c_follows(tmp_path: Path) -> None:
    """Other Q/R, calibration and classifier (memory on, per-axis bounds): still bit-exact,
    so the template reads its constants from the objects instead of fixing them."""
    params = {
        "filter": {
            "Q": [[4e-5, 0], [0, 1e-2]],
            "R": [[1e-2, 0], [0, 1e-3]],
            "state_shift": 3,
            "calibration": {"acc_zero": [500, 520, 512], "gyro_zero": 505},
        },
        "classifier": {
            "alpha_omega": [0.25, 0.15],
            "beta": 0.03,
            "roll_bound": 0.3,
            "pitch_bounds": [0.25, "inf"],
            "lateral_bound": 0.4,
            "memory": True,
        },
    }
    pfile = tmp_path / "p.json"
    pfile.write_text(json.dumps(params))
    _, digest = export_c(tmp_path / "c", pfile)
    assert digest != params_hash(build_detector())
    exe = compile_driver(tmp_path / "c", tmp_path / "build")
    det = build_detector(*load_params(pfile))
    assert det.classifier.memory and det.filter.calibration.acc_zero == (500, 520, 512)
    rng = np.random.default_rng(3)
    counts = np.vstack(
        [
            read_log(sample_log_path()).counts,
            np.clip(512 + np.cumsum(rng.integers(-4, 5, size=(20_000, 6)), axis=0), 0, 1023),
        ]
    )
    py = det.replay(counts)
    np.testing.assert_array_equal(replay_c(exe, counts), py)
    assert py[:, OUTPUT_FIELDS.index("unstable")].any()
    default = build_detector().replay(counts)
    assert not np.array_equal(py, default)  # the parameters did reach the outputs


def test_export_is_deterministic_and_carries_the_hash(tmp_path: Path) -> None:
    a, ha = export_c(tmp_path / "a")
    b, hb = export_c(tmp_path / "b")
    assert ha == hb and re.fullmatch(r"[0-9a-f]{64}", ha)
    for pa, pb in zip(a, b, strict=True):
        assert pa.read_bytes() == pb.read_bytes()
        assert ha in pa.read_text()
    other = build_detector(params=ClassifierParams(forward_bound=0.25))
    assert params_hash(other) != ha
    assert generate_c(other)[SOURCE_NAME] != (tmp_path / "a" / SOURCE_NAME).read_text()


# sha256 of the paper filter's module (header, source) and of its parameters, as exported
# before the bias filter became an option (commit 9702862): defaults and a parameters file.
PINNED_DEFAULT = (
    "31d5a59ea4a1f549473db8491d72323f062052ef697ccae7a69b34bdae53f283",
    "a836a9f69cec4c966950eed9680f8e6331933e2194bd73ede33f94daa3495e57",
    "85a4865b6ecb47ff89ad1673c35cf31a93a71b95b8f7f792ef6d895e05554683",
)
PINNED_PARAMS_FILE = (
    "b989dd31a30d3b4164062cd5bcefed04db216aed704cc19a4151bb83292fb698",
    "327d909a8685326a90016e0d11e68a5910980a0b39382b4ed783f658aeef446f",
    "467c7dc2ba3eca307d93184249fe77d951b5ba05735484aaba9d054e188438b4",
)


def test_paper_filter_export_is_pinned_byte_for_byte(tmp_path: Path) -> None:
    """The paper filter's files, default and from a parameters file, are the ones exported
    before the bias filter became an option. If this fails, the template or the spec changed
    the firmware of every robot that regenerates it (a changed default Q/R, calibration or
    classifier bound also lands here: then update the digests on purpose)."""
    params = {
        "filter": {
            "Q": [[4e-5, 0], [0, 1e-2]],
            "R": [[1e-2, 0], [0, 1e-3]],
            "state_shift": 3,
            "calibration": {"acc_zero": [500, 520, 512], "gyro_zero": 505},
        },
        "classifier": {
            "alpha_omega": [0.25, 0.15],
            "beta": 0.03,
            "roll_bound": 0.3,
            "pitch_bounds": [0.25, "inf"],
            "lateral_bound": 0.4,
            "memory": True,
        },
    }
    pfile = tmp_path / "p.json"
    pfile.write_text(json.dumps(params))
    for pinned, args in ((PINNED_DEFAULT, ()), (PINNED_PARAMS_FILE, (pfile,))):
        out = tmp_path / str(len(args))
        _, digest = export_c(out, *args)
        texts = [(out / name).read_bytes() for name in (HEADER_NAME, SOURCE_NAME)]
        assert (digest, *(hashlib.sha256(t).hexdigest() for t in texts)) == pinned


def test_update_path_is_integer_only() -> None:
    """No floating point, libm or heap in the module (the driver may use them)."""
    files = generate_c(build_detector())
    text = files[HEADER_NAME] + files[SOURCE_NAME]
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)  # comments may say "float"
    for word in ("float", "double", "malloc", "calloc", "realloc", "free", "math.h", "sqrt"):
        assert not re.search(rf"\b{re.escape(word)}\b", code), word
    assert "#include" in code and set(re.findall(r"#include\s+[<\"]([^>\"]+)", code)) == {
        "stdint.h",
        HEADER_NAME,
    }
    assert "malloc" in DRIVER_SOURCE  # the check above can see the words it bans


@needs_cc
def test_state_struct_and_object_size(tmp_path: Path) -> None:
    """State is one 32-byte struct (4 int32 filter + 2 int32 neutral + int64 memory)."""
    export_c(tmp_path)
    exe = compile_driver(tmp_path, tmp_path / "build")
    out = subprocess.run([str(exe), "sizeof"], capture_output=True, text=True, check=True)
    assert int(out.stdout) == 4 * 6 + 8
    assert "-Werror" in CFLAGS and "-std=c99" in CFLAGS
    assert (tmp_path / "build" / "pushbench_detector.o").stat().st_size > 0


@needs_cc
def test_bench_detector_prints_both_paths_from_one_run(capsys: pytest.CaptureFixture[str]) -> None:
    from pushbench.scripts.bench_detector import main

    assert main(["--c-updates", "20000", "--py-updates", "200"]) == 0
    out = capsys.readouterr().out
    assert "C pushbench_update" in out and "Python update_one, gain='paper'" in out
    assert "sizeof(pushbench_state) = 32 bytes" in out and "text" in out


def test_classifier_agreement_counts_disagreements() -> None:
    """Samples where the integer flag differs, and episodes whose first alarm differs."""
    from pushbench.scripts.classifier_agreement import episode_flags, summarise

    a = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 1], [0, 0, 1]], dtype=bool)
    b = np.array([[0, 0, 0], [0, 0, 0]], dtype=bool)
    s = summarise([{"flags": a}, {"flags": b}])
    assert s["samples"] == 6 and s["alarmed_episodes"] == 1
    assert s["sample_disagree_vs_float_paper"] == pytest.approx(2 / 6)  # rows 1 and 3 of a
    assert s["sample_disagree_vs_float_int_filter"] == pytest.approx(1 / 6)  # row 3 of a
    assert s["first_alarm_differs_vs_float_paper"] == pytest.approx(0.5)  # 1 vs 2
    assert s["first_alarm_differs_vs_float_int_filter"] == 0.0
    r = episode_flags("stand-push-v0", 0)  # the reset sample, then one per step
    assert r["flags"].shape[1] == 3 and 2 <= r["flags"].shape[0] <= round(6.0 / DT) + 1
    assert np.mean(r["flags"][:, 1] != r["flags"][:, 2]) < 0.05


def test_params_file_errors_name_the_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    for text, match in (
        ('{"filter": {"q": 1}}', r"unknown filter keys \['q'\]"),
        ('{"classifier": {"lateral": 1}}', r"unknown classifier keys \['lateral'\]"),
        ('{"filters": {}}', "must be a JSON object with the keys"),
        ('{"filter": {"calibration": {"zero": 1}}}', "filter.calibration"),
        ("{not json", "is not valid JSON"),
    ):
        bad.write_text(text)
        with pytest.raises(ValueError, match=match):
            load_params(bad)
    with pytest.raises(ValueError, match="cannot read"):
        load_params(tmp_path / "missing.json")
    bad.write_text('{"classifier": {"beta": 2}}')
    with pytest.raises(ValueError, match="beta"):
        load_params(bad)
