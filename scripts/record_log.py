"""Record a simulated suite episode as an IMU log (the CSV that ``pushbench detect`` reads).

Run: ``pushbench record-log --suite NAME --episode ID_OR_INDEX --out FILE.csv
[--policy no-reflex] [--duration S]``. The episode runs exactly as the suite fixes it (seed,
motion, disturbances) under ``--policy``; every sample the robot's filter sees (the reset
sample, then one per 10 ms step) goes into the log as raw ADC counts, with the simulator's
``dropped`` flag, a ``saturated`` flag (some count at an ADC rail, 0 or
``adc_max``) and the true roll and pitch (rad) as extra columns, and the
suite, episode, seed, policy, events and outcome as header comments.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from pushbench.baselines.evaluation import EpisodeSpec, make_env
from pushbench.baselines.imu_log import ImuLog, write_log
from pushbench.baselines.policies import make_policy
from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs.suites import Suite, load_suite
from pushbench.scripts.cli_support import ArgumentParser, out_file

_SAT_LOW = 0


def _short(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def _index(suite: Suite, episode: str) -> int:
    ids = [ep.id for ep in suite.episodes]
    if episode in ids:
        return ids.index(episode)
    try:
        i = int(episode)
    except ValueError:
        raise ValueError(
            f"episode={episode!r} is neither an episode id of {suite.name!r} nor an index"
        ) from None
    if not 0 <= i < len(ids):
        raise ValueError(f"episode={i} is outside the allowed range [0, {len(ids) - 1}]")
    return i


def record_episode(
    suite_name: str, episode: str, policy: str = "no-reflex", duration: float | None = None
) -> ImuLog:
    """The IMU log of one suite episode (module docstring)."""
    suite = load_suite(suite_name)
    idx = _index(suite, episode)
    spec = EpisodeSpec.from_suite(suite, idx, policy)
    if duration is not None:
        if not duration > 0:
            raise ValueError(f"duration={duration!r} s must be > 0")
        spec = replace(spec, duration_s=min(duration, spec.duration_s))
    env = make_env(spec)
    rows, flags, truth = [], [], []
    try:
        pol = make_policy(spec.policy, PolicyContext.from_env(env))
        obs, info = env.reset(seed=spec.seed)
        board = env.unwrapped.phases.sensors.board  # its ADC, not the filter's belief
        adc_max = board.params.adc_max

        def keep(info: dict) -> None:
            c = info["imu_counts"]
            counts = [*c["acc"].tolist(), *c["gyro"].tolist()]
            rows.append(counts)
            sat = any(v <= _SAT_LOW or v >= adc_max for v in counts)
            flags.append((int(info["imu_dropped"]), int(sat)))
            truth.append((info["true_roll"], info["true_pitch"]))

        keep(info)
        state, first = None, True
        while True:
            action, state = pol.predict(
                obs, state=state, episode_start=np.array([first]), deterministic=True
            )
            first = False
            obs, _r, terminated, truncated, info = env.step(action)
            keep(info)
            if terminated or truncated:
                break
    finally:
        env.close()
    dt = float(env.unwrapped.control_dt)
    ep = suite.episodes[idx]
    comments = [
        f"source: pushbench record-log --suite {suite.name} --episode {ep.id} --policy {policy}",
        f"dt_s: {dt:g}",
        f"seed: {ep.seed}",
        f"motion: {ep.motion}",
        f"fell: {bool(info['fallen'])}"
        + (f" at {info['fall_time']:.2f} s" if info["fallen"] else ""),
    ]
    for e in info["disturbances"]:
        keys = ("type", "start_time", "end_time", "direction_deg", "impulse", "kind", "magnitude")
        parts = [f"{k}={_short(e[k])}" for k in keys if e.get(k) is not None]
        comments.append("event: " + " ".join(parts))
    flags_a = np.array(flags, dtype=np.float64)
    truth_a = np.array(truth, dtype=np.float64)
    return ImuLog(
        time=np.arange(len(rows)) * dt,
        counts=np.array(rows, dtype=np.int64),
        extra={
            "dropped": flags_a[:, 0],
            "saturated": flags_a[:, 1],
            "true_roll": truth_a[:, 0],
            "true_pitch": truth_a[:, 1],
        },
        comments=tuple(comments),
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = ArgumentParser(prog="pushbench record-log", description=__doc__)
    ap.add_argument("--suite", required=True, help="suite name or file (pushbench suites)")
    ap.add_argument("--episode", required=True, help="episode id or index in the suite")
    ap.add_argument("--out", type=Path, required=True, help="CSV file to write")
    ap.add_argument("--policy", default="no-reflex", help="policy name (pushbench evaluate's)")
    ap.add_argument("--duration", type=float, default=None, help="s, at most the suite's")
    args = ap.parse_args(argv)
    if out_file("pushbench record-log", args.out) is None:
        return 2
    try:
        log = record_episode(args.suite, args.episode, args.policy, args.duration)
    except ValueError as exc:
        ap.error(str(exc))
    write_log(args.out, log)
    print(f"{len(log)} samples, {log.time[-1]:.2f} s; {log.comments[-1] if log.comments else ''}")
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
