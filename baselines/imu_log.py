"""The IMU log CSV format: one door for logs from the benchmark and from a robot.

A log is a CSV file with a header row; lines starting with ``#`` are comments (``pushbench
record-log`` writes the format version, the units and where the episode came from there).
Columns, by these names unless a column map renames them:

========== =============================================================================
``time``   s, strictly increasing, one sample per filter period δt (10 ms by default)
``acc_x``  accelerometer x (forward), y (left), z (up): raw ADC counts in ``[0, adc_max]``
``acc_y``  (``units="counts"``, integers), or specific force in m/s² (``units="si"``);
``acc_z``  (0, 0, +g) at rest upright
``gyro_x`` gyro body rates about x (roll), y (pitch), z: counts, or rad/s (``units="si"``)
``gyro_y``
``gyro_z``
========== =============================================================================

Any other column is kept as a number per row (``record-log`` adds ``dropped``,
``saturated``, ``true_roll`` and ``true_pitch`` in rad, the simulator's ground truth). In SI
units a value becomes ``count = round(zero + sensitivity·value)`` with the calibration's zero
and sensitivity (the sensor's scale and offsets: the ``detect`` options); a value outside the
ADC range is an error, never clipped. A malformed row is refused with its line and column; a
gap (an interval longer than ``(1 + time_tolerance)·δt``) or a non-increasing time with its
line, so a replay never silently runs the filter at the wrong rate.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushbench.envs.sensing.imu_calibration import ImuCalibration

__all__ = [
    "COUNT_COLUMNS",
    "FORMAT_LINE",
    "LOG_COLUMNS",
    "ImuLog",
    "parse_column_map",
    "read_log",
    "sample_log_path",
    "write_log",
]

FORMAT_LINE = "# pushbench-imu-log v1"
COUNT_COLUMNS: tuple[str, ...] = ("acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z")
LOG_COLUMNS: tuple[str, ...] = ("time", *COUNT_COLUMNS)
UNITS = ("counts", "si")


@dataclass(frozen=True, eq=False)
class ImuLog:
    """A log in memory: ``time`` (n,) s, ``counts`` (n, 6) int64 (acc xyz, gyro xyz),
    ``extra`` columns (n,) float64 by name, ``comments`` (header lines without ``#``)."""

    time: NDArray[np.float64]
    counts: NDArray[np.int64]
    extra: Mapping[str, NDArray[np.float64]] = field(default_factory=dict)
    comments: tuple[str, ...] = ()

    def __len__(self) -> int:
        return int(self.time.shape[0])


SAMPLE_LOG = "walk-push-v0_0014.csv"


def sample_log_path() -> Path:
    """The log shipped in the package: ``pushbench record-log --suite walk-push-v0 --episode
    walk-push-v0/0014`` (walking, a 2.2 N·s forward push at 3.19 s, a fall at 3.63 s)."""
    return Path(str(files("pushbench.baselines") / "sample_logs" / SAMPLE_LOG))


def parse_column_map(text: str | None) -> dict[str, str]:
    """``"time=t,acc_x=ax,..."`` → ``{"time": "t", "acc_x": "ax", ...}`` (format name =
    the CSV's header name); unknown format names are refused."""
    if not text:
        return {}
    out: dict[str, str] = {}
    for item in text.split(","):
        name, sep, header = item.partition("=")
        name, header = name.strip(), header.strip()
        if not sep or not name or not header:
            raise ValueError(f"columns={text!r}: {item!r} is not NAME=HEADER")
        if name not in LOG_COLUMNS:
            raise ValueError(f"columns={text!r}: {name!r} is not one of {LOG_COLUMNS}")
        out[name] = header
    return out


def _fmt_extra(v: float) -> str:
    if float(v).is_integer() and abs(v) < 2**53:
        return str(int(v))
    return repr(float(v))


def write_log(
    path: str | os.PathLike[str],
    log: ImuLog,
) -> Path:
    """Write ``log`` as a counts CSV (the format line, ``log.comments``, header, rows)."""
    counts = np.asarray(log.counts)
    n = len(log)
    if counts.shape != (n, 6):
        raise ValueError(f"counts must have shape ({n}, 6), got {counts.shape}")
    for name, col in log.extra.items():
        if name in LOG_COLUMNS or np.shape(col) != (n,):
            raise ValueError(f"extra column {name!r}: must be a new name with {n} values")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(log.extra)
    extra = [np.asarray(log.extra[k], dtype=np.float64).tolist() for k in names]
    with path.open("w", newline="") as fh:
        fh.write(FORMAT_LINE + "\n# units: counts\n")
        for line in log.comments:
            fh.write(f"# {line}\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow([*LOG_COLUMNS, *names])
        times = np.asarray(log.time, dtype=np.float64).tolist()
        for i, row in enumerate(counts.tolist()):
            w.writerow([repr(round(times[i], 9)), *row, *(_fmt_extra(c[i]) for c in extra)])
    return path


def read_log(
    path: str | os.PathLike[str],
    calibration: ImuCalibration | None = None,
    *,
    units: str = "counts",
    columns: Mapping[str, str] | None = None,
    dt: float = 0.01,
    time_tolerance: float = 0.5,
) -> ImuLog:
    """Read and check a log (module docstring); counts come back as integers in the ADC
    range of ``calibration`` (default :class:`ImuCalibration`), SI values converted with it.

    ``ValueError`` names the file, line and column of the first bad value, or the line of
    the first gap / non-increasing time.
    """
    cal = calibration or ImuCalibration()
    _check_read_args(units, dt, time_tolerance)
    cmap = {name: name for name in LOG_COLUMNS} | dict(columns or {})
    path = Path(path)
    where = str(path)
    comments: list[str] = []
    try:
        fh = path.open(newline="")
    except OSError as exc:
        raise ValueError(f"log={where!r}: cannot read it ({exc.strerror})") from None
    with fh:
        reader = csv.reader(fh)
        header: list[str] | None = None
        times: list[float] = []
        rows: list[list[int]] = []
        extra_rows: list[list[float]] = []
        idx: list[int] = []
        extra_names: list[str] = []
        extra_idx: list[int] = []
        for row in reader:
            line = reader.line_num
            if not row or not "".join(row).strip():
                continue
            if row[0].lstrip().startswith("#"):
                comments.append(",".join(row).lstrip()[1:].strip())
                continue
            if header is None:
                header, idx, extra_idx = _read_header(row, cmap, where, line)
                extra_names = [header[j] for j in extra_idx]
                continue
            if len(row) != len(header):
                raise ValueError(
                    f"{where} line {line}: {len(row)} fields, the header has {len(header)}"
                )
            t = _number(row[idx[0]], where, line, cmap["time"])
            if times:
                _check_step(t, times[-1], dt, time_tolerance, where, line)
            times.append(t)
            rows.append(_row_counts(row, idx, cmap, units, cal, where, line))
            extra_rows.append([_number(row[j], where, line, header[j]) for j in extra_idx])
        if header is None or not rows:
            raise ValueError(f"{where}: no header and data rows found")
    extra_arr = np.array(extra_rows, dtype=np.float64).reshape(len(rows), len(extra_idx))
    return ImuLog(
        time=np.array(times, dtype=np.float64),
        counts=np.array(rows, dtype=np.int64),
        extra={name: extra_arr[:, k] for k, name in enumerate(extra_names)},
        comments=tuple(comments),
    )


def _check_read_args(units: str, dt: float, time_tolerance: float) -> None:
    """:func:`read_log`'s ValueErrors for its settings."""
    if units not in UNITS:
        raise ValueError(f"units={units!r} is not one of {UNITS}")
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt={dt!r} must be a finite number of seconds > 0")
    if not (isinstance(time_tolerance, int | float) and 0 <= time_tolerance < 1):
        raise ValueError(f"time_tolerance={time_tolerance!r} is outside the allowed range [0, 1)")


def _read_header(
    row: list[str], cmap: Mapping[str, str], where: str, line: int
) -> tuple[list[str], list[int], list[int]]:
    """The header, the indices of :data:`LOG_COLUMNS` in it and those of the extra columns."""
    header = [h.strip() for h in row]
    missing = [f"{k} (CSV column {cmap[k]!r})" for k in LOG_COLUMNS if cmap[k] not in header]
    if missing:
        raise ValueError(
            f"{where} line {line}: header {header} lacks the columns " + ", ".join(missing)
        )
    idx = [header.index(cmap[k]) for k in LOG_COLUMNS]
    used = set(idx)
    return header, idx, [j for j in range(len(header)) if j not in used]


def _check_step(
    t: float, previous: float, dt: float, time_tolerance: float, where: str, line: int
) -> None:
    """A ValueError for a time that does not increase or leaves a gap beyond the tolerance."""
    step = t - previous
    if step <= 0:
        raise ValueError(
            f"{where} line {line}: time {t!r} s does not increase (previous {previous!r} s)"
        )
    if step > (1.0 + time_tolerance) * dt:
        raise ValueError(
            f"{where} line {line}: gap of {step:.6g} s after {previous!r} s "
            f"(the filter period is {dt:g} s, tolerance {time_tolerance:g})"
        )


def _row_counts(
    row: list[str],
    idx: list[int],
    cmap: Mapping[str, str],
    units: str,
    cal: ImuCalibration,
    where: str,
    line: int,
) -> list[int]:
    """One data row's six counts (SI values converted with ``cal``), in the ADC range."""
    zeros = (*cal.acc_zero, *cal.gyro_zero)
    sens = (cal.acc_counts_per_mps2,) * 3 + (cal.gyro_counts_per_radps,) * 3
    hi = cal.adc_max
    counts = []
    for k, j in enumerate(idx[1:]):
        name = cmap[COUNT_COLUMNS[k]]
        if units == "counts":
            c = _integer(row[j], where, line, name)
        else:
            v = _number(row[j], where, line, name)
            c = round(zeros[k] + sens[k] * v)
        if not 0 <= c <= hi:
            raise ValueError(
                f"{where} line {line}, column {name!r}: {row[j].strip()!r} is "
                f"{c} counts, outside the ADC range [0, {hi}]"
            )
        counts.append(c)
    return counts


def _number(text: str, where: str, line: int, column: str) -> float:
    try:
        v = float(text)
    except ValueError:
        msg = f"{where} line {line}, column {column!r}: {text!r} is not a number"
        raise ValueError(msg) from None
    if not math.isfinite(v):
        raise ValueError(f"{where} line {line}, column {column!r}: {text!r} is not finite")
    return v


def _integer(text: str, where: str, line: int, column: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise ValueError(
            f"{where} line {line}, column {column!r}: {text!r} is not an integer count "
            "(use units='si' for physical values)"
        ) from None


def comment_value(comments: Sequence[str], key: str) -> Any:
    """The value of a ``key: value`` header comment, or ``None``."""
    for c in comments:
        k, sep, v = c.partition(":")
        if sep and k.strip() == key:
            return v.strip()
    return None
