"""The on-disk layout of a sweep's output directory, shared by the runner and the report.

``dragcell sweep SWEEP.toml --out DIR`` (:mod:`experiments.sweeps.execution`) writes, and
``dragcell report DIR`` (:mod:`experiments.report.page`) reads::

    DIR/sweep.toml        the declaration as given (text copy)
    DIR/sweep.json        the resolved declaration: axes, replicas, seeds, point ids
    DIR/summary.csv       one row per point (SUMMARY_COLUMNS ...), rewritten atomically
    DIR/points/ID.h5      run file of a finished point: complete or absent
    DIR/points/ID.json    record of a finished or failed point, written after ID.h5

Every file is written under a temporary name in the same directory and renamed into place
(:func:`analysis.atomic.write_atomic`), so a reader never sees half a file.  A point is *done*
when its record says ``status = "ok"`` and its run file exists; a record with
``status = "failed"`` carries the error message instead.  Points without a record are
``pending`` (or ``running`` while a sweep is executing them).
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from analysis.atomic import write_atomic
from analysis.errors import InputError
from analysis.jsondata import jsonable

#: Leading columns of ``summary.csv``; the axis parameters follow, then the analysis results
#: (``SUMMARY_FIELDS``), the run diagnostics (``run.*``) and every scene key (``scene.*``).
SUMMARY_COLUMNS = ("point", "status", "replica", "seed", "wall_time_s", "attempts", "error")
#: RunSummary numbers in ``summary.csv``, flattened (``avalanches.count`` -> ``avalanches_count``).
SUMMARY_FIELDS = (
    "n_samples",
    "dt",
    "speed",
    "mean",
    "std",
    "mean_square",
    "psd_exponent",
    "psd_exponent_err",
    "psd_band_lo",
    "psd_band_hi",
    "correlation_time",
    "correlation_time_err",
    "correlation_length",
    *(
        f"{kind}_{name}"
        for kind in ("avalanches", "buildups")
        for name in ("count", "mean_size", "mean_duration", "rate_peak")
    ),
)


class Status(StrEnum):
    """Status of a point: its record says ``ok`` or ``failed``, ``summary.csv`` any of these."""

    PENDING = "pending"
    #: Handed to a Dask cluster, not known to run yet.
    QUEUED = "queued"
    RUNNING = "running"
    OK = "ok"
    FAILED = "failed"


@dataclass(frozen=True)
class SweepDir:
    """Paths inside one sweep output directory (module docstring)."""

    root: Path

    @property
    def declaration(self) -> Path:
        """Resolved declaration, ``sweep.json``."""
        return self.root / "sweep.json"

    @property
    def summary(self) -> Path:
        """Summary table, ``summary.csv``."""
        return self.root / "summary.csv"

    @property
    def points(self) -> Path:
        """Directory of run files and records."""
        return self.root / "points"

    def run_file(self, point: str) -> Path:
        """Run file of ``point``."""
        return self.points / f"{point}.h5"

    def record_file(self, point: str) -> Path:
        """Record of ``point``."""
        return self.points / f"{point}.json"

    def read_record(self, point: str) -> dict[str, Any] | None:
        """Return the record of ``point``, or ``None`` if it has none (or an unreadable one)."""
        try:
            return json.loads(self.record_file(point).read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return None

    def write_record(self, record: dict[str, Any]) -> Path:
        """Write the record of ``record["point"]`` atomically."""
        return write_atomic(
            self.record_file(record["point"]),
            json.dumps(jsonable(record), indent=1, sort_keys=True),
        )


def summary_row(
    point: dict[str, Any], record: dict[str, Any] | None, status: Status
) -> dict[str, Any]:
    """One ``summary.csv`` row of a point of ``sweep.json`` and its record (or none)."""
    row: dict[str, Any] = {
        "point": point["point"],
        "status": status,
        "replica": point["replica"],
        "seed": point["seed"],
    }
    row.update(point["params"])
    record = record or {}
    row.update(
        wall_time_s=record.get("wall_time_s"),
        attempts=record.get("attempts"),
        error=record.get("error", ""),
    )
    row.update(flatten_summary(record.get("summary") or {}))
    for key, value in sorted((record.get("metadata") or {}).items()):
        if isinstance(value, int | float) and not isinstance(value, bool):
            row[f"run.{key}"] = value
    for section, keys in sorted((record.get("scene") or point.get("scene") or {}).items()):
        for key, value in sorted(keys.items()):
            row[f"scene.{section}.{key}"] = value
    return row


def flatten_summary(summary: dict[str, Any]) -> dict[str, Any]:
    """Return the :data:`SUMMARY_FIELDS` of a ``RunSummary.to_dict()`` (missing ones ``None``)."""
    flat = {k: v for k, v in summary.items() if not isinstance(v, dict | list)}
    band = summary.get("psd_band") or [None, None]
    flat["psd_band_lo"], flat["psd_band_hi"] = band[0], band[1]
    for kind in ("avalanches", "buildups"):
        for name, value in (summary.get(kind) or {}).items():
            flat[f"{kind}_{name}"] = value
    return {name: flat.get(name) for name in SUMMARY_FIELDS}


def write_summary(path: str | os.PathLike, rows: list[dict[str, Any]], axes: list[str]) -> Path:
    """Write ``summary.csv`` atomically: fixed columns, then axes, results, run.*, scene.*."""
    extra = sorted(
        {k for r in rows for k in r} - set(SUMMARY_COLUMNS) - set(axes) - set(SUMMARY_FIELDS)
    )
    run_cols = [k for k in extra if k.startswith("run.")]
    scene_cols = [k for k in extra if not k.startswith("run.")]
    columns = [*SUMMARY_COLUMNS, *axes, *SUMMARY_FIELDS, *run_cols, *scene_cols]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(row.get(k)) for k in columns})
    return write_atomic(path, buf.getvalue(), durable=False)


def read_summary(path: str | os.PathLike) -> list[dict[str, Any]]:
    """Read ``summary.csv`` back; numbers become floats, empty cells ``None``."""
    with open(path, newline="") as fh:
        return [{k: _parse(v) for k, v in row.items()} for row in csv.DictReader(fh)]


#: Units of the ``summary.csv`` columns that carry one (``scene.*`` columns: the unit their key
#: names, ``scene.tracer.diameter_cm`` in cm).
SUMMARY_UNITS = {
    "wall_time_s": "s",
    "dt": "s",
    "speed": "m/s",
    "mean": "N",
    "std": "N",
    "mean_square": "N^2",
    "psd_exponent": "1",
    "psd_exponent_err": "1",
    "psd_band_lo": "Hz",
    "psd_band_hi": "Hz",
    "correlation_time": "s",
    "correlation_time_err": "s",
    "correlation_length": "m",
    **{
        f"{kind}_{name}": unit
        for kind in ("avalanches", "buildups")
        for name, unit in (("count", "1"), ("mean_size", "N"), ("mean_duration", "s"))
        + (("rate_peak", "N/s"),)
    },
}


def summary_frame(path: str | os.PathLike):
    """Return a sweep's ``summary.csv`` as a :class:`pandas.DataFrame`, one row per point.

    Parameters
    ----------
    path : path-like
        The sweep output directory, or its ``summary.csv``.

    Returns
    -------
    pandas.DataFrame
        Indexed by ``point``; the columns of :func:`write_summary` (SI, as
        :data:`SUMMARY_UNITS` says; the ``attrs["units"]`` map holds them).  Empty cells
        (a failed or pending point's results) are NaN.
    """
    import pandas as pd

    path = Path(path)
    csv_path = SweepDir(path).summary if path.is_dir() else path
    if not csv_path.is_file():
        raise InputError(f"{path}: no summary.csv (not a sweep output directory?)")
    df = pd.read_csv(csv_path, index_col="point")
    df.attrs["units"] = {k: v for k, v in SUMMARY_UNITS.items() if k in df.columns}
    return df


def read_declaration(root: str | os.PathLike) -> dict[str, Any]:
    """Read ``DIR/sweep.json``; raise :class:`InputError` if ``root`` is not a sweep output."""
    layout = SweepDir(Path(root))
    if not layout.declaration.exists():
        raise InputError(
            f"{root}: not a sweep output directory (no sweep.json; make one with "
            "'dragcell sweep SWEEP.toml --out DIR')"
        )
    try:
        return json.loads(layout.declaration.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{layout.declaration}: not valid JSON ({exc})") from None


def _cell(value: Any) -> Any:
    value = jsonable(value)  # NaN and infinities: None, an empty cell
    if value is None:
        return ""
    if isinstance(value, list):
        return json.dumps(value)
    if isinstance(value, str):
        return " ".join(value.split())  # one line per row
    return value


def _parse(text: str | None) -> Any:
    if text is None or text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text
