"""One-point statistics of a force series: moments, P(F), its mean-force collapse, KS distance.

Also the two error bars every consumer of runs uses: :func:`mean_sem` over independent values
(replicas, seeds) and :func:`batch_means` over contiguous blocks of one correlated series.

Section III.A.1 of Geng & Behringer: the mean drag force <F>, its standard deviation, the force
distribution P(F) and the collapse of P(F) for different drive rates and packing fractions onto
one curve when F is divided by <F> (their Figs. 5, 17, 18).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as _sps

from ._validate import samples
from .errors import require

#: Bin rules that :func:`numpy.histogram_bin_edges` understands.
BIN_RULES = ("auto", "fd", "doane", "scott", "stone", "rice", "sturges", "sqrt")


@dataclass(frozen=True)
class Moments:
    """Low moments of a force series.

    Attributes
    ----------
    mean : float
        Time average <F> [N].
    std : float
        Population standard deviation sqrt(<(F - <F>)^2>) [N] (1/N, as in the paper).
    mean_square : float
        Mean square <F^2> [N^2], *not* mean-removed (the paper's spectral scale factor).
    n : int
        Number of samples [-].
    """

    mean: float
    std: float
    mean_square: float
    n: int


@dataclass(frozen=True)
class Distribution:
    """A 1-D histogram normalised as a probability density.

    Attributes
    ----------
    centers : (m,) ndarray
        Bin centres, in the unit of the histogrammed quantity (e.g. [N]; [-] when scaled).
    density : (m,) ndarray
        Probability density in each bin, in the inverse of that unit (e.g. [1/N]);
        ``sum(density * diff(edges)) == 1``.
    edges : (m + 1,) ndarray
        Bin edges, same unit as ``centers``.
    scale : float or None
        The mean the values were divided by before binning (unit of the raw values, e.g. [N]),
        or ``None`` when the histogram is of the raw values.
    """

    centers: np.ndarray
    density: np.ndarray
    edges: np.ndarray
    scale: float | None = None


@dataclass(frozen=True)
class KS:
    """Two-sample Kolmogorov-Smirnov comparison.

    Attributes
    ----------
    statistic : float
        Largest distance between the two empirical CDFs [-], in [0, 1].
    pvalue : float
        Probability [-] of a distance at least this large if both samples came from one law.
        Serially correlated samples (every force series) make it far too small; use the
        statistic to rank shapes, not the p-value to test them.
    """

    statistic: float
    pvalue: float


def moments(force: ArrayLike) -> Moments:
    """Mean, standard deviation and mean square of a force series.

    Parameters
    ----------
    force : (n,) array_like
        Drag force samples [N], finite, n >= 2.

    Returns
    -------
    Moments
        ``mean`` [N], ``std`` [N] (population, 1/n), ``mean_square`` [N^2], ``n``.

    Notes
    -----
    ``std`` is the paper's StdDev(F) = sqrt((1/N) sum (F_i - <F>)^2) (Sec. III.A.1) and
    ``mean_square`` the <F^2> = (1/N) sum F_i^2 that scales the spectra of Fig. 19.

    Examples
    --------
    >>> m = moments([1.0, 3.0, 1.0, 3.0])
    >>> m.mean, m.std, m.mean_square
    (2.0, 1.0, 5.0)
    """
    f = samples(force, "force")
    mean = float(np.mean(f))
    mean_square = float(np.mean(f * f))
    return Moments(mean, float(np.std(f)), mean_square, int(f.size))


def density_histogram(
    values: ArrayLike,
    *,
    bins: str | int | ArrayLike = "auto",
    scaled: bool = False,
    name: str = "values",
) -> Distribution:
    """Histogram any sample as a probability density (the worker behind every P(x) here).

    Parameters
    ----------
    values : (n,) array_like
        The sample, in its own unit (e.g. [N], [s]), finite, n >= 2.
    bins : str, int or (m + 1,) array_like
        A numpy bin rule (``"auto"``, ``"fd"``, ``"sturges"``, ...), a number of equal bins, or
        increasing edges -- in the unit of the *output* x axis, i.e. dimensionless when
        ``scaled``.  Default ``"auto"``: numpy's smaller of the Freedman-Diaconis and Sturges
        widths, which is Freedman-Diaconis for the large samples met here but, unlike a bare
        ``"fd"``, does not collapse to one bin when the interquartile range is zero.
    scaled : bool
        Divide the values by their mean first: x = v/<v>, density = P(v) <v> (dimensionless).
    name : str
        Argument name used in error messages.

    Returns
    -------
    Distribution
        Density normalised to integrate to 1 over the bins (values outside given edges are
        ignored).

    Examples
    --------
    >>> d = density_histogram([0.5, 1.5, 1.5, 2.5], bins=[0, 1, 2, 3])
    >>> d.density.tolist()
    [0.25, 0.5, 0.25]
    """
    v = samples(values, name)
    scale = None
    if scaled:
        scale = float(np.mean(v))
        require(scale > 0, f"scaled=True needs a positive mean of {name}, got {scale:g}")
        v = v / scale
    density, edges = np.histogram(v, bins=_check_bins(bins), density=True)
    return Distribution(0.5 * (edges[1:] + edges[:-1]), density, edges, scale)


def force_distribution(
    force: ArrayLike, *, bins: str | int | ArrayLike = "auto", scaled: bool = False
) -> Distribution:
    """Histogram the force, P(F), or its mean-force collapse P(F/<F>) <F>.

    Parameters
    ----------
    force : (n,) array_like
        Drag force samples [N], finite, n >= 2.
    bins : str, int or array_like
        As in :func:`density_histogram` (default ``"auto"``, i.e. Freedman-Diaconis for large
        samples); edges are in [N], or dimensionless when ``scaled``.
    scaled : bool
        Return the paper's collapse (Figs. 5b,d, 17b, 18): x = F/<F> [-], y = P(F) <F> [-].

    Returns
    -------
    Distribution
        ``centers`` [N] (or [-]), ``density`` [1/N] (or [-]), ``edges``, ``scale`` = <F> [N]
        when scaled.

    Examples
    --------
    An exponential law of mean 2 N collapses onto exp(-x), whose density at x = 0 is 1:

    >>> rng = np.random.default_rng(0)
    >>> d = force_distribution(rng.exponential(2.0, 200_000), bins=np.linspace(0, 30, 301),
    ...                        scaled=True)
    >>> bool(abs(d.density[0] - (1 - np.exp(-0.1)) / 0.1) < 0.02)
    True
    """
    return density_histogram(force, bins=bins, scaled=scaled, name="force")


def ks_distance(a: ArrayLike, b: ArrayLike) -> KS:
    """Kolmogorov-Smirnov distance between the *shapes* of two force samples.

    Each sample is divided by its own mean first, so two series that differ only by their
    force scale (the collapse of Figs. 5 and 18) have distance ~0.

    Parameters
    ----------
    a, b : array_like
        Force samples [N] with positive means, finite, at least 2 values each.

    Returns
    -------
    KS
        ``statistic`` [-] and ``pvalue`` [-] of :func:`scipy.stats.ks_2samp` on a/<a>, b/<b>.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> bool(ks_distance(rng.exponential(1.0, 5000), rng.exponential(7.0, 5000)).statistic
    ...      < 0.04)
    True
    """
    scaled = []
    for name, x in (("a", a), ("b", b)):
        x = samples(x, name)
        mean = float(np.mean(x))
        require(mean > 0, f"{name} must have a positive mean to be scaled, got {mean:g}")
        scaled.append(x / mean)
    res = _sps.ks_2samp(*scaled)
    return KS(float(res.statistic), float(res.pvalue))


def _check_bins(bins):
    if isinstance(bins, str):
        require(bins in BIN_RULES, f"bins = {bins!r} is not one of {', '.join(BIN_RULES)}")
        return bins
    if np.ndim(bins) == 0:
        require(
            isinstance(bins, (int, np.integer)) and bins >= 1,
            f"bins = {bins!r} must be a bin rule, an integer >= 1 or increasing edges",
        )
        return int(bins)
    edges = np.asarray(bins, dtype=float)
    require(
        edges.ndim == 1 and edges.size >= 2 and bool(np.all(np.diff(edges) > 0)),
        f"bins edges {edges.tolist()[:6]} must be 1-D, at least 2 long and increasing",
    )
    return edges


def half_sample_mode(values: ArrayLike) -> float:
    """Mode of a sample by the half-sample mode estimator of Bickel & Fruehwirth (2006).

    Parameters
    ----------
    values : (n,) array_like
        The sample (any unit), finite, n >= 1.

    Returns
    -------
    float
        Location of the densest part of the sample, in the unit of ``values``.

    Notes
    -----
    Sort the sample; repeatedly keep the ceil(m/2) consecutive order statistics that span the
    shortest interval (the first such window on ties), until at most 3 remain; of 3, return the
    mean of the closer pair (the middle one if equidistant), of 1 or 2 their mean.  It needs no
    bin width or kernel, is deterministic, costs one sort plus O(n), and returns a value
    exactly when more than about half of the sample shares it -- a spike of identical values
    wins every shortest-interval step, as the pure build-up rates n k0 v of the spring model
    do.  D. R. Bickel and R. Fruehwirth, Comput. Stat. Data Anal. 50, 3500 (2006).

    Examples
    --------
    >>> half_sample_mode([1.0, 2.0, 2.0, 2.0, 2.0, 3.5, 9.0])
    2.0
    """
    x = np.sort(samples(values, "values", min_size=1))
    while x.size > 3:
        h = (x.size + 1) // 2
        i = int(np.argmin(x[h - 1 :] - x[: x.size - h + 1]))
        x = x[i : i + h]
    if x.size == 3:
        lower, upper = x[1] - x[0], x[2] - x[1]
        if lower != upper:
            x = x[:2] if lower < upper else x[1:]
        else:
            return float(x[1])
    # (a + b) / 2 rather than np.mean, so that equal values come back bit for bit.
    return float(0.5 * (x[0] + x[-1]))


def mean_sem(values: ArrayLike) -> tuple[float, float]:
    """Mean and standard error of the mean of independent values.

    Parameters
    ----------
    values : (n,) array_like
        The values (any unit; replicas, seeds, runs), n >= 0.

    Returns
    -------
    tuple of float
        The mean and ``std(ddof=1) / sqrt(n)``, in the unit of ``values``; the error is NaN for
        fewer than two values, the mean too for none.

    Examples
    --------
    >>> mean_sem([1.0, 2.0, 3.0])
    (2.0, 0.5773502691896258)
    >>> mean_sem([4.0])
    (4.0, nan)
    """
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return (float(v.mean()) if v.size else math.nan), math.nan
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size))


def batch_means(series: ArrayLike, blocks: int = 10, statistic=np.mean) -> tuple[float, float]:
    """Return a statistic of a correlated series and its batch-means standard error.

    Parameters
    ----------
    series : (n,) array_like
        The series (any unit), n >= ``blocks``.
    blocks : int
        Number of contiguous blocks (:func:`numpy.array_split`: sizes differ by at most one).
    statistic : callable
        Array -> float, e.g. ``np.mean``, ``np.std``.

    Returns
    -------
    tuple of float
        ``statistic(series)`` and the standard error of the mean of its value over the blocks
        (``std(ddof=1) / sqrt(blocks)``), valid when a block is much longer than the
        correlation time.

    Examples
    --------
    >>> batch_means([1.0, 1.0, 3.0, 3.0], blocks=2)
    (2.0, 1.0)
    """
    x = np.asarray(series, dtype=float)
    per_block = np.array([statistic(b) for b in np.array_split(x, blocks)])
    return float(statistic(x)), float(per_block.std(ddof=1) / math.sqrt(per_block.size))
