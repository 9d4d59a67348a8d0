"""Tune the reflex's trigger and step size on the training split only.

Run: ``python -m pushbench.scripts.tune_reflex [--motion walk] [--episodes N]
[--executor capture|lunge] [--trigger-scales 0.9 1.0] [--step-gains 0.15 0.25]
[--capture-triggers 0.05 0.06 0.08 inf] [--capture-trigger-slopes 0 0.28]
[--level-gains 0.3 0.5 0.7] [--level-pitch-gains 0.5 0.65] [--ankle-gains 0 0.5]
[--walk-steer-steps 0 8] [--walk-hip-gains 0 0.25]
[--env-kwargs imu_filter=fixed_point_bias] [--workers 2]
[--sampler tpe|cmaes|random|grid] [--trials N] [--storage sqlite:///tune.db]
[--backend process|ray]``.

The detector is fixed (tuned for detection by ``tune_classifier``); what is searched here is
how the reflex uses it: ``trigger_scale`` (step when the detector's score exceeds it, below
its alarm at 1), the capture trigger (also step when the capture-point estimate is that many
m out; ``inf``: off; ``walk_capture_trigger`` walking, ``stand_capture_trigger`` standing,
``capture_trigger`` kicking; walking, plus ``capture_trigger_per_speed`` m per m/s of the
command's speed, ``--capture-trigger-slopes``, which ``pushbench trigger-envelope``
measures), ``step_gain`` (× the capture-point offset of the step) and, for the capture-step
executor, its ``level_gain`` and ``level_pitch_gain`` (``--level-pitch-gains``: the swing
foot levelled against the trunk's roll and pitch), ``ankle_gain`` (``--ankle-gains``: the
ankle strategy's stance-foot pitch per rad of trunk pitch) and, walking,
``walk_steer_steps`` (``--walk-steer-steps``: how many recovery steps the requests re-aim
in direction, not only in length) and ``walk_hip_gain`` (``--walk-hip-gains``: the hip
strategy's trunk lean per rad of pitch). ``--env-kwargs`` sets the env of every episode,
no-reflex's included (e.g. ``imu_filter=fixed_point_bias``: triggers for another filter);
it is part of the study's settings, so another env is another study. Each
candidate runs, in closed loop (the paper classifier, step mode, the env's ``--executor``:
the capture-step controller, or the paper's one-shot lunge), the episodes of one motion
(walking by default) of

* ``train-push-v0``: scored by the fraction of episodes survived, against ``no-reflex`` on
  the same episodes;
* ``train-undisturbed-v0``: the reflex must not make undisturbed motion fall, and must not
  step more than ``--max-lunges-per-min`` (default 0.2, the benchmark's false-alarm limit)
  when nothing pushes the robot; a candidate that does is rejected whatever its survival.

The search is an Optuna study (:mod:`pushbench.baselines.tuning_study`): the values given
per parameter are the baseline grid (``--sampler grid`` runs exactly it); TPE (default),
CMA-ES or random search sample the ranges they span, ``--trials`` of them (default: as many
as the grid has points, the same budget of episodes). The study lives in ``--storage`` (an
SQLAlchemy URL): a rerun resumes it, and several machines may run trials of it at once. Each
trial's episodes run on ``--backend`` (a process pool or Ray tasks). The best admissible
candidate wins. The evaluation suites are never run here. Prints the no-reflex reference (run
once per study), one line per trial (survival; undisturbed falls and lunges per minute; wall
time), the best as the parameter block to paste (``--best-out``: as JSON too), and the
script's run time.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from pushbench.baselines.evaluation.backends import make_executor
from pushbench.baselines.tuning_study import (
    Outcome,
    Param,
    best_admissible,
    completed,
    grid_size,
    open_study,
    params_block,
    run_study,
    study_name,
    trial_params,
    trials_to_reach,
    write_best,
)
from pushbench.envs.suites import content_hash, train_suites
from pushbench.scripts.cli_support import (
    ArgumentParser,
    add_backend_options,
    add_study_options,
    backend_checked,
    fail,
    study_error,
)

PROG = "pushbench tune-reflex"
TRIGGER_SCALES = (0.9, 1.0)
STEP_GAINS = (0.15, 0.25)
CAPTURE_TRIGGERS = (0.05, 0.06, 0.08, math.inf)
LEVEL_GAINS = (0.3, 0.5, 0.7)


Job = tuple[str, int, dict[str, float] | None, str, dict[str, Any]]
"""(suite, episode index, reflex params or None for no reflex, executor, env kwargs)."""
OWN_ENV_KWARGS = ("step_executor", "capture_config")
"""Env kwargs the command sets itself (``--executor`` and the searched capture fields)."""


def _episode(job: Job) -> tuple[bool, int]:
    """One training episode in closed loop: (survived, lunges). ``None``: no reflex. The
    suite names its robot; the reflex and capture defaults are that robot's."""
    import dataclasses

    from pushbench.baselines.evaluation import EpisodeSpec, simulate
    from pushbench.baselines.reflex import ReflexPolicy, robot_reflex_params
    from pushbench.envs.robots import get_robot
    from pushbench.envs.suites import load_suite

    suite_name, index, params, executor, extra_kwargs = job
    robot = load_suite(suite_name).robot
    policy = "paper-reflex" if params is not None else "no-reflex"
    params = dict(params) if params is not None else None
    env_kwargs: dict[str, Any] = {**extra_kwargs, "step_executor": executor}
    capture = _capture_fields(params) if params is not None else {}
    if capture:  # the capture-step executor's own fields (env side)
        config = dataclasses.replace(get_robot(robot).capture, **capture)
        env_kwargs["capture_config"] = config
    spec = EpisodeSpec.from_suite(load_suite(suite_name), index, policy, env_kwargs=env_kwargs)
    if params is None:
        record = simulate(spec)
    else:
        reflex = robot_reflex_params(robot, **params)
        record = simulate(spec, lambda context: ReflexPolicy(context, "paper", reflex))
    return bool(record["survived"]), int(record["lunges"])


@dataclass(frozen=True)
class CaptureOption:
    """An optional search over one ``CaptureStepConfig`` field: left out, the field is the
    robot's own. ``low``/``high``: the values allowed; ``walking``: it applies to walking
    recoveries only."""

    flag: str
    field: str
    kind: type
    low: float
    high: float
    walking: bool
    help: str


CAPTURE_OPTIONS = (
    CaptureOption(
        "--level-pitch-gains", "level_pitch_gain", float, 0.0, 1.5, False,
        "CaptureStepConfig.level_pitch_gain values: the pitch levelled",
    ),
    CaptureOption(
        "--walk-steer-steps", "walk_steer_steps", int, 0, math.inf, True,
        "CaptureStepConfig.walk_steer_steps values: walking recovery steps whose direction "
        "follows the requests",
    ),
    CaptureOption(
        "--walk-hip-gains", "walk_hip_gain", float, 0.0, 2.0, True,
        "CaptureStepConfig.walk_hip_gain values: rad of trunk lean per rad of pitch during a "
        "walking recovery",
    ),
    CaptureOption(
        "--ankle-gains", "ankle_gain", float, 0.0, 2.0, False,
        "CaptureStepConfig.ankle_gain values: rad of a stance foot's pitch per rad of trunk "
        "pitch during a recovery",
    ),
)  # fmt: skip

# The searched fields that are the env's ``CaptureStepConfig``'s, not ``ReflexParams``': each
# with how a sampler's number becomes the field's type (a step count is an int).
CAPTURE_FIELDS: dict[str, Callable[[float], Any]] = {
    "level_gain": float,
    **{o.field: round if o.kind is int else float for o in CAPTURE_OPTIONS},
}


def _capture_fields(params: dict[str, float]) -> dict[str, Any]:
    """Pop the searched ``CaptureStepConfig`` fields (:data:`CAPTURE_FIELDS`) out of a
    trial's ``params``; the rest are ``ReflexParams``."""
    return {name: cast(params.pop(name)) for name, cast in CAPTURE_FIELDS.items() if name in params}


def _env_kwargs(items: list[str]) -> dict[str, Any]:
    """``--env-kwargs`` as a dict, checked by building the training env with it; the keys
    the command sets itself are refused (a ValueError naming them)."""
    from pushbench.baselines.detection_rollouts import check_env_kwargs
    from pushbench.scripts.cli_support import parse_key_values

    kwargs = parse_key_values(items)
    own = sorted(set(kwargs) & set(OWN_ENV_KWARGS))
    if own:
        raise ValueError(
            f"--env-kwargs may not set {own}: tune-reflex sets them (--executor, the searched "
            "capture fields)"
        )
    if kwargs:
        check_env_kwargs(kwargs)
    return kwargs


def _indices(suite_name: str, motion: str, n: int | None) -> list[int]:
    from pushbench.envs.suites import load_suite

    indices = [i for i, ep in enumerate(load_suite(suite_name).episodes) if ep.motion == motion]
    return indices[:n] if n else indices


def _parser() -> ArgumentParser:
    """The command's arguments."""
    from pushbench.envs.robots import robot_names

    parser = ArgumentParser(prog=PROG, description=__doc__)
    parser.add_argument("--motion", default="walk", choices=("stand", "walk", "kick"))
    parser.add_argument("--episodes", type=int, default=None, help="first N of each suite")
    parser.add_argument("--max-lunges-per-min", type=float, default=0.2)
    parser.add_argument("--trigger-scales", type=float, nargs="+", default=list(TRIGGER_SCALES))
    parser.add_argument("--step-gains", type=float, nargs="+", default=list(STEP_GAINS))
    parser.add_argument(
        "--capture-triggers", type=float, nargs="+", default=list(CAPTURE_TRIGGERS),
        help="m of capture-point excursion that also triggers a step (inf: off)",
    )  # fmt: skip
    parser.add_argument(
        "--capture-trigger-slopes", type=float, nargs="+", default=None,
        help="ReflexParams.capture_trigger_per_speed values, m per m/s of walking command "
        "(walking only; pushbench trigger-envelope measures the gait's; default: the robot's)",
    )  # fmt: skip
    parser.add_argument("--executor", default="capture", choices=("capture", "lunge"))
    parser.add_argument(
        "--level-gains", type=float, nargs="+", default=list(LEVEL_GAINS),
        help="CaptureStepConfig.level_gain values: the roll levelled (capture executor)",
    )  # fmt: skip
    for o in CAPTURE_OPTIONS:
        where = "capture executor, walking" if o.walking else "capture executor"
        parser.add_argument(
            o.flag, type=o.kind, nargs="+", default=None, dest=o.field,
            help=f"{o.help} ({where}; default: the robot's)",
        )  # fmt: skip
    parser.add_argument(
        "--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
        help="env kwargs of every episode, e.g. imu_filter=fixed_point_bias (triggers for "
        "another filter); part of the study's settings",
    )  # fmt: skip
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--robot", default="kidsize", choices=robot_names(),
        help="tune on this robot's training suites (<robot>-train-push-v0 ...)",
    )  # fmt: skip
    add_study_options(parser)
    add_backend_options(parser)
    return parser


def _check_args(parser: ArgumentParser, args: argparse.Namespace) -> None:
    """``parser.error`` (exit 2) on the first argument out of its range or for another setting."""
    for name, values in (
        ("--trigger-scales", args.trigger_scales),
        ("--step-gains", args.step_gains),
    ):
        bad = [v for v in values if not (math.isfinite(v) and v > 0)]
        if bad:
            parser.error(f"{name} must all be > 0, got {bad}")
    bad = [v for v in args.level_gains if not 0.0 <= v <= 1.5]
    if bad:
        parser.error(f"--level-gains must all be in [0, 1.5], got {bad}")
    bad = [v for v in args.capture_triggers if not v > 0]
    if bad:
        parser.error(f"--capture-triggers must all be > 0 m (inf: off), got {bad}")
    if args.capture_trigger_slopes is not None:
        bad = [v for v in args.capture_trigger_slopes if not (math.isfinite(v) and v >= 0)]
        if bad:
            parser.error(f"--capture-trigger-slopes must all be >= 0 m per m/s, got {bad}")
        if args.motion != "walk":
            parser.error(
                f"--capture-trigger-slopes applies to walking only, got --motion {args.motion}"
            )
    for o in CAPTURE_OPTIONS:
        values = getattr(args, o.field)
        if values is None:
            continue
        bad = [v for v in values if not o.low <= v <= o.high]
        if bad:
            allowed = f">= {o.low}" if o.high == math.inf else f"in [{o.low}, {o.high}]"
            parser.error(f"{o.flag} must all be {allowed}, got {bad}")
        if args.executor != "capture" or (o.walking and args.motion != "walk"):
            needs = "walking with the capture executor" if o.walking else "the capture executor"
            parser.error(
                f"{o.flag} applies to {needs} only, got --motion {args.motion} --executor "
                f"{args.executor}"
            )
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    if args.episodes is not None and args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if not args.max_lunges_per_min >= 0:
        parser.error(f"--max-lunges-per-min must be >= 0, got {args.max_lunges_per_min}")


def _search_space(args: argparse.Namespace) -> list[Param]:
    """The searched parameters and their grids."""
    # Standing, walking and kicking have their own capture-point triggers (gait sway).
    ct_key = {"stand": "stand_capture_trigger", "walk": "walk_capture_trigger"}.get(
        args.motion, "capture_trigger"
    )
    space = [
        Param("trigger_scale", tuple(args.trigger_scales)),
        Param("step_gain", tuple(args.step_gains)),
        Param(ct_key, tuple(args.capture_triggers)),
    ]
    if args.capture_trigger_slopes is not None:
        space.append(Param("capture_trigger_per_speed", tuple(args.capture_trigger_slopes)))
    if args.executor == "capture":
        space.append(Param("level_gain", tuple(args.level_gains)))
    for o in CAPTURE_OPTIONS:
        if (values := getattr(args, o.field)) is not None:
            space.append(Param(o.field, tuple(values)))
    return space


def _settings(
    args: argparse.Namespace, space: list[Param], pushed_suite: str, calm_suite: str
) -> dict[str, Any]:
    """What the study is of (its name is derived from it)."""
    import pushbench
    from pushbench.baselines.reflex import robot_reflex_params
    from pushbench.envs.robots import get_robot
    from pushbench.envs.suites import load_suite

    return {
        "motion": args.motion,
        "episodes": args.episodes,
        "executor": args.executor,
        "max_lunges_per_min": args.max_lunges_per_min,
        **({"env_kwargs": args.env_kwargs} if args.env_kwargs else {}),
        "suites": [content_hash(load_suite(pushed_suite)), content_hash(load_suite(calm_suite))],
        "space": {p.name: list(p.grid) for p in space},
        # What is not searched comes from the defaults: new defaults make a new study.
        "defaults": {
            "ReflexParams": asdict(robot_reflex_params(args.robot)),
            "CaptureStepConfig": asdict(get_robot(args.robot).capture),
            "pushbench": pushbench.__version__,
        },
    }


def _run_trials(
    args: argparse.Namespace,
    study: Any,
    space: list[Param],
    n_trials: int,
    suites: tuple[str, str],
    pushed: list[int],
    calm: list[int],
    calm_min: float,
) -> tuple[dict[str, Any], str | None]:
    """The no-reflex reference (once per study) and the trials, printed as they finish;
    returns the reference and the study's error, if any."""
    pushed_suite, calm_suite = suites
    with make_executor(args.backend, args.workers, args.address) as executor:

        def run(params: dict[str, float] | None) -> tuple[float, int, float]:
            kw = args.env_kwargs
            jobs = [(pushed_suite, i, params, args.executor, kw) for i in pushed]
            out = executor.map(_episode, jobs)
            quiet = executor.map(
                _episode, [(calm_suite, i, params, args.executor, kw) for i in calm]
            )
            survival = float(np.mean([ok for ok, _ in out]))
            falls = sum(not ok for ok, _ in quiet)
            return survival, falls, sum(n for _, n in quiet) / calm_min

        reference = study.user_attrs.get("no_reflex")
        if reference is None:  # once per study: the same episodes without a reflex
            survival, falls, per_min = run(None)
            reference = {"survival": survival, "falls": falls, "lunges_per_min": per_min}
            study.set_user_attr("no_reflex", reference)
        print(
            f"  no-reflex: survival {reference['survival']:.3f}; undisturbed: "
            f"{reference['falls']} falls, {reference['lunges_per_min']:.2f} lunges/min",
            flush=True,
        )

        def objective(params: dict[str, float]) -> Outcome:
            t = time.perf_counter()
            survival, falls, per_min = run(params)
            return Outcome(
                value=survival,
                admissible=falls == 0 and per_min <= args.max_lunges_per_min,
                violations=(float(falls), per_min - args.max_lunges_per_min),
                info={"falls": falls, "lunges_per_min": per_min,
                      "wall_time_s": time.perf_counter() - t},
            )  # fmt: skip

        def report(number: int, params: dict[str, float], out: Outcome) -> None:
            print(
                f"  trial {number} paper-reflex {params}: survival {out.value:.3f}; undisturbed: "
                f"{out.info['falls']} falls, {out.info['lunges_per_min']:.2f} lunges/min"
                f"{'' if out.admissible else ' (rejected)'} ({out.info['wall_time_s']:.0f} s)",
                flush=True,
            )

        try:
            run_study(study, args.sampler, space, objective, n_trials, report)
        except ValueError as exc:
            return {}, str(exc)
    return reference, None


def _print_best(args: argparse.Namespace, study: Any, reference: dict[str, Any]) -> None:
    """The best admissible trial, its parameter block (and file), the trials to the target."""
    trials = completed(study)
    best = best_admissible(trials)
    if best is None:
        print("best: none admissible")
    else:
        params = trial_params(best)
        capture = _capture_fields(params)
        groups = {"ReflexParams": params, "CaptureStepConfig": capture}
        info = best.user_attrs["info"]
        print(
            f"best: trial {best.number}, survival {best.user_attrs['value']:.3f} (no-reflex "
            f"{reference['survival']:.3f}); undisturbed {info['falls']} falls, "
            f"{info['lunges_per_min']:.2f} lunges/min; reached after "
            f"{trials_to_reach(trials, best.user_attrs['value'])} of {len(trials)} trials"
        )
        print(params_block(groups))
        if args.best_out is not None:
            write_best(args.best_out, study, best, groups)
            print(f"wrote {args.best_out}")
    if args.target is not None:
        k = trials_to_reach(trials, args.target)
        print(f"trials to reach survival {args.target:g}: {'not reached' if k is None else k}")


def main(argv: list[str] | None = None) -> int:
    from pushbench.envs.suites import load_suite

    parser = _parser()
    args = parser.parse_args(argv)
    _check_args(parser, args)
    if (problem := study_error(args)) is not None:
        return fail(PROG, problem)
    try:
        args.env_kwargs = _env_kwargs(args.env_kwargs)  # KEY=VALUE strings -> checked dict
    except ValueError as exc:
        return fail(PROG, str(exc))
    if not backend_checked(PROG, args.backend, args.workers, args.address):
        return 2
    t0 = time.perf_counter()
    pushed_suite, calm_suite = train_suites(args.robot)
    pushed = _indices(pushed_suite, args.motion, args.episodes)
    calm = _indices(calm_suite, args.motion, args.episodes)
    calm_min = len(calm) * load_suite(calm_suite).episode_duration_s / 60.0
    space = _search_space(args)
    settings = _settings(args, space, pushed_suite, calm_suite)
    try:
        study = open_study(
            args.study or study_name("tune-reflex", args.sampler, settings),
            args.storage, args.sampler, space, settings, args.seed,
        )  # fmt: skip
    except ValueError as exc:
        return fail(PROG, str(exc))
    n_trials = args.trials or grid_size(space)
    print(
        f"{pushed_suite}: {len(pushed)} {args.motion} episodes; {calm_suite}: {len(calm)} "
        f"({calm_min:.1f} min); executor {args.executor!r}; study {study.study_name!r} in "
        f"{args.storage} ({args.sampler}, {n_trials} trials of {len(pushed) + len(calm)} "
        f"episodes; {len(completed(study))} done)"
    )
    reference, error = _run_trials(
        args, study, space, n_trials, (pushed_suite, calm_suite), pushed, calm, calm_min
    )
    if error is not None:
        return fail(PROG, error)
    _print_best(args, study, reference)
    print(f"run time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
