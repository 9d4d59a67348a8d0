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

import sys
from collections.abc import Sequence
from pathlib import Path

from pushbench.scripts.cli_support import ArgumentParser, fail

PROG = "pushbench clone-reference"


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


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.periods < 1:
        return fail(PROG, f"--periods must be >= 1, got {args.periods}")
    if args.epochs < 1:
        return fail(PROG, f"--epochs must be >= 1, got {args.epochs}")
    from pushbench.baselines.reference_cloning import SEED_STRIDE, clone_reference, summary_line
    from pushbench.baselines.zoo import conf_file

    if not 0 <= args.seed < 2**32 // SEED_STRIDE:
        return fail(PROG, f"--seed must be in [0, {2**32 // SEED_STRIDE}), got {args.seed}")

    conf = args.conf_file or Path(conf_file("ppo"))
    if not conf.is_file():
        return fail(PROG, f"--conf-file {str(conf)!r} does not exist")
    try:
        record = clone_reference(args.env, conf, args.seed, args.periods, args.epochs, args.out)
    except ValueError as exc:
        return fail(PROG, str(exc))
    print(f"{PROG}: {summary_line(record)}\nwrote {args.out / 'start.zip'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
