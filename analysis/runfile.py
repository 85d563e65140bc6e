"""The project's HDF5 run file: its layout (schema 1) and how a run is written.

HDF5 layout (schema 1), shared by every producer so that one reader serves all:

``/``  attributes ``format = "dragcell-run"``, ``schema_version``, ``source`` (``model``,
``dem``, ``gauge``), ``package_version``, ``versions`` (JSON of numpy/scipy/h5py/pymunk versions),
``parameters`` (JSON of the full parameter set), ``created`` (ISO time), ``complete``.

``/series``  attribute ``speed`` [m/s] (NaN when unknown); datasets ``time`` [s], ``force`` [N]
and any further per-sample columns, each 1-D, resizable, with a ``units`` attribute.

Producers may add groups of their own (``/model/failures``, ``/snapshots``); every dataset in
them also carries ``units``.  A writer first takes the run lock of ``NAME``
(:func:`analysis.atomic.run_lock`, ``NAME.part.d/lock``), then writes ``NAME.part`` and gives it
the name ``NAME`` when it is complete (:func:`analysis.atomic.publish`), so a file under the
final name is always whole and no two writers ever share a name.  A DEM run keeps its
committed pieces in ``NAME.part.d`` beside the lock, and ``NAME.part`` is a view of them
(:mod:`dem_cell.writers`) that :func:`analysis.readers.read_series` reads back after an
interrupted run.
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

from .atomic import (
    LOCK_NAME,
    BusyError,
    DirLock,
    lock_dir,
    output_name,
    publish,
    run_lock,
)
from .errors import InputError
from .series import ForceSeries
from .storage import storage_error

FORMAT = "dragcell-run"
SCHEMA_VERSION = 1


def _unlink_unheld(head: Path, lock: DirLock) -> None:
    """Delete a dead writer's ``NAME.part``, unless a process holds it open (HDF5's flock).

    A writer of an older version, which took no run lock, is recognised by that flock.
    """
    try:
        fd = os.open(head, os.O_RDONLY)
    except FileNotFoundError:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise BusyError(
            f"{head}: being written by another process; wait for it to finish or stop it"
        ) from None
    finally:
        os.close(fd)
    head.unlink()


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
    """Return the directory of the run lock of ``path``, and of a DEM run's committed pieces."""
    return lock_dir(path)


def refuse_existing(path: Path, force: bool) -> None:
    """Refuse to write over ``path`` unless ``force`` (checked again when publishing).

    Also refused: an empty name, and a name whose folder exists but cannot be written.
    """
    path = output_name(path)
    if not force and path.exists():
        raise InputError(f"{path}: exists; choose another name or add --force to replace it")
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"--out {path}: cannot write in {folder} (permission denied)")


def segment_name(k: int) -> str:
    """Return the file name of the K-th committed segment of an unfinished DEM run."""
    return f"seg-{k:05d}.h5"


def unfinished_segments(path: str | os.PathLike) -> int:
    """Return how many committed segments the unfinished DEM run of ``path`` holds.

    0 when there is none, or when it holds only ``base.h5`` (the step-0 state, no work that a
    fresh start would not redo exactly).
    """
    folder = lock_dir(path)
    try:
        return sum(1 for n in os.listdir(folder) if n.startswith("seg-") and n.endswith(".h5"))
    except FileNotFoundError:
        return 0


def claim(path: str | os.PathLike, force: bool) -> DirLock:
    """Take the run lock of ``path`` and clear what a dead writer left under its name.

    A leftover ``NAME.part`` and pieces with no committed segment are ours to replace (their
    writer is dead: the lock is ours); an unfinished DEM run with segments is kept unless
    ``force``.

    Raises
    ------
    BusyError
        A living process writes ``path``.
    InputError
        An unfinished DEM run with committed work is there and ``force`` is false.
    """
    lock = run_lock(path)
    segments = unfinished_segments(path)
    if segments and not force:
        lock.release()
        raise InputError(
            f"{partial_path(path)}: an unfinished DEM run with {segments} checkpoint(s) is "
            "there; continue it with 'dragcell run ... --resume' or add --force to replace it"
        )
    _unlink_unheld(partial_path(path), lock)
    for name in os.listdir(lock.directory):
        if name != LOCK_NAME:
            (lock.directory / name).unlink()
    return lock


def _json_default(obj):
    # json.dumps' hook for the parameters, not analysis.jsondata.jsonable: a hook sees only
    # what json cannot write, so floats (NaN too) are stored as they always were and an
    # unknown type is an error rather than a value passed on
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")


def run_attrs(source: str, parameters: dict[str, Any]) -> dict[str, Any]:
    """Root attributes of a new run file (module docstring), ``complete = False``."""
    return {
        "format": FORMAT,
        "schema_version": SCHEMA_VERSION,
        "source": source,
        "package_version": package_versions()["dragcell"],
        "versions": json.dumps(package_versions()),
        "parameters": json.dumps(parameters, sort_keys=True, default=_json_default),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "complete": False,
    }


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
        self._lock = claim(self.path, force)  # a live writer of this name is never joined
        try:
            self.h5 = h5py.File(self.tmp, "x")
        except BaseException as exc:
            self._lock.close()
            raise storage_error(exc, self.tmp) or exc from None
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
        try:
            self.h5.attrs["complete"] = bool(complete)
            self.h5.close()
            if complete:
                publish(self.tmp, self.path, replace=self.force)
        except BaseException as exc:
            self.abort()
            raise storage_error(exc, self.path) or exc from None
        if not complete:
            self._lock.release()
            return self.tmp
        self.tmp.unlink()
        self._lock.close()
        return self.path

    def abort(self) -> None:
        """Close and delete the unfinished file (for runs too short to be worth resuming)."""
        try:
            self.h5.close()
        except (OSError, RuntimeError):  # a failed write: the file goes anyway
            pass
        self.tmp.unlink(missing_ok=True)
        self._lock.close()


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
    except BaseException as exc:
        w.abort()
        raise storage_error(exc, path) or exc from None
    return w.close()
