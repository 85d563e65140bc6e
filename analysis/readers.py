"""Reading force series: the project's run files (complete or ``.part``) and text gauge logs.

:func:`read_series` is the one reader of both.  An HDF5 run file (layout in
:mod:`analysis.runfile`) is opened by :func:`open_run`, which checks it is ours and turns every
way it can be bad into a one-line :class:`~analysis.errors.InputError`; any other file is read
as a gauge log by :func:`analysis.gaugelog.read_gauge_log` (columns by name, with units).
:func:`read_table` (numeric text tables) lives in :mod:`analysis.texttable`.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .errors import InputError
from .gaugelog import LogFormat, read_gauge_log
from .runfile import FORMAT, SCHEMA_VERSION
from .series import ForceSeries
from .texttable import read_table

__all__ = ["LogFormat", "open_run", "read_gauge_log", "read_series", "read_table"]


def read_series(
    path,
    *,
    speed: float | None = None,
    force_unit: str | None = None,
    log: LogFormat | None = None,
) -> ForceSeries:
    """Read a force series from a run file (complete or ``.part``) or from a gauge log.

    Parameters
    ----------
    path : path-like
        ``.h5`` run file of this project, or a CSV/TXT gauge log (see
        :func:`analysis.gaugelog.read_gauge_log`).
    speed : float, optional
        Drive speed [m/s]; overrides the stored one.
    force_unit : str, optional
        Unit of a gauge log's force column whose name carries none (default gf); shorthand
        for ``log=LogFormat(force_unit=...)``.  Ignored for run files, which store newtons.
    log : LogFormat, optional
        Columns, units and resampling of a gauge log (ignored for run files).
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        hint = f"; read {path.name[:-2]} instead" if path.name.endswith(".part.d") else ""
        raise InputError(f"{path}: is a directory, not a run file or gauge log{hint}")
    if h5py.is_hdf5(path):
        return _read_run(path).with_speed(speed)
    if log is None:
        log = LogFormat(force_unit=force_unit)
    elif force_unit is not None:
        raise InputError("give the force unit once: in log=LogFormat(...) or force_unit")
    return read_gauge_log(path, fmt=log, speed=speed)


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
