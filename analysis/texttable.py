"""Text tables (CSV, tab or space separated): the cells of each line, and numeric tables.

One parser serves the gauge logs (:mod:`analysis.gaugelog`, which reads columns by the names
of the header) and the numeric tables of :func:`read_table` (e.g. the gamma-c table).  Blank
lines and ``#`` comments are skipped, but every message names the line as an editor shows it.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError


@dataclass(frozen=True)
class TextTable:
    """The cells of a text table, line by line.

    Attributes
    ----------
    header : tuple of str or None
        The cells of the header line; ``None`` when the first line starts with a number.
    header_line : int
        Line number of the header in the file (0 without one).
    rows : list of (int, list of str)
        (line number in the file, cells) of each data line.
    """

    header: tuple[str, ...] | None
    header_line: int
    rows: list[tuple[int, list[str]]]


def text_rows(path) -> TextTable:
    """Split a text table into its header (if any) and the cells of every data line.

    The first line is a header unless its first cell is a number.
    The separator is a comma, a tab or spaces, whichever the first line uses (in that order).
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file (and not a dragcell HDF5 file)") from None
    lines = [
        (k, ln)
        for k, ln in enumerate(text.splitlines(), start=1)
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise InputError(f"{path}: empty file")
    first = lines[0][1]
    delim = "," if "," in first else ("\t" if "\t" in first else " ")
    rows = [(k, _cells(ln, delim)) for k, ln in lines]
    if rows[0][1] and not is_number(rows[0][1][0]):
        return TextTable(tuple(rows[0][1]), rows[0][0], rows[1:])
    return TextTable(None, 0, rows)


def read_table(path, *, min_columns: int = 2) -> list[np.ndarray]:
    """Read a numeric text table (CSV, tab or space separated; optional header, # comments).

    Returns one array per column; every row must have the same number of columns, at least
    ``min_columns``.
    """
    path = Path(path)
    table = text_rows(path)
    numbered = []
    for lineno, row in table.rows:
        if len(row) < min_columns or not all(is_number(c) for c in row[:min_columns]):
            raise InputError(
                f"{path}: line {lineno} is not {min_columns} numbers: {','.join(row)[:60]!r}"
            )
        numbered.append((lineno, [float(c) for c in row if is_number(c)]))
    if not numbered:
        raise InputError(f"{path}: has a header but no data")
    width = len(numbered[0][1])
    for lineno, row in numbered:
        if len(row) != width:
            raise InputError(
                f"{path}: line {lineno} has {len(row)} columns, the first data line has {width}"
            )
    arr = np.array([row for _, row in numbered], dtype=float)
    if not np.isfinite(arr).all():
        raise InputError(f"{path}: table has non-finite values (NaN/inf)")
    return [arr[:, j] for j in range(width)]


def _cells(line: str, delim: str) -> list[str]:
    """Non-empty cells of one line (each line alone, so a stray quote cannot swallow the next)."""
    return [c for c in next(csv.reader([line], delimiter=delim, skipinitialspace=True)) if c]


def is_number(s: str) -> bool:
    """Return whether the text cell ``s`` reads as a float (``nan`` and ``inf`` included)."""
    try:
        float(s)
    except ValueError:
        return False
    return True
