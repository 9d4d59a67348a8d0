"""``pushbench demo --video FILE``: one suite episode as a clip, a policy beside another.

The same episode (seed, pushes, gait phase) is rendered twice, ``--policy`` on the left and
``--beside`` (default ``no-reflex``) on the right, from the push's start minus ``--before``
seconds to ``--after`` seconds past it (or the fall). ``FILE`` ending in ``.gif`` is written
with Pillow (matplotlib's own dependency), ``.mp4`` with moviepy (the test extra). The
robot is the suite's; ``--episode`` defaults to the first episode that ``--policy`` survives
and ``--beside`` does not.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import numpy as np

FPS = 12.5  # frames per second of the clip: every 8th control period of 10 ms
GL_HINT = (
    "rendering needs an OpenGL backend: on a machine without a display set MUJOCO_GL=egl "
    "(Debian: apt install libegl1 libgl1-mesa-dri) or MUJOCO_GL=osmesa (libosmesa6)"
)


class RenderingUnavailable(RuntimeError):
    """MuJoCo could not make an off-screen GL context."""


def _spec(suite: Any, episode_id: str, policy: str, width: int, height: int) -> Any:
    from pushbench.baselines.evaluation.protocol import EpisodeSpec

    index = next(i for i, ep in enumerate(suite.episodes) if ep.id == episode_id)
    spec = EpisodeSpec.from_suite(suite, index, policy)
    render = {"render_mode": "rgb_array", "width": width, "height": height}
    return dataclasses.replace(spec, env_kwargs={**spec.env_kwargs, **render})


def pick_episode(suite: Any, policy: str, beside: str, limit: int = 64) -> str:
    """The first of ``suite``'s first ``limit`` episodes ``policy`` survives and ``beside``
    does not (no rendering): the clip that shows a difference."""
    from pushbench.baselines.evaluation.episode import simulate
    from pushbench.baselines.evaluation.protocol import EpisodeSpec

    for i, ep in enumerate(suite.episodes[:limit]):
        a = simulate(EpisodeSpec.from_suite(suite, i, policy))
        if a["fell"]:
            continue
        if simulate(EpisodeSpec.from_suite(suite, i, beside))["fell"]:
            return ep.id
    raise ValueError(
        f"--episode: none of {suite.name}'s first {limit} episodes is survived by {policy!r} "
        f"and lost by {beside!r}; name one with --episode"
    )


def render_episode(spec: Any, start_s: float, end_s: float) -> list[np.ndarray]:
    """Frames of ``spec``'s episode between ``start_s`` and ``end_s`` (or its end)."""
    from pushbench.baselines.evaluation.protocol import make_env
    from pushbench.baselines.policies import make_policy
    from pushbench.baselines.policy_api import PolicyContext

    env = make_env(spec)
    try:
        policy = make_policy(spec.policy, PolicyContext.from_env(env))
        obs, info = env.reset(seed=spec.seed)
        frames: list[np.ndarray] = []
        every = round(1.0 / (FPS * env.unwrapped.control_dt))
        step, tail = 0, None
        while True:
            action, _ = policy.predict(obs, episode_start=np.array([step == 0]))
            obs, _, terminated, truncated, info = env.step(action)
            step += 1
            t = float(info["time"])
            if start_s <= t <= end_s and step % every == 0:
                try:
                    frames.append(_crop(env.render()))
                except Exception as exc:  # mujoco raises its own FatalError types
                    raise RenderingUnavailable(f"{GL_HINT} ({type(exc).__name__}: {exc})") from None
            if terminated and tail is None:
                tail = round(0.6 * FPS)  # show the fall for 0.6 s more, the robot at rest
            if tail is not None:
                if tail == 0:
                    break
                tail -= 1 if step % every == 0 else 0
            if truncated or t > end_s:
                break
    finally:
        env.close()
    return frames


def _crop(frame: np.ndarray) -> np.ndarray:
    """The middle of the tracking camera's view, where the robot is (a GIF pays per pixel)."""
    h, w = frame.shape[:2]
    return frame[h // 16 : h - h // 8, w // 5 : w - w // 5]


def _label(frame: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    ImageDraw.Draw(image).text((6, 4), text, fill=(255, 255, 255))
    return np.asarray(image)


def side_by_side(
    left: list[np.ndarray], right: list[np.ndarray], labels: tuple[str, str] = ("", "")
) -> list[np.ndarray]:
    """Frame pairs side by side, each labelled; the shorter clip holds its last frame (a
    fallen robot)."""
    n = max(len(left), len(right))
    pad = lambda clip: clip + [clip[-1]] * (n - len(clip))  # noqa: E731
    gap = np.full((left[0].shape[0], 4, 3), 255, dtype=np.uint8)
    return [
        np.concatenate([_label(a, labels[0]), gap, _label(b, labels[1])], axis=1)
        for a, b in zip(pad(left), pad(right), strict=True)
    ]


def write_clip(frames: list[np.ndarray], path: Path) -> Path:
    """``frames`` as a GIF (Pillow) or MP4 (moviepy) at :data:`FPS`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        from PIL import Image

        images = [
            Image.fromarray(f).quantize(colors=64, method=Image.Quantize.MEDIANCUT) for f in frames
        ]
        images[0].save(
            path, save_all=True, append_images=images[1:], duration=round(1000 / FPS), loop=0
        )
        return path
    if path.suffix.lower() == ".mp4":
        try:
            from moviepy import ImageSequenceClip
        except ImportError:
            raise ValueError(
                "--video .mp4 needs moviepy (python -m pip install moviepy); .gif needs nothing"
            ) from None
        ImageSequenceClip(list(frames), fps=FPS).write_videofile(os.fspath(path), logger=None)
        return path
    raise ValueError(f"--video must end in .gif or .mp4, got {os.fspath(path)!r}")


def make_video(
    path: Path,
    policy: str,
    beside: str,
    suite_name: str,
    episode: str | None,
    before_s: float = 0.4,
    after_s: float = 2.2,
    width: int = 256,
    height: int = 192,
) -> tuple[Path, str]:
    """Write the clip; return (path, episode id)."""
    from pushbench.envs.suites import load_suite

    suite = load_suite(suite_name)
    episode = episode or pick_episode(suite, policy, beside)
    if episode not in {ep.id for ep in suite.episodes}:
        raise ValueError(f"--episode: {suite.name} has no episode {episode!r}")
    pushes = [e.start_time for e in suite.episode(episode).disturbances]
    t0 = max(0.0, (min(pushes) if pushes else 1.0) - before_s)
    t1 = t0 + before_s + after_s
    clips = [
        render_episode(_spec(suite, episode, p, width, height), t0, t1) for p in (policy, beside)
    ]
    return write_clip(side_by_side(*clips, labels=(policy, beside)), path), episode
