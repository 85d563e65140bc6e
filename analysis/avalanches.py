"""Avalanches (monotonic force drops) and build-ups, their distributions and k_eff.

Section III.A.3 of Geng & Behringer: an avalanche is a monotonic decrease of the force, its
size the total drop dF and its duration dt the time it lasts (Fig. 8); size and duration
distributions are roughly exponential and collapse when scaled by their means (Fig. 9); the
2-D size-duration histogram is oriented along a preferred slope (Fig. 11), so the avalanche
rate dF/dt has a peaked distribution whose peak grows linearly with the drive speed v, with
slope k_eff = (dF/dt)/v, an effective force-chain spring constant (Fig. 12, Eq. 2).  Build-ups
(monotonic increases) are treated the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as _sps

from ._validate import choice, positive, samples
from .errors import require
from .fits import LinearFit
from .stats import Distribution, density_histogram, half_sample_mode

#: Most bins the default (integer-aligned) duration binning makes.
MAX_DURATION_BINS = 200
#: Most bins per axis of the default 2-D size-duration histogram.
MAX_2D_BINS = 64


@dataclass(frozen=True)
class Avalanches:
    """Maximal monotonic runs of a force series.

    Attributes
    ----------
    start : (m,) ndarray of int
        Sample index at which each run begins (the last sample before the first step).
    stop : (m,) ndarray of int
        Sample index at which each run ends (inclusive: ``force[start:stop + 1]`` is the run).
    size : (m,) ndarray
        Total change |F[stop] - F[start]| [N], > 0.
    duration : (m,) ndarray
        (stop - start) * dt [s], a positive multiple of dt.
    rate : (m,) ndarray
        size / duration [N/s].
    force_start : (m,) ndarray
        F[start] [N].
    force_end : (m,) ndarray
        F[stop] [N].
    kind : str
        ``"release"`` (decreases, the paper's avalanches) or ``"buildup"`` (increases).
    dt : float
        Sampling interval of the series [s].
    """

    start: np.ndarray
    stop: np.ndarray
    size: np.ndarray
    duration: np.ndarray
    rate: np.ndarray
    force_start: np.ndarray
    force_end: np.ndarray
    kind: str = "release"
    dt: float = 1.0

    @property
    def count(self) -> int:
        """Number of runs [-]."""
        return int(self.start.size)

    @property
    def mean_size(self) -> float:
        """Mean size [N] (NaN if there are none), the paper's overline dF."""
        return float(np.mean(self.size)) if self.count else float("nan")

    @property
    def mean_duration(self) -> float:
        """Mean duration [s] (NaN if there are none), the paper's overline dt."""
        return float(np.mean(self.duration)) if self.count else float("nan")


@dataclass(frozen=True)
class Histogram2D:
    """Joint probability density of avalanche size and duration (paper Fig. 11).

    Attributes
    ----------
    size_edges : (p + 1,) ndarray
        Bin edges of size [N] ([-] when scaled by the mean size).
    duration_edges : (q + 1,) ndarray
        Bin edges of duration [s] ([-] when scaled by the mean duration).
    density : (p, q) ndarray
        Probability density [1/(N s)] ([-] when scaled); integrates to 1 over the bins.
    scaled : bool
        Whether both axes were divided by their means.
    """

    size_edges: np.ndarray
    duration_edges: np.ndarray
    density: np.ndarray
    scaled: bool = False


def find_avalanches(
    force: ArrayLike, dt: float, *, kind: str = "release", resolution: float = 0.0
) -> Avalanches:
    """Find the maximal monotonic runs of a force series.

    Parameters
    ----------
    force : (n,) array_like
        Drag force samples [N], finite, n >= 2.
    dt : float
        Sampling interval [s], > 0.
    kind : {"release", "buildup"}
        ``"release"``: runs of consecutive strictly negative increments (the paper's
        avalanches); ``"buildup"``: runs of strictly positive increments.
    resolution : float
        Force resolution of the gauge [N], >= 0: increments with |dF| <= resolution count as
        zero and end a run, so the quantisation steps of a digitised gauge do not split or
        join events.  Default 0 (any strict decrease counts).

    Returns
    -------
    Avalanches
        One entry per run, in time order; runs touching either end of the series are kept.

    Notes
    -----
    With increments d_i = F_{i+1} - F_i, a release is a maximal index range i = a .. b-1 with
    every d_i < -resolution; it starts at sample a, stops at sample b, has size
    F_a - F_b = -sum d_i and duration (b - a) dt (paper Fig. 8).  The runs are located with one
    ``np.diff`` of the boolean step mask, so the cost is a few passes over the data
    (~0.1 s for 10^7 samples).

    Examples
    --------
    >>> av = find_avalanches([5.0, 4.0, 2.0, 3.0, 3.0, 1.0], 0.5)
    >>> av.start.tolist(), av.stop.tolist(), av.size.tolist(), av.duration.tolist()
    ([0, 4], [2, 5], [3.0, 2.0], [1.0, 0.5])
    """
    f = samples(force, "force")
    dt = positive(dt, "dt", "s")
    kind = choice(kind, "kind", ("release", "buildup"))
    require(
        np.isfinite(resolution) and resolution >= 0,
        f"resolution = {resolution!r} must be a finite number >= 0 N",
    )
    step = np.diff(f)
    active = step < -resolution if kind == "release" else step > resolution
    # +1 where a run of active steps begins, -1 just after it ends (padding closes both ends).
    edges = np.diff(active.view(np.int8), prepend=np.int8(0), append=np.int8(0))
    start, stop = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    f0, f1 = f[start], f[stop]
    size = f0 - f1 if kind == "release" else f1 - f0
    duration = (stop - start) * dt
    return Avalanches(start, stop, size, duration, size / duration, f0, f1, kind, dt)


def size_distribution(
    av: Avalanches, *, bins: str | int | ArrayLike = "auto", scaled: bool = False
) -> Distribution:
    """Distribution of avalanche sizes P(dF) (paper Figs. 9a, 25a).

    Parameters
    ----------
    av : Avalanches
        At least 2 runs.
    bins : str, int or array_like
        As in :func:`analysis.stats.density_histogram` (default ``"auto"``); edges in [N], or
        [-] when ``scaled``.
    scaled : bool
        Divide the sizes by their mean: x = dF / mean(dF), y = P mean(dF) (Fig. 9a).

    Returns
    -------
    Distribution
        ``centers`` [N] or [-], ``density`` [1/N] or [-].

    Examples
    --------
    >>> av = find_avalanches([4.0, 3.0, 4.0, 2.0, 4.0, 1.0], 1.0)
    >>> size_distribution(av, bins=[0.5, 1.5, 2.5, 3.5]).density.tolist()
    [0.3333333333333333, 0.3333333333333333, 0.3333333333333333]
    """
    return density_histogram(av.size, bins=bins, scaled=scaled, name="avalanche sizes")


def duration_distribution(
    av: Avalanches, *, bins: str | int | ArrayLike | None = None, scaled: bool = False
) -> Distribution:
    """Distribution of avalanche durations P(dt) (paper Figs. 9b, 25b).

    Parameters
    ----------
    av : Avalanches
        At least 2 runs.
    bins : str, int or array_like, optional
        As in :func:`analysis.stats.density_histogram`; edges in [s], or [-] when ``scaled``.
        Default: one bin per whole number of samples, edges at (k - 1/2) dt, merged into
        bins of several samples if that would exceed ``MAX_DURATION_BINS`` = 200 -- durations
        are multiples of dt, and free bin widths would alias them into empty and double bins.
    scaled : bool
        Divide the durations by their mean: x = dt / mean(dt), y = P mean(dt) (Fig. 9b).

    Returns
    -------
    Distribution
        ``centers`` [s] or [-], ``density`` [1/s] or [-].

    Examples
    --------
    >>> av = find_avalanches([3.0, 2.0, 3.0, 2.0, 1.0, 2.0], 0.5)
    >>> d = duration_distribution(av)
    >>> d.centers.tolist(), d.density.tolist()
    ([0.5, 1.0], [1.0, 1.0])
    """
    if bins is None:
        bins = _duration_edges(av)
        if scaled and av.count:
            bins = bins / av.mean_duration
    return density_histogram(av.duration, bins=bins, scaled=scaled, name="avalanche durations")


def rate_distribution(
    av: Avalanches, *, bins: str | int | ArrayLike = "auto", scaled: bool = False
) -> Distribution:
    """Distribution of avalanche rates dF/dt (paper Figs. 12a, 26a).

    Parameters
    ----------
    av : Avalanches
        At least 2 runs.
    bins : str, int or array_like
        As in :func:`analysis.stats.density_histogram` (default ``"auto"``); edges in [N/s],
        or [-] when ``scaled``.
    scaled : bool
        Divide the rates by their mean.

    Returns
    -------
    Distribution
        ``centers`` [N/s] or [-], ``density`` [s/N] or [-].

    Examples
    --------
    >>> av = find_avalanches([4.0, 3.0, 4.0, 2.0, 4.0, 1.0], 1.0)
    >>> rate_distribution(av, bins=[0, 2, 4]).density.tolist()
    [0.16666666666666666, 0.3333333333333333]
    """
    return density_histogram(av.rate, bins=bins, scaled=scaled, name="avalanche rates")


def size_duration_histogram(
    av: Avalanches, *, bins: int | tuple | None = None, scaled: bool = False
) -> Histogram2D:
    """Joint distribution of avalanche size and duration (paper Fig. 11).

    Parameters
    ----------
    av : Avalanches
        At least 2 runs.
    bins : int or (size_bins, duration_bins), optional
        Anything :func:`numpy.histogram2d` accepts, in [N] and [s] (or [-] when ``scaled``).
        Default: sizes by numpy's ``"auto"`` rule and durations one bin per whole number of
        samples, each capped at ``MAX_2D_BINS`` = 64 equal bins over its range.
    scaled : bool
        Divide sizes and durations by their means (the collapse tested in Sec. III.A.3).

    Returns
    -------
    Histogram2D
        ``size_edges``, ``duration_edges``, ``density`` of shape (sizes, durations).

    Examples
    --------
    >>> av = find_avalanches([3.0, 2.0, 3.0, 1.0, 0.0, 2.0], 1.0)
    >>> h = size_duration_histogram(av, bins=([0, 1.5, 3], [0.5, 1.5, 2.5]))
    >>> h.density.tolist()
    [[0.3333333333333333, 0.0], [0.0, 0.3333333333333333]]
    """
    size = samples(av.size, "avalanche sizes")
    duration = samples(av.duration, "avalanche durations")
    if scaled:
        size, duration = size / size.mean(), duration / duration.mean()
    if bins is None:
        bins = [
            _capped(np.histogram_bin_edges(size, "auto")),
            _capped(_duration_edges(av) / (av.mean_duration if scaled else 1.0)),
        ]
    density, size_edges, duration_edges = np.histogram2d(size, duration, bins=bins, density=True)
    return Histogram2D(size_edges, duration_edges, density, scaled)


def rate_peak(av: Avalanches) -> float:
    """Position of the peak of the avalanche-rate distribution [N/s] (paper Fig. 12b).

    Parameters
    ----------
    av : Avalanches
        At least 1 run.

    Returns
    -------
    float
        ``exp`` of the half-sample mode of ``ln(av.rate)`` [N/s]
        (:func:`analysis.stats.half_sample_mode`).

    Notes
    -----
    Rates spread over decades, and the paper reads the peak off the distribution on a
    logarithmic rate axis; the mode of the linear density instead sits in the crowd of tiny
    rates from events that barely exceed the sampling noise, and jumps erratically between
    runs.  So the peak is taken in ln(rate), which also makes it scale-covariant: multiplying
    every force by c multiplies the peak by c.  The half-sample mode (Bickel & Fruehwirth
    2006) needs no bin width, is deterministic, and is exact on a spike of identical values:
    every pure build-up of the spring model has the rate n k0 v, so k_eff from build-ups
    comes out as n k0 without binning error.

    Examples
    --------
    >>> av = find_avalanches([0.0, 2.0, 1.0, 3.0, 2.5, 4.5, 0.0, 9.0], 1.0, kind="buildup")
    >>> av.rate.tolist(), rate_peak(av)
    ([2.0, 2.0, 2.0, 9.0], 2.0)
    """
    require(av.count >= 1, f"no {av.kind} events to take a rate peak of")
    return float(np.exp(half_sample_mode(np.log(av.rate))))


def k_eff(speeds: ArrayLike, peak_rates: ArrayLike) -> LinearFit:
    """Effective force-chain spring constant: slope of the rate peak against drive speed.

    Parameters
    ----------
    speeds : (m,) array_like
        Drive speeds v [m/s], at least 2 distinct, > 0.
    peak_rates : (m,) array_like
        Rate peak at each speed [N/s] (:func:`rate_peak`).

    Returns
    -------
    LinearFit
        ``slope`` = k_eff [N/m] and ``intercept`` [N/s] with standard errors (NaN with
        exactly 2 points, where the line has no residual to estimate them from).

    Notes
    -----
    Least squares, :func:`scipy.stats.linregress`; k_eff = (dF/dt)/v = dF/dx (paper Eq. 2).

    Examples
    --------
    >>> fit = k_eff([1e-4, 2e-4, 4e-4], [3e-3, 6e-3, 1.2e-2])
    >>> round(fit.slope, 9), abs(round(fit.intercept, 12))
    (30.0, 0.0)
    """
    v = samples(speeds, "speeds")
    r = samples(peak_rates, "peak_rates")
    require(
        v.size == r.size,
        f"speeds and peak_rates must have equal lengths, got {v.size} and {r.size}",
    )
    require(bool(np.all(v > 0)), f"speeds must be > 0 m/s, min is {v.min():g}")
    require(np.unique(v).size >= 2, "speeds must hold at least 2 distinct values")
    fit = _sps.linregress(v, r)
    if v.size == 2:
        return LinearFit(float(fit.slope), np.nan, float(fit.intercept), np.nan)
    return LinearFit(
        float(fit.slope), float(fit.stderr), float(fit.intercept), float(fit.intercept_stderr)
    )


def _duration_edges(av: Avalanches) -> np.ndarray:
    """Edges at (k - 1/2) dt around whole sample counts, at most MAX_DURATION_BINS bins."""
    require(av.count >= 2, f"{av.count} {av.kind} event(s), a distribution needs at least 2")
    k = np.rint(av.duration / av.dt).astype(np.int64)
    width = max(1, int(np.ceil((k.max() - k.min() + 1) / MAX_DURATION_BINS)))
    return (np.arange(k.min(), k.max() + width + 1, width) - 0.5) * av.dt


def _capped(edges: np.ndarray) -> np.ndarray:
    if edges.size - 1 <= MAX_2D_BINS:
        return edges
    return np.linspace(edges[0], edges[-1], MAX_2D_BINS + 1)
