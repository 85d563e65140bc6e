"""The project's HDF5 run file: its layout (schema 1) and how a run is written.

HDF5 layout (schema 1), shared by every producer so that one reader serves all:

``/``  attributes ``format = "dragcell-run"``, ``schema_version``, ``source`` (``model``,
``dem``, ``gauge``), ``package_version``, ``versions`` (JSON of numpy/scipy/h5py/pymunk versions),
``parameters`` (JSON of the full parameter set), ``created`` (ISO time), ``complete``.

``/series``  attribute ``speed`` [m/s] (NaN when unknown); datasets ``time`` [s], ``force`` [N]
and any further per-sample columns, each 1-D, resizable, with a ``units`` attribute.

Producers may add groups of their own (``/model/failures``, ``/snapshots``); every dataset in
them also carries ``units``.  A run is written to ``NAME.part`` (created exclusively) and given
the name ``NAME`` when it is complete (:func:`analysis.atomic.publish`), so a file under the
final name is always whole.  A DEM run keeps its committed pieces in ``NAME.part.d`` and
``NAME.part`` is a view of them (:mod:`dem_cell.writers`) that
:func:`analysis.readers.read_series` reads back after an interrupted run.
"""

from __future__ import annotations

import fcntl
import json
import os
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .atomic import publish
from .errors import InputError
from .jsondata import _jsonable
from .series import ForceSeries

FORMAT = "dragcell-run"
SCHEMA_VERSION = 1


def package_versions() -> dict[str, str]:
    """Versions of this package and of the libraries whose numerics shape the results.

    ``blas`` names the BLAS kernel each loaded BLAS library chose for this CPU (OpenBLAS picks
    one at load time, or takes ``OPENBLAS_CORETYPE``): the packing preparation's minimiser goes
    through it, and two kernels give packings 1e-13 m apart that the chaotic drag then
    separates, so runs repeat exactly only under the same kernel (docs/dem_cell.md).
    """
    out = {}
    for name in ("dragcell", "numpy", "scipy", "h5py", "pymunk"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "unknown"
    out["blas"] = blas_kernels()
    return out


def blas_kernels() -> str:
    """Return the loaded BLAS libraries as ``api version architecture``, ``;``-separated."""
    import scipy.linalg  # noqa: F401  (loads scipy's own BLAS, which the minimiser uses)
    from threadpoolctl import threadpool_info

    libs = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    return (
        "; ".join(
            f"{i.get('internal_api', '?')} {i.get('version', '?')} {i.get('architecture', '?')}"
            for i in libs
        )
        or "none loaded"
    )


def partial_path(path: str | os.PathLike) -> Path:
    """Return the name a run is written under until it is complete."""
    path = Path(path)
    return path.with_name(path.name + ".part")


def partial_dir(path: str | os.PathLike) -> Path:
    """Return the directory holding the committed pieces of an unfinished DEM run."""
    path = Path(path)
    return path.with_name(path.name + ".part.d")


def refuse_existing(path: Path, force: bool) -> None:
    """Refuse to write over ``path`` unless ``force`` (checked again when publishing)."""
    if not force and Path(path).exists():
        raise InputError(f"{path}: exists; choose another name or add --force to replace it")


def run_attrs(source: str, parameters: dict[str, Any]) -> dict[str, Any]:
    """Root attributes of a new run file (module docstring), ``complete = False``."""
    return {
        "format": FORMAT,
        "schema_version": SCHEMA_VERSION,
        "source": source,
        "package_version": package_versions()["dragcell"],
        "versions": json.dumps(package_versions()),
        "parameters": json.dumps(parameters, sort_keys=True, default=_jsonable),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "complete": False,
    }


def _create_exclusive(tmp: Path) -> h5py.File:
    """Create ``tmp`` without ever truncating a file that someone else may be writing.

    A leftover of a killed writer is removed first, but only after taking the lock that a
    living HDF5 writer holds on its file (``flock``).
    """
    busy = f"{tmp}: being written by another process; wait for it to finish or stop it"
    for attempt in range(2):
        if not tmp.exists():
            try:
                return h5py.File(tmp, "x")  # exclusive create: fails if it appeared meanwhile
            except OSError:
                if not tmp.exists():
                    raise
        if attempt:
            break
        fd = os.open(tmp, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(busy) from None
        else:
            tmp.unlink()
        finally:
            os.close(fd)
    raise InputError(busy)


class RunWriter:
    """Incremental writer of one run file (see the module docstring for the layout).

    Parameters
    ----------
    path : path-like
        Final file name; data go to ``path.part`` until :meth:`close`.
    source : str
        ``"model"``, ``"dem"`` or ``"gauge"``.
    parameters : dict
        Full, JSON-serialisable parameter set of the run.
    columns : dict of str -> str
        Per-sample column names and their units; must contain ``time`` and ``force``.
    speed : float or None
        Drive speed at the tracer [m/s].
    force : bool
        Replace an existing ``path`` when the run is complete (otherwise that is an error).
    """

    def __init__(
        self,
        path,
        *,
        source: str,
        parameters: dict[str, Any],
        columns: dict[str, str],
        speed: float | None = None,
        force: bool = False,
    ):
        self.path = Path(path)
        self.tmp = partial_path(self.path)
        self.force = force
        refuse_existing(self.path, force)
        if "time" not in columns or "force" not in columns:
            raise ValueError("columns must include 'time' and 'force'")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.h5 = _create_exclusive(self.tmp)
        self.h5.attrs.update(run_attrs(source, parameters))
        grp = self.h5.create_group("series")
        grp.attrs["speed"] = np.nan if speed is None else float(speed)
        for name, unit in columns.items():
            ds = grp.create_dataset(name, shape=(0,), maxshape=(None,), dtype="f8", chunks=(65536,))
            ds.attrs["units"] = unit

    @property
    def n_samples(self) -> int:
        """Number of samples written so far."""
        return int(self.h5["series/time"].shape[0])

    def append(self, **columns: np.ndarray) -> None:
        """Append equal-length arrays to every per-sample column."""
        grp = self.h5["series"]
        if set(columns) != set(grp):
            raise ValueError(f"append needs exactly the columns {sorted(grp)}")
        n0 = self.n_samples
        for name, values in columns.items():
            values = np.atleast_1d(np.asarray(values, dtype=float))
            ds = grp[name]
            ds.resize((n0 + values.size,))
            ds[n0:] = values

    def flush(self) -> None:
        """Push buffered data to disk so that a crash loses nothing already appended."""
        self.h5.flush()

    def close(self, complete: bool = True) -> Path:
        """Close the file; when ``complete``, mark it so and give it its final name."""
        self.h5.attrs["complete"] = bool(complete)
        self.h5.close()
        if complete:
            try:
                publish(self.tmp, self.path, replace=self.force)
            finally:
                self.tmp.unlink()
            return self.path
        return self.tmp

    def abort(self) -> None:
        """Close and delete the unfinished file (for runs too short to be worth resuming)."""
        self.h5.close()
        self.tmp.unlink(missing_ok=True)


def write_series(
    path,
    series: ForceSeries,
    *,
    groups: dict[str, dict[str, tuple]] | None = None,
    force: bool = False,
) -> Path:
    """Write a finished series (and optional extra groups) in one go.

    ``groups`` maps a group name to ``{dataset: (array, units)}``; an existing ``path`` is
    replaced only with ``force``.
    """
    columns = {"time": "s", "force": "N", **{k: "" for k in series.extra}}
    w = RunWriter(
        path,
        source=series.source,
        parameters=series.parameters,
        columns=columns,
        speed=series.speed,
        force=force,
    )
    try:
        w.append(time=series.time, force=series.force, **series.extra)
        for gname, datasets in (groups or {}).items():
            grp = w.h5.require_group(gname)
            for dname, (values, unit) in datasets.items():
                grp.create_dataset(dname, data=np.asarray(values), compression="gzip")
                grp[dname].attrs["units"] = unit
    except BaseException:
        w.abort()
        raise
    return w.close()
