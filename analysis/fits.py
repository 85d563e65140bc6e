"""Fits of the paper's empirical laws, each returning its parameters *and* their uncertainties.

Geng & Behringer fit the mean force <F> against the rotation rate by a logarithm (Fig. 3b,
Sec. III.A.1) and against the reduced packing fraction r = (gamma - gamma_c)/gamma_c by a power
law (Figs. 16b, 20); both are straight lines after a change of variables, fitted here.  The
piecewise law of <F>(gamma) that locates gamma_c is in :mod:`analysis.critical`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import OptimizeWarning, curve_fit

from ._validate import paired
from .errors import require


@dataclass(frozen=True)
class LinearFit:
    """Straight line y = slope x + intercept with standard errors.

    Attributes
    ----------
    slope : float
        dy/dx, in [unit of y / unit of x] (for k_eff: [N/m]).
    stderr : float
        Standard error of ``slope`` (same unit); NaN with only 2 points.
    intercept : float
        y at x = 0 [unit of y] (for k_eff: [N/s]).
    intercept_stderr : float
        Standard error of ``intercept`` [unit of y]; NaN with only 2 points.
    """

    slope: float
    stderr: float
    intercept: float
    intercept_stderr: float


@dataclass(frozen=True)
class LogFit:
    """Logarithmic law y = a + b ln x.

    Attributes
    ----------
    a : float
        y at x = 1 in the unit of x [unit of y] (e.g. [N] for <F>(omega) with omega in Hz).
    b : float
        dy / d ln x [unit of y].
    a_err, b_err : float
        Standard errors of ``a`` and ``b`` [unit of y]; NaN with 2 points and no ``sigma``.
    """

    a: float
    b: float
    a_err: float
    b_err: float


@dataclass(frozen=True)
class PowerLaw:
    """Power law y = prefactor * x^exponent.

    Attributes
    ----------
    prefactor : float
        y at x = 1 [unit of y].
    exponent : float
        d ln y / d ln x [-].
    prefactor_err : float
        Standard error of ``prefactor`` [unit of y] (first order, prefactor * err(ln A)).
    exponent_err : float
        Standard error of ``exponent`` [-].
    x_min : float
        Smallest x that entered the fit [unit of x].
    """

    prefactor: float
    exponent: float
    prefactor_err: float
    exponent_err: float
    x_min: float


def log_fit(x: ArrayLike, y: ArrayLike, sigma: ArrayLike | None = None) -> LogFit:
    """Least-squares fit of y = a + b ln x, e.g. <F> against the rotation rate (paper Fig. 3b).

    Parameters
    ----------
    x : (n,) array_like
        Abscissa, > 0, e.g. the rotation rate omega [Hz] or speed v [m/s]; n >= 2.
    y : (n,) array_like
        Ordinate, e.g. the mean force <F> [N].
    sigma : float or (n,) array_like, optional
        Standard errors of ``y`` [unit of y], > 0.  Given, they weight the fit and set the
        parameter errors (absolute); omitted, the errors come from the residual scatter.

    Returns
    -------
    LogFit
        ``a``, ``b`` and their standard errors [unit of y].

    Examples
    --------
    >>> x = np.array([1e-5, 1e-4, 1e-3])
    >>> fit = log_fit(x, 2.0 + 0.5 * np.log(x))
    >>> round(fit.a, 9), round(fit.b, 9)
    (2.0, 0.5)
    """
    x, y, sigma = paired(x, y, sigma)
    require(bool(np.all(x > 0)), f"x must be > 0 for a logarithmic fit, min is {x.min():g}")
    (a, b), (a_err, b_err) = _line(np.log(x), y, sigma)
    return LogFit(a, b, a_err, b_err)


def power_law_fit(
    x: ArrayLike, y: ArrayLike, *, x_min: float | None = None, sigma: ArrayLike | None = None
) -> PowerLaw:
    """Fit y = A x^p above a crossover, e.g. <F> or <F^2> against r (paper Figs. 16b, 20).

    Parameters
    ----------
    x : (n,) array_like
        Abscissa, e.g. the reduced packing fraction r [-]; points used must have x > 0.
    y : (n,) array_like
        Ordinate [unit of y]; points used must have y > 0.
    x_min : float, optional
        Crossover: only points with x >= x_min are fitted (at least 2).  Default: all.
    sigma : float or (n,) array_like, optional
        Standard errors of ``y`` [unit of y], > 0; propagated to ln y as sigma/y.

    Returns
    -------
    PowerLaw
        ``prefactor`` [unit of y], ``exponent`` [-], their errors, ``x_min``.

    Notes
    -----
    A straight-line least-squares fit of ln y on ln x, i.e. relative residuals, which weights
    every decade alike as the log-log plots of the paper do.

    Examples
    --------
    >>> r = np.array([0.01, 0.05, 0.1, 0.2, 0.5])
    >>> fit = power_law_fit(r, 3.0 * r ** 1.53, x_min=0.04)
    >>> round(fit.prefactor, 9), round(fit.exponent, 9), fit.x_min
    (3.0, 1.53, 0.05)
    """
    x, y, sigma = paired(x, y, sigma)
    keep = np.ones(x.size, bool) if x_min is None else x >= x_min
    require(keep.sum() >= 2, f"x_min = {x_min!r} leaves {keep.sum()} point(s), needs >= 2")
    x, y = x[keep], y[keep]
    require(
        bool(np.all(x > 0) and np.all(y > 0)), "x and y must be > 0 above x_min for a power-law fit"
    )
    sigma = None if sigma is None else sigma[keep] / y
    (ln_a, p), (ln_a_err, p_err) = _line(np.log(x), np.log(y), sigma)
    return PowerLaw(float(np.exp(ln_a)), p, float(np.exp(ln_a) * ln_a_err), p_err, float(x.min()))


def _line(u, y, sigma):
    """Weighted straight line y = c0 + c1 u; errors NaN when undetermined (2 points)."""
    with warnings.catch_warnings():
        # 2 points and no sigma: curve_fit warns and returns an infinite covariance.
        warnings.simplefilter("ignore", OptimizeWarning)
        coef, cov = curve_fit(
            lambda t, c0, c1: c0 + c1 * t,
            u,
            y,
            p0=(0.0, 0.0),
            sigma=sigma,
            absolute_sigma=sigma is not None,
        )
    err = np.sqrt(np.diag(cov))
    err[~np.isfinite(err)] = np.nan
    return (float(coef[0]), float(coef[1])), (float(err[0]), float(err[1]))
