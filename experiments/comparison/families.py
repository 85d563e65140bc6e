"""Families of report points and the paper's laws fitted to them.

:class:`ReportData` holds the finished points of the sweeps
(:mod:`experiments.comparison.run_points`) and groups them into *families* (:class:`Family`)
that vary along one control parameter with everything else fixed (the drive rate omega, the
packing fraction gamma, the tracer diameter a), and fits the paper's laws to them: gamma_c and
beta, <F^2> against r, <F> against ln omega and against a, the tail shapes and the product form
(:mod:`experiments.comparison.product`).
Replicas (and equal parameter sets from different directories) are averaged; the error of an
average is the standard error over replicas, or for a single run the batch-means error of the
series (10 contiguous blocks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from analysis import critical, fits
from analysis.errors import InputError
from analysis.inference import Slope, paired_slope, slope_over_groups
from analysis.stats import mean_sem
from analysis.tails import TailShape, tail_shape
from experiments.sweeps.grid import GAMMA, RATE, SIZE
from experiments.sweeps.layout import Status

from .paper import PAPER
from .product import ProductFit, fit_product
from .run_points import RunPoint, unique_runs

#: Scene keys that do not change the physics of a point and so do not split families.
NEUTRAL = ("run.", "output.snapshot_interval_s", "output.checkpoint_interval_s")
LABELS = {RATE: ("f", "Hz"), GAMMA: ("γ", ""), SIZE: ("a", "cm")}


@dataclass
class Family:
    """Finished points that differ only along ``axis`` (and in seed / run length)."""

    axis: str
    members: dict[float, list[RunPoint]]

    @property
    def values(self) -> np.ndarray:
        """Distinct axis values, ascending (scene-file units)."""
        return np.array(sorted(self.members))

    @property
    def points(self) -> list[RunPoint]:
        """One representative point per axis value (the first replica)."""
        return [self.members[v][0] for v in sorted(self.members)]

    def fixed(self, key: str) -> Any:
        """Value of another key, shared by the whole family."""
        return next(iter(self.members.values()))[0].axis(key)

    def label(self, *keys: str) -> str:
        """E.g. ``a = 0.744 cm, γ = 0.754`` for the given keys."""
        return ", ".join(_fmt(k, self.fixed(k)) for k in keys if k != self.axis)

    def stat(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Replica-averaged ``mean`` / ``std`` / ``mean_square`` per value, with errors [SI]."""
        out = [_combine([p.stat(name) for p in self.members[v]]) for v in sorted(self.members)]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])

    def summary(self, getter) -> tuple[np.ndarray, np.ndarray]:
        """Replica-averaged summary quantity ``getter(point)`` per value, with its error."""
        out = []
        for v in sorted(self.members):
            x = np.array([getter(p) for p in self.members[v]], dtype=float)
            out.append(mean_sem(x[np.isfinite(x)]))
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])


@dataclass(frozen=True)
class Onset:
    """gamma_c and beta decided elsewhere, with the packings as blocks, for r = (γ − γ_c)/γ_c.

    The results page decides the onset over every run of its packing sweeps
    (:mod:`experiments.results.onset`); the claims that need r take it from there instead of
    the replica-mean fit :attr:`ReportData.gamma_fit`, which it supersedes.

    Attributes
    ----------
    gamma_c : float
        Estimate of gamma_c [-]; NaN when no onset is decided.
    beta : float
        Estimate of beta [-].
    beta_ci : tuple of float
        95 % interval of beta [-] (NaN ends when open or not measured).
    problem : str
        Why r or beta cannot be used (empty when they can).
    source : str
        Where the onset is decided, as the page names it.
    """

    gamma_c: float
    beta: float
    beta_ci: tuple[float, float]
    problem: str
    source: str


class ReportData:
    """The finished points of the sweeps, their families and the fits the report shows.

    ``onset``, when given, is the onset decided with the packings as blocks
    (:class:`Onset`): :attr:`gamma_fit` is then not fitted (it would print a superseded
    gamma_c) and r is taken from it.
    """

    def __init__(self, points: list[RunPoint], onset: Onset | None = None):
        self.onset = onset
        self.all = points
        self.ok = unique_runs([p for p in points if p.status == Status.OK])
        if not self.ok:
            raise InputError(
                "no finished point in the sweep directories (run 'dragcell sweep' "
                "first, or look at summary.csv for the errors)"
            )

    def families(self, axis: str, min_values: int = 2) -> list[Family]:
        """Families along ``axis`` with at least ``min_values`` distinct values, largest first."""
        groups: dict[tuple, dict[float, list[RunPoint]]] = {}
        for p in self.ok:
            groups.setdefault(_key(p, axis), {}).setdefault(p.axis(axis), []).append(p)
        fams = [Family(axis, m) for m in groups.values() if len(m) >= min_values]
        return sorted(
            fams,
            key=lambda f: (
                -len(f.members),
                -sum(map(len, f.members.values())),
                str(f.label(RATE, GAMMA, SIZE)),
            ),
        )

    def family(self, axis: str, min_values: int = 2) -> Family | None:
        """Return the largest family along ``axis`` (``None`` if there is none)."""
        fams = self.families(axis, min_values)
        return fams[0] if fams else None

    @cached_property
    def gamma_fit(self) -> critical.GammaCFit | None:
        """The paper's linear + power-law fit of <F>(gamma) on the largest gamma family.

        Weighted by the batch-means errors of the runs' mean forces.  ``None`` when an
        :class:`Onset` was given: it supersedes this fit.
        """
        fam = self.family(GAMMA, 6)
        if fam is None or self.onset is not None:
            return None
        pts = [p for v in fam.values for p in fam.members[v]]
        g = np.array([p.axis(GAMMA) for p in pts])
        f, err = np.array([p.stat("mean") for p in pts]).T
        sigma = err if np.all(np.isfinite(err) & (err > 0)) else None
        try:
            return critical.gamma_c_fit(g, f, sigma=sigma, n_boot=200)
        except InputError:
            return None

    @property
    def gamma_c(self) -> float:
        """gamma_c of the given :class:`Onset`, else of the DEM fit, else the paper's."""
        if self.onset is not None:
            return self.onset.gamma_c
        return self.gamma_fit.gamma_c if self.gamma_fit else PAPER["gamma_c"]

    @property
    def gamma_known(self) -> bool:
        """Whether r can be formed: an :class:`Onset` without a problem, or a DEM fit."""
        if self.onset is not None:
            return not self.onset.problem and bool(np.isfinite(self.onset.gamma_c))
        return self.gamma_fit is not None

    @cached_property
    def mean_square_law(self) -> fits.PowerLaw | None:
        """Power law of <F^2> against r above gamma_c (paper Fig. 20), through replica means."""
        fam = self.family(GAMMA, 6)
        if fam is None or not self.gamma_known:
            return None
        ms, _ = fam.stat("mean_square")
        r = critical.reduced_packing(fam.values, self.gamma_c)
        keep = r > 0
        if keep.sum() < 3:
            return None
        return fits.power_law_fit(r[keep], ms[keep])

    @cached_property
    def mean_square_slope(self) -> Slope | None:
        """Exponent of <F^2> ~ r^x with the packings (seeds) as blocks, runs above gamma_c.

        ln <F^2> of every run of the largest gamma family against ln r, one intercept per seed
        (:func:`analysis.inference.paired_slope`): the seeds are shared across gamma, so the
        replica means are not independent.  ``None`` without r or with < 3 gamma above gamma_c.
        """
        fam = self.family(GAMMA, 6)
        if fam is None or not self.gamma_known:
            return None
        runs = [p for v in fam.values if v > self.gamma_c for p in fam.members[v]]
        if len({p.axis(GAMMA) for p in runs}) < 3:
            return None
        g = np.array([p.axis(GAMMA) for p in runs])
        ms = np.array([p.stat("mean_square")[0] for p in runs])
        try:
            return paired_slope(
                np.log(critical.reduced_packing(g, self.gamma_c)),
                np.log(ms),
                [p.scene.run.seed for p in runs],
            )
        except InputError:
            return None

    @cached_property
    def rate_slopes(self) -> list[tuple[Family, float, float]]:
        """Per rate family (>= 3 rates): d<F>/<F> per decade of omega and its error."""
        out = []
        for fam in self.families(RATE, 3):
            mean, err = fam.stat("mean")
            sigma = err if np.all(np.isfinite(err) & (err > 0)) else None
            lf = fits.log_fit(fam.values, mean, sigma)
            scale = math.log(10) / float(np.mean(mean))
            out.append((fam, lf.b * scale, lf.b_err * scale))
        return out

    @cached_property
    def size_exponents(self) -> list[tuple[Family, fits.PowerLaw, Slope]]:
        """Per tracer-size family (>= 3 sizes): <F> ~ a^p with the packings as blocks.

        The slope of ln <F> against ln a in each packing (its seed), averaged over the
        packings and judged on their scatter (:func:`analysis.inference.slope_over_groups`):
        a sweep that puts the same packings at every a shares a packing's level among its
        runs, which a fit through the replica means would count as noise.  With one packing
        the slope is that packing's regression, its interval from its own residuals.  The power
        law's prefactor is the packings' mean level (for drawing); the Slope carries the
        exponent's interval on its own degrees of freedom (NaN when no run is left to
        judge it by).
        """
        out = []
        for fam in self.families(SIZE, 3):
            runs = [(v, p) for v in fam.values for p in fam.members[v]]
            mean = np.array([p.stat("mean")[0] for _, p in runs])
            if not np.all(mean > 0):
                continue
            x, y = np.log([v for v, _ in runs]), np.log(mean)
            seeds = [p.scene.run.seed for _, p in runs]
            # one packing: its own regression, an interval for that packing only; several:
            # packing by packing, so a response that differs between packings is not noise
            s = (
                slope_over_groups(x, y, seeds)[0]
                if len(set(seeds)) > 1
                else paired_slope(x, y, seeds)
            )
            level = math.exp(float(np.mean(y - s.slope * x)))
            out.append((fam, fits.PowerLaw(level, s.slope, math.nan, s.err, fam.values[0]), s))
        return out

    @cached_property
    def force_tails(self) -> list[TailShape]:
        """Excess-CV tail shape of F/<F> above 1 for every finished point."""
        out = []
        for p in self.ok:
            s = p.series()
            mean = float(s.force.mean())
            tc = p.summary.get("correlation_time")
            block = max(1, int(round(tc / s.dt))) if tc else 1
            if mean > 0:
                out.append(tail_shape(s.force / mean, threshold=1.0, block=block))
        return out

    def event_tail(self, quantity: str) -> TailShape:
        """Excess-CV tail of avalanche ``size`` or ``duration`` over its mean, pooled."""
        pooled = [
            getattr(av, quantity) / getattr(av, quantity).mean()
            for av in (p.releases() for p in self.ok)
            if av.count >= 2
        ]
        if not pooled:
            return TailShape(1.0, 0, math.nan, math.nan, math.nan)
        return tail_shape(np.concatenate(pooled), threshold=1.0)

    @cached_property
    def product_fit(self) -> ProductFit | None:
        """The paper's product form, fitted to every finished point above gamma_c."""
        return fit_product(self.ok, self.gamma_c, self.gamma_known)


def _key(p: RunPoint, axis: str) -> tuple:
    items = []
    for section, keys in sorted(p.table.items()):
        for name, value in sorted(keys.items()):
            dotted = f"{section}.{name}"
            if dotted == axis or any(dotted.startswith(n) for n in NEUTRAL):
                continue
            items.append((dotted, tuple(value) if isinstance(value, list) else value))
    return tuple(items)


def _combine(stats: list[tuple[float, float]]) -> tuple[float, float]:
    values = np.array([s[0] for s in stats])
    if values.size > 1:
        return mean_sem(values)
    return float(values[0]), float(stats[0][1])


def _fmt(key: str, value: Any) -> str:
    sym, unit = LABELS.get(key, (key, ""))
    return (
        f"{sym} = {value:g}{' ' + unit if unit else ''}"
        if isinstance(value, int | float)
        else f"{sym} = {value}"
    )
