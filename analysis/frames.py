"""A force series as a pandas DataFrame or an xarray Dataset, for notebooks and other tools.

The run files are plain HDF5 (:mod:`analysis.runfile`): xarray opens them with anonymous
dimensions (``phony_dim_0``) and :func:`pandas.read_hdf` refuses them (it reads only PyTables
layouts).  :func:`to_dataframe` and :func:`to_dataset` give the same samples with named
coordinates -- time [s] and, when the drive speed is known, the medium displacement
x = v t [m] -- and the units of every column, as the file stores them.

Examples
--------
>>> import numpy as np
>>> s = ForceSeries(np.arange(20) * 0.5, np.full(20, 0.01), 1e-3, "gauge")
>>> ds = to_dataset(s)
>>> ds.force.dims, ds.force.attrs["units"], ds.displacement.attrs["units"]
(('time',), 'N', 'm')
>>> round(float(ds.displacement[-1]), 6)  # v t = 1 mm/s * 9.5 s
0.0095
>>> df = to_dataframe(s)
>>> df.index.name, list(df.columns), df.attrs["units"]["force"]
('time', ['force', 'displacement'], 'N')
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py

from .readers import column_units, read_series
from .series import ForceSeries

#: Units of the coordinates and the force of every series.
BASE_UNITS = {"time": "s", "force": "N", "displacement": "m"}


def _series_and_units(run, speed: float | None, force_unit: str):
    """Read ``run`` (a path or a series) and the units of its columns."""
    if isinstance(run, ForceSeries):
        series = run.with_speed(speed)
        stored = series.parameters.get("path")  # a series read from a run file knows it
    else:
        series = read_series(run, speed=speed, force_unit=force_unit)
        stored = str(run)
    units = dict(BASE_UNITS)
    if stored is not None and Path(stored).is_file() and h5py.is_hdf5(stored):
        units |= column_units(stored)
    return series, {k: units.get(k, "") for k in ("time", "force", "displacement", *series.extra)}


def _columns(series: ForceSeries) -> dict:
    cols = {"force": series.force, **series.extra}
    if series.speed is not None:
        cols["displacement"] = series.speed * series.time
    return cols


def to_dataframe(run, *, speed: float | None = None, force_unit: str = "gf"):
    """Return a force series as a :class:`pandas.DataFrame` indexed by time.

    Parameters
    ----------
    run : path-like or ForceSeries
        A run file (complete or ``.part``), a gauge log, or a series already read.
    speed : float, optional
        Drive speed [m/s]; overrides the stored one (and gives a gauge log its displacement).
    force_unit : str
        Force unit of a gauge log's force column (as :func:`analysis.readers.read_series`).

    Returns
    -------
    pandas.DataFrame
        Index ``time`` [s]; columns ``force`` [N], any further stored columns, and
        ``displacement`` x = v t [m] when the speed is known.  ``df.attrs`` holds
        ``units`` (column -> unit), ``source``, ``speed`` [m/s] and ``parameters``.
    """
    import pandas as pd

    series, units = _series_and_units(run, speed, force_unit)
    df = pd.DataFrame(_columns(series), index=pd.Index(series.time, name="time"))
    df.attrs = {
        "units": {k: units[k] for k in ("time", *df.columns)},
        "source": series.source,
        "speed": series.speed,
        "parameters": series.parameters,
    }
    return df


def to_dataset(run, *, speed: float | None = None, force_unit: str = "gf"):
    """Return a force series as an :class:`xarray.Dataset` along the dimension ``time``.

    Parameters
    ----------
    run : path-like or ForceSeries
        A run file (complete or ``.part``), a gauge log, or a series already read.
    speed : float, optional
        Drive speed [m/s]; overrides the stored one.
    force_unit : str
        Force unit of a gauge log's force column.

    Returns
    -------
    xarray.Dataset
        Coordinates ``time`` [s] and, when the speed is known, ``displacement`` [m] along
        it (select with ``ds.swap_dims(time="displacement")``); data variables ``force`` [N]
        and any further stored columns, each with a ``units`` attribute.  The dataset's attrs
        hold ``source``, ``speed`` [m/s] (NaN if unknown) and ``parameters`` (JSON text, so
        that ``ds.to_netcdf`` can write it).
    """
    import numpy as np
    import xarray as xr

    series, units = _series_and_units(run, speed, force_unit)
    cols = _columns(series)
    disp = cols.pop("displacement", None)
    coords = {"time": ("time", series.time, {"units": "s", "long_name": "time"})}
    if disp is not None:
        coords["displacement"] = (
            "time",
            disp,
            {"units": "m", "long_name": "medium displacement v t"},
        )
    data = {k: ("time", v, {"units": units[k]}) for k, v in cols.items()}
    data["force"][2]["long_name"] = "tangential drag force on the tracer"
    return xr.Dataset(
        data,
        coords=coords,
        attrs={
            "source": series.source,
            "speed": np.nan if series.speed is None else series.speed,
            "parameters": json.dumps(series.parameters, default=str),
        },
    )
