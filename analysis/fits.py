"""Fits of the paper's empirical laws, each returning its parameters *and* their uncertainties.

Geng & Behringer fit the mean force <F> against the rotation rate by a logarithm (Fig. 3b,
Sec. III.A.1), against the reduced packing fraction r = (gamma - gamma_c)/gamma_c by a power
law (Figs. 16b, 20), and against the packing fraction gamma by a line below a critical
gamma_c joined to F_c + d (gamma - gamma_c)^beta above it (Fig. 16a, beta = 1.53,
gamma_c = 0.645).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import OptimizeWarning, curve_fit, least_squares

from ._validate import positive, samples
from .errors import require

#: Bounds of the exponent beta searched by :func:`gamma_c_fit` [-].
BETA_RANGE = (0.1, 10.0)
#: Candidate gamma_c values tried inside each interval between neighbouring data points.
GAMMA_C_PER_INTERVAL = 16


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


@dataclass(frozen=True)
class GammaCFit:
    """Piecewise law of the mean force against the packing fraction (paper Fig. 16a).

    Attributes
    ----------
    gamma_c : float
        Critical packing fraction [-].
    beta : float
        Exponent of the power-law branch [-].
    d : float
        Amplitude of the power-law branch [N].
    slope : float
        dF/dgamma of the linear branch [N].
    intercept : float
        F at gamma = 0 of the linear branch [N].
    F_c : float
        slope * gamma_c + intercept, the force at gamma_c [N].
    gamma_c_ci : tuple of float
        95 % case-bootstrap percentile interval of ``gamma_c`` [-] (NaN if ``n_boot`` = 0).
    beta_ci : tuple of float
        Same for ``beta`` [-].
    residual_rms : float
        Root mean square of the (unweighted) residuals [N].
    n_boot : int
        Number of bootstrap resamples that could be fitted [-].
    """

    gamma_c: float
    beta: float
    d: float
    slope: float
    intercept: float
    F_c: float
    gamma_c_ci: tuple[float, float]
    beta_ci: tuple[float, float]
    residual_rms: float
    n_boot: int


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
    x, y, sigma = _xy(x, y, sigma)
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
    x, y, sigma = _xy(x, y, sigma)
    keep = np.ones(x.size, bool) if x_min is None else x >= x_min
    require(keep.sum() >= 2, f"x_min = {x_min!r} leaves {keep.sum()} point(s), needs >= 2")
    x, y = x[keep], y[keep]
    require(
        bool(np.all(x > 0) and np.all(y > 0)), "x and y must be > 0 above x_min for a power-law fit"
    )
    sigma = None if sigma is None else sigma[keep] / y
    (ln_a, p), (ln_a_err, p_err) = _line(np.log(x), np.log(y), sigma)
    return PowerLaw(float(np.exp(ln_a)), p, float(np.exp(ln_a) * ln_a_err), p_err, float(x.min()))


def reduced_packing(gamma: ArrayLike, gamma_c: float) -> float | np.ndarray:
    """Reduced packing fraction r = (gamma - gamma_c) / gamma_c.

    Parameters
    ----------
    gamma : float or array_like
        Packing fraction(s) [-].
    gamma_c : float
        Critical packing fraction [-], > 0.

    Returns
    -------
    float or ndarray
        r [-], of the shape of ``gamma``.

    Examples
    --------
    >>> round(reduced_packing(0.754, 0.645), 4)
    0.169
    """
    gamma_c = positive(gamma_c, "gamma_c")
    r = (np.asarray(gamma, dtype=float) - gamma_c) / gamma_c
    return float(r) if r.ndim == 0 else r


def gamma_c_fit(
    gamma: ArrayLike,
    force: ArrayLike,
    *,
    sigma: ArrayLike | None = None,
    n_boot: int = 200,
    seed: int = 0,
) -> GammaCFit:
    """Fit the paper's linear-then-power-law law of <F>(gamma) and locate gamma_c.

    Parameters
    ----------
    gamma : (n,) array_like
        Packing fractions [-], at least 6 distinct values.
    force : (n,) array_like
        Mean drag force at each packing fraction [N].
    sigma : float or (n,) array_like, optional
        Standard errors of ``force`` [N], > 0, used as weights 1/sigma.
    n_boot : int
        Case-bootstrap resamples for the confidence intervals (>= 0; 0 skips them).
    seed : int
        Seed of the bootstrap's :func:`numpy.random.default_rng`; the result is
        deterministic for a given seed.

    Returns
    -------
    GammaCFit
        Best-fit parameters, 95 % bootstrap intervals of gamma_c and beta, residual rms.

    Notes
    -----
    The model, continuous at gamma_c (paper Sec. III.B.1)::

        F = slope * gamma + intercept                       gamma <  gamma_c
        F = F_c + d * (gamma - gamma_c) ** beta             gamma >= gamma_c,
        F_c = slope * gamma_c + intercept

    For fixed (gamma_c, beta) it is linear in (F_c, slope, d), so the global search solves
    that weighted linear least-squares problem on a grid: ``GAMMA_C_PER_INTERVAL`` = 16
    candidates inside each gap between sorted distinct gamma values that leave at least 2
    of them on each side, times 41 log-spaced beta in ``BETA_RANGE`` = (0.1, 10).  The best
    grid point starts a bounded :func:`scipy.optimize.least_squares` refinement of all five
    parameters.  The intervals are the 2.5 and 97.5 percentiles over ``n_boot`` refits of
    (gamma, F) pairs drawn with replacement; resamples with fewer than 6 distinct gamma
    values are skipped (``n_boot`` in the result counts the rest).

    Examples
    --------
    >>> g = np.linspace(0.55, 0.80, 26)
    >>> f = np.where(g < 0.645, 0.2 * g - 0.05, 0.2 * 0.645 - 0.05
    ...              + 40 * np.clip(g - 0.645, 0, None) ** 1.53)
    >>> fit = gamma_c_fit(g, f, n_boot=0)
    >>> round(fit.gamma_c, 4), round(fit.beta, 3)
    (0.645, 1.53)
    """
    g, f, sigma = _xy(gamma, force, sigma, names=("gamma", "force"))
    require(
        np.unique(g).size >= 6,
        f"gamma has {np.unique(g).size} distinct values, the "
        "five-parameter gamma_c fit needs at least 6",
    )
    require(
        isinstance(n_boot, (int, np.integer)) and n_boot >= 0,
        f"n_boot = {n_boot!r} must be an integer >= 0",
    )
    w = np.ones_like(f) if sigma is None else 1.0 / sigma
    best = _gamma_c_single(g, f, w)
    rng = np.random.default_rng(seed)
    boot = []
    for _ in range(n_boot):  # few points, so a Python loop over resamples is cheap
        idx = rng.integers(0, g.size, g.size)
        if np.unique(g[idx]).size >= 6:
            boot.append(_gamma_c_single(g[idx], f[idx], w[idx])[:2])
    boot = np.array(boot).reshape(-1, 2)
    ci = np.percentile(boot, [2.5, 97.5], axis=0) if boot.size else np.full((2, 2), np.nan)
    gc, beta, f_c, slope, d = best
    rms = float(np.sqrt(np.mean((_piecewise(best, g) - f) ** 2)))
    return GammaCFit(
        float(gc),
        float(beta),
        float(d),
        float(slope),
        float(f_c - slope * gc),
        float(f_c),
        (float(ci[0, 0]), float(ci[1, 0])),
        (float(ci[0, 1]), float(ci[1, 1])),
        rms,
        len(boot),
    )


def gamma_c_grid(gamma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the distinct gamma, and the gamma_c and beta candidates a transition fit searches.

    gamma_c: ``GAMMA_C_PER_INTERVAL`` points inside each gap between sorted distinct gamma
    values that leaves at least 2 of them on each side; beta: 41 log-spaced values in
    ``BETA_RANGE`` [-].
    """
    u = np.unique(gamma)
    frac = (np.arange(GAMMA_C_PER_INTERVAL) + 0.5) / GAMMA_C_PER_INTERVAL
    gcs = (u[1:-2, None] + np.diff(u)[1:-1, None] * frac).ravel()
    return u, gcs, np.geomspace(*BETA_RANGE, 41)


def _gamma_c_single(g, f, w) -> np.ndarray:
    """Grid search plus refinement; returns (gamma_c, beta, F_c, slope, d)."""
    u, gcs, betas = gamma_c_grid(g)
    w2 = w * w
    below = np.minimum(g - gcs[:, None], 0)  # (C, n)
    above = np.maximum(g - gcs[:, None], 0)[:, None, :] ** betas[:, None]  # (C, B, n)
    # Normal equations of the basis (1, below, above) from sums, cheaper than the design.
    aw = above * w2
    s_b, s_bb, s_bf = below @ w2, (below * below) @ w2, (below * f) @ w2
    s_a, s_ab, s_aa = aw.sum(-1), np.einsum("cbn,cn->cb", aw, below), (aw * above).sum(-1)
    one = np.ones_like(s_a)
    s_b, s_bb = s_b[:, None] * one, s_bb[:, None] * one
    normal = np.stack(
        [
            np.stack([w2.sum() * one, s_b, s_a], -1),
            np.stack([s_b, s_bb, s_ab], -1),
            np.stack([s_a, s_ab, s_aa], -1),
        ],
        -2,
    )  # (C, B, 3, 3)
    rhs = np.stack([(f @ w2) * one, s_bf[:, None] * one, aw @ f], -1)  # (C, B, 3)
    coef = np.linalg.solve(normal, rhs[..., None])[..., 0]
    rss = (f * f) @ w2 - np.sum(coef * rhs, axis=-1)
    i, j = np.unravel_index(np.argmin(rss), rss.shape)
    start = np.array([gcs[i], betas[j], *coef[i, j]])
    lower = [u[1], BETA_RANGE[0], -np.inf, -np.inf, -np.inf]
    upper = [u[-2], BETA_RANGE[1], np.inf, np.inf, np.inf]
    res = least_squares(
        lambda p: (_piecewise(p, g) - f) * w, start, bounds=(lower, upper), x_scale="jac"
    )
    return res.x


def _piecewise(p, g):
    gc, beta, f_c, slope, d = p
    return f_c + slope * np.minimum(g - gc, 0) + d * np.maximum(g - gc, 0) ** beta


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


def _xy(x, y, sigma, names=("x", "y")):
    x = samples(x, names[0])
    y = samples(y, names[1])
    require(
        x.size == y.size,
        f"{names[0]} and {names[1]} must have equal lengths, got {x.size} and {y.size}",
    )
    if sigma is not None:
        sigma = np.broadcast_to(np.asarray(sigma, dtype=float), x.shape).copy()
        require(bool(np.all(np.isfinite(sigma) & (sigma > 0))), "sigma must be finite and > 0")
    return x, y, sigma
