"""The ``pushbench`` command line: one subcommand per job, each a module with ``main(argv)``."""

from __future__ import annotations

import importlib
import sys

COMMANDS: dict[str, tuple[str, str]] = {
    "reference": (
        "pushbench.scripts.reference",
        "the main job: paper reflex vs no reflex on the default suite, table + polar plot",
    ),
    "results": (
        "pushbench.scripts.results",
        "the results table (all policies, both tracks, same suites) into the README",
    ),
    "demo": ("pushbench.scripts.demo", "scripted demo episode: stand, walk, turn, stop, kick"),
    "make-suites": (
        "pushbench.scripts.make_suites",
        "write a robot's suites (--robot NAME --out DIR: a plugin robot's, hash-pinned there)",
    ),
    "policies": (
        "pushbench.scripts.list_policies",
        "list the policy names evaluate takes (built-in, installed plugins, your own)",
    ),
    "suites": (
        "pushbench.scripts.list_suites",
        "list the published evaluation and training suites",
    ),
    "bench-motion": (
        "pushbench.scripts.bench_motion",
        "undisturbed motions over seeds: falls, velocity, physics throughput",
    ),
    "bench-filters": ("pushbench.scripts.bench_filters", "per-update cost of the IMU filters"),
    "sensor-report": (
        "pushbench.scripts.sensor_chain_report",
        "attitude estimators vs MuJoCo ground truth (paper §2)",
    ),
    "plot-fig2": (
        "pushbench.scripts.plot_fig2",
        "the paper's Fig. 2 from simulation (accelerometer/gyro vs filter)",
    ),
    "evaluate": (
        "pushbench.scripts.evaluate",
        "run a policy over a suite: episodes.jsonl, summary (json/md/csv), plots",
    ),
    "compare": ("pushbench.scripts.compare", "compare evaluation folders: polar plot + table"),
    "plot-fig3": ("pushbench.scripts.plot_fig3", "the paper's Fig. 3: adaptive neutral position"),
    "plot-fig4": ("pushbench.scripts.plot_fig4", "the paper's Fig. 4: instability measures"),
    "tune-filter": (
        "pushbench.scripts.tune_filter",
        "tune the Kalman filter's Q and R against MuJoCo's truth on the training split",
    ),
    "tune-classifier": (
        "pushbench.scripts.tune_classifier",
        "tune the classifier and threshold bounds on the training split",
    ),
    "bench-lunge": (
        "pushbench.scripts.bench_lunge",
        "oracle benchmark: the lunge executor with a perfectly timed trigger",
    ),
    "tune-motion": (
        "pushbench.scripts.tune_motion",
        "tune a robot's walk (WalkConfig) against bench-motion's criteria",
    ),
    "tune-reflex": (
        "pushbench.scripts.tune_reflex",
        "tune the reflex's trigger and step size on the training split",
    ),
    "trigger-envelope": (
        "pushbench.scripts.trigger_envelope",
        "the reflex's trigger signals in undisturbed training episodes, by walking speed",
    ),
    "train": (
        "pushbench.scripts.train",
        "train an agent through rl-baselines3-zoo with the packaged hyperparameter files",
    ),
    "clone-reference": (
        "pushbench.scripts.clone_reference",
        "a PPO step policy cloned from the paper reflex, to train a raw step agent from",
    ),
    "train-detector": (
        "pushbench.scripts.train_detector",
        "fit the learned (logistic-regression) detector on the training split",
    ),
    "seed-report": (
        "pushbench.scripts.seed_report",
        "a learned agent over its training seeds: IQM with stratified 95 % intervals",
    ),
    "plot-learning-curve": (
        "pushbench.scripts.plot_learning_curve",
        "learning curve of training runs (evaluations.npz, monitor CSVs) to a PNG",
    ),
    "export-c": (
        "pushbench.scripts.export_c",
        "write the integer filter + classifier as a C99 module (parameters' hash inside)",
    ),
    "detect": (
        "pushbench.scripts.detect",
        "replay an IMU log CSV through filter + classifier: detections.csv + Fig. 4 plot",
    ),
    "record-log": (
        "pushbench.scripts.record_log",
        "record a suite episode's IMU counts as a log CSV (the format detect reads)",
    ),
    "bench-detector": (
        "pushbench.scripts.bench_detector",
        "ns per update of the exported C detector against the Python update_one",
    ),
    "classifier-agreement": (
        "pushbench.scripts.classifier_agreement",
        "how often the float and the integer classifiers disagree on suites",
    ),
    "bench-train": (
        "pushbench.scripts.bench_train",
        "pushbench train's PPO env steps/s (updates included): DummyVecEnv vs native env",
    ),
    "bench-env": (
        "pushbench.scripts.bench_env",
        "env steps/s: single, Sync/Async and native vector envs against bare physics",
    ),
    "bench-physics": (
        "pushbench.scripts.bench_physics",
        "mj_step cost per control period of physics-option alternatives, with falls",
    ),
}


def main(argv: list[str] | None = None) -> int:
    """Dispatch to a command. Ctrl-C anywhere exits 130 with one line (an evaluation says
    how many episodes it saved); a command's ``SystemExit`` becomes its return code."""
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in ("-V", "--version"):
        from pushbench import __version__

        print(f"pushbench {__version__}")
        return 0
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: pushbench COMMAND [options]   (pushbench COMMAND --help for its options)")
        print("       pushbench --version\n\ncommands:")
        for name, (_, help_text) in COMMANDS.items():
            print(f"  {name:20s} {help_text}")
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(
            f"pushbench: unknown command {name!r}; choose from {sorted(COMMANDS)}", file=sys.stderr
        )
        return 2
    from pushbench.scripts.cli_support import EXIT_INTERRUPTED

    try:
        module = importlib.import_module(COMMANDS[name][0])
        return int(module.main(rest) or 0)
    except SystemExit as exc:  # argparse's --help and usage errors
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except KeyboardInterrupt as exc:
        from pushbench.baselines.evaluation import EvaluationInterrupted

        line = str(exc) if isinstance(exc, EvaluationInterrupted) else "interrupted"
        print(f"pushbench {name}: {line}", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
