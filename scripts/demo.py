"""A scripted demo episode: the robot stands, walks, turns, stops and kicks; prints what happened.

It uses only the motion engine (no disturbances, no reflex), so it shows the undisturbed robot
the benchmark builds on. Exit code 1 if the robot fell.

``--video FILE`` (``.gif`` or ``.mp4``) instead renders one suite episode with ``--policy``
beside the same episode with ``--beside`` (default ``no-reflex``):
``pushbench demo --video runs/push.gif --policy paper-reflex --suite walk-push-v0``
(:mod:`pushbench.baselines.demo_video`). Rendering needs ``MUJOCO_GL=egl`` (or ``osmesa``) on a
machine without a display.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robots.kidsize import ROBOT as KIDSIZE
from pushbench.scripts.cli_support import ArgumentParser

# (start time s, action, argument)
SCRIPT: tuple[tuple[float, str, object], ...] = (
    (1.0, "walk", (0.15, 0.0, 0.0)),
    (6.0, "walk", (0.05, 0.0, 0.4)),
    (10.0, "stop", None),
    (13.0, "kick", "right"),
    (18.0, "walk", (-0.08, 0.03, 0.0)),
    (22.0, "stop", None),
)


def run_demo(seed: int = 0, duration: float = 26.0, verbose: bool = True) -> dict[str, object]:
    """Run the script; return a summary (distance, heading change, fall, events)."""
    sim = HumanoidSim(KIDSIZE)
    sim.reset(np.random.default_rng(seed), motion="stand")
    engine = sim.engine
    pending = list(SCRIPT)
    events: list[str] = []
    start_xy = sim.data.qpos[:2].copy()
    fell = None
    for i in range(round(duration / sim.control_dt)):
        t = i * sim.control_dt
        while pending and t >= pending[0][0]:
            _, action, arg = pending.pop(0)
            if action == "walk":
                if engine.motion == "walk":
                    engine.set_command(*arg)
                else:
                    engine.start_walking(arg)
            elif action == "stop":
                engine.stop_walking()
            elif action == "kick":
                engine.start_kick(arg)
            events.append(f"t={t:5.2f} s  {action} {arg if arg is not None else ''}".rstrip())
            if verbose:
                print(
                    events[-1], f"(trunk at x={sim.data.qpos[0]:+.3f} y={sim.data.qpos[1]:+.3f} m)"
                )
        sim.step()
        cause = sim.fall_cause()
        if cause:
            fell = (sim.time, cause)
            break
    summary = {
        "seed": seed,
        "simulated_s": round(sim.time, 2),
        "fell": fell,
        "displacement_m": np.round(sim.data.qpos[:2] - start_xy, 3).tolist(),
        "heading_deg": round(float(np.degrees(sim.trunk_heading())), 1),
        "final_motion": engine.motion,
        "events": events,
    }
    if verbose:
        status = f"FELL at {fell[0]:.2f} s ({fell[1]})" if fell else "stayed up"
        print(
            f"\n{summary['simulated_s']} s simulated, robot {status}; displacement "
            f"{summary['displacement_m']} m, heading {summary['heading_deg']} deg, "
            f"final motion {engine.motion!r}"
        )
    return summary


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench demo", description=__doc__)
    parser.add_argument("--seed", type=int, default=0, help="seed of the reset")
    parser.add_argument(
        "--duration", type=float, default=26.0, help="simulated seconds (the script ends at 22 s)"
    )
    parser.add_argument("--video", type=Path, default=None, help="write a clip (.gif or .mp4)")
    parser.add_argument("--policy", default="paper-reflex", help="--video: the left policy")
    parser.add_argument("--beside", default="no-reflex", help="--video: the right policy")
    parser.add_argument("--suite", default="walk-push-v0", help="--video: the suite")
    parser.add_argument(
        "--episode",
        default=None,
        help="--video: episode id; None: the first one --policy survives and --beside not",
    )
    args = parser.parse_args(argv)
    if args.duration <= 0:
        parser.error(f"--duration must be > 0 s, got {args.duration}")
    if args.video is not None:
        return _video(args)
    summary = run_demo(args.seed, args.duration)
    return 1 if summary["fell"] else 0


def _video(args: argparse.Namespace) -> int:
    from pushbench.baselines.demo_video import RenderingUnavailable, make_video
    from pushbench.baselines.policies import check_policy_name
    from pushbench.scripts.cli_support import fail

    try:
        for option, name in (("--policy", args.policy), ("--beside", args.beside)):
            check_policy_name(name, option)
        path, episode = make_video(args.video, args.policy, args.beside, args.suite, args.episode)
    except (ValueError, RenderingUnavailable) as exc:
        return fail("pushbench demo", str(exc))
    size = path.stat().st_size / 1024
    print(f"wrote {path} ({size:.0f} kB): {args.suite} {episode}, {args.policy} | {args.beside}")
    return 0
