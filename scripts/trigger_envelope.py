"""How far the reflex's trigger signals reach when nothing pushes the robot, by walking speed.

Run: ``python -m pushbench.scripts.trigger_envelope [--motion walk] [--robot kidsize]
[--episodes N] [--workers 2] [--json-out envelope.json]``.

The reflex steps when the classifier's score exceeds ``trigger_scale`` or its capture-point
estimate exceeds the capture trigger. Undisturbed, both still move with the gait: each step
tilts the trunk, and the faster the walk the more (on the kid-size robot the capture-point
estimate peaks at about 0.05 m walking in place and 0.10 m at 0.19 m/s). A trigger set above
the fastest walk's sway waits needlessly long at every slower speed; one set low steps for
nothing at the fast ones. This command measures that sway on the **training split only**
(``train-undisturbed-v0``, the robot's own for other robots): each episode of the motion runs
with the paper reflex watching but never stepping, and its largest score and capture-point
excursion after the first :data:`WARM_UP_S` s (the running posture mean settling) are
printed against the command's speed ``hypot(vx, vy)``. Then the least-squares line through
the excursions, ``a + b·speed``, and the largest excursion above it: ``b`` is what
``ReflexParams.capture_trigger_per_speed`` takes, ``a`` plus that residual the least
``walk_capture_trigger`` that no training episode crosses. That bound has no margin: on the
kid-size robot the training episodes near zero speed peak at 0.048-0.053 m against its
0.053 m, and other seeds and commands land on both sides of it, so the trigger needs some
above it; ``pushbench tune-reflex --capture-triggers ... --capture-trigger-slopes ...``
searches it with its admissibility rule.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from pushbench.scripts.cli_support import ArgumentParser, add_backend_options, backend_checked

PROG = "pushbench trigger-envelope"
WARM_UP_S = 1.0  # s: the reflex's running posture mean starts at the first reading


@dataclass(frozen=True)
class Envelope:
    """A least-squares line ``intercept + slope·speed`` through per-episode peaks, and how
    far the highest peak lies above it (``max_residual``, m or score units)."""

    intercept: float
    slope: float
    max_residual: float

    def bound(self, speed: float) -> float:
        """The line shifted up to the highest peak: no episode's peak lies above it."""
        return self.intercept + self.max_residual + self.slope * speed


def fit_envelope(speeds: np.ndarray, peaks: np.ndarray) -> Envelope:
    """Least-squares line of ``peaks`` over ``speeds`` and the largest residual above it."""
    speeds = np.asarray(speeds, dtype=np.float64)
    peaks = np.asarray(peaks, dtype=np.float64)
    if speeds.shape != peaks.shape or speeds.ndim != 1:
        raise ValueError(
            f"speeds and peaks must be 1-D of one length, got {speeds.shape} and {peaks.shape}"
        )
    if len(speeds) < 2 or np.ptp(speeds) == 0.0:
        raise ValueError(f"a line needs at least two distinct speeds, got {sorted(set(speeds))}")
    if not (np.all(np.isfinite(speeds)) and np.all(np.isfinite(peaks))):
        raise ValueError("speeds and peaks must be finite")
    slope, intercept = np.polyfit(speeds, peaks, 1)
    residual = peaks - (intercept + slope * speeds)
    return Envelope(float(intercept), float(slope), float(residual.max()))


class _Watch:
    """The paper reflex watching an episode (it never steps): its largest classifier score
    and capture-point excursion from the first :data:`WARM_UP_S` s on."""

    def __init__(self, context: Any) -> None:
        from pushbench.baselines.reflex import ReflexPolicy

        self.reflex = ReflexPolicy(context, "paper", react=False)
        self.warm_up = round(WARM_UP_S / context.control_dt)
        self.periods = 0
        self.max_score = 0.0
        self.max_capture_offset = 0.0

    @property
    def detection(self) -> Any:
        return self.reflex.detection

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None, **kw: Any) -> Any:
        out = self.reflex.predict(obs, state, episode_start, **kw)
        if self.periods >= self.warm_up:
            self.max_score = max(self.max_score, self.reflex.detection.score)
            self.max_capture_offset = max(self.max_capture_offset, self.reflex.capture_offset)
        self.periods += 1
        return out


def _episode(job: tuple[str, int]) -> dict[str, Any]:
    """One undisturbed training episode, the runner's own (``simulate``, detection mode: zero
    actions), watched by the paper reflex."""
    from pushbench.baselines.evaluation import EpisodeSpec, simulate
    from pushbench.envs.suites import load_suite

    suite_name, index = job
    suite = load_suite(suite_name)
    spec = EpisodeSpec.from_suite(suite, index, "paper-reflex", detection=True)
    watches: list[_Watch] = []

    def watch_of(context: Any) -> _Watch:
        watches.append(_Watch(context))
        return watches[-1]

    record = simulate(spec, watch_of)
    (watch,) = watches
    command = [float(c) for c in spec.command]
    return {
        "episode": suite.episodes[index].id,
        "command": command,
        "speed": math.hypot(command[0], command[1]),
        "max_score": watch.max_score,
        "max_capture_offset": watch.max_capture_offset,
        "fell": bool(record["fell"]),
    }


def main(argv: list[str] | None = None) -> int:
    from pushbench.baselines.evaluation.backends import make_executor
    from pushbench.envs.robots import robot_names
    from pushbench.envs.suites import load_suite, train_suites

    parser = ArgumentParser(prog=PROG, description=__doc__)
    parser.add_argument("--motion", default="walk", choices=("stand", "walk", "kick"))
    parser.add_argument("--robot", default="kidsize", choices=robot_names())
    parser.add_argument("--episodes", type=int, default=None, help="first N of the motion")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json-out", default=None, help="write the per-episode peaks here")
    add_backend_options(parser)
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    if args.episodes is not None and args.episodes < 2:
        parser.error(f"--episodes must be >= 2 (a line needs two points), got {args.episodes}")
    if not backend_checked(PROG, args.backend, args.workers, args.address):
        return 2
    t0 = time.perf_counter()
    _, calm_suite = train_suites(args.robot)
    suite = load_suite(calm_suite)
    indices = [i for i, ep in enumerate(suite.episodes) if ep.motion == args.motion]
    indices = indices[: args.episodes] if args.episodes else indices
    with make_executor(args.backend, args.workers, args.address) as executor:
        rows = executor.map(_episode, [(calm_suite, i) for i in indices])
    rows = sorted(rows, key=lambda r: r["speed"])
    print(f"{calm_suite}: {len(rows)} {args.motion} episodes, paper reflex watching (no step)")
    print("| episode | vx | vy | yaw rate | speed m/s | max score | max capture offset m |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        vx, vy, wz = r["command"]
        fell = " (fell)" if r["fell"] else ""
        print(
            f"| {r['episode']} | {vx:+.3f} | {vy:+.3f} | {wz:+.3f} | {r['speed']:.3f} | "
            f"{r['max_score']:.3f} | {r['max_capture_offset']:.3f}{fell} |"
        )
    speeds = np.array([r["speed"] for r in rows])
    if np.ptp(speeds) > 0.0:
        for key, what in (("max_capture_offset", "capture offset m"), ("max_score", "score")):
            env = fit_envelope(speeds, np.array([r[key] for r in rows]))
            print(
                f"{what}: {env.intercept:.4f} + {env.slope:.4f} x speed, largest peak "
                f"{env.max_residual:+.4f} above the line (bound at 0 / 0.1 / 0.2 m/s: "
                f"{env.bound(0.0):.3f} / {env.bound(0.1):.3f} / {env.bound(0.2):.3f})"
            )
    else:
        print(f"every episode has speed {speeds[0]:.3f}: no line to fit")
    if args.json_out:
        with open(args.json_out, "w") as f:
            json.dump(rows, f, indent=1)
        print(f"wrote {args.json_out}")
    print(f"run time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
