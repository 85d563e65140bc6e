"""The plate friction mu_b fitted to the paper's mean drag at its reference point.

Geng & Behringer do not give the friction between the disks and the plate, and in the DEM it
sets the force scale: every disk is held by its plate friction, and a chain can carry what
the disks behind it can push.  :func:`fit_plate_friction` takes a paired scan (the same
packings at every mu_b) and finds, packing by packing, the mu_b at which that packing gives
the target force, interpolating ``ln <F>`` linearly in ``ln mu_b`` between the two scanned
values that bracket it (``<F>`` need not be one power law over the whole scan); the packings
are the independent units, so the estimate is the mean of their mu_b and its interval is
Student's t over them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from analysis.errors import require
from analysis.stats import mean_sem
from experiments.comparison.paper import PAPER

#: The normalisation of the paper's Eq. 3 (f1 for its a = 1.25 cm tracer) [-].
EQ3_NORM = 14.51


def paper_eq3_gf(gamma: ArrayLike, omega: float = PAPER["omega0"]) -> np.ndarray:
    """Return the paper's Eq. 3, ``f2(omega) f3(r) / 14.51``, for gamma >= gamma_c [gf].

    ``r = (gamma - gamma_c) / gamma_c`` is clipped at 0, so below gamma_c this is F_c.
    """
    (c0, c1), (b0, b1, beta) = PAPER["f2"], PAPER["f3"]
    r = np.clip((np.asarray(gamma, float) - PAPER["gamma_c"]) / PAPER["gamma_c"], 0, None)
    return (c0 + c1 * np.log10(omega)) * (b0 + b1 * r**beta) / EQ3_NORM


#: The paper's Eq. 3 at its reference point gamma = 0.754, omega = 5e-4 Hz (a = 1.25 cm) [gf].
PAPER_REFERENCE_GF = float(paper_eq3_gf(0.754))


@dataclass(frozen=True)
class FrictionFit:
    """The plate friction at which the DEM gives the target mean force.

    Attributes
    ----------
    mu_b : float
        Mean over packings of the mu_b that gives ``target`` [-].
    ci : tuple of float
        Its 95 % interval (Student's t over ``n_packings`` - 1 degrees of freedom) [-].
    per_packing : tuple of float
        Each packing's mu_b [-].
    exponent, exponent_err : float
        Mean and standard error over packings of p in ``<F> ~ mu_b^p`` fitted over the whole
        scan: the sensitivity ``d ln <F> / d ln mu_b`` [-].
    target : float
        The force matched [N].
    mu_range : tuple of float
        The mu_b scanned; a fit outside it is an extrapolation [-].
    extrapolated : bool
        Whether ``mu_b`` lies outside ``mu_range``.
    """

    mu_b: float
    ci: tuple[float, float]
    per_packing: tuple[float, ...]
    exponent: float
    exponent_err: float
    target: float
    mu_range: tuple[float, float]
    extrapolated: bool

    @property
    def n_packings(self) -> int:
        """Number of packings (independent units) [-]."""
        return len(self.per_packing)


def fit_plate_friction(
    mu: ArrayLike, force: ArrayLike, packing: ArrayLike, target: float
) -> FrictionFit:
    """Fit mu_b so that the mean drag equals ``target``, packing by packing.

    Parameters
    ----------
    mu : (n,) array_like
        Plate friction coefficient of each run [-], > 0.
    force : (n,) array_like
        Mean gauge force of each run [N], > 0.
    packing : (n,) array_like
        Label of each run's packing (its seed); at least 2 packings, each run at >= 2 mu_b.
        A packing run twice at one mu_b has its forces averaged there.
    target : float
        Force to match [N], > 0.

    Returns
    -------
    FrictionFit

    Examples
    --------
    >>> mu = np.repeat([0.3, 0.5], 3)
    >>> f = 0.1 * np.tile([0.9, 1.0, 1.1], 2) * (mu / 0.3)
    >>> fit = fit_plate_friction(mu, f, np.tile([1, 2, 3], 2), 0.15)
    >>> round(fit.mu_b, 3), round(fit.exponent, 6)
    (0.453, 1.0)
    """
    mu, force, packing = (np.asarray(x) for x in (mu, force, packing))
    require(
        mu.shape == force.shape == packing.shape and mu.ndim == 1,
        "mu, force and packing must be 1-d arrays of one length",
    )
    require(np.all(np.isfinite(mu)) and np.all(mu > 0), "mu must be finite and > 0")
    require(
        np.all(np.isfinite(force)) and np.all(force > 0),
        "force must be finite and > 0 [N] (a power law in mu_b is fitted)",
    )
    require(np.isfinite(target) and target > 0, f"target = {target!r} must be > 0 [N]")
    labels = np.unique(packing)
    require(labels.size >= 2, "at least 2 packings are needed for an interval")
    crossings, exponents = [], []
    for label in labels:
        sel = packing == label
        require(np.unique(mu[sel]).size >= 2, f"packing {label!r} has runs at fewer than 2 mu_b")
        x, y = np.log(mu[sel]), np.log(force[sel])
        exponents.append(np.polyfit(x, y, 1)[0])
        crossings.append(_crossing(x, y, np.log(target)))
    n = len(crossings)
    mean = float(np.mean(crossings))
    half = stats.t.ppf(0.975, n - 1) * float(np.std(crossings, ddof=1)) / np.sqrt(n)
    lo, hi = float(mu.min()), float(mu.max())
    return FrictionFit(
        mu_b=mean,
        ci=(float(mean - half), float(mean + half)),
        per_packing=tuple(crossings),
        exponent=float(np.mean(exponents)),
        exponent_err=mean_sem(exponents)[1],
        target=float(target),
        mu_range=(lo, hi),
        extrapolated=not lo <= mean <= hi,
    )


def _crossing(x: np.ndarray, y: np.ndarray, target: float) -> float:
    """``exp(x)`` where the piecewise-linear ``y(x)`` first reaches ``target``.

    Between the two bracketing scan values; outside the scan, the nearest two extrapolate.
    """
    xs = np.unique(x)
    ys = np.array([y[x == v].mean() for v in xs])
    above = np.nonzero(ys >= target)[0]
    i = int(np.clip(above[0] if above.size else xs.size - 1, 1, xs.size - 1))
    slope = (ys[i] - ys[i - 1]) / (xs[i] - xs[i - 1])
    require(
        slope > 0,
        "<F> does not grow with mu_b where it crosses the target: no unique mu_b matches it",
    )
    return float(np.exp(xs[i - 1] + (target - ys[i - 1]) / slope))
