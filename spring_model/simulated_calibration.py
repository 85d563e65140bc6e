"""The result of a calibration by simulation: parameters with intervals, and the fit's record.

:class:`SimulatedCalibration` is what :func:`spring_model.simulated.calibrate_by_simulation`
returns: each parameter with its standard error and 95 % interval, their correlations and the
pairs that trade off, the per-summary misfit at the best fit, the profile over n; it builds the
calibrated model, converts to the fields of :class:`~spring_model.calibration.Calibration`,
and writes itself as JSON.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from analysis.summaries import SUMMARY_NAMES

from .calibration import Calibration
from .model import SpringModel
from .thresholds import Exponential

#: Parameters fitted.
PARAMETERS = ("n", "k_eff", "mean_excess", "f0")


@dataclass(frozen=True)
class Parameter:
    """One fitted parameter: value, standard error and 95 % interval (SI units)."""

    value: float
    stderr: float
    interval: tuple[float, float]


@dataclass(frozen=True)
class SimulatedCalibration:
    """The model calibrated by simulation (SI units).

    Attributes
    ----------
    parameters : dict of str -> Parameter
        ``n`` [1], ``k_eff`` [N/m], ``mean_excess`` (m) [N], ``f0`` [N].
    correlation : (4, 4) ndarray
        Correlation of the estimates, in the order of :data:`PARAMETERS`.
    trade_offs : list of (str, str, float)
        Pairs whose estimates correlate beyond :data:`TRADE_OFF`.
    objective : float
        Q at the best fit [1] (~ number of summaries for a model that fits).
    z_scores : dict of str -> float
        Per summary, (model - observed) / its standard error at the best fit: which
        statistic fails, and by how much.
    observed, simulated, scatter : (d,) ndarray
        Mean observed and simulated summaries, and the one-series scatter sigma.
    profile : dict of int -> float
        Q minimised at each n tried.
    start : Calibration
        The moment calibration the fit started from.
    gauge : dict or None
        The gauge the model was read through.
    evaluations : int
        Model simulations (of R K series each) the fit made.
    notes : dict of str -> str
        What was done: constraint activity, the warning of a too-short series, seeds.
    """

    parameters: dict[str, Parameter]
    correlation: np.ndarray
    trade_offs: list[tuple[str, str, float]]
    objective: float
    z_scores: dict[str, float]
    observed: np.ndarray
    simulated: np.ndarray
    scatter: np.ndarray
    profile: dict[int, float]
    start: Calibration
    gauge: dict[str, float] | None
    evaluations: int
    notes: dict[str, str] = field(default_factory=dict)

    def model(self, v: float) -> SpringModel:
        """Build the calibrated model at speed ``v`` [m/s] (f0 >= 0 by construction)."""
        p = {k: q.value for k, q in self.parameters.items()}
        n = int(p["n"])
        return SpringModel(
            n=n,
            k0=p["k_eff"] / n,
            v=v,
            f0=p["f0"],
            thresholds=Exponential(p["mean_excess"], offset=p["f0"]),
        )

    def to_calibration(self) -> Calibration:
        """Return the result in the fields of :class:`Calibration` (method ``"simulation"``)."""
        p = self.parameters
        n, k_eff = p["n"], p["k_eff"]
        k0 = k_eff.value / n.value
        return Calibration(
            n=n.value,
            n_err=n.stderr,
            k_eff=k_eff.value,
            k_eff_err=k_eff.stderr,
            k0=k0,
            k0_err=k0 * math.hypot(n.stderr / n.value, k_eff.stderr / k_eff.value),
            f0=p["f0"].value,
            f0_err=p["f0"].stderr,
            law=f"exponential:{p['mean_excess'].value:.6g},{p['f0'].value:.6g}",
            law_params={"mean": p["mean_excess"].value},
            law_params_err={"mean": p["mean_excess"].stderr},
            chi2={"exponential": self.objective / max(len(self.observed) - 4, 1)},
            t0=None,
            t0_err=None,
            tau1=None,
            speeds=self.start.speeds,
            method="simulation",
            notes=self.notes,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the :class:`Calibration` fields plus a ``simulation`` block."""
        out = self.to_calibration().to_dict()
        out["simulation"] = {
            "parameters": {
                k: {"value": q.value, "stderr": q.stderr, "interval_95": list(q.interval)}
                for k, q in self.parameters.items()
            },
            "correlation": {
                "order": list(PARAMETERS),
                "matrix": self.correlation.tolist(),
            },
            "trade_offs": [list(t) for t in self.trade_offs],
            "objective": self.objective,
            "z_scores": self.z_scores,
            "summaries": {
                name: {"observed": o, "model": s, "scatter": d}
                for name, o, s, d in zip(
                    SUMMARY_NAMES, self.observed, self.simulated, self.scatter, strict=True
                )
            },
            "profile_n": {str(k): v for k, v in sorted(self.profile.items())},
            "start": {"method": self.start.method, "n": self.start.n, "f0": self.start.f0},
            "gauge": self.gauge,
            "evaluations": self.evaluations,
            "units": {"k_eff": "N/m", "mean_excess": "N", "f0": "N", "n": "1"},
        }
        return out
