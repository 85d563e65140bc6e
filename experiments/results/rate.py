"""The DEM's rate dependence of the mean drag, against the paper's logarithmic law.

Geng & Behringer find <F> growing slowly, as a logarithm, with the rotation rate (their
Fig. 3b, and f2 = 22.802 + 2.588 log10(omega) of the product form, Eq. 3): a relative growth
of :data:`~experiments.comparison.paper.PAPER_RATE_PER_DECADE` = 0.18 <F> per decade at
omega_0 = 5e-4 Hz.  They trace it to slow relaxation (ageing) of the force network.  Rigid
Coulomb disks have no such relaxation, so in quasi-static flow the DEM's <F> is expected not
to grow at all; this section measures by how much it can grow.

The data are the rate study's run files (``dragcell rate-study``, ``docs/rate.md``): one
point per rate and seed, ``points/f<rate>mHz_seed<k>.h5``, the same packings (seeds) at every
rate.  The mean force of each run is read from its file after the study's start-up transient, so no
column name of a table can change the answer; its rate, seed and plate friction are read from
the scene the file stores, not from its name.  The growth is taken packing by packing
(:func:`growth_per_decade`), since the packing-to-packing spread of <F> (~19 %) is far
larger than any rate effect looked for.  :func:`read_rate_means` reads the runs,
:func:`paper_growth` is the paper's growth (Eq. 3) at a reference rate, and :func:`section`
judges the one against the other and builds the tables, prose, row and the ``rate_law`` figure
(each packing's <F> against the rate behind the means, the quasi-static range, the paper's f2
scaled to the DEM at its slowest rate and the DEM's paired growth per decade).
"""

from __future__ import annotations

import csv
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.ticker import NullLocator
from scipy import stats
from scipy.stats import t as student_t

from analysis import avalanches
from analysis.errors import InputError, require
from analysis.inference import Slope, paired_slope
from analysis.readers import read_series
from analysis.series import GF
from analysis.stats import mean_sem
from dem_cell.scene import load_scene, scene_from_table
from experiments.comparison.paper import PAPER, PAPER_RATE_PER_DECADE
from experiments.comparison.verdicts import MIN_EVENT_SAMPLES, Row, Verdict

from .friction import PAPER_SCENE
from .section import Section, figure, md_table, note_on

#: Top of the quasi-static range shipped by the rate study [Hz] (docs/rate.md: 10 mHz by
#: judgement; the strict rule ends at 2.5 mHz, :data:`STRICT_TOP_HZ`).
QUASI_STATIC_TOP_HZ = 1e-2
#: Top of the range by the rate study's strict rule [Hz].
STRICT_TOP_HZ = 2.5e-3
#: Start-up transient of the rate study [m] (``experiments.studies.rate.TRANSIENT_CM``; not
#: imported, so that reading the results needs none of the study's code; the tests check they
#: agree).
TRANSIENT_M = 0.02
#: A finished run of a rate family in the study's sweep directory,
#: ``points/f<rate in mHz>mHz_seed<k>.h5`` (the gauge check ``f2.5mHz_reference_gauge_seed<k>``,
#: a run being written, ``.h5.part``, and anything else do not match).  The name only picks
#: the runs; their rate and seed are read from the scene each run file stores.
RUN = re.compile(r"^f\d+(?:\.\d+)?mHz_seed\d+\.h5$")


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
        Plate friction of the runs, read from their scene [-] (``None`` if the runs differ).
    peak : (m, s) ndarray or None
        Peak of each run's release-rate distribution (:func:`analysis.avalanches.rate_peak`)
        after the transient [N/s]; NaN where missing or without releases.
    speeds : (m,) ndarray or None
        Drive speed at the tracer at each rate [m/s].
    release_samples : (m, s) ndarray or None
        Median release duration of each run in sampling intervals [-] (whether the sampling
        resolves the events the peak is taken over).
    """

    rates: np.ndarray
    seeds: tuple[int, ...]
    mean: np.ndarray
    mu_b: float | None
    peak: np.ndarray | None = None
    speeds: np.ndarray | None = None
    release_samples: np.ndarray | None = None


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


@dataclass(frozen=True)
class PeakLaw:
    """The peak release rate against the drive speed: the paper's k_eff (its Eq. 2).

    Attributes
    ----------
    exponent : Slope
        e of peak ~ v^e: slope of ln peak against ln v, one intercept per packing [-]; the
        paper's "increases roughly linearly" is e = 1.
    k_eff : Slope
        The paper's k_eff: least-squares slope of the peak against v, one intercept per
        packing [N/m].
    ratio : (m,) ndarray
        Mean over packings of peak / v at each rate (the one-speed k_eff) [N/m].
    rates : (m,) ndarray
        Rates fitted [Hz].
    packings : int
        Packings with a peak at every fitted rate [-].
    """

    exponent: Slope
    k_eff: Slope
    ratio: np.ndarray
    rates: np.ndarray
    packings: int


def peak_law(means: RateMeans, top_hz: float = QUASI_STATIC_TOP_HZ, level: float = 0.95) -> PeakLaw:
    """Fit the peak release rate against v over the rates up to ``top_hz``, packings as blocks.

    Examples
    --------
    >>> rates = np.array([1e-3, 3e-3, 1e-2])
    >>> v = 2 * np.pi * rates * 0.18
    >>> peak = np.outer(v, [40.0, 50.0])  # k_eff = 40 and 50 N/m on two packings
    >>> law = peak_law(RateMeans(rates, (1, 2), peak, 0.3, peak, v))
    >>> round(law.exponent.slope, 9), round(law.k_eff.slope, 6), law.packings
    (1.0, 45.0, 2)
    """
    require(
        means.peak is not None and means.speeds is not None,
        "the rate study's runs were read without their release-rate peaks",
    )
    inside = means.rates <= top_hz * (1 + 1e-9)
    peak, v = means.peak[inside], means.speeds[inside]
    full = np.all(np.isfinite(peak) & (peak > 0), axis=0)
    require(
        full.sum() >= 2 and inside.sum() >= 3,
        f"{int(full.sum())} packings with releases at all {int(inside.sum())} rates; the peak "
        "law needs >= 2 packings at >= 3 rates",
    )
    block = peak[:, full]
    group = np.repeat(np.arange(block.shape[1])[None, :], block.shape[0], axis=0).ravel()
    vv = np.repeat(v[:, None], block.shape[1], axis=1).ravel()
    return PeakLaw(
        paired_slope(np.log(vv), np.log(block.ravel()), group, level),
        paired_slope(vv, block.ravel(), group, level),
        (block / v[:, None]).mean(axis=1),
        means.rates[inside],
        int(full.sum()),
    )


def read_rate_means(rate_dir: Path, transient: float = TRANSIENT_M) -> RateMeans:
    """Read <F> of every finished run ``points/f<rate>mHz_seed<k>.h5`` under ``rate_dir``.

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
    peaks: dict[tuple[float, int], float] = {}
    lengths: dict[tuple[float, int], float] = {}
    speeds: dict[float, float] = {}
    mu = set()
    for path in sorted((Path(rate_dir) / "points").glob("f*mHz_seed*.h5")):
        if not RUN.match(path.name):
            continue
        s = read_series(path)
        require("scene" in s.parameters, f"{path}: stores no scene; not a run of a rate study")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the sampling note was the run's to give
            scene = scene_from_table(s.parameters["scene"], str(path))
        keep = s.time * s.speed > transient
        require(keep.sum() >= 16, f"{path}: fewer than 16 samples after {transient} m")
        key = scene.drive.frequency, scene.run.seed
        runs[key] = float(s.force[keep].mean())
        av = avalanches.find_avalanches(s.force[keep], s.dt)
        peaks[key] = avalanches.rate_peak(av) if av.count else math.nan
        # the median release: a few long ones carry the mean (the gauge section's rule)
        lengths[key] = float(np.median(av.duration)) / s.dt if av.count else math.nan
        speeds[scene.drive.frequency] = float(s.speed)
        mu.add(scene.friction.substrate)
    require(bool(runs), f"{rate_dir}: no rate family points/f<rate>mHz_seed<k>.h5")
    rates = np.array(sorted({r for r, _ in runs}))
    seeds = tuple(sorted({k for _, k in runs}))
    mean = np.array([[runs.get((r, k), math.nan) for k in seeds] for r in rates])
    peak = np.array([[peaks.get((r, k), math.nan) for k in seeds] for r in rates])
    return RateMeans(
        rates,
        seeds,
        mean,
        mu.pop() if len(mu) == 1 else None,
        peak,
        np.array([speeds[r] for r in rates]),
        np.array([[lengths.get((r, k), math.nan) for k in seeds] for r in rates]),
    )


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


def _figure(means: RateMeans, law: RateGrowth):
    fig, axes = figure(1, 1, size=(6.0, 5.2))
    ax = axes[0, 0]
    f = 1e3 * means.rates
    top = 1e3 * QUASI_STATIC_TOP_HZ
    ax.axvspan(
        f[0] / 1.15, top * 1.05, color="#dfe", zorder=0, label=f"quasi-static range (≤ {top:g} mHz)"
    )
    for j in range(len(means.seeds)):
        ax.plot(
            f, means.mean[:, j] / GF, color="0.75", lw=0.8, label="one packing" if j == 0 else None
        )
    ok = np.isfinite(means.mean)
    avg = np.array([m[k].mean() for m, k in zip(means.mean, ok, strict=True)]) / GF
    err = (
        np.array(
            [
                m[k].std(ddof=1) / math.sqrt(k.sum()) if k.sum() > 1 else 0
                for m, k in zip(means.mean, ok, strict=True)
            ]
        )
        / GF
    )
    inside = means.rates <= QUASI_STATIC_TOP_HZ * (1 + 1e-9)
    ax.errorbar(
        f[inside],
        avg[inside],
        err[inside],
        fmt="o",
        color="k",
        capsize=3,
        label="mean ± se over packings",
    )
    ax.errorbar(
        f[~inside],
        avg[~inside],
        err[~inside],
        fmt="o",
        mfc="white",
        color="k",
        capsize=3,
        label="mean, outside the range",
    )
    grid = np.geomspace(f[0], f[-1], 50)
    a, b = PAPER["f2"]
    paper = avg[0] * (a + b * np.log10(1e-3 * grid)) / (a + b * np.log10(means.rates[0]))
    ax.plot(
        grid,
        paper,
        "--",
        color="#c30",
        label=f"paper's f2, scaled to the DEM at "
        f"{f[0]:g} mHz ({paper_growth(means.rates[0]):.2f} per decade)",
    )
    fit = grid[grid <= top * (1 + 1e-9)]
    ax.plot(
        fit,
        avg[0] * (1 + law.growth * np.log10(fit / f[0])),
        "-",
        color="#06c",
        label=f"DEM: {law.growth:+.3f} ± {law.se:.3f} per decade (paired)",
    )
    ax.set(
        xscale="log",
        xlabel="plate rotation rate f [mHz]",
        ylabel="<F> [gf]",
        title=f"Mean drag against rate, {len(means.seeds)} packings "
        f"(μ_b = {means.mu_b if means.mu_b is not None else '?'})",
    )
    ax.set_xticks(f, [f"{x:g}" for x in f], minor=False)
    ax.xaxis.set_minor_locator(NullLocator())
    # below the axes, so that no entry covers a point
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=7.5)
    verdict, _ = _verdict(law)
    if verdict == Verdict.INCONCLUSIVE:
        note_on(ax, "inconclusive: the interval ends between the paper's two values")
    return fig


TITLE = "Rate dependence of the mean drag (paper Fig. 3b, Eq. 3)"


def section(rate_dir: Path) -> Section:
    """Build the rate section of the results page from the rate study in ``rate_dir``.

    Parameters
    ----------
    rate_dir : Path
        Output directory of ``dragcell rate-study`` (``points/f<rate>mHz_seed<k>.h5``).

    Returns
    -------
    Section
        Body (tables, the growth and its criterion), the ``rate_law`` figure and one row;
        a section saying what is missing, with a "not measured" row, if the study is absent
        or has fewer than 3 rates in the quasi-static range on 2 or more packings.
    """
    try:
        means = read_rate_means(Path(rate_dir))
        law = growth_per_decade(means)
        require(
            law.rates.size >= 3,
            f"{law.rates.size} rates up to {1e3 * QUASI_STATIC_TOP_HZ:g} mHz; a law needs >= 3",
        )
    except InputError as err:
        return Section(TITLE, f"Not measured: {err}.", rows=(_absent(str(err)),))
    try:
        strict = growth_per_decade(means, STRICT_TOP_HZ)
    except InputError:
        strict = None
    try:
        peaks = peak_law(means)
    except InputError as err:
        peaks = str(err)
    body = "\n\n".join(
        [
            _intro(means),
            _table(means),
            _law_text(law, strict, means),
            _rests_on(law),
            _peak_text(peaks, means),
            _cross_check(Path(rate_dir), means),
        ]
    )
    return Section(
        TITLE, body, (("rate_law", _figure(means, law)),), (_row(law), _peak_row(peaks, means))
    )


def not_run(command: str) -> Section:
    """Return the section of a page given no rate study: not measured, and how to measure it."""
    why = "no rate study given (dragcell results --rate DIR)"
    return Section(
        TITLE,
        f"Not measured yet: {why}.  Measure it with `{command}`.",
        rows=(_absent(why), _peak_row(why, None)),
    )


def _row(law: RateGrowth) -> Row:
    verdict, why = _verdict(law)
    lo, hi = law.ci
    f_ref = 1e3 * law.rates[0]
    dem = (
        f"{law.growth:+.3f} ± {law.se:.3f} <F> per decade, {100 * law.level:.0f} % "
        f"[{lo:+.3f}, {hi:+.3f}] ({len(law.seeds)} paired packings, "
        f"{f_ref:g}-{1e3 * law.rates[-1]:g} mHz): |growth| < {law.bound:.3f} per decade"
    )
    note = (
        f"slope of <F>/<F>({f_ref:g} mHz) against log10 f per packing, mean and Student-t "
        f"interval over packings; agree when the paper's value ({PAPER_RATE_PER_DECADE:.3f} "
        f"at 5e-4 Hz, {paper_growth(law.rates[0]):.3f} relative to {f_ref:g} mHz) lies "
        f"inside it: {why}.  Expected: no growth (rigid Coulomb disks carry no state, and "
        "the paper ascribes its growth to slow relaxation of the force network).  Cause, "
        "measured: slide-hold-slide in the paper cell (section 'Causes, measured: ageing and "
        "relaxation at rest'), whether the resting network's force and restart peak change "
        "with the hold time."
    )
    paper = paper_growth(law.rates[0])
    dof = len(law.seeds) - 1
    p = 2 * float(student_t.sf(abs(law.growth - paper) / law.se, dof)) if law.se > 0 else np.nan
    return Row(
        "growth of <F> with rate ω (quasi-static range)",
        f"logarithmic, {PAPER_RATE_PER_DECADE:.2f} <F> per decade at 5e-4 Hz",
        dem,
        verdict,
        note,
        p,
        f"growth = {paper:.3f} per decade" if verdict == Verdict.DISAGREE else "",
    )


PEAK_QUANTITY = "peak release rate against the drive speed v (k_eff, paper Eq. 2)"
PEAK_CLAIM = "grows roughly linearly with v; k_eff = the slope of the line"


def _resolved(means: RateMeans) -> float:
    """Median over the runs of their median release duration, in samples (NaN if unknown)."""
    d = means.release_samples
    return float(np.nanmedian(d)) if d is not None and np.isfinite(d).any() else math.nan


def _peak_row(peaks: PeakLaw | str, means: RateMeans | None) -> Row:
    if isinstance(peaks, str):
        return Row(PEAK_QUANTITY, PEAK_CLAIM, "—", Verdict.NOT_MEASURED, peaks)
    e, k = peaks.exponent, peaks.k_eff
    lo, hi = e.slope - e.half_width, e.slope + e.half_width
    dem = (
        f"peak ∝ v^e, e = {e.slope:.2f}, 95 % [{lo:.2f}, {hi:.2f}]; k_eff (slope) = "
        f"{k.slope:.3g} ± {k.err:.2g} N/m ({peaks.packings} packings as blocks, "
        f"{1e3 * peaks.rates[0]:g}-{1e3 * peaks.rates[-1]:g} mHz)"
    )
    crit = (
        "Criterion: ln peak = c_packing + e ln v over the quasi-static rates; linear (agree) "
        "when e's 95 % interval holds 1 and excludes 0, disagree when it excludes 1, "
        "otherwise inconclusive; judged only when the releases last >= "
        f"{MIN_EVENT_SAMPLES} samples in the median run (sampled in displacement, an "
        "unresolved release's rate is its size over one interval, which grows as v by "
        "construction)."
    )
    samples = _resolved(means)
    if not samples >= MIN_EVENT_SAMPLES:
        return Row(
            PEAK_QUANTITY,
            PEAK_CLAIM,
            f"{dem}; not judged",
            Verdict.INCONCLUSIVE,
            f"Not judged: releases last {samples:.2g} samples in the median run (< "
            f"{MIN_EVENT_SAMPLES}).  {crit}",
        )
    if not np.isfinite(e.half_width):
        return Row(PEAK_QUANTITY, PEAK_CLAIM, dem, Verdict.INCONCLUSIVE, f"No interval.  {crit}")
    if not lo <= 1 <= hi:
        verdict = Verdict.DISAGREE
    elif lo > 0:
        verdict = Verdict.AGREE
    else:
        verdict = Verdict.INCONCLUSIVE
    q0 = 1.0 if verdict == Verdict.DISAGREE else 0.0
    p = 2 * float(student_t.sf(abs(e.slope - q0) / e.err, e.dof)) if e.err > 0 else math.nan
    return Row(PEAK_QUANTITY, PEAK_CLAIM, dem, verdict, crit, p, f"e = {q0:g}")


def _peak_text(peaks: PeakLaw | str, means: RateMeans) -> str:
    if isinstance(peaks, str):
        return f"**k_eff by the paper's definition.** Not measured: {peaks}."
    ratios = ", ".join(
        f"{1e3 * r:g} mHz: {x:.3g}" for r, x in zip(peaks.rates, peaks.ratio, strict=True)
    )
    return (
        "**k_eff by the paper's definition** (its Eq. 2 and Fig. 13b: the least-squares slope "
        "of the release-rate peak against the drive speed, over the rates; here with one "
        f"intercept per packing): {_peak_row(peaks, means).dem}.  The one-speed ratio peak "
        f"/ v, mean over packings [N/m]: {ratios}.  Releases last {_resolved(means):.2g} "
        "samples in the median run."
    )


def _absent(why: str) -> Row:
    return Row(
        "growth of <F> with rate ω (quasi-static range)",
        f"logarithmic, {PAPER_RATE_PER_DECADE:.2f} <F> per decade at 5e-4 Hz",
        "—",
        Verdict.NOT_MEASURED,
        why,
    )


def _intro(means: RateMeans) -> str:
    mu = "unknown" if means.mu_b is None else f"{means.mu_b:g}"
    shipped = f"{load_scene(PAPER_SCENE).friction.substrate:g}"
    at = "the shipped value" if mu == shipped else f"**not** the shipped {shipped}"
    return (
        f"The rate study (`docs/rate.md`): the paper cell at plate friction mu_b = {mu} "
        f"(read from the run files; {at}, `scenes/paper.toml`), {len(means.seeds)} packings, "
        f"the same at every rate, {', '.join(f'{1e3 * r:g}' for r in means.rates)} mHz; "
        f"<F> of each run after its first {100 * TRANSIENT_M:g} cm of drive.  The law is "
        f"fitted up to {1e3 * QUASI_STATIC_TOP_HZ:g} mHz, the quasi-static range shipped "
        f"(the study's strict rule ends it at {1e3 * STRICT_TOP_HZ:g} mHz); faster rates "
        "are shown, outside the range.  The DEM's contacts are rigid and Coulomb: they do "
        "not age, so no growth is expected; the paper's logarithmic growth is ascribed to "
        "slow relaxation of the force network."
    )


def _table(means: RateMeans) -> str:
    ref = means.mean[0]
    rows = []
    for r, m in zip(means.rates, means.mean, strict=True):
        ok = np.isfinite(m)
        rel = (m / ref)[ok & np.isfinite(ref)]
        rows.append(
            [
                f"{1e3 * r:g}",
                f"{ok.sum()}",
                _pm(m[ok] / GF),
                "1 (reference)" if r == means.rates[0] else _pm(rel),
                "yes" if r <= QUASI_STATIC_TOP_HZ * (1 + 1e-9) else "no (faster)",
            ]
        )
    return md_table(
        [
            "f [mHz]",
            "runs",
            "<F> [gf], mean ± se",
            f"<F>/<F>({1e3 * means.rates[0]:g} mHz), paired",
            "in the range",
        ],
        rows,
    )


def _law_text(law: RateGrowth, strict: RateGrowth | None, means: RateMeans) -> str:
    verdict, why = _verdict(law)
    lo, hi = law.ci
    per_seed = ", ".join(f"{g:+.3f}" for g in law.per_seed)
    text = (
        f"**Growth per decade** ({1e3 * law.rates[0]:g}-{1e3 * law.rates[-1]:g} mHz, "
        f"packings {', '.join(map(str, law.seeds))}): per packing {per_seed}; mean "
        f"**{law.growth:+.3f} ± {law.se:.3f}**, {100 * law.level:.0f} % interval "
        f"[{lo:+.3f}, {hi:+.3f}] (Student's t, {len(law.seeds) - 1} dof), so |growth| < "
        f"{law.bound:.3f} <F> per decade at {100 * law.level:.0f} %.  The paper: "
        f"{PAPER_RATE_PER_DECADE:.3f} per decade at 5e-4 Hz, "
        f"{paper_growth(law.rates[0]):.3f} relative to {1e3 * law.rates[0]:g} mHz (what "
        "the paired slope measures).  Criterion: agree when the paper's value lies inside "
        f"the interval, disagree when outside.  Verdict: **{verdict}** ({why})."
    )
    text += _departure(means, law)
    if strict is not None:
        text += (
            f"  Up to {1e3 * STRICT_TOP_HZ:g} mHz only (the strict range): "
            f"{strict.growth:+.3f} ± {strict.se:.3f} per decade, [{strict.ci[0]:+.3f}, "
            f"{strict.ci[1]:+.3f}]."
        )
    try:
        every = growth_per_decade(means, top_hz=float(means.rates[-1]))
        text += (
            f"  Over every rate to {1e3 * every.rates[-1]:g} mHz (outside the range, for "
            f"information): {every.growth:+.3f} ± {every.se:.3f} per decade."
        )
    except InputError:
        pass
    return text


def _rests_on(law: RateGrowth) -> str:
    """Return what the comparison assumes: the paper's law past its rates, a quasi-static DEM."""
    top = PAPER["omega_range"][1]
    lo, hi = (math.log10(r / top) for r in (law.rates[0], law.rates[-1]))
    where = (
        f"the DEM's rates lie {lo:.2f}-{hi:.2f} decades above it, so its Eq. 3 is carried "
        "past its own range"
        if lo > 0
        else f"the DEM's slowest rate ({1e3 * law.rates[0]:g} mHz) lies inside that range and "
        f"its fastest {hi:.2f} decades above it, so Eq. 3 is carried past its range over "
        "part of the fit"
    )
    return (
        f"**What the comparison rests on.**  The paper measured up to {1e3 * top:.3g} mHz; "
        f"{where}, and the DEM stands for the paper's rates only because it is "
        "quasi-static there (`docs/rate.md`: its statistics depend on the displacement "
        f"alone).  <F> is each run's mean over the same window of drive "
        f"({100 * TRANSIENT_M:g} cm on), not necessarily a steady state (the run-length "
        "section says where <F> levels off); the growth is taken packing by packing over "
        "equal windows, so a drift common to every rate cancels."
    )


def _departure(means: RateMeans, law: RateGrowth) -> str:
    """Name the fitted rate whose paired ratio to the reference departs most from 1.

    A law linear in log f cannot follow one family that stands apart; that family widens the
    per-packing scatter, and so the interval, rather than biasing the growth unseen.
    """
    cols = [means.seeds.index(s) for s in law.seeds]
    ratio = means.mean[: law.rates.size, cols] / means.mean[0, cols]
    mean = ratio.mean(axis=1)[1:]
    se = ratio.std(axis=1, ddof=1)[1:] / math.sqrt(len(cols))
    with np.errstate(divide="ignore", invalid="ignore"):  # an exact law has se = 0
        score = np.abs(mean - 1) / se
    if not np.any(np.isfinite(score)):
        return ""
    i = int(np.nanargmax(np.where(np.isfinite(score), score, np.nan)))
    return (
        f"  Largest paired departure from {1e3 * law.rates[0]:g} mHz inside the range: "
        f"{1e3 * law.rates[i + 1]:g} mHz at {mean[i]:.3f} ± {se[i]:.3f} "
        f"({abs(mean[i] - 1) / se[i]:.1f} se)."
    )


def _cross_check(rate_dir: Path, means: RateMeans) -> str:
    """Compare the family means with the study's own ``rate.csv`` (its ``mean`` column)."""
    path = rate_dir / "rate.csv"
    if not path.exists():
        return "Cross-check: no rate.csv beside the runs."
    with open(path, newline="") as fh:
        table = {r.get("label"): r.get("mean") for r in csv.DictReader(fh)}
    diffs = []
    for r, m in zip(means.rates, means.mean, strict=True):
        value = table.get(f"f{1e3 * r:g}mHz")
        if value not in (None, "") and np.all(np.isfinite(m)):
            diffs.append(abs(float(value) / m.mean() - 1))
    if not diffs:
        return "Cross-check: rate.csv holds no mean of these families."
    worst = max(diffs)
    return (
        f"Cross-check: the family means agree with the study's rate.csv to "
        f"{worst:.1e} (relative, largest of {len(diffs)} families)"
        + ("." if worst < 1e-6 else " -- **they differ**: the two readings disagree.")
    )


def _pm(values) -> str:
    v = np.asarray(values, float)
    if v.size == 0:
        return "—"
    if v.size == 1:
        return f"{v[0]:.3g}"
    m, e = mean_sem(v)
    return f"{m:.3g} ± {e:.2g}"
