"""The mean drag and the force distribution against the tracer diameter (paper Fig. 18).

Geng & Behringer (Sec. III.B.2, Fig. 18) find <F> growing *faster than linearly* with the
tracer diameter a at gamma = 0.754, and (Sec. III.A.1, Fig. 5) that P(F/<F>) of a larger
tracer has fewer very small forces: a larger tracer always touches some strong chain, and
summing several contacts narrows the scaled distribution towards a Gaussian (the paper's
model, Sec. IV: a sum of n independent chains tends to a Gaussian of relative width
~ 1/sqrt(n)).  The programme's ``tracer`` sweep runs the five diameters of the paper on the
same packings (seeds) at every a, so every trend here is taken packing by packing
(:func:`paired_trend`) and the packings are the independent units.  :func:`run_stats` reads
<F>, the width, the excess kurtosis and the tail shape of P(F/<F>) from one finished point;
:func:`exponent_verdict` and :func:`trend_verdict` judge the power law of <F>(a) and the
slopes against the paper's claims; :func:`section` selects the runs and builds the tables,
prose, rows and the two figures (each packing's <F>(a) behind the means and the power law;
the pooled P(F/<F>) at every diameter and its width against a).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps
from numpy.typing import ArrayLike
from scipy import stats
from scipy.stats import t as student_t

from analysis.errors import InputError, require
from analysis.exponents import LocalSlope, PowerLawInterval, local_slopes, power_law_interval
from analysis.inference import Slope, slope_over_groups
from analysis.series import GF
from analysis.stats import density_histogram, mean_sem
from analysis.tails import tail_shape
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import Row, Verdict
from experiments.sweeps.grid import SIZE

from .section import (
    Section,
    by_value,
    figure,
    finished,
    md_table,
    note_on,
    progress,
)

SWEEP = "tracer"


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
        float(p.axis(SIZE)),  # [cm], as swept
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
    return p.scene.run.seed


def _exponent(sizes: np.ndarray, means: list[tuple[float, float]]) -> PowerLawInterval:
    """Power law through the replica means, its error from their scatter about the line.

    Means, not single runs: the same packings at every a are common random numbers, not
    independent cases (:func:`analysis.exponents.power_law_interval`).  No sigma is passed:
    the standard error over replicas is mostly the packing-to-packing spread, which moves the
    mean at every a alike and so cannot move the exponent; the scatter of the means about the
    line holds what can (the noise particular to each a, and any curvature).
    """
    return power_law_interval(sizes, np.array([m for m, _ in means]), n_boot=200)


def _packings_behind(ax, runs: list[RunStats], value) -> None:
    """Draw ``value(run)`` against a for each packing, light, behind the means."""
    for k, label in enumerate(sorted({r.packing for r in runs})):
        mine = sorted((r.a_cm, value(r)) for r in runs if r.packing == label)
        ax.plot(
            *np.array(mine).T,
            "o-",
            color="0.75",
            ms=3,
            lw=0.7,
            label="one packing" if k == 0 else None,
        )


def _mean_figure(runs: list[RunStats], sizes, means, fit: PowerLawInterval):
    fig, axes = figure(1, 1, size=(6.0, 5.0))
    ax = axes[0, 0]
    _packings_behind(ax, runs, lambda r: r.mean / GF)
    f = np.array([m for m, _ in means]) / GF
    err = np.nan_to_num(np.array([e for _, e in means]) / GF)
    ax.errorbar(sizes, f, err, fmt="o", color="k", capsize=3, label="mean ± se over packings")
    grid = np.geomspace(sizes[0], sizes[-1], 50)
    lo, hi = fit.exponent_ci
    ax.plot(
        grid,
        fit.fit.prefactor * grid**fit.fit.exponent / GF,
        "-",
        color="#06c",
        label=f"fit: p = {fit.fit.exponent:.2f} [{lo:.2f}, {hi:.2f}] (95 %)",
    )
    mid = math.exp(np.log(sizes).mean())
    ax.plot(
        grid,
        math.exp(np.log(f).mean()) * grid / mid,
        ":",
        color="#c30",
        label="slope 1 (linear), for reference",
    )
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="tracer diameter a [cm]",
        ylabel="<F> [gf]",
        title="Mean drag against tracer diameter",
    )
    ax.set_xticks(sizes, [f"{a:g}" for a in sizes])
    ax.minorticks_off()
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=7.5)
    if exponent_verdict(fit) == Verdict.INCONCLUSIVE:
        _note(ax, f"inconclusive: the 95 % interval of p, [{lo:.2f}, {hi:.2f}], contains 1")
    _log_ticks(ax)
    return fig


def _pdf_figure(groups, runs: list[RunStats], sizes, widths, trend: PairedTrend | None):
    fig, axes = figure(1, 2, size=(10.0, 4.6))
    ax = axes[0, 0]
    scaled = {
        a: np.concatenate([p.series().force / p.series().force.mean() for p in groups[a]])
        for a in sizes
    }
    top = max(float(np.quantile(x, 0.9995)) for x in scaled.values())
    edges = np.linspace(0.0, top, 61)
    # viridis from small (dark) to large tracers
    colours = [colormaps["viridis"](0.85 * i / max(1, sizes.size - 1)) for i in range(sizes.size)]
    for a, c in zip(sizes, colours, strict=True):
        d = density_histogram(scaled[a], bins=edges)
        keep = d.density > 0
        ax.plot(d.centers[keep], d.density[keep], "-", color=c, label=f"a = {a:g} cm")
    ax.plot(edges, np.exp(-edges), ":", color="0.4", label="exp(-x), for reference")
    ax.set(
        yscale="log",
        xlabel="F/<F> [-]",
        ylabel="P(F/<F>) [-]",
        title="(a) P(F/<F>), replicas pooled",
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=7.5)
    ax = axes[0, 1]
    _packings_behind(ax, runs, lambda r: r.width)
    w = np.array([m for m, _ in widths])
    ax.errorbar(
        sizes,
        w,
        np.nan_to_num([e for _, e in widths]),
        fmt="o",
        color="k",
        capsize=3,
        label="mean ± se over packings",
    )
    slope = "" if trend is None else f": slope vs ln a {trend.slope:+.3f} ± {trend.se:.3f}"
    ax.set(
        xscale="log",
        xlabel="tracer diameter a [cm]",
        ylabel="std(F)/<F> [-]",
        title=f"(b) width of P(F/<F>){slope}",
    )
    ax.set_xticks(sizes, [f"{a:g}" for a in sizes])
    ax.minorticks_off()
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=7.5)
    if trend is None:
        _note(ax, "trend not measured: fewer than 2 packings at >= 3 diameters")
    elif trend_verdict(trend) == Verdict.INCONCLUSIVE:
        _note(ax, f"trend inconclusive: the slope is within 2 se of 0 ({trend.n} packings)")
    return fig


def _note(ax, text: str) -> None:
    """Write ``text`` in a band added above the data, so that the note covers none of it."""
    lo, hi = ax.get_ylim()
    if ax.get_yscale() == "log":
        ax.set_ylim(lo, hi * (hi / lo) ** 0.25)
    else:
        ax.set_ylim(lo, hi + 0.25 * (hi - lo))
    note_on(ax, text)


def _log_ticks(ax) -> None:
    """Label five round values on a log y axis (a narrow range may hold no power of ten)."""
    lo, hi = ax.get_ylim()
    ticks = [float(f"{t:.2g}") for t in np.geomspace(lo, hi, 7)[1:-1]]
    ax.set_yticks(ticks, [f"{t:g}" for t in ticks])
    ax.set_ylim(lo, hi)


#: Fewest tracer diameters for a power law with an interval (t on m - 2 >= 1 dof).
MIN_SIZES = 3
TITLE = "Mean drag and P(F/<F>) against the tracer diameter (paper Figs. 5, 18)"
QUANTITIES = {
    "exponent": ("exponent p of <F> ~ a^p", "faster than linear (p > 1), Fig. 18"),
    "width": (
        "width std(F)/<F> of P(F/<F>) against a",
        "narrower for larger a (fewer very small forces, Fig. 5)",
    ),
    "gauss": (
        "Gaussianity of P(F/<F>) against a (excess kurtosis)",
        "closer to Gaussian for larger a (Fig. 5; Sec. IV: a sum of chains)",
    ),
}


def section(points: list[RunPoint]) -> Section:
    """Build the tracer-size section of the results page.

    Parameters
    ----------
    points : list of RunPoint
        Points of any sweeps; those of the ``tracer`` sweep are used, the finished ones
        analysed.

    Returns
    -------
    Section
        A per-diameter table, the power law of <F>(a) with its 95 % interval, the paired
        trends of the width and the excess kurtosis of P(F/<F>), figures ``mean_size`` and
        ``pdf_size``, and three rows; with fewer than 3 diameters finished, a section saying
        so with "not measured" rows.
    """
    mine = [p for p in points if p.sweep == SWEEP]
    done, rate_note = _one_rate(finished(mine))
    groups = by_value(done, SIZE)
    head = f"Sweep `{SWEEP}`: {progress(points, SWEEP)}.{rate_note}"
    if len(groups) < MIN_SIZES:
        why = (
            f"{len(groups)} tracer diameter(s) finished; the power law and the trends need "
            f">= {MIN_SIZES}"
        )
        return Section(
            TITLE,
            f"{head}\n\nNot measured: {why}.",
            rows=tuple(
                Row(q, paper, "—", Verdict.NOT_MEASURED, why) for q, paper in QUANTITIES.values()
            ),
        )
    runs = [run_stats(p) for p in done]
    sizes = np.array(sorted(groups))
    used, balance = _balanced(runs, sizes)
    table = {
        name: [mean_sem([getattr(r, name) for r in used if r.a_cm == a]) for a in sizes]
        for name in ("mean", "width", "kurtosis", "tail_cv")
    }
    fit = _exponent(sizes, table["mean"])
    a_run = np.array([r.a_cm for r in runs])
    f_run = np.array([r.mean for r in runs])
    pack = np.array([r.packing for r in runs])
    # packing by packing, then the mean: valid when the packings' responses to a differ
    blocked, _ = slope_over_groups(np.log(a_run), np.log(f_run), pack)
    local = local_slopes(a_run, f_run, pack)
    trends = {name: _trend(runs, name) for name in ("width", "kurtosis", "tail_cv", "mean_log")}
    counts = {a: sum(r.a_cm == a for r in used) for a in sizes}
    body = "\n\n".join(
        [
            head,
            _table(sizes, counts, table) + balance,
            _fit_text(fit, trends["mean_log"]),
            _local_text(blocked, local),
            _trend_text(trends),
        ]
    )
    figures = (
        ("mean_size", _mean_figure(runs, sizes, table["mean"], fit)),
        ("pdf_size", _pdf_figure(groups, runs, sizes, table["width"], trends["width"])),
    )
    rows = (
        _exponent_row(blocked, local, sizes.size),
        _trend_row("width", trends),
        _trend_row("gauss", trends),
    )
    return Section(TITLE, body, figures, rows)


def _one_rate(points: list[RunPoint]) -> tuple[list[RunPoint], str]:
    """Keep the most common drive rate: <F> depends on it, so sizes compare at one rate."""
    rates = Counter(p.scene.drive.frequency for p in points)
    if len(rates) <= 1:
        return points, ""
    rate = rates.most_common(1)[0][0]
    return (
        [p for p in points if p.scene.drive.frequency == rate],
        f"  Several rates finished; only f = {rate:g} Hz is used.",
    )


def _balanced(runs: list[RunStats], sizes: np.ndarray) -> tuple[list[RunStats], str]:
    """Keep the packings finished at every size, so each mean is over the same packings.

    A mean over fewer packings at one a would carry the packing spread (~20 %) into the
    power law; while the sweep runs, the means wait for a packing to finish everywhere.
    """
    common = set.intersection(*({r.packing for r in runs if r.a_cm == a} for a in sizes))
    if not common:
        return runs, (
            "\n\nNo packing has finished at every a yet: the means are over "
            "different packings and carry their spread."
        )
    used = [r for r in runs if r.packing in common]
    left = len(runs) - len(used)
    return used, (
        f"\n\n{left} run(s) left out of the means until their packing has finished "
        "at every a (the paired trends use them)."
        if left
        else ""
    )


def _trend(runs: list[RunStats], name: str) -> PairedTrend | None:
    """Return the paired trend of one run statistic (``mean_log``: ln <F>), or ``None``."""
    y = [math.log(r.mean) if name == "mean_log" else getattr(r, name) for r in runs]
    try:
        return paired_trend([r.a_cm for r in runs], [r.packing for r in runs], y)
    except InputError:
        return None


def _table(sizes, counts, table) -> str:
    rows = [
        [
            f"{a:g}",
            f"{counts[a]}",
            _pm(table["mean"][i], scale=1 / GF),
            _pm(table["width"][i]),
            _pm(table["kurtosis"][i]),
            _pm(table["tail_cv"][i]),
        ]
        for i, a in enumerate(sizes)
    ]
    return (
        "Per tracer diameter, mean ± standard error over replicas (each replica one "
        "packing, the same packings at every a):\n\n"
        + md_table(
            [
                "a [cm]",
                "runs",
                "<F> [gf]",
                "std(F)/<F>",
                "excess kurtosis (Gaussian 0, exponential 6)",
                "tail CV above <F> (exponential 1, Gaussian 0.76)",
            ],
            rows,
        )
    )


def _fit_text(fit: PowerLawInterval, paired: PairedTrend | None) -> str:
    lo, hi = fit.exponent_ci
    blo, bhi = fit.exponent_boot_ci
    text = (
        f"**Power law** <F> ~ a^p through the replica means, its error from their scatter "
        "about the line (the packing-to-packing spread is common to every a and cannot "
        f"move p, so it is not used as a weight): p = {fit.fit.exponent:.3f}, "
        f"{100 * fit.level:.0f} % interval [{lo:.3f}, {hi:.3f}]"
        f" (Student's t on m - 2 dof); case bootstrap [{blo:.3f}, {bhi:.3f}].  This fit of "
        "the replica means describes the data; the verdict rests on the blocked fit below."
    )
    if paired is not None:
        half = stats.t.ppf(0.975, paired.n - 1) * paired.se
        text += (
            f"  Paired cross-check (slope of ln <F> against ln a per packing): "
            f"p = {paired.slope:.3f} ± {paired.se:.3f} ({paired.n} packings, 95 % "
            f"[{paired.slope - half:.3f}, {paired.slope + half:.3f}])."
        )
    return text


def _trend_text(trends: dict[str, PairedTrend | None]) -> str:
    parts = []
    for name, label in (
        ("width", "std(F)/<F>"),
        ("kurtosis", "excess kurtosis"),
        ("tail_cv", "tail CV"),
    ):
        t = trends[name]
        parts.append(
            f"d({label})/d ln a = "
            + (
                "not measured (fewer than 2 packings at >= 3 diameters)"
                if t is None
                else f"{t.slope:+.3g} ± {t.se:.2g} ({t.n} packings: "
                + ", ".join(f"{s:+.3g}" for s in t.per_packing)
                + ")"
            )
        )
    n = next((t.n for t in trends.values() if t is not None), 0)
    level = (
        (
            f"; with {n} packings, ±2 se is a {100 * (1 - 2 * stats.t.sf(2, n - 1)):.0f} % "
            "interval (Student's t), not 95 %"
        )
        if n >= 2
        else ""
    )
    return (
        "**Shape of P(F/<F>) against a**, each packing's least-squares slope against ln a, "
        "then their mean ± standard error: " + "; ".join(parts) + ".  Criterion (width: "
        "narrower for larger a; kurtosis: closer to Gaussian for larger a): agree when the "
        "slope is negative beyond 2 standard errors, disagree when positive beyond 2, "
        f"inconclusive otherwise{level}.  Verdicts: width **"
        f"{_trend_verdict(trends['width'])}**, kurtosis **"
        f"{_trend_verdict(trends['kurtosis'])}**.  The excess kurtosis tends to 0 from "
        "above as the distribution becomes Gaussian; a negative slope with a negative "
        "kurtosis would mean flatter than Gaussian, and the table shows which."
    )


def _trend_verdict(t: PairedTrend | None) -> Verdict:
    return Verdict.NOT_MEASURED if t is None else trend_verdict(t)


def _exponent_row(blocked: Slope, local: tuple[LocalSlope, ...], n_sizes: int) -> Row:
    """Return the row of the exponent of <F>(a), packings as blocks, and where it exceeds 1."""
    q, paper = QUANTITIES["exponent"]
    lo, hi = blocked.slope - blocked.half_width, blocked.slope + blocked.half_width
    verdict = (
        Verdict.INCONCLUSIVE
        if not np.isfinite(blocked.half_width)
        else Verdict.AGREE
        if lo > 1
        else Verdict.DISAGREE
        if hi <= 1
        else Verdict.INCONCLUSIVE
    )
    faster = [s for s in local if np.isfinite(s.lo) and s.lo > 1]
    slower = [s for s in local if np.isfinite(s.hi) and s.hi < 1]
    where = (
        "faster than linear between " + ", ".join(f"{s.x_lo:g}-{s.x_hi:g} cm" for s in faster)
        if faster
        else "no neighbouring pair of sizes shows a local slope above 1"
    )
    err = blocked.err
    p_value = (
        2 * float(student_t.sf(abs(blocked.slope - 1) / err, blocked.dof))
        if np.isfinite(err) and err > 0
        else np.nan
    )
    return Row(
        q,
        paper,
        f"p = {blocked.slope:.3g} [{lo:.3g}, {hi:.3g}] (95 %, {n_sizes} diameters, "
        "packings as blocks)",
        verdict,
        "ln <F> against ln a in each packing (the same packings at every a), the slopes "
        "averaged and judged on their scatter over packings; agree when the 95 % interval "
        "lies above 1, disagree when at or below 1, inconclusive when it contains 1.  "
        f"Without a power law: {where}"
        + (
            f"; below 1 between {', '.join(f'{s.x_lo:g}-{s.x_hi:g}' for s in slower)} cm"
            if slower
            else ""
        )
        + " (local log-log slopes, packings as blocks, Student t).",
        p_value,
        "p = 1" if verdict in (Verdict.AGREE, Verdict.DISAGREE) else "",
    )


def _local_text(blocked: Slope, local: tuple[LocalSlope, ...]) -> str:
    lo, hi = blocked.slope - blocked.half_width, blocked.slope + blocked.half_width
    rows = [
        [f"{s.x_lo:g} - {s.x_hi:g}", str(s.n), f"{s.slope:.2f} [{s.lo:.2f}, {s.hi:.2f}]"]
        for s in local
    ]
    return (
        "**The same with the packings as blocks**, the verdict's fit: ln <F> against ln a "
        f"in each packing, the slopes averaged, p = {blocked.slope:.3f}, 95 % "
        f"[{lo:.3f}, {hi:.3f}] ({blocked.dof} dof).  Without assuming a power law, the "
        "log-log slope between neighbouring sizes, each packing's own pair (faster than "
        "linear where it exceeds 1):\n\n"
        + md_table(["a [cm]", "packings", "d ln <F> / d ln a, 95 %"], rows)
    )


def _trend_row(which: str, trends: dict[str, PairedTrend | None]) -> Row:
    q, paper = QUANTITIES[which]
    t = trends["width" if which == "width" else "kurtosis"]
    if t is None:
        return Row(q, paper, "—", Verdict.NOT_MEASURED, "needs >= 2 packings at >= 3 diameters")
    label = "std(F)/<F>" if which == "width" else "excess kurtosis"
    return Row(
        q,
        paper,
        f"d({label})/d ln a = {t.slope:+.3g} ± {t.se:.2g} ({t.n} packings)",
        trend_verdict(t),
        f"slope against ln a per packing (the same packings at "
        f"every a), mean ± se over packings; agree when negative beyond 2 se, "
        f"disagree when positive beyond 2 se (with {t.n} packings 2 se is not a 95 % "
        "interval).",
        2 * float(student_t.sf(abs(t.slope) / t.se, t.n - 1)) if t.se > 0 else np.nan,
        "slope = 0" if trend_verdict(t) in (Verdict.AGREE, Verdict.DISAGREE) else "",
    )


def _pm(value: tuple[float, float], scale: float = 1.0) -> str:
    m, e = value
    if not np.isfinite(m):
        return "—"
    return f"{m * scale:.3g}" if not np.isfinite(e) else f"{m * scale:.3g} ± {e * scale:.2g}"
