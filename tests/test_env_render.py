"""Rendering: ``render_mode="rgb_array"`` frames and ``RecordVideo`` mp4 files, headless.

The GL backend is ``MUJOCO_GL`` (``tests/conftest.py`` defaults it to ``egl``); if that one
cannot make a context, ``osmesa`` is tried. Each backend is probed in a subprocess first, since
a failed GL initialisation cannot be undone in this process. The tests skip only if no backend
works.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import pushbench  # noqa: F401  (registers the ids)

WIDTH, HEIGHT = 96, 72
_PROBE = (
    "import mujoco\n"
    "ctx = mujoco.GLContext(32, 32)\n"
    "ctx.make_current()\n"
    "model = mujoco.MjModel.from_xml_string('<mujoco/>')\n"
    "con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)\n"
    "print('ok', flush=True)\n"
    "con.free()\n"
    "ctx.free()\n"
)


def _probe(backend: str) -> str | None:
    """None if ``backend`` makes a GL context in a fresh interpreter, else the error."""
    env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=60
        )
    except subprocess.TimeoutExpired:
        return "timed out"
    if proc.returncode == 0 and "ok" in proc.stdout.splitlines():
        return None
    return (proc.stderr.strip().splitlines() or ["no output"])[-1]


@pytest.fixture(scope="module")
def gl_backend() -> str:
    """The first working headless backend, exported to MUJOCO_GL for this process."""
    current = os.environ.get("MUJOCO_GL", "egl")
    candidates = list(dict.fromkeys([current, "egl", "osmesa"]))
    errors: dict[str, str] = {}
    for backend in candidates:
        error = _probe(backend)
        if error is not None:
            errors[backend] = error
            continue
        if backend != current and "OpenGL" in sys.modules:
            errors[backend] = "works, but PyOpenGL was already imported for " + current
            continue
        os.environ["MUJOCO_GL"] = backend
        if "OpenGL" not in sys.modules:
            os.environ["PYOPENGL_PLATFORM"] = backend
        os.environ["PUSHBENCH_TEST_GL_BACKEND"] = backend  # reported by conftest's summary
        print(f"\nrendering with MUJOCO_GL={backend}")
        return backend
    pytest.skip(f"no headless GL backend could be initialised: {errors}")


def test_rgb_array_frame(gl_backend: str) -> None:
    """``render()`` in ``rgb_array`` mode must return an (H, W, 3) uint8 image of the scene:
    not constant, the same when nothing moved, different after the robot moved. A failure
    means videos and the record command show nothing (or a stale frame)."""
    env = gym.make(
        "pushbench/Walk-v1",
        render_mode="rgb_array",
        width=WIDTH,
        height=HEIGHT,
        disturbances="none",
    )
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.shape == (HEIGHT, WIDTH, 3) and frame.dtype == np.uint8
    assert frame.min() != frame.max(), "constant image"
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20, "hardly any colours: empty scene?"
    np.testing.assert_array_equal(env.render(), frame)
    for _ in range(50):
        env.step(np.zeros(3, np.float32))
    moved = env.render()
    assert moved.shape == frame.shape and not np.array_equal(moved, frame)
    env.close()
    env.close()  # closing twice must be harmless


def test_render_without_render_mode_returns_none() -> None:
    """Without a ``render_mode`` ``render()`` must warn and return None (Gymnasium's contract),
    not open a context or raise."""
    env = gym.make("pushbench/Stand-v1", disturbances="none")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    env.close()


def test_record_video_writes_mp4(gl_backend: str, tmp_path: Path) -> None:
    """``gymnasium.wrappers.RecordVideo`` must write a playable mp4 for a short episode, one
    frame per control step plus the reset frame; else ``pushbench record`` and users' video
    scripts produce nothing. (RecordVideo needs ``moviepy``.)"""
    try:
        import imageio_ffmpeg
        import moviepy  # noqa: F401
    except ImportError as exc:
        pytest.fail(f"RecordVideo needs moviepy (and its imageio-ffmpeg) in the test extra: {exc}")
    n_steps = 30
    env = gym.make(
        "pushbench/Stand-v1",
        render_mode="rgb_array",
        width=WIDTH,
        height=HEIGHT,
        disturbances="none",
        max_episode_steps=n_steps,
    )
    env = gym.wrappers.RecordVideo(
        env,
        video_folder=str(tmp_path / "videos"),
        episode_trigger=lambda _: True,
        name_prefix="pushbench",
    )
    env.reset(seed=0)
    truncated = terminated = False
    steps = 0
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step(np.zeros(3, np.float32))
        steps += 1
    env.close()
    assert truncated and steps == n_steps
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1, list(tmp_path.rglob("*"))
    assert videos[0].stat().st_size > 1000
    n_frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(videos[0]))
    assert n_frames == n_steps + 1
    assert seconds == pytest.approx((n_steps + 1) / env.metadata["render_fps"], abs=0.05)
    reader = imageio_ffmpeg.read_frames(str(videos[0]))
    meta = next(reader)
    assert tuple(meta["size"]) == (WIDTH, HEIGHT)
    first = np.frombuffer(next(reader), dtype=np.uint8)
    reader.close()
    assert first.size == WIDTH * HEIGHT * 3 and first.std() > 1.0, "blank video"


def test_demo_video_writes_the_same_episode_twice_side_by_side(
    gl_backend: str, tmp_path: Path
) -> None:
    """``pushbench demo --video``: a GIF of one suite episode, the policy beside the other,
    cropped and labelled; the two halves differ once the pushed episode diverges."""
    from PIL import Image

    from pushbench.baselines.demo_video import make_video
    from pushbench.tests.test_evaluation import write_suite

    suite = write_suite(tmp_path)
    path, episode = make_video(
        tmp_path / "clip.gif", "paper-reflex", "no-reflex", str(suite), "tiny-eval-v0/1",
        before_s=0.0, after_s=1.0, width=96, height=72,
    )  # fmt: skip
    assert episode == "tiny-eval-v0/1"
    with Image.open(path) as im:
        assert im.n_frames >= 5  # 1 s at 12.5 fps; Pillow merges identical frames
        assert im.size[0] > 2 * im.size[1] * 0.9  # two panels side by side
    with pytest.raises(ValueError, match=r"--video must end in \.gif or \.mp4"):
        make_video(tmp_path / "clip.avi", "no-reflex", "no-reflex", str(suite), "tiny-eval-v0/0",
                   after_s=0.1, width=32, height=24)  # fmt: skip
