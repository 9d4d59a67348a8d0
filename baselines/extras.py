"""The install command that adds an optional extra, worded for how pushbench was installed.

From a source checkout (an editable install, or the tree on ``sys.path``) ``pip install
'pushbench[rl]'`` would fetch another copy from an index; the checkout's own extra is
``pip install -e '<checkout>[rl]'``. From a wheel the package name is right.
"""

from __future__ import annotations

import os
from pathlib import Path

import pushbench


def checkout_root() -> Path | None:
    """The source checkout pushbench runs from (its ``pyproject.toml`` beside the package
    files: the package directory is the repository root), or None for an installed wheel."""
    root = Path(pushbench.__file__).resolve().parent
    return root if (root / "pyproject.toml").is_file() else None


def install_hint(extra: str) -> str:
    """``python -m pip install ...`` adding ``extra`` to this installation."""
    root = checkout_root()
    if root is None:
        return f"python -m pip install 'pushbench[{extra}]'"
    here = Path.cwd().resolve()
    where = "." if here == root else os.fspath(root)
    return f"python -m pip install -e '{where}[{extra}]'"


__all__ = ["checkout_root", "install_hint"]
