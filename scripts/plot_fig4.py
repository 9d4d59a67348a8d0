"""The paper's Fig. 4 from simulation: instability measures while walking, and the bird's-eye view.

Run: ``python -m pushbench.scripts.plot_fig4 --out DIR [--duration 9] [--seed 0]``.
The robot starts walking from standing (the jerky start the paper mentions) and is pushed
twice, backward and to its left, lightly enough not to fall (no reaction). Left: L_roll and
L_pitch against the filtered roll and pitch: L runs ahead of the attitude, and a held lean
is not an instability once the adaptive neutral has taken it. Right: the trajectory of
(L_roll, L_pitch) − neutral around the robot seen from above, the robot looking along +y
(forward) with +x its right side (roll > 0 = left side up), inside the direction-dependent
bound of :class:`~pushbench.baselines.classifier.ClassifierParams` (wider sideways).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pushbench.baselines.classifier import ClassifierParams
from pushbench.baselines.classifier_trace import classifier_trace
from pushbench.baselines.instability_figure import draw_instability_figure, plt
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.scripts.cli_support import ArgumentParser, out_folder

COMMAND = (0.1, 0.0, 0.0)
# (force N, duration s, direction deg, start s): 0.6 N*s backward, 0.5 N*s to the left
PUSHES = ((6.0, 0.1, 180.0, 3.0), (5.0, 0.1, 90.0, 6.0))


def simulate(duration: float, seed: int) -> dict:
    """Walk ``duration`` s with the two pushes; attitude, L, neutral, deviation, alarms."""
    from pushbench.envs.disturbances.events import Push
    from pushbench.envs.push_env import PushRecoveryEnv

    pushes = [Push(force=f, duration=d, direction_deg=a, start_time=s) for f, d, a, s in PUSHES]
    env = PushRecoveryEnv(motion="walk", command=COMMAND, disturbances=pushes)
    trace, info = classifier_trace(env, seed, duration)
    return {
        **{k: trace[k] for k in ("t", "att", "L", "N", "D", "alarm", "score")},
        "fallen": bool(info["fallen"]),
        "pushes": [
            (d["start_time"], d["end_time"], d["direction_deg"], d["impulse"])
            for d in info["disturbances"]
        ],
    }


def make_figure(out_dir: Path, duration: float = 9.0, seed: int = 0) -> tuple[list[Path], dict]:
    rec = simulate(duration, seed)
    fig = draw_instability_figure(
        rec,
        ClassifierParams(),
        f"Fig. 4 from simulation: walking at {COMMAND[0]:g} m/s from standing, two light pushes "
        f"(no reaction){', FELL' if rec['fallen'] else ''}",
        "time (s): walking starts at 0",
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / "fig4_instability_measures.png", out_dir / "fig4_instability_measures.pdf"]
    for path in paths:
        fig.savefig(path, dpi=130)
    plt.close(fig)
    lead = _lead_over_attitude(rec)
    summary = {
        "fallen": rec["fallen"],
        "alarm_steps": int(rec["alarm"].sum()),
        "max_score": float(rec["score"].max()),
        "L_lead_s": lead,
    }
    return paths, summary


def _lead_over_attitude(rec: dict) -> dict[str, float]:
    """s by which L runs ahead of the filtered attitude (lag of the best cross-correlation
    of the two after removing their means), per axis: the "run ahead" of Fig. 4."""
    out = {}
    for k, name in enumerate(("roll", "pitch")):
        a = rec["att"][:, k] - rec["att"][:, k].mean()
        b = rec["L"][:, k] - rec["L"][:, k].mean()
        lags = range(0, 40)
        cc = [float(np.dot(a[lag:], b[: len(b) - lag])) for lag in lags]
        out[name] = CONTROL_DT * int(np.argmax(cc))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = ArgumentParser(prog="pushbench plot-fig4", description=__doc__)
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--duration", type=float, default=9.0, help="s")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if not args.duration > 1.0:
        ap.error(f"--duration must be > 1 s, got {args.duration}")
    if out_folder("pushbench plot-fig4", args.out) is None:
        return 2
    paths, summary = make_figure(args.out, args.duration, args.seed)
    print(
        f"fell: {summary['fallen']}; alarm steps: {summary['alarm_steps']}; max score "
        f"{summary['max_score']:.2f}; L ahead of the attitude by "
        f"{summary['L_lead_s']['roll']:.2f} s (roll), {summary['L_lead_s']['pitch']:.2f} s (pitch)"
    )
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
