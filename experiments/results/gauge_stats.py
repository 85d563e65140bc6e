"""The gauge scan's keys and per-run record, and the two fits its verdicts rest on.

The scene keys of the scanned gauge, the event kinds, the confidence level and
:class:`GaugeRun`, the numbers of one run; :func:`stiffness_exponent` fits k_eff = A k^q to the
per-stiffness means, and :func:`paired_slope` the change of a quantity with the gauge, one
intercept per packing (:class:`Slope`); :func:`blocked_exponent` is that slope for ln k_eff,
the verdicts' fit, and :func:`design_problem` says when the scan cannot separate the gauge
stiffness from its moving mass or from the sampling.  The section built on them is
:mod:`experiments.results.gauge`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import t as student_t

from analysis.errors import InputError
from analysis.exponents import PowerLawInterval, power_law_interval
from experiments.report.verdicts import MIN_EVENT_SAMPLES

SWEEP = "gauge"
#: Scene keys of the scanned gauge: its stiffness [N/m] and moving mass [g].
STIFFNESS, MASS = "gauge.stiffness_N_per_m", "gauge.moving_mass_g"
#: Event kinds: releases (the paper's avalanches, its Fig. 12) and build-ups.
KINDS = ("release", "buildup")
KIND_LABEL = {"release": "releases (force drops)", "buildup": "build-ups (force rises)"}
#: Confidence level of every interval in this section [-].
LEVEL = 0.95


@dataclass(frozen=True)
class GaugeRun:
    """The gauge-sweep numbers of one run.

    Attributes
    ----------
    point : str
        Point id.
    replica : int
        Replica (packing) index; the same packings are used at every stiffness.
    stiffness : float
        Gauge stiffness k [N/m].
    k_eff : dict of str -> float
        ``"release"`` / ``"buildup"``: peak event rate over the drive speed [N/m] (NaN when the
        series has no such event).
    mean : float
        Mean drag <F> [N].
    cv : float
        std(F) / <F> [-].
    releases_per_cm : float
        Number of releases per cm of analysed drive [1/cm].
    release_samples : float
        Mean release duration in sampling intervals [-]: a rate peak of events one or two
        samples long is bounded by size / dt, so this says how far the sampling may set it.
    moving_mass : float
        Moving mass of the gauge [kg] (NaN when the scene does not say).
    """

    point: str
    replica: int
    stiffness: float
    k_eff: dict[str, float]
    mean: float
    cv: float
    releases_per_cm: float
    release_samples: float
    moving_mass: float = math.nan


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
        Half-width of the ``LEVEL`` interval, t_dof * err [unit of y / unit of x].
    """

    slope: float
    err: float
    dof: int
    half_width: float

    @property
    def within_noise(self) -> bool:
        """Whether the interval contains 0 (False when it cannot be formed)."""
        return bool(np.isfinite(self.half_width) and abs(self.slope) <= self.half_width)


def stiffness_exponent(stiffness: ArrayLike, k_eff: ArrayLike) -> PowerLawInterval:
    """Fit k_eff = A k^q to the per-stiffness means and give the interval of q.

    Parameters
    ----------
    stiffness : (m,) array_like
        Distinct gauge stiffnesses k [N/m], at least 3.
    k_eff : (m,) array_like
        Replica mean of k_eff at each k [N/m], > 0.

    Returns
    -------
    PowerLawInterval
        ``exponent_ci`` is the ``LEVEL`` Student-t interval of q (m - 2 dof) from the scatter
        of the means about the power law.

    Notes
    -----
    The means are fitted unweighted: the replicas are the same packings at every k (common
    random numbers), so they are not independent cases (:func:`power_law_interval`), and a
    standard error from two replicas is too rough to weight by.

    Examples
    --------
    >>> k = np.array([1e3, 2e3, 4e3, 8e3])
    >>> r = stiffness_exponent(k, 0.1 * k * np.array([1.02, 0.97, 1.01, 0.99]))
    >>> r.exponent_ci[0] < 1 < r.exponent_ci[1]
    True
    """
    return power_law_interval(stiffness, k_eff, level=LEVEL, n_boot=0)


def paired_slope(x: ArrayLike, y: ArrayLike, group: ArrayLike) -> Slope:
    """Fit y = a_g + b x: one slope, one intercept per group (e.g. per packing).

    Parameters
    ----------
    x, y : (n,) array_like
        Abscissa and ordinate of every run [any units].
    group : (n,) array_like
        Label of each run's group (its packing); x and y are centred within each group.

    Returns
    -------
    Slope
        b with its standard error from the within-group residuals, n - groups - 1 dof.

    Notes
    -----
    The gauge sweep puts the same packings at every k, so a packing's offset is common to its
    runs; removing it (the fixed-effects estimator) leaves the scatter that is not shared, the
    noise against which a change with k is judged.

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
    return Slope(b, err, dof, float(student_t.ppf(0.5 + LEVEL / 2, dof) * err))


def release_range(runs: list[GaugeRun]) -> str:
    """``"lo–hi"`` of the runs' mean release durations in samples (``"n/a"`` without any)."""
    d = [r.release_samples for r in runs if np.isfinite(r.release_samples)]
    return f"{min(d):.2g}–{max(d):.2g}" if d else "n/a"


def blocked_exponent(runs: list[GaugeRun], kind: str) -> Slope | None:
    """Fit k_eff ~ k^q with the packings as blocks: ln k_eff on ln k, one intercept each.

    Parameters
    ----------
    runs : list of GaugeRun
        Every measured run of the scan.
    kind : {"release", "buildup"}
        Which events' k_eff.

    Returns
    -------
    Slope or None
        The common slope q with its standard error and ``LEVEL`` half-width from the
        within-packing residuals (:func:`~.gauge_stats.paired_slope`); ``None`` with fewer
        than 3 runs with that kind of event.

    Notes
    -----
    The same packings are used at every k, so a packing's offset in ln k_eff is common to
    its runs; the fixed-effects slope removes it rather than counting it as noise, which the
    fit through the replica means does (its interval is the scatter of the means about the
    line, on m - 2 dof).
    """
    good = [r for r in runs if np.isfinite(r.k_eff[kind]) and r.k_eff[kind] > 0]
    if len(good) < 3 or len({r.stiffness for r in good}) < 2:
        return None
    return paired_slope(
        np.log([r.stiffness for r in good]),
        np.log([r.k_eff[kind] for r in good]),
        [r.replica for r in good],
    )


def design_problem(runs: list[GaugeRun]) -> str | None:
    """Why the scan cannot separate the gauge stiffness from the rest, or ``None``.

    Two problems are checked: the moving mass changed with the stiffness (so any change of
    k_eff is the stiffness's or the mass's), and the releases last fewer than
    :data:`~experiments.report.verdicts.MIN_EVENT_SAMPLES` samples on average (so the rate
    peak is bounded by size / dt, the sampling's, not the medium's).
    """
    parts = []
    masses = {r.moving_mass for r in runs if np.isfinite(r.moving_mass)}
    if len(masses) > 1:
        parts.append(
            f"confounded: the moving mass changed with the stiffness "
            f"({1e3 * min(masses):g}–{1e3 * max(masses):g} g), so a change of k_eff is the "
            "stiffness's or the mass's"
        )
    d = [r.release_samples for r in runs if np.isfinite(r.release_samples)]
    if d and np.median(d) < MIN_EVENT_SAMPLES:
        parts.append(
            f"releases last {release_range(runs)} samples (< {MIN_EVENT_SAMPLES}), so the rate "
            "peak is bounded by the sampling"
        )
    return "; ".join(parts) or None
