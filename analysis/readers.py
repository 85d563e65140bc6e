"""Reading force series: the project's run files (complete or ``.part``) and text gauge logs.

:func:`read_series` is the one reader of both.  An HDF5 run file (layout in
:mod:`analysis.runfile`) is opened by :func:`open_run`, which checks it is ours and turns every
way it can be bad into a one-line :class:`~analysis.errors.InputError`; any other file is read
as a gauge log (:func:`read_gauge_log`) by the numeric text-table parser that also serves
:func:`read_table`.
"""

from __future__ import annotations

import csv
import json
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .errors import InputError
from .runfile import FORMAT, SCHEMA_VERSION
from .series import FORCE_UNITS, ForceSeries, validate_samples


def read_series(path, *, speed: float | None = None, force_unit: str = "gf") -> ForceSeries:
    """Read a force series from a run file (complete or ``.part``) or from a gauge log.

    Parameters
    ----------
    path : path-like
        ``.h5`` run file of this project, or a CSV/TXT gauge log (see :func:`read_gauge_log`).
    speed : float, optional
        Drive speed [m/s]; overrides the stored one.
    force_unit : str
        Unit of the force column of a gauge log (ignored for run files, which store newtons).
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        hint = f"; read {path.name[:-2]} instead" if path.name.endswith(".part.d") else ""
        raise InputError(f"{path}: is a directory, not a run file or gauge log{hint}")
    if h5py.is_hdf5(path):
        return _read_run(path).with_speed(speed)
    return read_gauge_log(path, force_unit=force_unit, speed=speed)


def _check_ours(h5: h5py.File, path) -> None:
    if h5.attrs.get("format") != FORMAT:
        raise InputError(f"{path}: not a dragcell run file (no format='{FORMAT}' attribute)")
    version = int(h5.attrs.get("schema_version", -1))
    if version != SCHEMA_VERSION:
        raise InputError(f"{path}: schema version {version}, this dragcell reads {SCHEMA_VERSION}")


@contextmanager
def open_run(path) -> Iterator[h5py.File]:
    """Open one of our run files for reading; every way it can be bad is an :class:`InputError`.

    The message is one line naming the file: being written by a running process, truncated or
    damaged, not a dragcell run file, an object missing or unreadable.
    """
    try:
        h5 = h5py.File(path, "r")
    except BlockingIOError:
        raise InputError(
            f"{path}: being written by a running process; wait for it to finish"
        ) from None
    except OSError as exc:
        raise InputError(
            f"{path}: not a readable HDF5 file, truncated or damaged ({_h5_reason(exc)})"
        ) from None
    with h5:
        _check_ours(h5, path)
        try:
            yield h5
        except (KeyError, OSError) as exc:  # an object missing, or its bytes unreadable
            raise InputError(f"{path}: damaged run file ({_h5_reason(exc)})") from None


def _h5_reason(exc: BaseException) -> str:
    text = str(exc).strip("\"' ")
    return text.split("(", 1)[1].rstrip(")") if "(" in text else text


def _read_run(path: Path) -> ForceSeries:
    with open_run(path) as h5:
        grp = h5.get("series")
        if not isinstance(grp, h5py.Group):
            raise InputError(
                f"{path}: no /series group (a run file holds /series/time and /series/force)"
            )
        for name in ("time", "force"):
            if not isinstance(grp.get(name), h5py.Dataset):
                raise InputError(f"{path}: no /series/{name} dataset")
            unit = grp[name].attrs.get("units")
            expected = "s" if name == "time" else "N"
            if unit != expected:
                raise InputError(f"{path}: series/{name} has units {unit!r}, expected {expected!r}")
        for name, ds in grp.items():
            if not isinstance(ds, h5py.Dataset) or not np.issubdtype(ds.dtype, np.number):
                kind = ds.dtype if isinstance(ds, h5py.Dataset) else "a group"
                raise InputError(f"{path}: series/{name} holds {kind}, not numbers")
        cols = {name: grp[name][()] for name in grp}
        stored = float(grp.attrs.get("speed", np.nan))
        params = _parameters(h5, path)
        source = str(h5.attrs.get("source", "unknown"))
        complete = bool(h5.attrs.get("complete", False))
    if not complete:
        warnings.warn(
            f"{path}: run is incomplete; reading the {cols['time'].size} samples written so far",
            stacklevel=2,
        )
    time, force = cols.pop("time"), cols.pop("force")
    try:
        return ForceSeries(
            time,
            force,
            None if np.isnan(stored) else stored,
            source,
            {**params, "path": str(path)},
            cols,
        )
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def column_units(path) -> dict[str, str]:
    """Return the ``units`` attribute of every ``/series`` column of run file ``path``.

    ``{"time": "s", "force": "N", ...}``; a column stored without one maps to ``""``.
    """
    with open_run(path) as h5:
        grp = h5.get("series")
        if not isinstance(grp, h5py.Group):
            raise InputError(f"{path}: no /series group")
        return {name: str(ds.attrs.get("units", "")) for name, ds in grp.items()}


def _parameters(h5: h5py.File, path) -> dict[str, Any]:
    try:
        params = json.loads(h5.attrs.get("parameters", "{}"))
    except (TypeError, ValueError) as exc:
        raise InputError(f"{path}: attribute 'parameters' is not valid JSON ({exc})") from None
    if not isinstance(params, dict):
        raise InputError(f"{path}: attribute 'parameters' is not a JSON object")
    return params


def read_gauge_log(path, *, force_unit: str = "gf", speed: float | None = None) -> ForceSeries:
    """Read a gauge log: a CSV/TXT file whose first two columns are time [s] and force.

    A header line is optional; separators may be commas, tabs or spaces.  Logs from a serial
    port often have jittery time stamps: if the steps vary by more than 0.1 % but by less than
    25 %, the force is linearly interpolated onto a uniform grid at the median step (recorded
    in ``parameters['resampled']``); larger gaps are an error, since interpolating across them
    would invent data.

    Parameters
    ----------
    path : path-like
        The log file.
    force_unit : str
        Unit of the force column: one of ``N``, ``mN``, ``gf`` (grams-force, the paper's unit,
        default) or ``kgf``.
    speed : float, optional
        Drive speed [m/s].
    """
    path = Path(path)
    if force_unit not in FORCE_UNITS:
        raise InputError(f"--force-unit {force_unit!r} is not one of {sorted(FORCE_UNITS)}")
    time, force = _parse_two_columns(path)
    params: dict[str, Any] = {"path": str(path), "force_unit": force_unit, "resampled": False}
    steps = np.diff(time)
    if time.size >= 2 and np.all(steps > 0):
        dt = float(np.median(steps))
        spread = np.max(np.abs(steps - dt)) / dt
        if 1e-3 < spread <= 0.25:
            grid = time[0] + dt * np.arange(int(np.floor((time[-1] - time[0]) / dt)) + 1)
            force = np.interp(grid, time, force)
            time = grid
            params["resampled"] = True
    force = force * FORCE_UNITS[force_unit]
    try:
        validate_samples(time, force)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    return ForceSeries(time, force, speed, "gauge", params)


def read_table(path, *, min_columns: int = 2) -> list[np.ndarray]:
    """Read a numeric text table (CSV, tab or space separated; optional header, # comments).

    Returns one array per column; every row must have the same number of columns, at least
    ``min_columns``.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    numbered = _numeric_rows(path, min_columns)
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


def _numeric_rows(path: Path, min_columns: int) -> list[tuple[int, list[float]]]:
    """Return (line number in the file, numbers) of each data line; the header is skipped."""
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file (and not a dragcell HDF5 file)") from None
    # Blank and comment lines are dropped, but messages name the line as an editor shows it.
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
    header = 1 if rows[0][1] and not _is_number(rows[0][1][0]) else 0
    out = []
    for lineno, row in rows[header:]:
        if len(row) < min_columns or not all(_is_number(c) for c in row[:min_columns]):
            raise InputError(
                f"{path}: line {lineno} is not {min_columns} numbers: {','.join(row)[:60]!r}"
            )
        out.append((lineno, [float(c) for c in row if _is_number(c)]))
    if not out:
        raise InputError(f"{path}: has a header but no data")
    return out


def _cells(line: str, delim: str) -> list[str]:
    """Non-empty cells of one line (each line alone, so a stray quote cannot swallow the next)."""
    return [c for c in next(csv.reader([line], delimiter=delim, skipinitialspace=True)) if c]


def _parse_two_columns(path: Path) -> tuple[np.ndarray, np.ndarray]:
    rows = _numeric_rows(path, 2)
    arr = np.array([r[:2] for _, r in rows])
    return arr[:, 0], arr[:, 1]


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True
