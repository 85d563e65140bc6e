r"""Exact stationary statistics of the spring model from renewal theory, without simulation.

Each spring is a renewal process: after a reset it loads for an age
:math:`\tau_f(g)` fixed by its threshold :math:`g`, then resets.  In the stationary state the
time-averaged force of one spring is the mean over a cycle weighted by the cycle length,

.. math::  \langle f \rangle = f_0 + k_0 v\,\frac{E[\tau_f^2]}{2\,E[\tau_f]},

which without decay (:math:`\tau_f = (g - f_0)/k_0 v`) and with :math:`f_0 = 0` is
:math:`E[g^2]/(2E[g])`; the stationary density of one spring's force is
:math:`p(f) = P(g > f)/E[g - f_0]` for :math:`f > f_0`.  The ``n`` springs are independent, so
means add and the total's density is the ``n``-fold convolution.

The decaying-threshold mean uses a bracketing root finder on the failure condition, a code path
independent of the Lambert-W formula of :func:`spring_model.model.failure_ages`, so the two
can check each other.
"""

from __future__ import annotations

import numpy as np
from scipy import integrate, optimize

from .model import SpringModel


def mean_force(model: SpringModel) -> float:
    """Stationary mean drag force [N] of the whole model (all ``n`` springs)."""
    if model.decay is None:
        law, f0 = model.thresholds, model.f0
        g1, g2 = law.mean(f0), law.moment2(f0)
        excess1, excess2 = g1 - f0, g2 - 2 * f0 * g1 + f0 * f0
        return model.n * (f0 + excess2 / (2 * excess1))
    m1 = _expect(lambda u: _decayed_age(model, u), model)
    m2 = _expect(lambda u: _decayed_age(model, u) ** 2, model)
    return model.n * (model.f0 + model.k0 * model.v * m2 / (2 * m1))


def single_spring_cdf(model: SpringModel, f: np.ndarray, *, grid: int = 20001) -> np.ndarray:
    """Stationary CDF of one spring's force, P(f_i <= f), without decay.

    Integrates the survival function of the threshold law on a fine grid (trapezoid rule;
    ``grid`` points over the law's range, error well below 1e-6 for smooth laws).
    """
    law, f0 = model.thresholds, model.f0
    top = float(law.ppf(1 - 1e-12, f0))
    x = np.linspace(f0, top, grid)
    cum = integrate.cumulative_trapezoid(law.sf(x, f0), x, initial=0.0)
    return np.interp(f, x, cum / (law.mean(f0) - f0), left=0.0, right=1.0)


def single_spring_density(model: SpringModel, f: np.ndarray) -> np.ndarray:
    """Stationary density [1/N] of one spring's force without decay: P(g > f) / E[g - f0]."""
    law, f0 = model.thresholds, model.f0
    f = np.asarray(f, dtype=float)
    return np.where(f >= f0, law.sf(f, f0), 0.0) / (law.mean(f0) - f0)


def _decayed_age(model: SpringModel, u: float) -> float:
    """Failure age [s] for the threshold at quantile ``u``, by bracketing root search."""
    g = float(model.thresholds.ppf(u, model.f0))
    d, kv = model.decay, model.k0 * model.v
    scale = g if d.mode == "multiplicative" else model.thresholds.mean(model.f0)
    b = d.amplitude * scale

    def gap(tau: float) -> float:
        return g - b * np.log1p(tau / d.tau1) - model.f0 - kv * tau

    hi = (g - model.f0) / kv  # no decay: the latest possible failure
    if hi <= 0:
        return 0.0
    return optimize.brentq(gap, 0.0, hi, xtol=1e-14 * hi, rtol=1e-13)


def _expect(h, model: SpringModel) -> float:
    """E[h] over the threshold quantile u in (0, 1) by adaptive quadrature."""
    # the exponential law's quantile diverges at u -> 1 (integrably); quad handles it
    val, _ = integrate.quad(h, 0.0, 1.0, limit=200, epsabs=0, epsrel=1e-10)
    return val
