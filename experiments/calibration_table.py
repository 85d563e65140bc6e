"""The per-run calibration table: the spring-failure model calibrated on each run on its own.

``dragcell calibrate RUN ... --per-run --out CALIB.json`` calibrates every run file alone
(:func:`spring_model.calibrate.calibrate`) and :func:`write_table` writes the rows as JSON,
CSV and a plot of the parameters against the runs' packing fraction and tracer size
(:func:`run_axes`, read from a DEM run's stored parameters).
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from analysis.atomic import replacing, write_atomic
from analysis.jsondata import jsonable
from analysis.series import ForceSeries


def run_axes(series: ForceSeries) -> dict:
    """Packing fraction and tracer diameter of a DEM run (None for other sources)."""
    p = series.parameters
    return {"gamma": p.get("packing_fraction"), "tracer_diameter_m": p.get("tracer_diameter_m")}


def write_json(path: Path, obj) -> None:
    """Write ``obj`` as JSON to ``path`` atomically (NaN as null)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    # NaN (an error that cannot be had, the coarse chi-square) is null: NaN is not JSON
    write_atomic(path, json.dumps(jsonable(obj), indent=2, allow_nan=False))


def write_table(out: Path, rows: list[dict]) -> list[Path]:
    """Write per-run calibrations as JSON, CSV and a plot against gamma and tracer size.

    ``rows`` are ``{"input": file, **run_axes(series), **Calibration.to_dict()}``; the CSV and
    PNG go beside ``out`` (``out.with_suffix(".csv")``, ``.png``; the plot only when gamma or
    the tracer size takes two or more values).  Returns the paths written.
    """
    write_json(out, rows)
    cols = [
        "input",
        "gamma",
        "tracer_diameter_m",
        "method",
        "n",
        "n_err",
        "k_eff",
        "k0",
        "f0",
        "f0_err",
        "law",
    ]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    csv_path = out.with_suffix(".csv")
    write_atomic(csv_path, buf.getvalue())
    written = [out, csv_path]
    fig = _calibration_figure(rows)
    if fig is not None:
        png = out.with_suffix(".png")
        with replacing(png) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
        written.append(png)
    return written


def _calibration_figure(rows: list[dict]) -> Figure | None:

    axes_keys = [
        (k, lab)
        for k, lab in (
            ("gamma", "packing fraction gamma"),
            ("tracer_diameter_m", "tracer diameter a [m]"),
        )
        if len({r[k] for r in rows if r[k] is not None}) >= 2
    ]
    if not axes_keys:
        return None
    fig = Figure(figsize=(10, 3.5 * len(axes_keys)), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.subplots(len(axes_keys), 3, squeeze=False)
    for (key, label), row_axes in zip(axes_keys, grid, strict=True):
        pts = sorted((r for r in rows if r[key] is not None), key=lambda r: r[key])
        x = [r[key] for r in pts]
        row_axes[0].errorbar(x, [r["n"] for r in pts], [r["n_err"] for r in pts], fmt="o")
        row_axes[0].set(xlabel=label, ylabel="effective springs n")
        row_axes[1].plot(x, [r["k_eff"] for r in pts], "s")
        row_axes[1].set(xlabel=label, ylabel="k_eff [N/m]")
        mean_g = [r["f0"] + next(iter(r["law_params"].values())) for r in pts]
        row_axes[2].plot(x, mean_g, "^")
        row_axes[2].set(xlabel=label, ylabel="mean threshold f0 + m [N]")
    return fig
