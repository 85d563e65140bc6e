r"""The estimators behind :func:`spring_model.calibrate.calibrate`: moments and coarse-grained.

Each turns one series piece and k_eff into n, f0 and the excess law: :func:`block_estimates` by
the method of moments on the five statistics of :func:`stats` (for every threshold family tried),
:func:`coarse_blocks` from the mean, variance and correlation length; both repeat the estimate
on contiguous blocks for its batch-means standard error.

Estimators (method of moments on the model's exact statistics)
--------------------------------------------------------------
Between failures every spring loads at :math:`k_0 v`, so the build-up rate peak is
:math:`k_{eff} v` with :math:`k_{eff} = n k_0` (:func:`analysis.avalanches.rate_peak`; with
several speeds, the slope of the peaks against v).  With the loading increment per sample
:math:`L = k_{eff} v\,\delta t`, the *deficit* of sample :math:`j`,
:math:`X_j = L - (F_{j+1} - F_j)`, is the summed excess :math:`x = g - f_0` of the failures
in that sample (zero when none failed).  If each spring fails at most once per sample (true
when :math:`\delta t` is short against the loading cycle), spring :math:`i` contributes an
independent Bernoulli(:math:`p`) times an excess, :math:`p = L/(n m_1)`, and

.. math::
    q = P(X > 0) = 1 - (1 - p)^n, \quad
    \kappa_2(X) = n(p m_2 - p^2 m_1^2), \quad
    \kappa_3(X) = n(p m_3 - 3p^2 m_1 m_2 + 2p^3 m_1^3),

with :math:`m_k = E[x^k]`.  Renewal theory adds the force moments
:math:`\langle F \rangle = n f_0 + n m_2/(2 m_1)` and
:math:`\mathrm{Var} F = n\,[m_3/(3 m_1) - m_2^2/(4 m_1^2)]`.  These five statistics are fitted
(weighted least squares, weights from block standard errors) for each threshold family --
exponential excess (unknowns n, mean, f0) and uniform excess (n, lower, upper, f0) -- and the
family with the smaller chi-square per degree of freedom is reported.  ``n`` is the effective
number of springs, a real number.

Coarse-grained estimator (``method="coarse"``)
----------------------------------------------
Sample-to-sample increments of a DEM or lab series are dominated by small fluctuations that
the model does not have, so the deficit statistics above see thousands of tiny "failures".
The coarse estimator uses only statistics at the scale of the correlation length, for an
exponential excess law of mean m: :math:`\mathrm{Var} F = n m^2`,
:math:`\langle F \rangle = n (f_0 + m)`, and :math:`\Delta x_c = c\, m / k_0 = c\, n m / k_{eff}`,
where the pure number :math:`c = \Delta x_c k_0 / m` of the exponential model does not depend
on n (the springs are independent and identical, so the normalised C(t) of the sum is that of
one spring); it is measured once on a long model run with the same t_c estimator.
``method="auto"`` uses the moments when fewer than 30 % of the samples show a deficit (a clean,
finely sampled series) and the coarse estimator otherwise.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from analysis import correlation
from analysis.series import ForceSeries

from .model import SpringModel, simulate
from .thresholds import Exponential


@dataclass(frozen=True)
class _Stats:
    """The five statistics the estimators match, for one piece of series."""

    q: float
    k2: float
    k3: float
    mean: float
    var: float
    load: float  # L = k_eff v dt [N]


def stats(force: np.ndarray, load: float, tol: float) -> _Stats:
    """Return the five statistics of ``force`` [N] at loading increment ``load`` [N]."""
    x = load - np.diff(force)
    x = np.where(x > tol, x, 0.0)
    c = x - x.mean()
    return _Stats(
        q=float(np.mean(x > 0)),
        k2=float(np.mean(c * c)),
        k3=float(np.mean(c**3)),
        mean=float(force.mean()),
        var=float(force.var()),
        load=load,
    )


def _predict(family: str, n: float, f0: float, theta: np.ndarray, load: float) -> np.ndarray:
    if family == "exponential":
        (m,) = theta
        m1, m2, m3 = m, 2 * m * m, 6 * m**3
    else:
        a, b = theta
        m1, m2, m3 = (a + b) / 2, (a * a + a * b + b * b) / 3, (a + b) * (a * a + b * b) / 4
    p = load / (n * m1)
    return np.array(
        [
            1 - (1 - min(p, 1.0)) ** n,
            n * (p * m2 - p * p * m1 * m1),
            n * (p * m3 - 3 * p * p * m1 * m2 + 2 * p**3 * m1**3),
            n * f0 + n * m2 / (2 * m1),
            n * (m3 / (3 * m1) - m2 * m2 / (4 * m1 * m1)),
        ]
    )


def _fit_family(family: str, s: _Stats, scale: np.ndarray) -> tuple[np.ndarray, float]:
    """Weighted least squares of the five statistics; returns (n, f0, theta...) and chi2/dof."""
    obs = np.array([s.q, s.k2, s.k3, s.mean, s.var])
    # start: exponential moments ignoring the O(p) corrections
    m0 = max(s.k2 / (2 * s.load), 1e-12)
    n0 = max(s.var / m0**2, 1.0)
    theta0 = [m0] if family == "exponential" else [0.2 * m0, 1.8 * m0]

    def resid(z):
        n, f0, theta = math.exp(z[0]), z[1], np.exp(z[2:])
        if family == "uniform":
            theta = np.array([theta[0], theta[0] + theta[1]])  # lower, lower + width
        return (_predict(family, n, f0, theta, s.load) - obs) / scale

    z0 = np.r_[
        math.log(n0),
        max(s.mean / n0 - m0, 0.0),
        np.log(theta0 if family == "exponential" else [theta0[0], theta0[1] - theta0[0]]),
    ]
    sol = optimize.least_squares(resid, z0, method="lm", x_scale="jac")
    n, f0, theta = math.exp(sol.x[0]), sol.x[1], np.exp(sol.x[2:])
    if family == "uniform":
        theta = np.array([theta[0], theta[0] + theta[1]])
    dof = max(obs.size - sol.x.size, 1)
    return np.r_[n, f0, theta], float(np.sum(sol.fun**2) / dof)


def block_estimates(
    s: ForceSeries, k_eff: float, blocks: int, resolution: float, families
) -> dict[str, dict]:
    """Method-of-moments estimates per family on the whole series, with batch-means errors."""
    load = k_eff * s.speed * s.dt
    tol = max(resolution, 1e-9 * load)
    pieces = np.array_split(s.force, blocks)
    block_stats = [stats(p, load, tol) for p in pieces]
    scale = np.array(
        [
            np.std([getattr(b, k) for b in block_stats], ddof=1)
            for k in ("q", "k2", "k3", "mean", "var")
        ]
    ) / math.sqrt(blocks)
    scale = np.where(scale > 0, scale, 1e-12)
    whole = stats(s.force, load, tol)
    out: dict[str, dict] = {"whole": {}, "err": {}, "chi2": {}}
    for fam in families:
        est, chi2 = _fit_family(fam, whole, scale)
        reps = np.array([_fit_family(fam, b, scale * math.sqrt(blocks))[0] for b in block_stats])
        out["whole"][fam] = est
        out["err"][fam] = reps.std(axis=0, ddof=1) / math.sqrt(blocks)
        out["chi2"][fam] = chi2
    return out


@functools.lru_cache(maxsize=1)
def _coarse_constant() -> float:
    """Measure c = dx_c k0 / m of the exponential-threshold model once (about 1e5 cycles).

    Deterministic (fixed seed); its own statistical error is about 1 %.
    """
    model = SpringModel(n=4, k0=1.0, v=1.0, thresholds=Exponential(1.0))
    run = simulate(model, duration=2.5e4, sample_dt=0.02, seed=12345)
    corr = correlation.autocorrelation(run.series.force, run.series.dt, max_lag=2000)
    return float(correlation.correlation_time(corr).t_c)  # v = k0 = m = 1


def _coarse(force: np.ndarray, dt: float, speed: float, k_eff: float) -> np.ndarray:
    corr = correlation.autocorrelation(force, dt, max_lag=min(force.size // 2, 200000))
    dxc = correlation.correlation_time(corr).t_c * speed
    std, mean = force.std(), force.mean()
    n = (dxc * k_eff / (_coarse_constant() * std)) ** 2
    m = std / math.sqrt(n)
    return np.array([n, mean / n - m, m])


def coarse_blocks(s: ForceSeries, k_eff: float, blocks: int) -> dict[str, dict]:
    """Coarse-grained estimate (exponential excess) on the whole series, with batch-means errors."""
    whole = _coarse(s.force, s.dt, s.speed, k_eff)
    reps = np.array([_coarse(p, s.dt, s.speed, k_eff) for p in np.array_split(s.force, blocks)])
    err = reps.std(axis=0, ddof=1) / math.sqrt(blocks)
    return {
        "whole": {"exponential": whole},
        "err": {"exponential": err},
        "chi2": {"exponential": float("nan")},
        "notes": {
            "chi2": "the coarse estimator solves three statistics for three "
            "parameters: no residual is left for a chi-square"
        },
    }
