"""The CSV reader of a measured decay: :func:`read_decay_csv` -> :class:`DecayRecord`."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .. import _validation as V
from ..results import result_dataclass
from .signal import MIN_SAMPLES

__all__ = ["DecayRecord", "read_decay_csv"]


@result_dataclass
class DecayRecord:
    """A measured record read by :func:`read_decay_csv`: times t [s] and positions x [m (rad)]."""

    t: np.ndarray
    x: np.ndarray
    time_name: str
    position_name: str

    def __iter__(self):  # t, x = read_decay_csv(...)
        return iter((self.t, self.x))




def read_decay_csv(path, *, time_column=0, position_column=1, delimiter=None, position_scale=1.0):
    """Read a measured decay (time, position) from a CSV file, e.g. a Simulink or scope export.

    Header lines (any non-numeric first rows, e.g. ``"Time (s)","Angle (rad)"``) and lines
    starting with ``#`` or ``%`` are skipped; the delimiter (``,``, ``;``, tab or blanks) is
    detected unless given.

    Parameters
    ----------
    path : str or Path
        The file.
    time_column, position_column : int or str, optional
        Column index (0-based) or header name of the time [s] and position columns.
    delimiter : str, optional
        Column separator; detected from the first data line by default.
    position_scale : float, optional
        Factor applied to the positions (e.g. pi/180 for degrees, 2 pi/2000 for counts).

    Returns
    -------
    DecayRecord
        (t [s], x [m (rad)], header names); unpacks as ``t, x = read_decay_csv(path)``.

    Raises
    ------
    ValueError
        Naming the line and column: a missing column, a non-numeric or NaN/inf entry after
        the header, times that do not increase, fewer than 8 samples, an unknown column name.
    """
    path = Path(path)
    position_scale = V.check_scalar("position_scale", position_scale, V.check_positive)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path.name}: not a text CSV file ({exc})") from None
    lines = text.splitlines()
    header = None
    rows = []  # (line number, fields)
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line[0] in "#%":
            continue
        if delimiter is None:
            delimiter = _detect_delimiter(line)
        fields = _split_fields(line, delimiter)
        if not rows and header is None and not _numeric_row(fields):
            header = [f.strip().strip('"') for f in fields]
            continue
        if not rows and header is not None and not _numeric_row(fields):
            header = [f.strip().strip('"') for f in fields]  # several header lines: keep the last
            continue
        rows.append((number, fields))
    if not rows:
        raise ValueError(f"{path.name}: no numeric data lines found")
    ti = _column_index("time_column", time_column, header, path.name)
    xi = _column_index("position_column", position_column, header, path.name)
    t = np.empty(len(rows))
    x = np.empty(len(rows))
    for n, (number, fields) in enumerate(rows):
        for col, out, what in ((ti, t, "time"), (xi, x, "position")):
            if col >= len(fields):
                raise ValueError(f"{path.name}, line {number}: has {len(fields)} column(s), the {what} "
                                 f"column {col + 1} is missing")
            entry = fields[col].strip().strip('"')
            try:
                value = float(entry)
            except ValueError:
                raise ValueError(f"{path.name}, line {number}, column {col + 1} ({what}): {entry!r} is not "
                                 "a number") from None
            if not math.isfinite(value):
                raise ValueError(f"{path.name}, line {number}, column {col + 1} ({what}): the sample is "
                                 f"{entry!r}; every sample must be finite (drop or repair it)")
            out[n] = value
    if len(rows) < MIN_SAMPLES:
        raise ValueError(f"{path.name}: {len(rows)} data line(s); a decay needs at least {MIN_SAMPLES}")
    step = np.diff(t)
    if np.any(step <= 0):
        bad = int(np.argmax(step <= 0)) + 1
        raise ValueError(f"{path.name}, line {rows[bad][0]}, column {ti + 1} (time): the time "
                         f"{float(t[bad])!r} does not increase (previous {float(t[bad - 1])!r})")
    names = header or []
    return DecayRecord(t=t, x=x * position_scale,
                       time_name=names[ti] if ti < len(names) else f"column {ti + 1}",
                       position_name=names[xi] if xi < len(names) else f"column {xi + 1}")


def _detect_delimiter(line):
    for candidate in (",", ";", "\t"):
        if candidate in line:
            return candidate
    return " "  # blanks (a whitespace-separated export)


def _split_fields(line, delimiter):
    if delimiter == " ":
        return line.split()
    return next(csv.reader([line], delimiter=delimiter))


def _numeric_row(fields):
    try:
        [float(f.strip().strip('"')) for f in fields]
    except ValueError:
        return False
    return True


def _column_index(name, column, header, filename):
    if isinstance(column, str):
        if header is None or column not in header:
            raise ValueError(f"{name}: {filename} has no column named {column!r} "
                             f"(header: {header if header else 'none'})")
        return header.index(column)
    return V.check_int(name, column, 0)

