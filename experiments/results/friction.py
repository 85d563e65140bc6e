"""The plate friction mu_b fitted to the paper's mean drag at its reference point.

Geng & Behringer do not give the friction between the disks and the plate, and in the DEM it
sets the force scale: every disk is held by its plate friction, and a chain can carry what
the disks behind it can push.  :func:`fit_plate_friction` takes a paired scan (the same
packings at every mu_b) and finds, packing by packing, the mu_b at which that packing gives
the target force, interpolating ``ln <F>`` linearly in ``ln mu_b`` between the two scanned
values that bracket it (``<F>`` need not be one power law over the whole scan); the packings
are the independent units, so the estimate is the mean of their mu_b and its interval is
Student's t over them.  :func:`section` is the page's part on it: the scan, the fit, its figure
and the fit redone on the leading window of the runs (:func:`run_length_text`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

from analysis.errors import require
from analysis.series import GF
from analysis.stats import mean_sem
from dem_cell.scene import load_scene
from experiments.comparison.paper import PAPER
from experiments.comparison.run_points import RunPoint
from experiments.sweeps.grid import MU

from .section import (
    Section,
    by_value,
    figure,
    finished,
    md_table,
    progress,
    replica_means,
    run_thirds,
)

#: The shipped paper cell, whose plate friction the fit sets.
PAPER_SCENE = Path(__file__).parents[2] / "scenes" / "paper.toml"
#: Drive analysed by the first mu_b scan (17.5 cm runs, the 3.5 cm transient dropped) [m]: the
#: page refits mu_b on this leading window of the long runs, to show what a short scan misses.
SHORT_WINDOW_M = 0.14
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


def section(points: list[RunPoint]) -> Section:
    """Return the section on mu_b, fitted to the paper's <F> at its reference point."""
    title = "The one unknown: the plate friction mu_b"
    done = finished(points, "friction")
    if len({p.scene.friction.substrate for p in done}) < 2:
        return Section(title, f"Not measured yet ({progress(points, 'friction')}).")
    mu = np.array([p.scene.friction.substrate for p in done])
    force = np.array([p.summary["mean"] for p in done])
    seeds = np.array([p.record.get("seed", p.scene.run.seed) for p in done])
    fit = fit_plate_friction(mu, force, seeds, PAPER_REFERENCE_GF * GF)
    rows = []
    for value, group in by_value(done, MU).items():
        m, e = mean_sem([p.summary["mean"] / GF for p in group])
        w, we = mean_sem([p.summary["std"] / p.summary["mean"] for p in group])
        rows.append([f"{value:g}", str(len(group)), f"{m:.2f} ± {e:.2f}", f"{w:.2f} ± {we:.2f}"])
    lo, hi = fit.ci
    shipped = load_scene(PAPER_SCENE).friction.substrate
    short = run_length_text(done, mu, seeds)
    body = "\n\n".join(
        [
            f"The paper does not give the friction between disks and plate, and in the DEM it sets "
            f"the force scale.  Paired scan at the reference point (gamma = 0.754, a = 1.25 cm, "
            f"10 mHz; the same {fit.n_packings} packings at every mu_b), "
            f"{progress(points, 'friction')}:",
            md_table(["mu_b", "runs", "<F> [gf]", "std(F)/<F>"], rows),
            f"**mu_b = {fit.mu_b:.3f}, 95 % interval [{lo:.3f}, {hi:.3f}]** (Student's t over the "
            f"{fit.n_packings} packings, each interpolated where its <F> crosses the paper's "
            f"{PAPER_REFERENCE_GF:.1f} gf, Eq. 3 at omega = 5e-4 Hz)"
            + (" -- an extrapolation beyond the scan." if fit.extrapolated else ".")
            + f"  Per packing: {', '.join(f'{v:.3f}' for v in fit.per_packing)}.  Sensitivity "
            f"d ln<F>/d ln mu_b = {fit.exponent:.2f} ± {fit.exponent_err:.2f} over the scan.  "
            f"`scenes/paper.toml` ships mu_b = {shipped:g}; the rate study (docs/rate.md) ran at "
            "mu_b = 0.3.",
            *([short] if short else []),
        ]
    )
    fig, ax = figure()
    ax = ax[0, 0]
    ax.plot(mu, force / GF, "o", color="0.7", ms=4, label="one packing")
    x, m, e = replica_means(done, MU)
    ax.errorbar(x, m / GF, e / GF, fmt="o-", color="C0", capsize=3, label="mean ± se")
    ax.axhline(PAPER_REFERENCE_GF, color="C3", ls="--", label="paper, Eq. 3")
    ax.axvspan(lo, hi, color="C2", alpha=0.2, label=f"fitted mu_b, 95 % [{lo:.2f}, {hi:.2f}]")
    ax.set(
        xlabel="plate friction mu_b [-]",
        ylabel="<F> [gf]",
        title="<F> at the reference point against mu_b",
    )
    fig.legend(loc="outside lower center", ncols=2, fontsize=8)
    return Section(title, body, (("friction", fig),))


def run_length_text(done: list[RunPoint], mu: np.ndarray, seeds: np.ndarray) -> str | None:
    """Return the fit redone on each run's first :data:`SHORT_WINDOW_M` of drive, as prose.

    None when a run file is missing or the runs are not longer than twice the window.
    """
    if not all(p.path.is_file() for p in done):
        return None
    lengths = [p.series().duration * (p.series().speed or np.nan) for p in done]
    if not np.all(np.asarray(lengths) > 2 * SHORT_WINDOW_M):
        return None
    full = np.array([p.summary["mean"] for p in done])
    # per run: the leading window and the three thirds, relative to the run's whole mean; the
    # runs of one packing at several mu_b are not independent, so packings are the units
    rel = np.array([[_lead_mean(p) / f, *run_thirds(p)] for p, f in zip(done, full, strict=True)])
    lead = rel[:, 0] * full
    units = np.array([rel[seeds == s].mean(axis=0) for s in np.unique(seeds)])
    (ratio, ratio_e), *thirds = map(mean_sem, units.T)
    late, late_e = mean_sem(units[:, 3] - units[:, 2])
    trend = (
        "it levels off"
        if abs(late) <= 2 * late_e
        else "it is still changing in the last third"
        if np.isfinite(late_e)
        else "(one packing: no error)"
    )
    refit = fit_plate_friction(mu, lead, seeds, PAPER_REFERENCE_GF * GF)
    return (
        f"**Run length.** Over the first {100 * SHORT_WINDOW_M:.0f} cm after the transient "
        f"(all a 17.5 cm run analyses) <F> is {ratio:.3f} ± {ratio_e:.3f} of its mean "
        f"over the whole {100 * min(lengths):.0f} cm (mean ± se over the {len(units)} "
        "packings, each averaged over its mu_b): "
        + (
            "the drag still grows after the first scan's window, and "
            if ratio + 2 * ratio_e < 1
            else ""
        )
        + f"{trend} (the three thirds of the run: "
        + ", ".join(f"{m:.3f} ± {e:.3f}" for m, e in thirds)
        + f" of the whole; last minus middle {late:+.3f} ± {late_e:.3f}; criterion: "
        "levels off if within 2 se of zero).  Fitted on that window, the same runs give "
        f"mu_b = {refit.mu_b:.3f} [{refit.ci[0]:.3f}, {refit.ci[1]:.3f}]; the first scan "
        "(17.5 cm runs at 0.3 .. 0.6) gave 0.386 [0.296, 0.476], the 0.39 the superseded "
        "pilot sweeps (packing, tracer, gauge) ran at; the sweeps this page reads run at "
        "the shipped value (the section on the plate friction behind each sweep)."
    )


def _lead_mean(p: RunPoint) -> float:
    s = p.series()
    n = int(round(SHORT_WINDOW_M / (s.speed * s.dt)))
    return float(np.mean(s.force[:n]))
