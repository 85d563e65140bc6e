"""A power-law exponent with a confidence interval, e.g. <F> against the tracer size a.

:func:`local_slopes` gives the log-log slope between neighbouring sizes with the packings as
blocks, a test of "faster than linear" that assumes no power law.

The paper (Fig. 18, Sec. III.B.2) reports how the mean drag grows with the tracer diameter.
:func:`analysis.fits.power_law_fit` gives the exponent and its standard error;
:func:`power_law_interval` turns that into a 95 % interval two ways -- the weighted
least-squares interval with Student's t and a case bootstrap -- so a verdict can say whether
the paper's value lies inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import t as student_t

from ._validate import samples
from .errors import require
from .fits import PowerLaw, power_law_fit


@dataclass(frozen=True)
class PowerLawInterval:
    """A power law y = A x^p with intervals of its exponent.

    Attributes
    ----------
    fit : PowerLaw
        The fit of :func:`analysis.fits.power_law_fit` (prefactor [unit of y], exponent [-]).
    exponent_ci : tuple of float
        Weighted least-squares interval of the exponent at ``level`` [-]:
        p +- t_{m-2} * err * sqrt(max(1, chi2_dof)).
    exponent_boot_ci : tuple of float
        Case-bootstrap percentile interval of the exponent at ``level`` [-] (NaN if
        ``n_boot`` = 0 or too few resamples could be fitted).
    chi2_dof : float
        chi2 / (m - 2) of the fit in ln y with the given sigma [-]; NaN without sigma.
    level : float
        Confidence level of both intervals [-].
    n_boot : int
        Bootstrap resamples that could be fitted [-].
    """

    fit: PowerLaw
    exponent_ci: tuple[float, float]
    exponent_boot_ci: tuple[float, float]
    chi2_dof: float
    level: float
    n_boot: int


def power_law_interval(
    x: ArrayLike,
    y: ArrayLike,
    *,
    sigma: ArrayLike | None = None,
    x_min: float | None = None,
    level: float = 0.95,
    n_boot: int = 200,
    seed: int = 0,
) -> PowerLawInterval:
    """Fit y = A x^p and give the exponent's confidence interval (e.g. <F> against a).

    Parameters
    ----------
    x : (n,) array_like
        Abscissa, e.g. the tracer diameter a [m] (any unit: the exponent does not depend on
        it); repeated values (replicas one by one) are allowed; at least 3 distinct.
    y : (n,) array_like
        Ordinate, e.g. the mean drag force <F> [N], > 0.
    sigma : float or (n,) array_like, optional
        Standard errors of ``y`` [unit of y], > 0.  Omitted, the errors come from the scatter.
    x_min : float, optional
        Only points with x >= x_min are fitted [unit of x].
    level : float
        Confidence level in (0, 1) [-].
    n_boot : int
        Case-bootstrap resamples (>= 0; 0 skips the bootstrap interval).
    seed : int
        Seed of the bootstrap's :func:`numpy.random.default_rng`.

    Returns
    -------
    PowerLawInterval
        The fit, the least-squares and the bootstrap interval of the exponent [-].

    Notes
    -----
    The fit is the straight line ln y = ln A + p ln x.  Its interval uses Student's t with
    m - 2 degrees of freedom (m points) because with five tracer sizes the normal quantile
    1.96 would understate it (t = 3.18 at 3 dof).  With sigma given, the standard error is
    inflated by sqrt(chi2/dof) when that exceeds 1 (the Birge ratio): scatter larger than the
    stated errors widens the interval, smaller scatter does not narrow it.  The bootstrap
    resamples (x, y, sigma) cases with replacement, skipping resamples with fewer than 3
    distinct x; it needs no Gaussian assumption but, with few distinct x, is itself rough.
    Replicas that share a preparation seed across x (common random numbers) are not
    independent cases; pass their means then.

    Examples
    --------
    >>> a = np.array([0.744, 0.876, 1.25, 1.61, 1.93])
    >>> r = power_law_interval(a, 0.05 * a ** 1.5, sigma=1e-4, n_boot=0)
    >>> round(r.fit.exponent, 6), r.exponent_ci[0] < 1.5 < r.exponent_ci[1]
    (1.5, True)
    """
    x = samples(x, "x")
    y = samples(y, "y")
    require(x.size == y.size, f"x and y must have equal lengths, got {x.size} and {y.size}")
    require(0 < level < 1, f"level = {level!r} must be in (0, 1)")
    require(
        isinstance(n_boot, (int, np.integer)) and n_boot >= 0,
        f"n_boot = {n_boot!r} must be an integer >= 0",
    )
    s = None if sigma is None else np.broadcast_to(np.asarray(sigma, float), x.shape).copy()
    keep = np.ones(x.size, bool) if x_min is None else x >= x_min
    x, y, s = x[keep], y[keep], None if s is None else s[keep]
    require(
        np.unique(x).size >= 3,
        f"{np.unique(x).size} distinct x above x_min; the interval needs at least 3",
    )
    fit = power_law_fit(x, y, sigma=s)
    chi2_dof = (
        float(np.sum((np.log(y / (fit.prefactor * x**fit.exponent)) * y / s) ** 2) / (x.size - 2))
        if s is not None
        else float("nan")
    )
    err = fit.exponent_err * (np.sqrt(max(1.0, chi2_dof)) if s is not None else 1.0)
    half = student_t.ppf(0.5 + level / 2, x.size - 2) * err
    boot, used = _bootstrap(x, y, s, level, n_boot, seed)
    ci = (float(fit.exponent - half), float(fit.exponent + half))
    return PowerLawInterval(fit, ci, boot, chi2_dof, level, used)


def _bootstrap(x, y, s, level, n_boot, seed):
    rng = np.random.default_rng(seed)
    exps = []
    for _ in range(n_boot):  # few points: a Python loop over resamples is cheap
        idx = rng.integers(0, x.size, x.size)
        if np.unique(x[idx]).size >= 3:
            exps.append(power_law_fit(x[idx], y[idx], sigma=None if s is None else s[idx]).exponent)
    if len(exps) < 10:
        return (float("nan"), float("nan")), len(exps)
    lo, hi = np.percentile(exps, [50 - 50 * level, 50 + 50 * level])
    return (float(lo), float(hi)), len(exps)


@dataclass(frozen=True)
class LocalSlope:
    """The log-log slope of y against x between two neighbouring x, packings as blocks.

    Attributes
    ----------
    x_lo, x_hi : float
        The two abscissae [unit of x].
    slope : float
        Mean over blocks of d ln y / d ln x between them [-].
    lo, hi : float
        Its Student-t interval at ``level`` over the blocks (n - 1 dof) [-]; NaN with one block.
    n : int
        Blocks with a value at both abscissae [-].
    level : float
        Confidence level [-].
    """

    x_lo: float
    x_hi: float
    slope: float
    lo: float
    hi: float
    n: int
    level: float


def local_slopes(
    x: ArrayLike, y: ArrayLike, block: ArrayLike, *, level: float = 0.95
) -> tuple[LocalSlope, ...]:
    """Log-log slopes between neighbouring x, each from the blocks' own pairs.

    A test of "faster than linear" that assumes no power law: y grows faster than x between
    two sizes when d ln y / d ln x > 1 there.  Each block (a packing used at every x) gives its
    own difference, so its offset cancels, and the interval is over blocks.

    Parameters
    ----------
    x : (n,) array_like
        Abscissa of every run (e.g. the tracer diameter), > 0.
    y : (n,) array_like
        Ordinate of every run (e.g. <F>), > 0.
    block : (n,) array_like
        Block (packing) of every run; repeated (x, block) pairs are averaged in ln y.
    level : float
        Confidence level of the intervals, in (0, 1).

    Returns
    -------
    tuple of LocalSlope
        One per neighbouring pair of distinct x, in increasing x.

    Examples
    --------
    >>> a = np.repeat([1.0, 2.0, 4.0], 2)
    >>> F = np.r_[1, 1.3, 2, 2.6, 16, 20.8]  # two packings: slope 1 from 1 to 2, 3 from 2 to 4
    >>> [round(s.slope, 6) for s in local_slopes(a, F, np.tile([0, 1], 3))]
    [1.0, 3.0]
    """
    xs = samples(x, "x")
    ys = samples(y, "y")
    b = np.asarray(block).astype(str)
    require(xs.size == ys.size == b.size, "x, y and block must have equal lengths")
    require(bool(np.all(xs > 0) and np.all(ys > 0)), "x and y must be > 0 (log-log slopes)")
    require(0 < level < 1, f"level = {level} must lie in (0, 1)")
    cell: dict[tuple[float, str], list[float]] = {}
    for xi, yi, bi in zip(xs, ys, b, strict=True):
        cell.setdefault((float(xi), bi), []).append(float(np.log(yi)))
    ux = sorted({k[0] for k in cell})
    blocks = sorted({k[1] for k in cell})
    out = []
    for x0, x1 in zip(ux[:-1], ux[1:], strict=True):
        d = [
            (np.mean(cell[(x1, bk)]) - np.mean(cell[(x0, bk)])) / np.log(x1 / x0)
            for bk in blocks
            if (x0, bk) in cell and (x1, bk) in cell
        ]
        n = len(d)
        m = float(np.mean(d)) if n else np.nan
        half = (
            float(student_t.ppf(0.5 + level / 2, n - 1) * np.std(d, ddof=1) / np.sqrt(n))
            if n > 1
            else np.nan
        )
        out.append(LocalSlope(x0, x1, m, m - half, m + half, n, level))
    return tuple(out)
