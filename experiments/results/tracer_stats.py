"""The numbers of the tracer-size sweep: one run's statistics and the trends against a.

:func:`run_stats` reads <F>, the width, the excess kurtosis and the tail shape of P(F/<F>) from
one finished tracer point; :func:`paired_trend` takes the slope of a quantity against ln a
packing by packing (the packings are the independent units), and :func:`exponent_verdict` and
:func:`trend_verdict` judge the power law of <F>(a) and those slopes against the paper's
claims.  The page section built from them is :mod:`experiments.results.tracer`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from analysis.errors import require
from analysis.exponents import PowerLawInterval, power_law_interval
from analysis.stats import mean_sem
from analysis.tails import tail_shape
from experiments.report.data import RunPoint
from experiments.report.verdicts import Verdict

SWEEP, SIZE, RATE = "tracer", "tracer.diameter_cm", "drive.frequency_hz"


@dataclass(frozen=True)
class RunStats:
    """One-run statistics of the analysed force series (transient dropped).

    Attributes
    ----------
    a_cm : float
        Tracer diameter [cm].
    packing : int
        Seed of the prepared packing (the same at every a).
    mean : float
        <F> [N].
    width : float
        std(F)/<F> [-] (population std, as the paper's StdDev(F)).
    kurtosis : float
        Excess kurtosis of F [-]: 0 for a Gaussian, 6 for an exponential.
    tail_cv : float
        Excess CV of F/<F> above 1 (:func:`analysis.tails.tail_shape`) [-]: 1 for an
        exponential tail, 0.76 for a Gaussian.
    """

    a_cm: float
    packing: int
    mean: float
    width: float
    kurtosis: float
    tail_cv: float


@dataclass(frozen=True)
class PairedTrend:
    """Slope of a quantity against ln a, taken packing by packing.

    Attributes
    ----------
    slope, se : float
        Mean and standard error over packings of each packing's slope [unit of y per
        e-fold of a].
    per_packing : tuple of float
        Each packing's least-squares slope [unit of y].
    """

    slope: float
    se: float
    per_packing: tuple[float, ...]

    @property
    def n(self) -> int:
        """Number of packings [-]."""
        return len(self.per_packing)


def run_stats(p: RunPoint) -> RunStats:
    """Return the statistics of one finished tracer point.

    The tail statistic's block bootstrap is not used (errors come from the replicas), so it
    runs with the minimum of resamples.
    """
    f = p.series().force
    mean = float(f.mean())
    require(mean > 0, f"{p.id}: <F> = {mean:g} N is not positive; P(F/<F>) is undefined")
    tc, dt = p.summary.get("correlation_time"), p.series().dt
    block = max(1, int(round(tc / dt))) if tc and np.isfinite(tc) else 1
    return RunStats(
        float(p.value(SIZE)),
        _packing(p),
        mean,
        float(f.std() / mean),
        float(stats.kurtosis(f)),
        tail_shape(f / mean, threshold=1.0, block=block, n_boot=2).cv,
    )


def paired_trend(a_cm: ArrayLike, packing: ArrayLike, y: ArrayLike) -> PairedTrend:
    """Slope of ``y`` against ln a per packing, then their mean and standard error.

    Parameters
    ----------
    a_cm : (n,) array_like
        Tracer diameter of each run [cm].
    packing : (n,) array_like
        Packing (seed) of each run.
    y : (n,) array_like
        The quantity, one value per run [any unit].

    Returns
    -------
    PairedTrend

    Notes
    -----
    A packing's own spread (a denser or looser preparation moves y at every a alike) drops
    out of its slope, so the error of the mean slope is the scatter of the trend alone.  Only
    packings with at least 3 diameters and a finite y at each enter; at least 2 are needed.

    Examples
    --------
    >>> a = np.tile([1.0, 2.0, 4.0], 2)
    >>> t = paired_trend(a, np.repeat([1, 2], 3), np.log(a) * -0.1 + np.repeat([0.5, 0.7], 3))
    >>> round(t.slope, 12), round(t.se, 12), t.n
    (-0.1, 0.0, 2)
    """
    a, k, v = np.asarray(a_cm, float), np.asarray(packing), np.asarray(y, float)
    slopes = []
    for label in np.unique(k):
        sel = (k == label) & np.isfinite(v)
        if np.unique(a[sel]).size >= 3:
            slopes.append(float(np.polyfit(np.log(a[sel]), v[sel], 1)[0]))
    require(
        len(slopes) >= 2, f"{len(slopes)} packing(s) at >= 3 diameters; a paired trend needs >= 2"
    )
    mean, se = mean_sem(slopes)
    return PairedTrend(mean, se, tuple(slopes))


def exponent_verdict(fit: PowerLawInterval) -> Verdict:
    """Judge "faster than linear": the exponent's 95 % interval above 1, at or below, or across.

    Returns "agree" if the interval lies above 1, "disagree" if at or below 1, else
    "inconclusive".
    """
    lo, hi = fit.exponent_ci
    return Verdict.AGREE if lo > 1 else Verdict.DISAGREE if hi <= 1 else Verdict.INCONCLUSIVE


def trend_verdict(trend: PairedTrend) -> Verdict:
    """Judge "falls with a": "agree" if the slope is negative beyond 2 se, "disagree" if positive.

    Within 2 se of zero (or without an error) the verdict is "inconclusive".
    """
    if not np.isfinite(trend.se):
        return Verdict.INCONCLUSIVE
    return (
        Verdict.AGREE
        if trend.slope + 2 * trend.se < 0
        else Verdict.DISAGREE
        if trend.slope - 2 * trend.se > 0
        else Verdict.INCONCLUSIVE
    )


def _packing(p: RunPoint) -> int:
    seed = p.value("run.seed")
    return int(seed if seed is not None else p.record.get("seed", p.record.get("replica", 0)))


def _exponent(sizes: np.ndarray, means: list[tuple[float, float]]) -> PowerLawInterval:
    """Power law through the replica means, its error from their scatter about the line.

    Means, not single runs: the same packings at every a are common random numbers, not
    independent cases (:func:`analysis.exponents.power_law_interval`).  No sigma is passed:
    the standard error over replicas is mostly the packing-to-packing spread, which moves the
    mean at every a alike and so cannot move the exponent; the scatter of the means about the
    line holds what can (the noise particular to each a, and any curvature).
    """
    return power_law_interval(sizes, np.array([m for m, _ in means]), n_boot=200)
