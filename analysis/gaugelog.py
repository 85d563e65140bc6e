"""A lab's gauge log: a text table whose time and force columns are found by name, with units.

A logger export often carries more than two columns (a sample index first, a time stamp in
ms, the force in gf, ...), so the columns are read by the names of the header line, each with
its unit: ``time_s``, ``time_ms``, ``time_us`` and ``force_N``, ``force_mN``, ``force_gf``,
``force_kgf`` (also written ``force [gf]`` or ``force (gf)``), or plain ``time`` (seconds) and
``force`` (in the unit the caller gives, grams-force by default).  Columns of other names are
chosen with :class:`LogFormat`.  A header that maps to no time or no force column, a unit
that contradicts the one the caller gives, a time column that does not increase, or one that
is not uniformly sampled, is refused in one line naming the row; nothing is guessed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .series import FORCE_UNITS, ForceSeries, validate_samples
from .texttable import TextTable, is_number, text_rows

#: Seconds per unit of the time units a log may use.
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6}
#: Largest distance of a time stamp from the uniform grid t_0 + k dt [fraction of dt].  A
#: reading taken 1 % of a step early or late differs from the one on the grid by at most 1 %
#: of the sample-to-sample change of the force (at the Nyquist frequency a phase error of
#: 2 pi 0.5 0.01 = 3 %), far below what any statistic of the pipeline resolves; and time
#: stamps printed with 4 significant digits of the step stay inside it.  Beyond it the log
#: has gaps, jumps or a drifting clock, and is refused unless resampling is asked for.
GRID_TOLERANCE = 0.01
#: With ``resample``, the largest step accepted [fraction of the median step]: interpolating
#: across a longer gap would invent data.
RESAMPLE_LIMIT = 0.25
#: Force used for a ``force`` column (or a chosen one) whose name carries no unit.
DEFAULT_FORCE_UNIT = "gf"

_NAME_UNIT = re.compile(r"^\s*(?P<name>.*?)\s*(?:_|\[|\(|\s)\s*(?P<unit>[^\s\])]+)\s*[\])]?\s*$")


@dataclass(frozen=True)
class LogFormat:
    """How to read a gauge log: its columns and units, when the header does not say.

    Attributes
    ----------
    time_column, force_column : str or None
        Header names of the two columns; ``None`` finds them by their names (module doc).
    time_unit : str or None
        Unit of the time column (``s``, ``ms``, ``us``) when its name carries none; must agree
        with a unit in the name.
    force_unit : str or None
        Unit of the force column (``N``, ``mN``, ``gf``, ``kgf``) when its name carries none
        (default ``gf``); must agree with a unit in the name.
    resample : bool
        Interpolate a jittery time column (steps within 25 % of the median) onto a uniform
        grid instead of refusing it.
    """

    time_column: str | None = None
    force_column: str | None = None
    time_unit: str | None = None
    force_unit: str | None = None
    resample: bool = False


def column_unit(cell: str, quantity: str) -> tuple[bool, str | None]:
    """Say whether a header cell names ``quantity`` (``"time"`` or ``"force"``), and its unit.

    Examples
    --------
    >>> column_unit("time_ms", "time"), column_unit("Force [gf]", "force")
    ((True, 'ms'), (True, 'gf'))
    >>> column_unit("force", "force"), column_unit("sample", "time")
    ((True, None), (False, None))
    """
    units = TIME_UNITS if quantity == "time" else FORCE_UNITS
    if cell.strip().lower() == quantity:
        return True, None
    m = _NAME_UNIT.match(cell)
    if m and m["name"].lower() == quantity and m["unit"] in units:
        return True, m["unit"]
    return False, None


def read_gauge_log(
    path, *, fmt: LogFormat | None = None, speed: float | None = None
) -> ForceSeries:
    """Read a gauge log: the time and force columns of a CSV/TXT table, found by name.

    Parameters
    ----------
    path : path-like
        The log: comma, tab or space separated, ``#`` comments and blank lines skipped.  A
        header line names the columns (module docstring); a file without one must have
        exactly two columns, time [s] and force.
    fmt : LogFormat, optional
        Columns and units the header does not give, and whether to resample.
    speed : float, optional
        Drive speed [m/s].

    Returns
    -------
    ForceSeries
        Time [s] on the uniform grid the stamps lie on (within ``GRID_TOLERANCE`` of a step),
        force [N]; ``parameters`` records the columns, their units, the largest distance of a
        stamp from the grid [steps] and whether the force was resampled.

    Raises
    ------
    InputError
        One line: the columns found and the names accepted; a unit contradicting ``fmt``; the
        line where time stops increasing or leaves the uniform grid.
    """
    path, fmt = Path(path), fmt or LogFormat()
    table = text_rows(path)
    cols = _choose_columns(table, fmt, path)
    (ti, tname, tunit), (fi, fname, funit) = cols
    lines, raw = _numbers(table, (ti, fi), (tname, fname), path)
    time, force = raw[:, 0] * TIME_UNITS[tunit], raw[:, 1] * FORCE_UNITS[funit]
    time, deviation, resampled, force = _uniform(time, force, lines, tname, fmt.resample, path)
    params: dict[str, Any] = {
        "path": str(path),
        "time_column": tname,
        "time_unit": tunit,
        "force_column": fname,
        "force_unit": funit,
        "time_grid_deviation": deviation,
        "resampled": resampled,
    }
    try:
        validate_samples(time, force)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    return ForceSeries(time, force, speed, "gauge", params)


def _choose_columns(table: TextTable, fmt: LogFormat, path: Path):
    """Return ((index, name, unit) of the time column, the same of the force column)."""
    if table.header is None:
        width = len(table.rows[0][1]) if table.rows else 0
        if width != 2 or fmt.time_column or fmt.force_column:
            raise InputError(
                f"{path}: no header line and {width} columns; name the columns in a header "
                "line (e.g. time_s,force_gf) to say which is time and which is force"
            )
        return (0, "column 1", _unit(None, fmt.time_unit, "time", "s", path)), (
            1,
            "column 2",
            _unit(None, fmt.force_unit, "force", DEFAULT_FORCE_UNIT, path),
        )
    out = []
    for quantity, chosen, given, default in (
        ("time", fmt.time_column, fmt.time_unit, "s"),
        ("force", fmt.force_column, fmt.force_unit, DEFAULT_FORCE_UNIT),
    ):
        index = _find(table, quantity, chosen, path)
        name = table.header[index]
        _, unit = column_unit(name, quantity)
        out.append((index, name, _unit(unit, given, name, default, path)))
    return tuple(out)


def _find(table: TextTable, quantity: str, chosen: str | None, path: Path) -> int:
    header = table.header
    found = ", ".join(header)
    if chosen is not None:
        hits = [k for k, c in enumerate(header) if c.strip() == chosen]
        hits = hits or [k for k, c in enumerate(header) if c.strip().lower() == chosen.lower()]
        if len(hits) != 1:
            where = "not" if not hits else "more than once"
            raise InputError(
                f"{path}: --{quantity}-column {chosen!r} is {where} in the header "
                f"(line {table.header_line}: {found})"
            )
        return hits[0]
    hits = [k for k, c in enumerate(header) if column_unit(c, quantity)[0]]
    units = "s, ms, us" if quantity == "time" else ", ".join(FORCE_UNITS)
    if len(hits) != 1:
        raise InputError(
            f"{path}: line {table.header_line}: the header ({found}) has "
            f"{'no' if not hits else 'more than one'} {quantity} column; accepted are "
            f"{quantity} or {quantity}_UNIT with UNIT one of {units}, or name the column with "
            f"--{quantity}-column"
        )
    return hits[0]


def _unit(named: str | None, given: str | None, column: str, default: str, path: Path) -> str:
    """Return the column's unit: its name's, which the caller's must not contradict."""
    units = TIME_UNITS if default in TIME_UNITS else FORCE_UNITS
    quantity = "time" if default in TIME_UNITS else "force"
    if given is not None and given not in units:
        raise InputError(f"--{quantity}-unit {given!r} is not one of {', '.join(units)}")
    if named is not None and given is not None and named != given:
        raise InputError(
            f"{path}: column {column!r} is in {named} but --{quantity}-unit {given} was given; "
            f"drop --{quantity}-unit or make them agree"
        )
    return named or given or default


def _numbers(table: TextTable, idx, names, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Line numbers and an (n, 2) array of the two chosen columns; other cells are not read."""
    lines, values = [], []
    for lineno, row in table.rows:
        cells = [row[k] if k < len(row) else "" for k in idx]
        if not all(is_number(c) for c in cells):
            raise InputError(
                f"{path}: line {lineno} is not 2 numbers in columns {names[0]}, {names[1]}: "
                f"{','.join(row)[:60]!r}"
            )
        lines.append(lineno)
        values.append([float(c) for c in cells])
    if not values:
        raise InputError(f"{path}: has a header but no data")
    return np.asarray(lines), np.asarray(values)


def _uniform(time, force, lines, name, resample: bool, path: Path):
    """Return (grid time [s], largest distance from it [steps], resampled, force [N])."""
    steps = np.diff(time)
    if time.size < 2 or not np.isfinite(time).all():
        return time, 0.0, False, force  # validate_samples names the problem
    bad = np.flatnonzero(~(steps > 0))
    if bad.size:
        k = bad[0] + 1
        raise InputError(
            f"{path}: line {lines[k]}: {name} = {time[k]:g} s is not after line {lines[k - 1]} "
            f"({time[k - 1]:g} s); time must increase strictly"
        )
    dt = (time[-1] - time[0]) / (time.size - 1)
    grid = time[0] + dt * np.arange(time.size)
    off = np.abs(time - grid) / dt
    if off.max() <= GRID_TOLERANCE:
        return grid, float(off.max()), False, force
    median = float(np.median(steps))
    irregular = np.flatnonzero(np.abs(steps - median) > 2 * GRID_TOLERANCE * median)
    k = irregular[0] + 1 if irregular.size else int(np.argmax(off))
    if resample and steps.max() <= (1 + RESAMPLE_LIMIT) * median:
        grid = time[0] + median * np.arange(int(np.floor((time[-1] - time[0]) / median)) + 1)
        return grid, float(off.max()), True, np.interp(grid, time, force)
    limit = (
        f"; --resample interpolates steps up to {1 + RESAMPLE_LIMIT:g}x the median"
        if not resample
        else f"; a step of {steps.max() / median:.3g}x the median is too long to resample over"
    )
    raise InputError(
        f"{path}: line {lines[k]}: {name} = {time[k]:g} s is off the uniform grid (step "
        f"{median:g} s) by more than {GRID_TOLERANCE:g} of a step{limit}"
    )
