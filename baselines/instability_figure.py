"""The Fig. 4 layout of the classifier's instability measures (matplotlib, files only).

:func:`draw_instability_figure` draws a record of the filtered attitude, the instability
measures L, the neutral N_L and the deviation D: L against the attitude per axis, and the
bird's-eye deviation inside the direction-dependent bound (:func:`bound_curve`).
``pushbench plot-fig4`` draws a simulated walk with it, ``pushbench detect`` a robot's log.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")  # headless: files only, never a window
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from pushbench.baselines.classifier import ClassifierParams


def bound_curve(p: ClassifierParams, n: int = 361) -> np.ndarray:
    """(D_roll, D_pitch) points on the direction-dependent bound, all around the robot."""
    th = np.radians(np.linspace(0.0, 360.0, n))
    pts = []
    for a in th:
        ux, uy = math.sin(a), math.cos(a)  # angle a from the viewing direction (0, 1)
        b = p.vector_bound(ux, uy)
        pts.append((ux * b, uy * b))
    return np.array(pts)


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


__all__ = ["bound_curve", "draw_instability_figure", "plt"]
