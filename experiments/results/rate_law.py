"""The rate law of the mean drag: the rate study's run means, their growth per decade, the paper's.

:func:`read_rate_means` reads <F> of every run of the rate study from its files (one directory
per rate, the same packings at every rate, the start-up transient dropped);
:func:`growth_per_decade` fits the relative growth of <F> per decade of rate packing by packing
over the quasi-static range; :func:`paper_growth` is the paper's growth (Eq. 3) at a reference
rate, and :func:`_verdict` judges the one against the other.  The page section is
:mod:`experiments.results.rate`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from analysis.errors import require
from analysis.readers import read_series
from analysis.stats import mean_sem
from experiments.report.paper import PAPER, PAPER_RATE_PER_DECADE
from experiments.report.verdicts import Verdict

#: Top of the quasi-static range shipped by the rate study [Hz] (docs/rate.md: 10 mHz by
#: judgement; the strict rule ends at 2.5 mHz, :data:`STRICT_TOP_HZ`).
QUASI_STATIC_TOP_HZ = 1e-2
#: Top of the range by the rate study's strict rule [Hz].
STRICT_TOP_HZ = 2.5e-3
#: Start-up transient of the rate study [m] (``experiments.studies.rate.TRANSIENT_CM``; not
#: imported, so that reading the results needs none of the study's code; the tests check they
#: agree).
TRANSIENT_M = 0.02
#: A rate family's directory: ``f<rate in mHz>mHz`` (the gauge check ``f1mHz_reference_gauge``
#: and anything else do not match).
FAMILY = re.compile(r"^f(\d+(?:\.\d+)?)mHz$")
#: A finished run of a family (one being written is ``seed<k>.h5.part``).
RUN = re.compile(r"^seed(\d+)\.h5$")


@dataclass(frozen=True)
class RateMeans:
    """Mean drag of every run of a rate study.

    Attributes
    ----------
    rates : (m,) ndarray
        Plate rotation rates, ascending [Hz].
    seeds : tuple of int
        Packing seeds found at any rate.
    mean : (m, s) ndarray
        <F> of the run at rate i on seed j, after the transient [N]; NaN where missing.
    mu_b : float or None
        Plate friction of the runs, read from their scene [-] (``None`` if not stored or if
        the runs differ).
    """

    rates: np.ndarray
    seeds: tuple[int, ...]
    mean: np.ndarray
    mu_b: float | None


@dataclass(frozen=True)
class RateGrowth:
    """Relative growth of <F> per decade of rate, paired by packing.

    Attributes
    ----------
    rates : (m,) ndarray
        Rates fitted, ascending [Hz]; the first is the reference f_ref.
    seeds : tuple of int
        Packings run at every one of them (the independent units).
    per_seed : (s,) ndarray
        Each packing's least-squares slope of <F>(f)/<F>(f_ref) against log10 f
        [1/decade].
    growth, se : float
        Mean and standard error of ``per_seed`` [1/decade].
    ci : tuple of float
        Student-t interval of the growth at ``level``, s - 1 degrees of freedom [1/decade].
    level : float
        Confidence level of ``ci`` [-].
    """

    rates: np.ndarray
    seeds: tuple[int, ...]
    per_seed: np.ndarray
    growth: float
    se: float
    ci: tuple[float, float]
    level: float

    @property
    def bound(self) -> float:
        """Largest |growth| the interval allows [1/decade]."""
        return max(abs(self.ci[0]), abs(self.ci[1]))


def read_rate_means(rate_dir: Path, transient: float = TRANSIENT_M) -> RateMeans:
    """Read <F> of every finished run ``f<rate>mHz/seed<k>.h5`` under ``rate_dir``.

    Parameters
    ----------
    rate_dir : Path
        Output directory of ``dragcell rate-study``.
    transient : float
        Plate displacement dropped at the start of each run [m]; the displacement of a sample
        is ``speed * time``, the drive starting at t = 0.

    Returns
    -------
    RateMeans
        The rates found, the seeds and the means [N].

    Raises
    ------
    InputError
        If ``rate_dir`` holds no rate family.
    """
    runs: dict[tuple[float, int], float] = {}
    mu = set()
    for fam in sorted(Path(rate_dir).glob("f*mHz")):
        match = FAMILY.match(fam.name)
        if not match or not fam.is_dir():
            continue
        for path in fam.iterdir():
            run = RUN.match(path.name)
            if not run:
                continue
            s = read_series(path)
            keep = s.time * s.speed > transient
            require(keep.sum() >= 16, f"{path}: fewer than 16 samples after {transient} m")
            runs[1e-3 * float(match.group(1)), int(run.group(1))] = float(s.force[keep].mean())
            mu.add((s.parameters.get("scene") or {}).get("friction", {}).get("substrate"))
    require(bool(runs), f"{rate_dir}: no rate family f<rate>mHz/seed<k>.h5")
    rates = np.array(sorted({r for r, _ in runs}))
    seeds = tuple(sorted({k for _, k in runs}))
    mean = np.array([[runs.get((r, k), math.nan) for k in seeds] for r in rates])
    return RateMeans(rates, seeds, mean, mu.pop() if len(mu) == 1 else None)


def growth_per_decade(
    means: RateMeans, top_hz: float = QUASI_STATIC_TOP_HZ, level: float = 0.95
) -> RateGrowth:
    """Relative growth of <F> per decade of rate up to ``top_hz``, packing by packing.

    Parameters
    ----------
    means : RateMeans
        The runs (:func:`read_rate_means`).
    top_hz : float
        Fastest rate fitted [Hz].
    level : float
        Confidence level of the interval [-].

    Returns
    -------
    RateGrowth

    Notes
    -----
    For each packing s, y_s(f) = <F>(f, s) / <F>(f_ref, s) with f_ref the slowest rate, and
    g_s the least-squares slope of y_s against log10 f (intercept free): for the paper's law
    <F> = A + B log10 f it is B / (A + B log10 f_ref) exactly, the relative growth per decade
    at f_ref.  Dividing by each packing's own <F>(f_ref) and differencing within a packing
    removes the packing-to-packing spread; the packings are the independent units, so the
    estimate is the mean of g_s with a Student-t interval on s - 1 degrees of freedom.  Only
    packings run at every fitted rate are used.

    Examples
    --------
    >>> rates = np.array([1e-3, 1e-2, 1e-1])
    >>> mean = np.outer(1 + 0.1 * np.log10(rates / 1e-3), [0.1, 0.2, 0.15])
    >>> g = growth_per_decade(RateMeans(rates, (1, 2, 3), mean, 0.3), top_hz=0.1)
    >>> round(g.growth, 12), round(g.se, 12)
    (0.1, 0.0)
    """
    inside = means.rates <= top_hz * (1 + 1e-9)
    rates, block = means.rates[inside], means.mean[inside]
    complete = np.all(np.isfinite(block), axis=0)
    require(rates.size >= 2, f"{rates.size} rate(s) up to {top_hz:g} Hz; the growth needs >= 2")
    require(
        complete.sum() >= 2,
        f"{complete.sum()} packing(s) run at every rate up to "
        f"{top_hz:g} Hz; the interval needs >= 2",
    )
    y = block[:, complete] / block[0, complete]
    per_seed = np.polyfit(np.log10(rates), y, 1)[0]
    n = per_seed.size
    mean, se = mean_sem(per_seed)
    half = float(stats.t.ppf(0.5 + level / 2, n - 1)) * se
    seeds = tuple(s for s, ok in zip(means.seeds, complete, strict=True) if ok)
    return RateGrowth(rates, seeds, per_seed, mean, se, (mean - half, mean + half), level)


def paper_growth(reference_hz: float) -> float:
    """Return the paper's relative growth of <F> per decade at ``reference_hz`` [1/decade].

    d<F>/d log10(omega) / <F> = b / (a + b log10 omega) for f2 = a + b log10 omega (Eq. 3).
    """
    a, b = PAPER["f2"]
    return b / (a + b * math.log10(reference_hz))


def _verdict(law: RateGrowth) -> tuple[Verdict, str]:
    """Return the verdict and why: the paper's value inside the interval or not.

    The paper's growth is tested at both references it can be quoted at (its omega_0 and the
    DEM's slowest rate); the two differ by 5 %, and an interval edge between them is a tie.
    """
    values = (PAPER_RATE_PER_DECADE, paper_growth(law.rates[0]))
    inside = [law.ci[0] <= v <= law.ci[1] for v in values]
    if all(inside):
        return Verdict.AGREE, "the paper's growth lies inside the DEM's interval"
    if not any(inside):
        return Verdict.DISAGREE, "the paper's growth lies outside the DEM's interval"
    return Verdict.INCONCLUSIVE, "the interval ends between the paper's two quotable values"
