"""``pushbench clone-reference``: a PPO step policy cloned from the paper reflex, to train from.

``pushbench clone-reference --env pushbench/Walk-v1 --seed 0 --out DIR [--conf-file YAML]
[--periods 100000]`` runs the paper reflex in the training env of the hyperparameter file's
entry for ``--env`` (``hyperparams/ppo.yml`` by default: its ``env_kwargs`` and
``env_wrapper`` list), fits that entry's PPO policy to the reflex's step requests and its
value head to the reflex's returns, and writes ``DIR/start.zip`` with its VecNormalize
statistics (:mod:`pushbench.baselines.reference_cloning`). Train from it with the zoo's
trained-agent option::

    pushbench train --algo ppo --env pushbench/Walk-v1 --seed 0 -- -i DIR/start.zip

or in one go ``pushbench train --algo ppo --start reference``. Episodes are seeded ``--seed``
x 100 000 upwards (``TrainingSeeds`` maps them into the training range), the fit by ``--seed``.
It prints the reference's survival in the recorded episodes and the clone's agreement with it
on held-out periods, and writes them to ``DIR/start.json``.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from pushbench.scripts.cli_support import ArgumentParser, fail

PROG = "pushbench clone-reference"
SEED_STRIDE = 100_000  # the episodes of seed s start at s x this: seeds do not share episodes


def _parser() -> ArgumentParser:
    from pushbench.envs.registration import ENV_IDS

    ap = ArgumentParser(prog=PROG, description=__doc__)
    ap.add_argument("--env", default=ENV_IDS["walk"], help="the env id (its YAML entry)")
    ap.add_argument("--seed", type=int, default=0, help="episodes and fit (default 0)")
    ap.add_argument("--out", type=Path, required=True, help="folder for start.zip")
    ap.add_argument("--conf-file", type=Path, default=None, help="default: hyperparams/ppo.yml")
    ap.add_argument("--periods", type=int, default=100_000, help="control periods to record")
    ap.add_argument("--epochs", type=int, default=20, help="passes of the fit over them")
    return ap


def clone(env_id: str, conf: Path, seed: int, periods: int, epochs: int, out: Path) -> dict:
    """Record, fit and write (the module docstring); the figures written to ``start.json``."""
    import yaml

    from pushbench.baselines.reference_cloning import (
        CloneSettings,
        clone_start,
        make_training_env,
        record_reference,
        write_start,
    )

    hyper = yaml.safe_load(conf.read_text(encoding="utf-8")).get(env_id)
    if not isinstance(hyper, dict):
        raise ValueError(f"--conf-file {conf} has no entry for --env {env_id!r}")
    env = make_training_env(env_id, hyper)
    t0 = time.perf_counter()
    rollouts = record_reference(env, periods, seed * SEED_STRIDE)
    t1 = time.perf_counter()
    model, venv, figures = clone_start(rollouts, env, hyper, CloneSettings(epochs, seed=seed))
    t2 = time.perf_counter()
    path = write_start(model, venv, env_id, out)
    record = {
        "env": env_id,
        "conf_file": str(conf),
        "seed": seed,
        "record_s": round(t1 - t0, 1),
        "fit_s": round(t2 - t1, 1),
        **figures,
    }
    (out / "start.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    print(
        f"{PROG}: the reference survived {rollouts.survived} of {rollouts.episodes} episodes "
        f"({periods} periods, {100 * figures['reference_step_share']:.1f} % of them stepping; "
        f"{record['record_s']} s); the clone agrees on {100 * figures['holdout_agreement']:.1f} "
        f"% of held-out periods, keeps {100 * figures['holdout_steps_kept']:.1f} % of the "
        f"reference's steps, adds {100 * figures['holdout_false_steps']:.1f} % false ones "
        f"(fit {record['fit_s']} s)\nwrote {path}"
    )
    return record


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.periods < 1:
        return fail(PROG, f"--periods must be >= 1, got {args.periods}")
    if args.epochs < 1:
        return fail(PROG, f"--epochs must be >= 1, got {args.epochs}")
    if not 0 <= args.seed < 2**32 // SEED_STRIDE:
        return fail(PROG, f"--seed must be in [0, {2**32 // SEED_STRIDE}), got {args.seed}")
    from pushbench.baselines.zoo import conf_file

    conf = args.conf_file or Path(conf_file("ppo"))
    if not conf.is_file():
        return fail(PROG, f"--conf-file {str(conf)!r} does not exist")
    try:
        clone(args.env, conf, args.seed, args.periods, args.epochs, args.out)
    except ValueError as exc:
        return fail(PROG, str(exc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
