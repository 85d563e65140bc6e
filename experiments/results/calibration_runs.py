"""The failure model calibrated on each finished DEM run of the packing and tracer sweeps.

:data:`SWEEPS` names the sweeps calibrated and their axis; :func:`calibrate_point` calibrates
the model on one point's analysed series exactly as ``dragcell calibrate --per-run`` does
(:func:`spring_model.calibrate.calibrate`, default options) and keeps a failed or non-finite
calibration with the reason (:class:`RunCalibration`); :func:`calibrate_points` does every
finished point of those sweeps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from experiments.report.data import GAMMA, SIZE, RunPoint
from spring_model.calibrate import Calibration, calibrate

from .sections import by_value, finished

#: The sweeps calibrated and their axis: scene key, symbol, unit, figure stem.
SWEEPS = {
    "packing": (GAMMA, "γ", "", "calibration_gamma"),
    "tracer": (SIZE, "a", "cm", "calibration_a"),
}


@dataclass(frozen=True)
class RunCalibration:
    """The model calibrated on one DEM run (or why it could not be).

    Attributes
    ----------
    sweep, point : str
        Sweep name and point id.
    replica : int
        Replica index of the point.
    axis : float
        The sweep's axis value: packing fraction gamma [-] or tracer diameter a [cm].
    calibration : Calibration or None
        The result of :func:`spring_model.calibrate.calibrate` (SI units); ``None`` if it
        raised.
    problem : str
        Empty when the calibration is usable; else why not (the exception, or the fields
        that are not finite).
    """

    sweep: str
    point: str
    replica: int
    axis: float
    calibration: Calibration | None
    problem: str = ""

    @property
    def ok(self) -> bool:
        """Whether the calibration is usable (finite n, k_eff, f0 and law parameters)."""
        return self.calibration is not None and not self.problem

    @property
    def mean_excess(self) -> tuple[float, float]:
        """Mean threshold excess m1 = E[g - f0] and its standard error [N], any family."""
        c = self.calibration
        if c is None:
            return math.nan, math.nan
        p, e = c.law_params, c.law_params_err
        if "mean" in p:
            return p["mean"], e.get("mean", math.nan)
        return (p["lower"] + p["upper"]) / 2, math.hypot(e["lower"], e["upper"]) / 2


def calibrate_point(point: RunPoint, sweep_axis: str | None = None) -> RunCalibration:
    """Calibrate the failure model on one finished point's analysed series.

    Parameters
    ----------
    point : RunPoint
        A finished point; its series (transient dropped) must know its drive speed.
    sweep_axis : str, optional
        Scene key of the axis to record (default: that of the point's sweep in ``SWEEPS``,
        else the packing fraction).

    Returns
    -------
    RunCalibration
        Never raises for a bad run: the exception's type and message are in ``problem``.
    """
    key = sweep_axis or SWEEPS.get(point.sweep, (GAMMA,))[0]
    rep = point.record.get("replica")
    value = point.value(key)
    head = dict(
        sweep=point.sweep,
        point=point.id,
        replica=-1 if rep is None else int(rep),
        axis=math.nan if value is None else float(value),
    )
    try:
        cal = calibrate([point.series()])
    except Exception as exc:  # any failure is a result to list, not a crash of the page
        return RunCalibration(
            **head, calibration=None, problem=f"{type(exc).__name__}: {exc}".splitlines()[0]
        )
    values = {"n": cal.n, "k_eff": cal.k_eff, "f0": cal.f0, **cal.law_params}
    bad = [name for name, v in values.items() if not np.isfinite(v)]
    if bad:
        problem = f"not finite: {', '.join(bad)}"
    elif not (cal.n > 0 and cal.k_eff > 0):
        problem = f"n = {cal.n:.3g}, k_eff = {cal.k_eff:.3g} N/m: both must be > 0"
    else:
        problem = ""
    return RunCalibration(**head, calibration=cal, problem=problem)


def calibrate_points(points: list[RunPoint]) -> list[RunCalibration]:
    """Calibrate every finished point of the packing and tracer sweeps (sweep, axis order)."""
    out = []
    for sweep, (key, *_) in SWEEPS.items():
        for _, group in by_value(finished(points, sweep), key).items():
            out += [calibrate_point(p, key) for p in group]
    return out
