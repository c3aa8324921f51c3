"""The CSV reader of a measured decay: :func:`read_decay_csv` -> :class:`DecayRecord`."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .. import _validation as V
from ..results import result_dataclass
from .signal import MIN_SAMPLES

__all__ = ["DecayRecord", "POSITION_UNITS", "TIME_UNITS", "read_decay_csv"]


@result_dataclass
class DecayRecord:
    """A measured record read by :func:`read_decay_csv`: times t [s] and positions x [m (rad)]."""

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    time_name: str
    position_name: str

    def __iter__(self) -> Iterator[NDArray[np.float64]]:  # t, x = read_decay_csv(...)
        return iter((self.t, self.x))


#: seconds per unit of the time column
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
#: the position units read_decay_csv converts to radians ("counts" needs counts_per_rev)
POSITION_UNITS = ("rad", "deg", "counts")


def read_decay_csv(
    path: str | os.PathLike[str],
    *,
    time_unit: str = "s",
    position_unit: str = "rad",
    counts_per_rev: int | None = None,
    columns: Sequence[int | str] | None = None,
    delimiter: str | None = None,
) -> DecayRecord:
    """Read a measured decay (time, position) from a CSV export, in seconds and radians.

    Header lines (any non-numeric first rows, e.g. ``"Time (ms)","Encoder (counts)"``) and
    lines starting with ``#`` or ``%`` are skipped; the delimiter (``,``, ``;``, tab or
    blanks) is detected unless given.

    Parameters
    ----------
    path : str or Path
        The file (UTF-8 or ASCII text).
    time_unit : {"s", "ms"}, optional
        Unit of the time column; converted to seconds.
    position_unit : {"rad", "deg", "counts"}, optional
        Unit of the position column; converted to radians (counts: 2 pi/counts_per_rev each).
    counts_per_rev : int, optional
        Encoder counts per revolution, > 0 (e.g. 2000): required with ``position_unit="counts"``.
    columns : (time, position), optional
        The two columns, each a 0-based index or a header name; default (0, 1).
    delimiter : str, optional
        Column separator; detected from the first data line by default.

    Returns
    -------
    DecayRecord
        (t [s], x [rad], header names); unpacks as ``t, x = read_decay_csv(path)``.

    Raises
    ------
    ValueError
        Naming the line (and column): an empty or binary file, a missing column, a non-numeric
        or NaN/inf entry after the header, times that do not increase, fewer than 8 samples, an
        unknown column name; a bad time_unit, position_unit, counts_per_rev or columns.
    """
    path = Path(V.check_path("path", path))
    if delimiter is not None:
        V.check_text("delimiter", delimiter)
    V.check_choice("time_unit", time_unit, tuple(TIME_UNITS))
    V.check_choice("position_unit", position_unit, POSITION_UNITS)
    if position_unit == "counts":
        if counts_per_rev is None:
            raise ValueError(
                "counts_per_rev: position_unit='counts' needs the encoder's counts per revolution "
                "(e.g. counts_per_rev=2000)"
            )
        counts_per_rev = V.check_int("counts_per_rev", counts_per_rev, 1)
        position_scale = 2.0 * math.pi / counts_per_rev
    elif counts_per_rev is not None:
        raise ValueError(
            f"counts_per_rev is only used with position_unit='counts', got {counts_per_rev!r} "
            f"with position_unit={position_unit!r}"
        )
    else:
        position_scale = math.pi / 180.0 if position_unit == "deg" else 1.0
    if columns is None:
        columns = (0, 1)
    if isinstance(columns, (str, bytes)) or not hasattr(columns, "__len__") or len(columns) != 2:
        raise ValueError(f"columns must be a pair (time, position) of indices or header names, got {columns!r}")
    raw_bytes = path.read_bytes()
    if b"\x00" in raw_bytes:
        line_number = raw_bytes[: raw_bytes.index(b"\x00")].count(b"\n") + 1
        raise ValueError(f"{path.name}, line {line_number}: a NUL byte: a binary file, not a text CSV export")
    try:
        text = raw_bytes.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line_number = raw_bytes[: exc.start].count(b"\n") + 1
        raise ValueError(
            f"{path.name}, line {line_number}: byte {raw_bytes[exc.start]:#04x} is not text (UTF-8): "
            "a binary file, not a text CSV export"
        ) from None
    if not text.strip():
        raise ValueError(f"{path.name}, line 1: the file is empty (no header, no data lines)")
    lines = text.splitlines()
    header: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []  # (line number, fields)
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line[0] in "#%":
            continue
        if delimiter is None:
            delimiter = _detect_delimiter(line)
        fields = _split_fields(line, delimiter)
        if not rows and not _numeric_row(fields):
            header = [f.strip().strip('"') for f in fields]  # several header lines: keep the last
            continue
        rows.append((number, fields))
    if not rows:
        raise ValueError(f"{path.name}, line {len(lines)}: no numeric data lines found (only a header or comments)")
    ti = _column_index("columns[0]", columns[0], header, path.name)
    xi = _column_index("columns[1]", columns[1], header, path.name)
    t = np.empty(len(rows))
    x = np.empty(len(rows))
    for n, (number, fields) in enumerate(rows):
        for col, out, what in ((ti, t, "time"), (xi, x, "position")):
            if col >= len(fields):
                raise ValueError(
                    f"{path.name}, line {number}: has {len(fields)} column(s), the {what} column {col + 1} is missing"
                )
            entry = fields[col].strip().strip('"')
            try:
                value = float(entry)
            except ValueError:
                raise ValueError(
                    f"{path.name}, line {number}, column {col + 1} ({what}): {entry!r} is not a number"
                ) from None
            if not math.isfinite(value):
                raise ValueError(
                    f"{path.name}, line {number}, column {col + 1} ({what}): the sample is "
                    f"{entry!r}; every sample must be finite (drop or repair it)"
                )
            out[n] = value
    if len(rows) < MIN_SAMPLES:
        raise ValueError(
            f"{path.name}, line {rows[-1][0]}: {len(rows)} data line(s); a decay needs at least {MIN_SAMPLES}"
        )
    step = np.diff(t)
    if np.any(step <= 0):
        bad = int(np.argmax(step <= 0)) + 1
        raise ValueError(
            f"{path.name}, line {rows[bad][0]}, column {ti + 1} (time): the time "
            f"{float(t[bad])!r} does not increase (previous {float(t[bad - 1])!r})"
        )
    names = header or []
    return DecayRecord(
        t=t * TIME_UNITS[time_unit],
        x=x * position_scale,
        time_name=names[ti] if ti < len(names) else f"column {ti + 1}",
        position_name=names[xi] if xi < len(names) else f"column {xi + 1}",
    )


def _detect_delimiter(line: str) -> str:
    for candidate in (",", ";", "\t"):
        if candidate in line:
            return candidate
    return " "  # blanks (a whitespace-separated export)


def _split_fields(line: str, delimiter: str) -> list[str]:
    if delimiter == " ":
        return line.split()
    return next(csv.reader([line], delimiter=delimiter))


def _numeric_row(fields: list[str]) -> bool:
    try:
        [float(f.strip().strip('"')) for f in fields]
    except ValueError:
        return False
    return True


def _column_index(name: str, column: int | str, header: list[str] | None, filename: str) -> int:
    if isinstance(column, str):
        if header is None or column not in header:
            raise ValueError(
                f"{name}: {filename} has no column named {column!r} (header: {header if header else 'none'})"
            )
        return header.index(column)
    return V.check_int(name, column, 0)
