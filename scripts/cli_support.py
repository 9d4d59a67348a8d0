"""What every ``pushbench`` command shares: plain-text help, the ``--out`` check, exit codes.

Docstrings are written for Sphinx-style readers (````code````, ``:func:`name```); ``--help``
is read in a terminal, so the parser strips that markup. Exit codes: 0 success, 2 bad input
(one line on stderr naming what and why, no traceback), 130 interrupted by Ctrl-C.
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

_ROLE = re.compile(r":(?:py:)?(?:func|class|mod|meth|attr|data|obj|exc|const):`~?([^`]+)`")
_LITERAL = re.compile(r"``([^`]+)``")


def plain(text: str) -> str:
    """``text`` without reStructuredText inline markup: ````x```` → x, ``:func:`~a.b``` → b."""
    text = _ROLE.sub(lambda m: m.group(1).rsplit(".", 1)[-1], text)
    return _LITERAL.sub(r"\1", text)


def summary(doc: str | None) -> str | None:
    """A docstring's first paragraph, as plain one-line text (the parser's description)."""
    if not doc:
        return None
    first = doc.strip().split("\n\n", 1)[0]
    return plain(" ".join(line.strip() for line in first.splitlines()))


class ArgumentParser(argparse.ArgumentParser):
    """argparse with plain-text help (no reST markup) and every option's default shown."""

    def __init__(self, prog: str, description: str | None = None, **kwargs: object) -> None:
        kwargs.setdefault("formatter_class", argparse.ArgumentDefaultsHelpFormatter)
        super().__init__(prog=prog, description=summary(description), **kwargs)  # type: ignore[arg-type]

    def format_help(self) -> str:
        return plain(super().format_help())

    def format_usage(self) -> str:
        return plain(super().format_usage())


def fail(prog: str, message: str) -> int:
    """One line on stderr, exit code 2."""
    print(f"{prog}: {message}", file=sys.stderr)
    return EXIT_USAGE


def add_backend_options(parser: argparse.ArgumentParser) -> None:
    """``--backend process|ray`` and ``--address``
    (:mod:`pushbench.baselines.evaluation.backends`)."""
    parser.add_argument(
        "--backend",
        choices=("process", "ray"),
        default="process",
        help="where episodes run: a process pool of --workers here, or Ray tasks (a local Ray "
        "of --workers CPUs; needs the distributed extra)",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="with --backend ray: join this Ray cluster (auto, HOST:PORT or ray://HOST:PORT; "
        "RAY_ADDRESS too) instead of starting a local one",
    )


def backend_checked(prog: str, backend: str, workers: int, address: str | None) -> bool:
    """True when the backend options are usable; else False after one line saying why."""
    from pushbench.baselines.evaluation.backends import check_backend

    try:
        check_backend(backend, workers, address)
    except ValueError as exc:
        fail(prog, str(exc))
        return False
    return True


def add_study_options(parser: argparse.ArgumentParser) -> None:
    """The Optuna study options of the tuning commands (:mod:`pushbench.baselines.tuning_study`)."""
    from pushbench.baselines.tuning_study import DEFAULT_STORAGE, SAMPLERS

    parser.add_argument(
        "--sampler",
        choices=SAMPLERS,
        default="tpe",
        help="Optuna sampler over the ranges of the grid values (grid: exactly the grid, the "
        "baseline)",
    )
    parser.add_argument(
        "--trials",
        type=int,
        default=None,
        help="completed trials to reach (default: the grid's size)",
    )
    parser.add_argument(
        "--storage",
        default=DEFAULT_STORAGE,
        help="SQLAlchemy database URL of the study (several machines may share one; reruns resume)",
    )
    parser.add_argument(
        "--study", default=None, help="study name (default: named for the command's settings)"
    )
    parser.add_argument("--seed", type=int, default=0, help="the sampler's seed")
    parser.add_argument(
        "--best-out",
        type=Path,
        default=None,
        help="write the best admissible trial's params as JSON",
    )
    parser.add_argument(
        "--target",
        type=float,
        default=None,
        help="also print how many trials it took to reach this objective value",
    )


def study_error(args: argparse.Namespace) -> str | None:
    """Why the study options cannot be used (one line), or None."""
    from pushbench.baselines.tuning_study import check_storage

    if args.trials is not None and args.trials < 1:
        return f"--trials must be >= 1, got {args.trials}"
    if args.best_out is not None and args.best_out.is_dir():
        return f"--best-out: {str(args.best_out)!r} is a folder; name a file"
    try:
        check_storage(args.storage)
    except ValueError as exc:
        return str(exc)
    return None


def out_folder(prog: str, out: Path) -> Path | None:
    """``--out`` as a writable folder (created), or None after one line saying why not."""
    from pushbench.baselines.evaluation import prepare_out

    try:
        return prepare_out(out)
    except ValueError as exc:
        fail(prog, f"--out: {exc}")
        return None


def out_file(prog: str, out: Path) -> Path | None:
    """``--out`` as a file that can be written (its folder created), or None after one line
    saying why not."""
    if out.is_dir():
        fail(prog, f"--out: {os.fspath(out)!r} is a folder; name a file")
        return None
    if out_folder(prog, out.parent if out.parent != Path("") else Path(".")) is None:
        return None
    return out


__all__ = [
    "EXIT_INTERRUPTED",
    "EXIT_USAGE",
    "ArgumentParser",
    "add_backend_options",
    "add_study_options",
    "backend_checked",
    "fail",
    "out_file",
    "out_folder",
    "plain",
    "study_error",
    "summary",
]


def parse_value(text: str) -> Any:
    """A command-line value: a Python literal (number, tuple, list, bool, None) or a string.

    ``action_mode=joint_residual`` is the string, ``command=(0.2,0,0)`` the tuple,
    ``fall_penalty=5`` the int: what a user types means what it looks like.
    """
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        return text


def parse_key_values(items: Sequence[str], what: str = "--env-kwargs") -> dict[str, Any]:
    """``["key=value", ...]`` -> dict, or a ValueError naming the bad item."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise ValueError(f"{what}: expected key=value with a Python name as key, got {item!r}")
        if key in out:
            raise ValueError(f"{what}: {key!r} given twice ({item!r})")
        out[key] = parse_value(value.strip())
    return out
