"""``pushbench plot-learning-curve RUN_DIR [RUN_DIR ...] --out FILE.png``: learning curves.

Reads what rl-baselines3-zoo (``python -m rl_zoo3.train`` or ``pushbench train``) leaves in
a run folder, with no TensorBoard needed:

* ``fixed_evaluations.jsonl`` (``--fixed-eval-freq``, :mod:`pushbench.baselines.zoo_runs`):
  the same episodes at every evaluation; used instead of ``evaluations.npz`` when present;
* ``evaluations.npz`` (SB3's EvalCallback): mean ± std episode reward of the evaluation
  episodes at each evaluation, and their survival rate (``successes``: the env's
  ``info["is_success"]`` = no fall);
* ``*.monitor.csv`` (SB3's Monitor, one per training env; also ``monitor/``): the training
  episodes' reward and survival, as a rolling mean over ``--window`` episodes, against the
  total timesteps (the envs' episodes merged in wall-clock order).

Two panels (reward, survival rate), one colour per run; solid = evaluation, thin = training.
With ``--seeds`` the runs are the training seeds of one agent: each panel draws the mean
evaluation curve over them with its stratified-bootstrap 95 % band (rliable's
``get_interval_estimates``; :func:`pushbench.baselines.seed_intervals.curve_band`), on the
evaluation timesteps all runs share.
"""

from __future__ import annotations

import csv
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pushbench.scripts.cli_support import ArgumentParser, out_file


@dataclass(frozen=True)
class Curves:
    """A run's curves (arrays may be empty when the run has no such log)."""

    label: str
    eval_t: np.ndarray
    eval_mean: np.ndarray
    eval_std: np.ndarray
    eval_survival: np.ndarray  # nan where no successes were logged
    train_t: np.ndarray
    train_reward: np.ndarray
    train_survival: np.ndarray  # nan where the monitor has no is_success column


def _label(run: Path) -> str:
    zoo_args = [p / "args.yml" for p in sorted(run.glob("*/")) if (p / "args.yml").is_file()]
    if len(zoo_args) == 1:  # an rl-baselines3-zoo run
        try:
            from pushbench.baselines.zoo import read_zoo_yaml

            a = read_zoo_yaml(zoo_args[0])
            return f"{a.get('algo', '?')} seed {a.get('seed', '?')} ({run.name})"
        except Exception:  # a label is not worth failing for
            pass
    cfg = run / "config.yml"
    if cfg.is_file():
        try:
            import yaml

            c = yaml.safe_load(cfg.read_text(encoding="utf-8")) or {}
            mode = (c.get("env_kwargs") or {}).get("action_mode", "")
            return f"{c.get('algo', '?')} {mode} seed {c.get('seed', '?')} ({run.name})"
        except Exception:  # a label is not worth failing for
            pass
    return run.name


def read_monitors(run: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cumulative timesteps, episode reward, survived or nan) of the training episodes."""
    rows: list[tuple[float, float, int, float]] = []
    for path in sorted((run / "monitor").glob("*.monitor.csv")) + sorted(run.glob("*.monitor.csv")):
        with path.open(encoding="utf-8") as f:
            first = f.readline()
            if not first.startswith("#"):
                raise ValueError(f"{path}: not an SB3 monitor file (no '#' header line)")
            start = float(json.loads(first[1:]).get("t_start", 0.0))
            offset, last = 0.0, -np.inf  # a resumed run appends rows whose clock restarts
            for rec in csv.DictReader(f):
                try:
                    ok = rec.get("is_success")
                    surv = float(ok == "True") if ok not in (None, "") else np.nan
                    t = float(rec["t"]) + offset
                    if t < last:
                        offset, t = offset + last - t, last
                    last = t
                    rows.append((start + t, float(rec["r"]), int(rec["l"]), surv))
                except (KeyError, ValueError) as exc:
                    raise ValueError(f"{path}: bad row {rec!r}: {exc}") from None
    rows.sort()
    if not rows:
        return np.empty(0), np.empty(0), np.empty(0)
    arr = np.array(rows, dtype=np.float64)
    return np.cumsum(arr[:, 2]), arr[:, 1], arr[:, 3]


def read_run(run: Path) -> Curves:
    """The curves of one run folder, or a ValueError naming it when it holds no logs."""
    if not run.is_dir():
        raise ValueError(f"run folder {str(run)!r} does not exist")
    ev = run / "evaluations.npz"
    fixed = run / "fixed_evaluations.jsonl"
    e_t = e_m = e_s = e_surv = np.empty(0)
    if fixed.is_file():  # the same episodes every time (pushbench.baselines.zoo_runs)
        recs = [json.loads(x) for x in fixed.read_text(encoding="utf-8").splitlines() if x]
        e_t = np.array([r["timesteps"] for r in recs], dtype=np.float64)
        returns = [[e["return"] for e in r["episodes"]] for r in recs]
        e_m = np.array([np.mean(x) for x in returns])
        e_s = np.array([np.std(x) for x in returns])
        e_surv = np.array([r["survival"] for r in recs], dtype=np.float64)
    elif ev.is_file():
        try:
            with np.load(ev, allow_pickle=False) as z:
                e_t = z["timesteps"].astype(np.float64)
                res = z["results"].astype(np.float64)
                succ = z["successes"] if "successes" in z.files else np.empty((0, 0))
        except (OSError, ValueError, KeyError) as exc:
            raise ValueError(f"{ev}: not an EvalCallback file: {exc}") from None
        res = res.reshape(len(e_t), -1)
        e_m, e_s = res.mean(axis=1), res.std(axis=1)
        e_surv = (
            succ.reshape(len(e_t), -1).astype(np.float64).mean(axis=1)
            if succ.size and len(succ) == len(e_t)
            else np.full(len(e_t), np.nan)
        )
    t_t, t_r, t_surv = read_monitors(run)
    if not len(e_t) and not len(t_t):
        raise ValueError(
            f"run folder {str(run)!r} has no evaluations.npz and no finished episodes in "
            "monitor/*.monitor.csv"
        )
    return Curves(_label(run), e_t, e_m, e_s, e_surv, t_t, t_r, t_surv)


def _rolling(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values (NaN-aware)."""
    out = np.full(len(x), np.nan)
    for i in range(len(x)):
        seg = x[max(0, i - window + 1) : i + 1]
        seg = seg[np.isfinite(seg)]
        if len(seg):
            out[i] = seg.mean()
    return out


def plot(curves: Sequence[Curves], out: Path, window: int = 20, title: str | None = None) -> Path:
    """Write the two-panel PNG (Agg: no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_r, ax_s) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for k, c in enumerate(curves):
        color = f"C{k % 10}"
        if len(c.train_t):
            ax_r.plot(c.train_t, _rolling(c.train_reward, window), color=color, lw=0.8, alpha=0.6,
                      label=f"{c.label}: training (mean of {window})")  # fmt: skip
            if np.isfinite(c.train_survival).any():
                ax_s.plot(c.train_t, _rolling(c.train_survival, window), color=color, lw=0.8,
                          alpha=0.6, label=f"{c.label}: training")  # fmt: skip
        if len(c.eval_t):
            ax_r.plot(c.eval_t, c.eval_mean, color=color, lw=2, marker="o", ms=3,
                      label=f"{c.label}: evaluation")  # fmt: skip
            ax_r.fill_between(c.eval_t, c.eval_mean - c.eval_std, c.eval_mean + c.eval_std,
                              color=color, alpha=0.15, lw=0)  # fmt: skip
            if np.isfinite(c.eval_survival).any():
                ax_s.plot(c.eval_t, c.eval_survival, color=color, lw=2, marker="o", ms=3,
                          label=f"{c.label}: evaluation")  # fmt: skip
    ax_r.set(xlabel="timesteps", ylabel="episode reward", title="reward")
    ax_s.set(
        xlabel="timesteps", ylabel="survival rate (no fall)", title="survival", ylim=(-0.03, 1.03)
    )
    for ax in (ax_r, ax_s):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="best")
    fig.suptitle(title or "pushbench learning curve")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_seeds(curves: Sequence[Curves], out: Path, title: str | None = None) -> Path:
    """Mean over seeds of the evaluation curves with the stratified-bootstrap 95 % band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pushbench.baselines.seed_intervals import curve_band

    t = _common_evaluations(curves)

    def stack(attr: str) -> np.ndarray:
        return np.stack([getattr(c, attr)[np.isin(c.eval_t, t)] for c in curves])

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for ax, attr, ylabel in (
        (axes[0], "eval_mean", "evaluation episode reward"),
        (axes[1], "eval_survival", "evaluation survival rate"),
    ):
        values = stack(attr)
        if not np.all(np.isfinite(values)):
            continue
        mean, lo, hi = curve_band(values)
        ax.plot(t, mean, color="C0", lw=2, marker="o", ms=3,
                label=f"mean over {len(curves)} seeds")  # fmt: skip
        ax.fill_between(t, lo, hi, color="C0", alpha=0.2, lw=0, label="95 % CI (bootstrap)")
        for v in values:
            ax.plot(t, v, color="C0", lw=0.6, alpha=0.4)
        ax.set(xlabel="timesteps", ylabel=ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[1].set_ylim(-0.03, 1.03)
    fig.suptitle(title or "pushbench learning curve over training seeds")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


LAST_SHARE = 0.2  # "flattened": the gain over the last 20 % of the steps holds 0


def _common_evaluations(curves: Sequence[Curves]) -> np.ndarray:
    if any(not len(c.eval_t) for c in curves):
        raise ValueError("--seeds needs evaluations.npz in every run")
    common = sorted(set.intersection(*(set(c.eval_t.tolist()) for c in curves)))
    if not common:
        raise ValueError("--seeds: the runs share no evaluation timestep")
    return np.array(common)


def seed_summary(curves: Sequence[Curves]) -> list[str]:
    """Per evaluation measure, the first and the last evaluation (mean over seeds with its
    stratified-bootstrap 95 % interval) and the gain over the last :data:`LAST_SHARE` of the
    steps, from the evaluation nearest that point: flattened when its interval holds 0."""
    from pushbench.baselines.seed_intervals import curve_band

    t = _common_evaluations(curves)
    k = int(np.argmin(np.abs(t - (1.0 - LAST_SHARE) * t[-1])))
    lines = []
    for attr, name, fmt in (("eval_mean", "return", "{:.1f}"), ("eval_survival", "survival",
                                                                 "{:.2f}")):  # fmt: skip
        v = np.stack([getattr(c, attr)[np.isin(c.eval_t, t)] for c in curves])
        if not np.all(np.isfinite(v)):
            continue
        ends = np.stack([v[:, 0], v[:, -1], v[:, -1] - v[:, k]], axis=1)
        mean, lo, hi = curve_band(ends)
        ci = [f"{fmt.format(m)} [{fmt.format(a)}, {fmt.format(b)}]" for m, a, b in
              zip(mean, lo, hi, strict=True)]  # fmt: skip
        flat = "flattened" if lo[2] <= 0.0 <= hi[2] else ("rising" if lo[2] > 0 else "falling")
        lines.append(
            f"evaluation {name} over {len(curves)} seeds: first {ci[0]} at {t[0]:.0f} steps, "
            f"last {ci[1]} at {t[-1]:.0f}; last {LAST_SHARE:.0%} of the steps ({t[k]:.0f} -> "
            f"{t[-1]:.0f}): {ci[2]}, {flat}"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="pushbench plot-learning-curve", description=__doc__)
    p.add_argument("runs", nargs="+", type=Path, help="run folders (logs/<algo>/<env>_<n>)")
    p.add_argument("--out", required=True, type=Path, help="PNG to write")
    p.add_argument("--window", type=int, default=20, help="training episodes per rolling mean")
    p.add_argument("--title", default=None)
    p.add_argument(
        "--seeds",
        action="store_true",
        help="the runs are seeds of one agent: mean evaluation curve with its 95 %% band",
    )
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    if args.window < 1:
        print(
            f"pushbench plot-learning-curve: --window must be >= 1, got {args.window}",
            file=sys.stderr,
        )
        return 2
    if args.out.suffix.lower() != ".png":
        print(
            f"pushbench plot-learning-curve: --out must end in .png, got {str(args.out)!r}",
            file=sys.stderr,
        )
        return 2
    if out_file("pushbench plot-learning-curve", args.out) is None:
        return 2
    try:
        curves = [read_run(r) for r in args.runs]
    except ValueError as exc:
        print(f"pushbench plot-learning-curve: {exc}", file=sys.stderr)
        return 2
    try:
        if args.seeds:
            plot_seeds(curves, args.out, args.title)
        else:
            plot(curves, args.out, args.window, args.title)
    except ValueError as exc:
        print(f"pushbench plot-learning-curve: {exc}", file=sys.stderr)
        return 2
    for c in curves:
        last = f"{c.eval_mean[-1]:.1f}" if len(c.eval_t) else "–"
        print(f"{c.label}: {len(c.eval_t)} evaluations (last mean reward {last}), "
              f"{len(c.train_t)} training episodes")  # fmt: skip
    if args.seeds:
        print("\n".join(seed_summary(curves)))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
