"""Inference across runs that share packings: cluster-bootstrap centres and family-wise tests.

The sweeps put the same packings (seeds) at every value of their axis, so two runs of one seed
are not independent replicas: the packing's offset is common to both.  :func:`cluster_bootstrap`
resamples whole seeds (clusters, blocks) with replacement, so its interval carries the
seed-to-seed scatter once and not as if each run brought its own; with a median as the
statistic it is a robust centre of a heavy-tailed quantity (Delta x_c).  :func:`paired_slope`
is the common slope of y against x with one intercept per packing (the fixed-effects estimator
of a blocked design, :class:`Slope`); :func:`slope_over_groups` takes the slope packing by
packing and judges their mean, valid when the packings' responses differ.  :func:`holm` is
Holm's step-down correction of several p-values, the family-wise rule of the results page.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import t as student_t

from ._validate import samples
from .errors import InputError, require


@dataclass(frozen=True)
class ClusterEstimate:
    """A statistic of runs with its cluster (block) bootstrap interval.

    Attributes
    ----------
    estimate : float
        The statistic of all values [unit of the values].
    ci : tuple of float
        Percentile interval at ``level`` of the statistic over resampled clusters [unit of the
        values] (NaN with fewer than 2 clusters).
    level : float
        Confidence level of ``ci`` [-].
    count : int
        Values [-].
    clusters : int
        Distinct clusters (seeds) [-].
    boot : (n_boot,) ndarray
        The resampled statistics [unit of the values], for p-values (:meth:`p_outside`).
    """

    estimate: float
    ci: tuple[float, float]
    level: float
    count: int
    clusters: int
    boot: np.ndarray

    def p_outside(self, lo: float, hi: float) -> float:
        """Bootstrap p-value of "the statistic lies in [lo, hi]" [-].

        Twice the fraction of resampled statistics on the other side of the nearer bound from
        the estimate (the percentile interval's own test: p < 1 - level exactly when the
        interval misses [lo, hi]); 1 when the estimate lies inside.
        """
        if lo <= self.estimate <= hi or self.boot.size == 0:
            return 1.0
        far = self.boot >= lo if self.estimate < lo else self.boot <= hi
        return float(min(1.0, 2 * (far.sum() + 1) / (self.boot.size + 1)))

    def p_inside(self, lo: float, hi: float) -> float:
        """Bootstrap p-value of "the statistic lies outside [lo, hi]" [-].

        Twice the larger fraction of resampled statistics beyond either bound (two one-sided
        tests: p < 1 - level exactly when the interval lies inside [lo, hi]); 1 when the
        estimate lies outside.
        """
        if not lo <= self.estimate <= hi or self.boot.size == 0:
            return 1.0
        beyond = max((self.boot < lo).sum(), (self.boot > hi).sum())
        return float(min(1.0, 2 * (beyond + 1) / (self.boot.size + 1)))


def cluster_bootstrap(
    values: ArrayLike,
    clusters: ArrayLike,
    statistic: Callable[[np.ndarray], float] = np.median,
    *,
    level: float = 0.95,
    n_boot: int = 2000,
    seed: int = 0,
) -> ClusterEstimate:
    """Statistic of ``values`` with an interval that resamples whole clusters.

    Parameters
    ----------
    values : (n,) array_like
        One value per run [any unit], finite.
    clusters : (n,) array_like
        Cluster label of each run (its seed: the packing it shares with other runs).
    statistic : callable
        Maps a 1-D array to a float (default the median, a robust centre).
    level : float
        Confidence level, in (0, 1).
    n_boot : int
        Bootstrap resamples, >= 100.
    seed : int
        Seed of the resampling (same input and seed, same interval).

    Returns
    -------
    ClusterEstimate

    Notes
    -----
    Each resample draws as many clusters as there are, with replacement, and pools all runs
    of the drawn clusters (the cluster bootstrap of Davison & Hinkley 1997, Sec. 3.8; strategy
    1, resampling the top level only, which keeps the within-cluster correlation).  With few
    clusters the interval is coarse (at most C(2c - 1, c) distinct resamples) and too narrow:
    it cannot reach beyond the most extreme cluster, and it ignores the t-factor of c - 1
    degrees of freedom, so with 3-6 clusters read it as a lower bound on the uncertainty.

    Examples
    --------
    Three seeds, each with an offset common to its runs: the centre is the median of all.

    >>> v = [1.0, 1.1, 1.2, 2.0, 2.1, 2.2, 3.0, 3.1, 3.2]
    >>> r = cluster_bootstrap(v, [0, 0, 0, 1, 1, 1, 2, 2, 2])
    >>> r.estimate, r.clusters, bool(r.ci[0] < 2.1 < r.ci[1])
    (2.1, 3, True)
    """
    x = samples(values, "values", min_size=1)
    labels = np.asarray(clusters)
    require(labels.shape == x.shape, f"clusters has shape {labels.shape}, values {x.shape}")
    require(0 < level < 1, f"level = {level} must lie in (0, 1)")
    require(n_boot >= 100, f"n_boot = {n_boot} must be >= 100")
    groups = [x[labels == c] for c in np.unique(labels)]
    est = float(statistic(x))
    if len(groups) < 2:
        return ClusterEstimate(est, (np.nan, np.nan), level, x.size, len(groups), np.empty(0))
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, len(groups), size=(n_boot, len(groups)))
    boot = np.array([statistic(np.concatenate([groups[i] for i in row])) for row in draws])
    q = np.quantile(boot, [(1 - level) / 2, (1 + level) / 2])
    return ClusterEstimate(est, (float(q[0]), float(q[1])), level, x.size, len(groups), boot)


@dataclass(frozen=True)
class Holm:
    """Holm's step-down correction of a family of tests.

    Attributes
    ----------
    p : (m,) ndarray
        The raw p-values, in input order [-].
    adjusted : (m,) ndarray
        Holm-adjusted p-values, in input order [-]: reject test i at family-wise level alpha
        exactly when ``adjusted[i] <= alpha``.
    reject : (m,) ndarray of bool
        Which nulls are rejected at ``alpha``.
    alpha : float
        Family-wise error rate [-].
    """

    p: np.ndarray
    adjusted: np.ndarray
    reject: np.ndarray
    alpha: float


@dataclass(frozen=True)
class Slope:
    """Common slope of y against x with one intercept per group (paired design).

    Attributes
    ----------
    slope, err : float
        dy/dx and its standard error [unit of y / unit of x] (NaN error without residual dof).
    dof : int
        Residual degrees of freedom, runs - groups - 1 [-].
    half_width : float
        Half-width of the interval at the fit's level, t_dof * err [unit of y / unit of x].
    """

    slope: float
    err: float
    dof: int
    half_width: float

    @property
    def within_noise(self) -> bool:
        """Whether the interval contains 0 (False when it cannot be formed)."""
        return bool(np.isfinite(self.half_width) and abs(self.slope) <= self.half_width)


def paired_slope(x: ArrayLike, y: ArrayLike, group: ArrayLike, level: float = 0.95) -> Slope:
    """Fit y = a_g + b x: one slope, one intercept per group (e.g. per packing).

    Parameters
    ----------
    x, y : (n,) array_like
        Abscissa and ordinate of every run [any units].
    group : (n,) array_like
        Label of each run's group (its packing); x and y are centred within each group.
    level : float
        Confidence level of the half-width [-].

    Returns
    -------
    Slope
        b with its standard error from the within-group residuals, n - groups - 1 dof.

    Notes
    -----
    A sweep that puts the same packings at every x shares a packing's offset among its runs;
    removing it (the fixed-effects estimator) leaves the scatter that is not shared, the noise
    against which a change with x is judged.

    Examples
    --------
    >>> s = paired_slope([0, 1, 2, 0, 1, 2], [1.0, 1.5, 2.0, 3.0, 3.5, 4.0], [0, 0, 0, 1, 1, 1])
    >>> round(s.slope, 12), s.dof
    (0.5, 3)
    """
    x, y, g = (np.asarray(v) for v in (x, y, group))
    xc, yc = x.astype(float).copy(), y.astype(float).copy()
    for label in np.unique(g):
        sel = g == label
        xc[sel] -= xc[sel].mean()
        yc[sel] -= yc[sel].mean()
    sxx = float(np.sum(xc * xc))
    if sxx == 0:
        raise InputError("paired_slope needs x to vary within at least one group")
    b = float(np.sum(xc * yc) / sxx)
    dof = int(x.size - np.unique(g).size - 1)
    if dof < 1:
        return Slope(b, math.nan, max(dof, 0), math.nan)
    err = math.sqrt(float(np.sum((yc - b * xc) ** 2)) / dof / sxx)
    return Slope(b, err, dof, float(student_t.ppf(0.5 + level / 2, dof) * err))


def slope_over_groups(
    x: ArrayLike, y: ArrayLike, group: ArrayLike, level: float = 0.95
) -> tuple[Slope, tuple[float, ...]]:
    """Fit y = a_g + b_g x in each group, then judge the mean slope over groups.

    Parameters
    ----------
    x, y : (n,) array_like
        Abscissa and ordinate of every run [any units].
    group : (n,) array_like
        Label of each run's group (its packing); a group enters with at least 2 distinct x.
    level : float
        Confidence level of the half-width [-].

    Returns
    -------
    Slope
        The mean of the groups' least-squares slopes, its standard error over groups and
        the Student t half-width on groups - 1 dof (NaN error with one group).
    tuple of float
        Each entering group's slope, in the order of the sorted labels [unit of y / unit of x].

    Notes
    -----
    :func:`paired_slope` assumes one slope shared by every packing, so a packing whose
    response differs counts as run noise on runs - groups - 1 dof.  Taken packing by
    packing, the interval holds whether or not the slopes differ between packings (the
    random-slope reading), on only groups - 1 dof: with 3 packings, t = 4.30.

    Examples
    --------
    >>> s, per = slope_over_groups([0, 1, 0, 1, 0, 1], [0, 1, 0, 2, 0, 3], [0, 0, 1, 1, 2, 2])
    >>> per, s.slope, s.dof
    ((1.0, 2.0, 3.0), 2.0, 2)
    """
    x, y, g = (np.asarray(v) for v in (x, y, group))
    require(x.shape == y.shape == g.shape and x.ndim == 1, "x, y and group: equal 1-d lengths")
    per = []
    for label in np.unique(g):
        sel = g == label
        xs, ys = x[sel].astype(float), y[sel].astype(float)
        if np.unique(xs).size >= 2:
            xc = xs - xs.mean()
            per.append(float(np.sum(xc * (ys - ys.mean())) / np.sum(xc * xc)))
    if not per:
        raise InputError("slope_over_groups needs x to vary within at least one group")
    b = float(np.mean(per))
    if len(per) < 2:
        return Slope(b, math.nan, 0, math.nan), tuple(per)
    err = float(np.std(per, ddof=1) / math.sqrt(len(per)))
    dof = len(per) - 1
    return Slope(b, err, dof, float(student_t.ppf(0.5 + level / 2, dof) * err)), tuple(per)


def holm(pvalues: ArrayLike, alpha: float = 0.05) -> Holm:
    """Holm (1979) step-down correction: family-wise error rate ``alpha`` over m tests.

    Parameters
    ----------
    pvalues : (m,) array_like
        p-values in [0, 1], m >= 1.
    alpha : float
        Family-wise level, in (0, 1).

    Returns
    -------
    Holm

    Notes
    -----
    Sort the p-values, p_(1) <= ... <= p_(m); the adjusted value of the j-th smallest is
    max_{i <= j} min(1, (m - i + 1) p_(i)).  Holm's rule rejects the j-th null when every
    p_(i), i <= j, is at most alpha / (m - i + 1); it controls the family-wise error under any
    dependence between the tests, and it is uniformly more powerful than Bonferroni.

    Examples
    --------
    >>> h = holm([0.01, 0.04, 0.03, 0.005])
    >>> h.adjusted.round(3).tolist(), h.reject.tolist()
    ([0.03, 0.06, 0.06, 0.02], [True, False, False, True])
    """
    p = samples(pvalues, "pvalues", min_size=1)
    require(bool(np.all((p >= 0) & (p <= 1))), "pvalues must lie in [0, 1]")
    require(0 < alpha < 1, f"alpha = {alpha} must lie in (0, 1)")
    order = np.argsort(p, kind="stable")
    m = p.size
    scaled = np.minimum(1.0, (m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.maximum.accumulate(scaled)
    return Holm(p, adjusted, adjusted <= alpha, alpha)
