"""The rate extrapolation of a calibration: the decay time t0 fitted to <F>(v).

:func:`fit_decay` gives a :class:`~spring_model.calibration.Calibration` the decay time of
modification II when its runs show a rate dependence, and returns it unchanged otherwise.

The decay time t0 (modification II) is fitted only when the runs span at least three speeds
and the mean force grows with ln v by more than three standard errors: the calibrated model of
the fastest run is given the decay amplitude A = 1/ln(1 + t0/tau1) that makes the renewal
mean (:func:`spring_model.theory.mean_force`) follow the observed <F>(v).
"""

from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np
from scipy import optimize

from analysis import fits
from analysis.series import ForceSeries

from . import theory
from .calibration import Calibration
from .model import SpringModel
from .thresholds import Exponential, LogDecay, Uniform


def fit_decay(cal: Calibration, series: list[ForceSeries], tau1: float | None) -> Calibration:
    """Return ``cal`` with t0 fitted to the mean force against speed, if it grows with ln v."""
    speeds = np.array([s.speed for s in series])
    if np.unique(speeds).size < 3:
        return cal
    means = np.array([s.force.mean() for s in series])
    lf = fits.log_fit(speeds, means)
    if not (lf.b > 3 * lf.b_err and lf.b > 0):
        return cal
    tau1 = float(tau1 if tau1 is not None else min(s.dt for s in series))
    base = cal.model()

    def predict(z: np.ndarray) -> np.ndarray:
        # z = (ln(t0/tau1), ln c): decay time, and a factor c on the undecayed thresholds'
        # excess, since the fastest run only shows thresholds already decayed somewhat
        law = _scaled_law(base, math.exp(z[1]))
        decay = LogDecay(tau1 * math.exp(z[0]), tau1)
        return np.array(
            [
                theory.mean_force(SpringModel(base.n, base.k0, float(v), base.f0, law, decay))
                for v in speeds
            ]
        )

    sol = optimize.least_squares(
        lambda z: predict(z) - means,
        x0=[math.log(1e4), 0.3],
        bounds=([math.log(10.0), -3.0], [math.log(1e15), 3.0]),
    )
    jac = sol.jac
    cov = np.linalg.pinv(jac.T @ jac) * max(np.sum(sol.fun**2) / max(len(means) - 2, 1), 1e-300)
    t0 = tau1 * math.exp(sol.x[0])
    t0_err = t0 * math.sqrt(max(cov[0, 0], 0.0))
    law = _scaled_law(base, math.exp(sol.x[1]))
    return Calibration(
        **{
            **asdict(cal),
            "t0": t0,
            "t0_err": t0_err,
            "tau1": tau1,
            "law": law.spec,
            "law_params": _law_params(law, base.f0),
        }
    )


def _scaled_law(model: SpringModel, c: float):
    law, f0 = model.thresholds, model.f0
    if isinstance(law, Exponential):
        return Exponential(c * law.mean_excess, offset=law.offset)
    return Uniform(f0 + c * (law.g0 - f0), f0 + c * (law.g1 - f0))


def _law_params(law, f0: float) -> dict[str, float]:
    if isinstance(law, Exponential):
        return {"mean": law.mean_excess}
    return {"lower": law.g0 - f0, "upper": law.g1 - f0}
