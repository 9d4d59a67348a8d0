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

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: files only, never a window
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from pushbench.baselines.classifier import ClassifierParams
from pushbench.baselines.classifier_trace import classifier_trace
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


def bound_curve(p: ClassifierParams, n: int = 361) -> np.ndarray:
    """(D_roll, D_pitch) points on the direction-dependent bound, all around the robot."""
    th = np.radians(np.linspace(0.0, 360.0, n))
    pts = []
    for a in th:
        ux, uy = math.sin(a), math.cos(a)  # angle a from the viewing direction (0, 1)
        b = p.vector_bound(ux, uy)
        pts.append((ux * b, uy * b))
    return np.array(pts)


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


def draw_instability_figure(
    rec: dict, p: ClassifierParams, title: str, xlabel: str = "time (s)"
) -> plt.Figure:
    """The Fig. 4 layout for a record of ``t`` (s), ``att``, ``L``, ``N``, ``D`` ((n, 2) rad),
    ``alarm`` (n,) and optional ``pushes`` ((start, end, direction deg, impulse) tuples):
    L against the attitude per axis on the left, the bird's-eye deviation inside the
    direction-dependent bound of ``p`` on the right. Shared by ``plot-fig4`` and ``detect``."""
    t, deg = rec["t"], np.degrees
    fig = plt.figure(figsize=(14, 6.8), constrained_layout=True)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.6, 1.0))
    ax_r = fig.add_subplot(grid[0, 0])
    ax_p = fig.add_subplot(grid[1, 0], sharex=ax_r)
    for ax, k, name in ((ax_r, 0, "roll"), (ax_p, 1, "pitch")):
        ax.plot(t, deg(rec["att"][:, k]), color="black", lw=1.0, label=f"filtered {name}")
        ax.plot(t, deg(rec["L"][:, k]), color="tab:blue", lw=1.3, label=f"L_{name}")
        ax.plot(t, deg(rec["N"][:, k]), color="tab:red", lw=1.0, ls="--", label="neutral N_L")
        for s, e, d, imp in rec.get("pushes", ()):
            ax.axvspan(s, e if e is not None else s + 0.1, color="tab:orange", alpha=0.35)
            if k == 0:
                ax.text(
                    s,
                    1.0,
                    f" push {d:.0f}°, {imp:.1f} N·s",
                    transform=ax.get_xaxis_transform(),
                    va="top",
                    fontsize=8.5,
                    color="tab:orange",
                )
        if rec["alarm"].any():
            ax.plot(
                t[rec["alarm"]],
                deg(rec["L"][rec["alarm"], k]),
                "x",
                color="tab:red",
                ms=5,
                label="alarm (score > 1)",
            )
        ax.set_ylabel(f"{name} (deg)")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=8.5, ncol=4)
    ax_p.set_xlabel(xlabel)
    ax_r.set_title(
        "instability measures L = Φ + α_ω·ω against the filtered attitude", fontsize=10, loc="left"
    )

    ax_b = fig.add_subplot(grid[:, 1])
    d = deg(rec["D"])
    seg = np.stack([d[:-1], d[1:]], axis=1)
    lc = LineCollection(seg, cmap="viridis", linewidths=1.3)
    lc.set_array(t[:-1])
    ax_b.add_collection(lc)
    cb = fig.colorbar(lc, ax=ax_b, shrink=0.7, pad=0.01)
    cb.set_label("time (s)")
    bc = deg(bound_curve(p))
    ax_b.plot(bc[:, 0], bc[:, 1], color="tab:red", lw=1.6, label="direction-dependent bound")
    if rec["alarm"].any():
        ax_b.plot(d[rec["alarm"], 0], d[rec["alarm"], 1], "x", color="tab:red", ms=5, label="alarm")
    lim = 1.15 * max(np.abs(bc).max(), np.abs(d).max())
    ax_b.set_xlim(-lim, lim)
    ax_b.set_ylim(-lim, lim)
    ax_b.set_aspect("equal")
    ax_b.axhline(0, color="gray", lw=0.5)
    ax_b.axvline(0, color="gray", lw=0.5)
    ax_b.annotate(
        "",
        xy=(0, 0.35 * lim),
        xytext=(0, 0),
        arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.5},
    )
    ax_b.text(0.02 * lim, 0.36 * lim, "viewing direction (0, 1)", fontsize=8.5)
    ax_b.text(0.98 * lim, -0.95 * lim, "robot's right →", ha="right", fontsize=8.5)
    ax_b.text(-0.98 * lim, 0.92 * lim, "forward ↑", fontsize=8.5)
    ax_b.set_xlabel("L_roll − N_L,roll (deg)")
    ax_b.set_ylabel("L_pitch − N_L,pitch (deg)")
    ax_b.set_title("bird's-eye view: deviation from the neutral", fontsize=10, loc="left")
    ax_b.legend(loc="lower left", fontsize=8.5)
    ax_b.grid(alpha=0.3)
    fig.suptitle(title, fontsize=11)
    return fig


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
