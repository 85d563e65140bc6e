"""The onset of spanning: where strong force chains first link the tracer to a ring.

A microscopic candidate for gamma_c, set beside the onset of <F>(gamma) (:mod:`analysis.onset`):
in each contact snapshot of a run, either a chain of strong contacts links the tracer to a
ring or it does not (``dem_cell.load_paths``).  Per run that is k spanning snapshots of n.  The
spanning probability is fitted as a logistic in gamma,

    P(gamma) = 1 / (1 + exp(-(gamma - gamma_p) / w)),

by the binomial likelihood over the runs, and gamma_p -- where half the snapshots span -- is
the onset.  Snapshots of one run are not independent draws (a chain can outlive the 5 s
between snapshots) and runs of one packing share its structure, so the likelihood is
quasi-binomial: the deviance is divided by the Pearson dispersion of the run counts (at
least 1), the profile of gamma_p is referred to F(1, runs - 2), and a bootstrap over the seeds
(the packings shared across gamma) is the cross-check, as for gamma_c.  Where the profile
reaches the edge of the gamma simulated, the onset is a one-sided bound, never a point there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize, special, stats

from .errors import require
from .laws import Interval
from .onset import MIN_BOOT_BLOCKS


@dataclass(frozen=True)
class SpanOnset:
    """The spanning probability's logistic in gamma and where it crosses one half.

    Attributes
    ----------
    gamma_p : Interval
        Packing fraction at which half the snapshots span, with its 95 % profile set (open,
        with a one-sided bound, where the set reaches the edge of the gamma simulated) [-].
    centre : float
        The fit's gamma_p, also where it lies beyond the data (then it is no estimate, only
        what draws the fitted curve) [-].
    width : float
        Logistic width w of the fit [-] (NaN when there is no crossing to fit).
    dispersion : float
        Pearson dispersion of the run counts about the fit, >= 1 [-].
    runs : int
        Runs fitted.
    seeds : int
        Distinct seeds (blocks).
    boot : (b,) ndarray
        gamma_p refitted on seeds resampled with replacement (empty without a bootstrap) [-].
    """

    gamma_p: Interval
    centre: float
    width: float
    dispersion: float
    runs: int
    seeds: int
    boot: np.ndarray = field(repr=False)

    def boot_interval(self) -> tuple[float, float]:
        """2.5 and 97.5 percentiles of the seed bootstrap (NaN without one) [-]."""
        if self.boot.size == 0:
            return (np.nan, np.nan)
        lo, hi = np.percentile(self.boot, [2.5, 97.5])
        return (float(lo), float(hi))


def _nll(gamma, k, n, gp, log_w) -> float:
    z = (gamma - gp) / np.exp(log_w)
    # log P and log (1 - P) without overflow at large |z|
    return float(-(k * -np.logaddexp(0.0, -z) + (n - k) * -np.logaddexp(0.0, z)).sum())


def _fit_width(gamma, k, n, gp, span) -> tuple[float, float]:
    """Return the best log-width at fixed gamma_p, and its negative log-likelihood."""
    lo, hi = np.log(span * 1e-3), np.log(span * 10.0)
    r = optimize.minimize_scalar(
        lambda lw: _nll(gamma, k, n, gp, lw), bounds=(lo, hi), method="bounded"
    )
    return float(r.x), float(r.fun)


def _fit(gamma, k, n, grid) -> tuple[float, float, float]:
    """Return the global fit: gamma_p, log w, nll (a grid start, then both free)."""
    span = float(np.ptp(gamma))
    nll = [_fit_width(gamma, k, n, g, span) for g in grid]
    i = int(np.argmin([v for _, v in nll]))
    r = optimize.minimize(
        lambda p: _nll(gamma, k, n, p[0], p[1]), [grid[i], nll[i][0]], method="Nelder-Mead"
    )
    if r.fun <= nll[i][1]:
        return float(r.x[0]), float(r.x[1]), float(r.fun)
    return float(grid[i]), nll[i][0], nll[i][1]


def span_onset(
    gamma: ArrayLike,
    seed: ArrayLike,
    spanning: ArrayLike,
    snapshots: ArrayLike,
    *,
    points: int = 41,
    n_boot: int = 0,
    rng_seed: int = 0,
) -> SpanOnset:
    """Fit the spanning probability's logistic in gamma; gamma_p with its profile interval.

    Parameters
    ----------
    gamma : (r,) array_like
        Packing fraction of each run [-].
    seed : (r,) array_like
        Packing (seed) label of each run: the blocks of the bootstrap.
    spanning : (r,) array_like of int
        Snapshots of each run in which strong chains link the tracer to a ring [-].
    snapshots : (r,) array_like of int
        Snapshots of each run analysed, >= 1 [-].
    points : int
        gamma_p values profiled across the range of gamma (>= 9).
    n_boot : int
        Seed-bootstrap resamples: 0 (none) or >= 40.
    rng_seed : int
        Seed of the bootstrap.

    Returns
    -------
    SpanOnset
    """
    g = np.asarray(gamma, dtype=float)
    k = np.asarray(spanning, dtype=float)
    n = np.asarray(snapshots, dtype=float)
    s = np.asarray(seed).astype(str)
    require(
        g.ndim == 1 and g.size == k.size == n.size == s.size,
        "gamma, seed, spanning, snapshots: one value per run, equal lengths",
    )
    require(
        np.all(n >= 1) and np.all((k >= 0) & (k <= n)),
        "snapshots >= 1 and 0 <= spanning <= snapshots for every run",
    )
    require(
        np.unique(g).size >= 4,
        f"{np.unique(g).size} distinct gamma: need >= 4 for a logistic with its interval",
    )
    require(points >= 9, f"points = {points} must be >= 9")
    require(n_boot == 0 or n_boot >= 40, f"n_boot = {n_boot}: 0 (none) or >= 40")
    edge = (float(g.min()), float(g.max()))
    grid = np.linspace(*edge, points)
    gp, log_w, nll_min = _fit(g, k, n, grid)
    p = special.expit((g - gp) / np.exp(log_w))
    dof = max(g.size - 2, 1)
    pearson = float((((k - n * p) ** 2) / np.maximum(n * p * (1 - p), 1e-12)).sum())
    phi = max(pearson / dof, 1.0)
    span = float(np.ptp(g))
    dev = np.array([2.0 * (_fit_width(g, k, n, v, span)[1] - nll_min) / phi for v in grid])
    dev = np.maximum(dev, 0.0)
    q2, q1 = float(stats.f.ppf(0.95, 1, dof)), float(stats.f.ppf(0.90, 1, dof))
    open_lo = bool(dev[0] <= q2 or gp < edge[0])
    open_hi = bool(dev[-1] <= q2 or gp > edge[1])

    def crossing(level: float, side: str) -> float:
        ok = np.flatnonzero(dev <= level)
        if ok.size == 0:
            return np.nan
        i = int(ok[0]) if side == "lo" else int(ok[-1])
        j = i - 1 if side == "lo" else i + 1
        if j < 0 or j >= grid.size:
            return float(grid[i])
        a, b = float(grid[j]), float(grid[i])  # a outside, b inside
        for _ in range(10):  # the profile is curved: bisect it, do not interpolate it
            mid = 0.5 * (a + b)
            if 2.0 * (_fit_width(g, k, n, mid, span)[1] - nll_min) / phi <= level:
                b = mid
            else:
                a = mid
        return 0.5 * (a + b)

    lo = edge[0] if open_lo else crossing(q2, "lo")
    hi = edge[1] if open_hi else crossing(q2, "hi")
    bound = np.nan
    if open_lo and not open_hi:
        bound = crossing(q1, "hi")
        if not np.isfinite(bound):
            hi = bound = edge[0]
    elif open_hi and not open_lo:
        bound = crossing(q1, "lo")
        if not np.isfinite(bound):
            lo = bound = edge[1]
    est = gp if not (open_lo or open_hi) else np.nan
    interval = Interval(
        "gamma_p", est, float(lo), float(hi), open_lo, open_hi, float(bound), edge, grid, dev
    )
    blocks = np.unique(s)
    boot = np.empty(0)
    if n_boot and blocks.size >= MIN_BOOT_BLOCKS:
        rng = np.random.default_rng(rng_seed)
        members = [np.flatnonzero(s == b) for b in blocks]
        out = []
        for _ in range(n_boot):
            idx = np.concatenate([members[j] for j in rng.integers(0, blocks.size, blocks.size)])
            if np.unique(g[idx]).size >= 4:
                # a coarse grid start: the global fit's refinement does the rest
                out.append(_fit(g[idx], k[idx], n[idx], grid[::4])[0])
        boot = np.array(out)
    width = float(np.exp(log_w)) if not (open_lo and open_hi) else np.nan
    return SpanOnset(interval, float(gp), width, phi, int(g.size), int(blocks.size), boot)
