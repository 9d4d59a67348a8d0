"""The results store: ``episodes.jsonl`` / ``bisection.jsonl``, one JSON record a line.

Each record is appended (flush, fsync) as it arrives, so an interrupted run loses at most the
jobs in flight; a half-written last line is cut off when the file is read again. A folder
whose records carry another identity (:data:`~.protocol.IDENTITY_KEYS`) is refused.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from pushbench.baselines.evaluation.protocol import IDENTITY_KEYS
from pushbench.baselines.policies import PolicySpec, parse_policy

EPISODES_FILE = "episodes.jsonl"
BISECTION_FILE = "bisection.jsonl"


def read_jsonl(path: Path) -> list[dict[str, Any]]:
    """The records of a results file; a half-written last line (an interrupted run) is cut
    off the file so the next append starts on a clean line. A broken line elsewhere is
    corruption, not an interruption, and raises ``ValueError`` naming the line."""
    if not path.exists():
        return []
    data = path.read_bytes()
    lines = data.split(b"\n")  # a complete file ends in b"\n", so the last item is b""
    last = max((i for i, raw in enumerate(lines) if raw.strip()), default=-1)
    records: list[dict[str, Any]] = []
    offset = 0
    for i, raw in enumerate(lines):
        if raw.strip():
            rec = _parse_line(raw) if i < len(lines) - 1 else None
            if rec is None:
                if i != last:
                    raise ValueError(f"{path}: line {i + 1} is not a JSON record: {raw[:80]!r}")
                with path.open("r+b") as f:  # an interrupted write: drop it
                    f.truncate(offset)
                break
            records.append(rec)
        offset += len(raw) + 1
    return records


def _parse_line(raw: bytes) -> dict[str, Any] | None:
    try:
        rec = json.loads(raw)
    except ValueError:
        return None
    return rec if isinstance(rec, dict) else None


def append_record(path: Path, record: Mapping[str, Any]) -> None:
    """One line, on disk before we go on (an interruption loses only episodes in flight)."""
    line = json.dumps(record, allow_nan=False, separators=(",", ":")) + "\n"
    with path.open("a", encoding="utf-8") as f:
        f.write(line)
        f.flush()
        os.fsync(f.fileno())


def policy_file_hash(policy: str | PolicySpec) -> str | None:
    """What a user policy's results are pinned to (:func:`~pushbench.baselines.user_policies.
    user_policy_pin`), or the sha256 of the checkpoint a ``NAME:PATH`` policy loads (None
    for built-in policies),
    with the VecNormalize statistics its loader applies when the run has them: a retrained
    file (or re-fitted statistics) at the same path is another policy, and resuming must not
    mix them."""
    from pushbench.baselines.user_policies import user_policy_pin

    spec = parse_policy(policy)
    if spec.user is not None:
        return user_policy_pin(spec.user)
    path = spec.path
    if path is None:
        return None
    file = Path(path)
    if not file.is_file() and Path(path + ".zip").is_file():
        file = Path(path + ".zip")
    if not file.is_file():
        return None  # make_policy reports the missing file by name
    digest = hashlib.sha256(file.read_bytes())
    try:
        from pushbench.baselines.zoo import find_vecnormalize
    except ImportError:  # no rl extra: no loader would apply statistics either
        return digest.hexdigest()
    stats = find_vecnormalize(file)
    if stats is not None:
        digest.update(b"\0vecnormalize\0" + stats.read_bytes())
    return digest.hexdigest()


def check_identity(path: Path, records: Iterable[Mapping[str, Any]], identity: Mapping) -> None:
    for rec in records:
        theirs = {k: rec.get(k) for k in IDENTITY_KEYS}
        if theirs != dict(identity):
            diff = {k: (theirs[k], identity[k]) for k in IDENTITY_KEYS if theirs[k] != identity[k]}
            detail = "; ".join(
                f"{k}: folder has {a!r}, this run {b!r}" for k, (a, b) in diff.items()
            )
            raise ValueError(
                f"{path} holds results of another experiment ({detail}); "
                f"use another --out folder or delete it"
            )


def prepare_out(out: Path | str) -> Path:
    """``out`` as a folder this process can write into, created if missing; otherwise a
    ValueError naming the path and the reason (an existing file, no permission …)."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ValueError(f"cannot use {os.fspath(path)!r} as the output folder: it is a file")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        where = f" ({exc.filename})" if exc.filename and exc.filename != os.fspath(path) else ""
        raise ValueError(
            f"cannot create the output folder {os.fspath(path)!r}: {reason}{where}"
        ) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write into the output folder {os.fspath(path)!r}: no permission")
    return path


__all__ = [
    "BISECTION_FILE",
    "EPISODES_FILE",
    "append_record",
    "check_identity",
    "policy_file_hash",
    "prepare_out",
    "read_jsonl",
]
