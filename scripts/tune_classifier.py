"""Tune the instability classifier and the threshold detector on the training split only.

Run: ``python -m pushbench.scripts.tune_classifier [--episodes N] [--workers 2]
[--cache runs/tune_cache/] [--sampler tpe|cmaes|random|grid] [--storage sqlite:///tune.db]
[--backend process|ray]``.

1. Detection-track rollouts (open loop: zero actions in ``action_mode="step"``, so no lunge
   ever starts) of ``train-push-v0`` and ``train-undisturbed-v0`` — the training split; the
   evaluation suites are never run here. Per step the filtered ``roll``, ``pitch``,
   ``roll_rate``, ``pitch_rate`` are recorded with the env's fall label (``info["fallen"]``,
   ``fall_time``) and the actual push start times, into a cache file so reruns are fast.
2. Two Optuna studies (:mod:`pushbench.baselines.tuning_study`; ``--sampler``, TPE by
   default, ``grid`` for the baseline grid, ``--trials`` each, default the grid's size; in
   ``--storage``, so a rerun resumes), vectorised with numpy/scipy (the neutral is an
   ``lfilter``): over the classifier's look-ahead α_ω per axis and the shape of its
   direction-dependent bound (lateral : forward : backward), and over the threshold
   detector's rate/angle ratios; for each shape the overall scale of the bounds is swept
   (scaling the bounds by s is alarming at score > s). The chosen parameters are re-checked
   with the real, per-step Python detectors.

Scoring rule: the benchmark's own, :mod:`pushbench.baselines.detection_scoring` (an alarm
is an onset of ``unstable``; a fall is detected by an onset in ``[first push, fall)``, ``[0, fall)``
without a push; false alarms are the onsets of undisturbed episodes that did not fall, per minute).
Onsets after a push that did not make the robot fall are **not** false alarms: such a push may well
need a reaction; the script prints how many there were, per minute of pushed motion outside fall
windows, for information.

``--objective lead`` (earlier warnings, a preset beside the defaults): the longest median lead
with a detection rate >= ``--tpr-min`` and false alarms under ``--fa-target``, over a space
with longer look-aheads and the neutral's β (``EARLY_CLASSIFIER_SPACE``). ``--env-kwargs``
records the rollouts through another env setting (``imu_filter=fixed_point_bias``);
``--walk-commands N`` adds N undisturbed walks per benchmark walking command, on training
seeds, to the false-alarm minutes.

Target: ≥ 90 % detected, median lead ≥ 150 ms, < 0.2 false alarms per minute. The search
asks for fewer false alarms than that, ``--fa-target`` (default 0.1/min, half the limit), as a
margin for episodes it has not seen; among the candidates meeting the lead and false-alarm
constraints the highest detection rate wins (ties: longer median lead, then fewer false
alarms). The script prints the chosen
parameters as Python literals and the figures reached, and its run time.
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.signal import lfilter

from pushbench.baselines.classifier import ClassifierParams, InstabilityClassifier
from pushbench.baselines.detection_rollouts import (
    Data,
    Windows,
    cache_path,
    check_env_kwargs,
    check_with_detector,
    evaluate_scores,
    record,
    rollout_jobs,
    windows,
)
from pushbench.baselines.threshold_detector import ThresholdDetector, ThresholdParams
from pushbench.baselines.tuning_study import (
    Outcome,
    Param,
    best_admissible,
    completed,
    grid_size,
    open_study,
    run_study,
    study_name,
    trial_params,
    trials_to_reach,
)
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.scripts.cli_support import (
    ArgumentParser,
    add_backend_options,
    add_study_options,
    backend_checked,
    fail,
    parse_key_values,
    study_error,
)

PROG = "pushbench tune-classifier"
FA_PER_MIN_MAX = 0.2
LEAD_MEDIAN_MIN_S = 0.15
TPR_TARGET = 0.9
BETA = ClassifierParams().beta  # fixed by the Fig. 3 requirement (tuned by --objective lead)
OBJECTIVES: tuple[str, ...] = ("detection", "lead")
PUSHED_EPISODE_S = 10.0  # train-push-v0's episode length: no lead is longer


def _hp(x: np.ndarray, data: Data, beta: float) -> np.ndarray:
    """x minus its adaptive neutral (EMA with N_0 = 0), episode by episode."""
    out = np.empty_like(x)
    for a, b in zip(data.start, data.stop, strict=True):
        out[a:b] = x[a:b] - lfilter([beta], [1.0, beta - 1.0], x[a:b])
    return out


@dataclass(frozen=True)
class Rule:
    """What a study maximises and under which constraints.

    ``objective="detection"`` (the default rule of the module docstring): the detection rate,
    with a median lead >= ``lead_min`` and false alarms < ``fa_max``. ``objective="lead"``
    (earlier warnings): the median lead, with a detection rate >= ``tpr_min`` and false alarms
    < ``fa_max``."""

    fa_max: float
    objective: str = "detection"
    tpr_min: float = TPR_TARGET
    lead_min: float = LEAD_MEDIAN_MIN_S
    lead_norm_s: float = PUSHED_EPISODE_S  # the study's value is lead / this

    def feasible(self, m: dict) -> np.ndarray:
        if self.objective == "lead":
            return (m["fa"] < self.fa_max) & (m["tpr"] >= self.tpr_min)
        return (m["fa"] < self.fa_max) & (m["lead"] >= self.lead_min)

    def keys(self, m: dict) -> list[tuple]:
        """Sort keys per scale: the constraints met first, then the objective, the other
        figure, fewer false alarms."""
        first, second = ("lead", "tpr") if self.objective == "lead" else ("tpr", "lead")
        return list(zip(self.feasible(m), m[first], m[second], -m["fa"], strict=True))

    def violations(self, tpr: float, lead: float, fa: float) -> tuple[float, float]:
        second = self.tpr_min - tpr if self.objective == "lead" else self.lead_min - lead
        return fa - self.fa_max, second


def _pick_scale(m: dict, rule: Rule) -> tuple[int, bool]:
    """The overall scale of one shape (index into the sweep) by ``rule``, and whether it
    meets the rule's constraints."""
    keys = rule.keys(m)
    i = max(range(len(keys)), key=keys.__getitem__)  # the first of equal keys, as a grid scan
    return i, bool(keys[i][0])


def _outcome(m: dict, i: int, feasible: bool, rule: Rule, shape_ok: bool, extra: dict) -> Outcome:
    tpr, lead, fa = float(m["tpr"][i]), float(m["lead"][i]), float(m["fa"][i])
    lead_objective = rule.objective == "lead"
    return Outcome(
        value=lead / rule.lead_norm_s if lead_objective else tpr,
        admissible=feasible and shape_ok,
        violations=(*rule.violations(tpr, lead, fa), 0.0 if shape_ok else 1.0),
        tiebreak=(tpr, -fa) if lead_objective else (lead, -fa),
        info={"tpr": tpr, "lead": lead, "fa": fa, "feasible": feasible, **extra},
    )


CLASSIFIER_SPACE = (
    Param("tau_roll", (0.1, 0.15, 0.2, 0.25, 0.3)),
    Param("tau_pitch", (0.1, 0.15, 0.2, 0.25, 0.3)),
    Param("lateral_ratio", (1.0, 1.25, 1.5, 2.0, 2.5)),
    Param("backward_ratio", (0.75, 1.0, 1.25, 1.5)),
)
"""The classifier's look-ahead α_ω per axis and its bound's shape (lateral and backward over
forward); the values are the baseline grid."""
EARLY_CLASSIFIER_SPACE = (
    Param("tau_roll", (0.1, 0.2, 0.3, 0.4, 0.5)),
    Param("tau_pitch", (0.1, 0.2, 0.3, 0.4, 0.5)),
    Param("lateral_ratio", (1.0, 1.25, 1.5, 2.0, 2.5)),
    Param("backward_ratio", (0.75, 1.0, 1.25, 1.5)),
    Param("beta", (0.005, 0.01, 0.02, 0.05)),
)
"""``--objective lead``'s space: longer look-aheads, and the adaptive neutral's β searched too
(a slower neutral absorbs less of a slow tip-over; the default β = 0.05 is the Fig. 3
requirement's, which a preset for earlier warnings need not keep)."""
THRESHOLD_SPACE = (
    Param("rate_ratio_roll", (2.0, 3.0, 4.0, 6.0, 8.0, 12.0)),  # ω_th / Φ_th, 1/s
    Param("rate_ratio_pitch", (2.0, 3.0, 4.0, 6.0, 8.0, 12.0)),
    Param("roll_ratio", (0.75, 1.0, 1.25, 1.5, 2.0)),  # roll thresholds / pitch thresholds
)


def classifier_objective(
    data: Data, w: Windows, ts: np.ndarray, rule: Rule
) -> Callable[[dict[str, float]], Outcome]:
    """A classifier shape → its best overall scale's figures (the paper's §3.3 shape, a
    higher bound sideways than forward and backward, is a constraint). A shape without
    ``beta`` keeps the default β."""

    # TPE draws a new β almost every trial: keep the few latest (4 x N floats each), not all.
    @functools.lru_cache(maxsize=4)
    def hp_for(beta: float) -> list[np.ndarray]:
        return [_hp(data.obs[:, k].copy(), data, beta) for k in range(4)]

    def objective(p: dict[str, float]) -> Outcome:
        hp = hp_for(p.get("beta", BETA))
        d_r = hp[0] + p["tau_roll"] * hp[2]
        d_p = hp[1] + p["tau_pitch"] * hp[3]
        sag = np.where(d_p >= 0.0, 1.0, p["backward_ratio"])
        u = np.sqrt((d_r / p["lateral_ratio"]) ** 2 + (d_p / sag) ** 2)  # score × forward_bound
        m = evaluate_scores(u, data, w, ts, near=False)
        i, feasible = _pick_scale(m, rule)
        paper = p["lateral_ratio"] > max(1.0, p["backward_ratio"])
        return _outcome(m, i, feasible, rule, paper, {"scale": float(ts[i]), "paper": paper})

    return objective


def classifier_params(p: dict[str, float], scale: float) -> ClassifierParams:
    fwd = float(scale)
    return ClassifierParams(
        alpha_phi=(1.0, 1.0),
        alpha_omega=(round(p["tau_roll"], 4), round(p["tau_pitch"], 4)),
        beta=round(p.get("beta", BETA), 5),
        lateral_bound=round(fwd * p["lateral_ratio"], 4),
        forward_bound=round(fwd, 4),
        backward_bound=round(fwd * p["backward_ratio"], 4),
    )


def threshold_objective(
    data: Data, w: Windows, ts: np.ndarray, rule: Rule
) -> Callable[[dict[str, float]], Outcome]:
    """A threshold detector shape → its best overall scale's figures."""
    a_r, a_p = np.abs(data.obs[:, 0]), np.abs(data.obs[:, 1])
    w_r, w_p = np.abs(data.obs[:, 2]), np.abs(data.obs[:, 3])

    def objective(p: dict[str, float]) -> Outcome:
        c_r, c_p, q = p["rate_ratio_roll"], p["rate_ratio_pitch"], p["roll_ratio"]
        u = np.maximum((a_r + w_r / c_r) / q, a_p + w_p / c_p)  # score × pitch_angle
        m = evaluate_scores(u, data, w, ts, near=False)
        i, feasible = _pick_scale(m, rule)
        return _outcome(m, i, feasible, rule, True, {"scale": float(ts[i])})

    return objective


def threshold_params(p: dict[str, float], scale: float) -> ThresholdParams:
    t = float(scale)
    return ThresholdParams(
        roll_angle=round(t * p["roll_ratio"], 4),
        roll_rate=round(t * p["roll_ratio"] * p["rate_ratio_roll"], 4),
        pitch_angle=round(t, 4),
        pitch_rate=round(t * p["rate_ratio_pitch"], 4),
    )


def _fmt(name: str, m: dict) -> str:
    near = (
        ""
        if "near" not in m
        else f", {m['near']:.2f} alarms/min on pushed motion outside fall windows"
    )
    return (
        f"{name}: detected {100 * m['tpr']:.1f} % of falls, median lead "
        f"{1000 * m['lead']:.0f} ms, {m['fa']:.3f} false alarms/min undisturbed{near}"
    )


def _study(
    args: argparse.Namespace, kind: str, space: Sequence[Param], settings: dict,
    objective: Callable[[dict[str, float]], Outcome],
) -> tuple[Any, list[Any], Any]:  # fmt: skip
    """Run (or resume) one detector's study; (study, completed trials, best admissible)."""
    name = f"{args.study}-{kind}" if args.study else study_name(f"tune-{kind}", args.sampler,
                                                                  settings)  # fmt: skip
    study = open_study(name, args.storage, args.sampler, space, settings, args.seed)
    run_study(study, args.sampler, space, objective, args.trials or grid_size(space))
    trials = completed(study)
    best = best_admissible(trials)
    reached = None if best is None else trials_to_reach(trials, best.user_attrs["value"])
    print(
        f"{kind} study {name!r} ({args.sampler}): {len(trials)} trials, best admissible "
        + ("none" if best is None else f"trial {best.number}, reached after {reached}")
    )
    if args.target is not None:
        lead = args.objective == "lead"
        k = trials_to_reach(trials, args.target / PUSHED_EPISODE_S if lead else args.target)
        what = "median lead (s)" if lead else "detection rate"
        print(f"  trials to reach {what} {args.target:g}: {k or 'not reached'}")
    return study, trials, best


def _parser() -> ArgumentParser:
    ap = ArgumentParser(prog=PROG, description=__doc__)
    ap.add_argument("--episodes", type=int, default=None, help="first N episodes of each suite")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cache", type=Path, default=Path("runs/tune_cache"), help="cache folder")
    ap.add_argument(
        "--fa-target",
        type=float,
        default=0.1,
        help="false alarms/min allowed while tuning (default 0.1: half the benchmark's 0.2, "
        "a margin for the unseen evaluation episodes)",
    )
    ap.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="detection",
        help="detection: the largest detection rate with a median lead >= 150 ms (the "
        "defaults' rule); lead: the longest median lead with a detection rate >= --tpr-min, "
        "over a space with longer look-aheads and the neutral's beta (earlier warnings)",
    )
    ap.add_argument(
        "--tpr-min", type=float, default=0.95, help="--objective lead: detection rate to keep"
    )
    ap.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="env kwargs of the rollouts over the suites', e.g. imu_filter=fixed_point_bias "
        "(a detector for another filter); part of the cache key",
    )
    ap.add_argument(
        "--walk-commands",
        type=int,
        default=0,
        metavar="N",
        help="add N undisturbed walks (training seeds, 20 s) at each of walk-undisturbed-v0's "
        "seven commands to the false-alarm minutes (train-undisturbed-v0 walks at most "
        "0.16 m/s); default 0",
    )
    add_study_options(ap)
    add_backend_options(ap)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    if args.episodes is not None and args.episodes < 1:
        ap.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.walk_commands < 0:
        ap.error(f"--walk-commands must be >= 0, got {args.walk_commands}")
    if not 0.0 < args.tpr_min <= 1.0:
        ap.error(f"--tpr-min must be in (0, 1], got {args.tpr_min}")
    if (problem := study_error(args)) is not None:
        return fail(PROG, problem)
    try:
        env_kwargs = parse_key_values(args.env_kwargs)
        if env_kwargs:
            check_env_kwargs(env_kwargs)
    except ValueError as exc:
        return fail(PROG, str(exc))
    workers = max(1, args.workers)
    if not backend_checked(PROG, args.backend, workers, args.address):
        return 2
    rule = Rule(args.fa_target, args.objective, args.tpr_min)
    t0 = time.perf_counter()
    data, t_rec, cached = record(
        args.episodes,
        workers,
        args.cache,
        args.backend,
        args.address,
        env_kwargs,
        args.walk_commands,
    )
    w = windows(data)
    n_ud = int(data.undisturbed.sum())
    print(
        f"rollouts: {len(data.ids)} episodes ({len(data.ids) - n_ud} pushed, {n_ud} undisturbed),"
        f" {len(data.t)} steps, {'from cache' if cached else 'simulated'} in {t_rec:.1f} s"
    )
    falls_ud = int(np.isfinite(data.fall_time[data.undisturbed]).sum())
    print(
        f"falls: {len(w.fall_eps)} with a detection window ({falls_ud} undisturbed); "
        f"{w.fa_minutes:.1f} min undisturbed motion for false alarms"
    )
    ts = np.geomspace(0.01, 1.5, 400)
    base: dict[str, Any] = {
        "rollouts": cache_path(args.cache, rollout_jobs(args.episodes), env_kwargs).stem,
        "fa_target": args.fa_target,
        "scales": [float(ts[0]), float(ts[-1]), len(ts)],
    }
    if rule.objective != "detection":  # (the default rule's studies keep their names)
        base.update(objective=rule.objective, tpr_min=rule.tpr_min)
    if args.walk_commands:
        base["walk_commands"] = args.walk_commands
    t1 = time.perf_counter()
    found = {}
    classifier_space = EARLY_CLASSIFIER_SPACE if rule.objective == "lead" else CLASSIFIER_SPACE
    try:
        for kind, space, make in (
            ("classifier", classifier_space, classifier_objective),
            ("threshold", THRESHOLD_SPACE, threshold_objective),
        ):
            settings = {**base, "space": {p.name: list(p.grid) for p in space}}
            found[kind] = _study(args, kind, space, settings, make(data, w, ts, rule))
    except ValueError as exc:
        return fail(PROG, str(exc))
    print(f"studies: {time.perf_counter() - t1:.1f} s")
    _report(args, found, data, w, rule)
    print(f"\ntotal run time: {time.perf_counter() - t0:.1f} s")
    return 0


def _report(args: argparse.Namespace, found: dict, data: Data, w: Windows, rule: Rule) -> None:
    """The chosen parameters, re-checked with the real per-step detectors, beside the
    defaults (and written to ``--best-out``)."""
    # The paper's §3.3 restricts the classifier's shape; what the search would pick without
    # that restriction is printed for information.
    free = [t for t in found["classifier"][1] if t.user_attrs["info"]["feasible"]]
    if free:
        f = max(free, key=lambda t: (t.user_attrs["value"], *t.user_attrs["tiebreak"], -t.number))
        print(
            f"classifier, unrestricted best: {trial_params(f)} at forward bound "
            f"{f.user_attrs['info']['scale']:.4f} rad: " + _fmt("", f.user_attrs["info"])
        )
    chosen = {}
    for kind, to_params in (("classifier", classifier_params), ("threshold", threshold_params)):
        best = found[kind][2]
        if best is None:
            print(f"{kind}: no admissible trial (constraints NOT met); nothing chosen")
            continue
        chosen[kind] = (to_params(trial_params(best), best.user_attrs["info"]["scale"]), best)
    if args.best_out is not None and chosen:
        blob = {
            type(p).__name__: {"study": found[k][0].study_name, "trial": t.number, **asdict(p)}
            for k, (p, t) in chosen.items()
        }
        args.best_out.write_text(json.dumps(blob, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {args.best_out}")
    for kind, (p, best) in chosen.items():
        make_detector = InstabilityClassifier if kind == "classifier" else ThresholdDetector
        chk = check_with_detector(lambda p=p, d=make_detector: d(p, CONTROL_DT), data, w)
        print(f"\n{type(p).__name__}(**{asdict(p)!r})")
        print(_fmt("  study    ", best.user_attrs["info"]))
        print(_fmt("  detector ", chk))
        if rule.objective == "lead":
            ok = chk["tpr"] >= rule.tpr_min and chk["fa"] < rule.fa_max
            wanted = f">= {100 * rule.tpr_min:g} %, < {rule.fa_max:g}/min"
        else:
            ok = chk["tpr"] >= TPR_TARGET and chk["lead"] >= LEAD_MEDIAN_MIN_S
            ok = ok and chk["fa"] < FA_PER_MIN_MAX
            wanted = ">= 90 %, >= 150 ms, < 0.2/min"
        print(f"  targets ({wanted}): {'met' if ok else 'NOT met'}")
    for name, p in (
        ("default ClassifierParams", ClassifierParams()),
        ("default ThresholdParams", ThresholdParams()),
    ):
        factory = (
            (lambda p=p: InstabilityClassifier(p, CONTROL_DT))
            if isinstance(p, ClassifierParams)
            else (lambda p=p: ThresholdDetector(p, CONTROL_DT))
        )
        print(_fmt(f"\n{name}", check_with_detector(factory, data, w)))


if __name__ == "__main__":
    raise SystemExit(main())
