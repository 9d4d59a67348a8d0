"""The sweep backends: a local Ray writes the records the process backend writes, resumes
the same way, stops on Ctrl-C, and bad options are one line."""

from __future__ import annotations

import json
import socket
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from pushbench.baselines.evaluation import backends, evaluate, read_jsonl, strip_timing
from pushbench.scripts.cli import main
from pushbench.tests.test_evaluation import write_suite

BISECT = {"bisect": True, "bisect_samples": 1, "bisect_range": (0.0, 0.3)}
"""A bisection per direction that ends at its first trial (0.3 N·s is survived): every
bisection record, cheaply."""


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_suite(tmp_path_factory.mktemp("suite"))


@pytest.fixture(scope="module")
def ray_stopped_after() -> Any:
    yield
    backends.shutdown_ray()


def _records(out: Path, name: str) -> list[dict[str, Any]]:
    return sorted((strip_timing(r) for r in read_jsonl(out / name)), key=json.dumps)


def test_local_ray_writes_the_process_backends_records_and_resumes_alike(
    suite_file: Path, tmp_path: Path, ray_stopped_after: None
) -> None:
    """If this fails, --backend ray changes what an episode or a bisection records (beyond
    its wall time), loses or duplicates records when it resumes a folder, or summarises them
    differently."""
    proc, ray_out = tmp_path / "process", tmp_path / "ray"
    evaluate("paper-reflex", str(suite_file), proc, workers=1, progress=False, **BISECT)
    # Ray resumes a folder the way the process backend does: two episodes first, then all.
    evaluate("paper-reflex", str(suite_file), ray_out, workers=2, progress=False,
             episodes=2, backend="ray")  # fmt: skip
    first = {r["id"]: r["wall_time_s"] for r in read_jsonl(ray_out / "episodes.jsonl")}
    assert len(first) == 2
    evaluate("paper-reflex", str(suite_file), ray_out, workers=2, progress=False,
             backend="ray", **BISECT)  # fmt: skip
    resumed = read_jsonl(ray_out / "episodes.jsonl")
    assert len(resumed) == 3  # the third episode added, the first two not rerun
    assert {r["id"]: r["wall_time_s"] for r in resumed if r["id"] in first} == first
    for name in ("episodes.jsonl", "bisection.jsonl"):
        assert _records(ray_out, name) == _records(proc, name), name
    assert len(_records(proc, "bisection.jsonl")) == 8
    assert (ray_out / "summary.json").read_text() == (proc / "summary.json").read_text()


def test_ray_executor_stops_at_ctrl_c_and_cancels_what_is_pending(
    ray_stopped_after: None,
) -> None:
    """If this fails, Ctrl-C under --backend ray waits for (or still runs) every queued job,
    or leaves the Ray unusable for the next sweep."""
    executor = backends.make_executor("ray", 2)
    jobs = [(time.sleep, 0.0)] + [(time.sleep, 60.0)] * 4

    def interrupt(i: int, value: Any) -> None:
        raise KeyboardInterrupt

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        executor.run(jobs, interrupt)
    assert time.perf_counter() - t0 < 40.0  # not after the 60 s sleeps
    assert executor.map(abs, [-1, 2, -3]) == [1, 2, 3]  # in order, on the same Ray


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("address", ["not an address", "10.0.0.1", "host:0", "host:70000"])
def test_a_malformed_address_is_refused_before_anything_starts(address: str) -> None:
    with pytest.raises(ValueError, match=r"--address must be 'auto', HOST:PORT"):
        backends.make_executor("ray", 2, address)


def _one_line(capsys: pytest.CaptureFixture) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


def test_an_unreachable_address_is_one_line_and_exit_2(
    suite_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """If this fails, a wrong --address hangs in Ray's retries or ends in a traceback."""
    address = f"127.0.0.1:{_free_port()}"  # nothing listens there
    argv = ["evaluate", "--policy", "no-reflex", "--suite", str(suite_file), "--no-progress"]
    argv += ["--out", str(tmp_path / "run"), "--backend", "ray", "--address", address]
    t0 = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - t0 < 30.0
    err = _one_line(capsys)
    assert err.startswith("pushbench evaluate: --address") and address in err
    assert main([*argv[:-2], "--address", "nowhere"]) == 2
    assert "--address must be" in _one_line(capsys)
    assert main([*argv[:-4], "--address", address]) == 2  # an address needs --backend ray
    assert "--backend ray" in _one_line(capsys)


def test_backend_ray_without_ray_says_how_to_install_it(
    suite_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture, monkeypatch: Any
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # not installed
    argv = ["evaluate", "--policy", "no-reflex", "--suite", str(suite_file), "--no-progress"]
    argv += ["--out", str(tmp_path / "run"), "--backend", "ray"]
    assert main(argv) == 2
    err = _one_line(capsys)
    assert "needs Ray" in err and "pip install" in err and "[distributed]" in err
    assert not (tmp_path / "run").exists()  # refused before any folder was made
    with pytest.raises(ValueError, match=r"\[distributed\]"):
        evaluate("no-reflex", str(suite_file), tmp_path / "run", backend="ray", progress=False)
