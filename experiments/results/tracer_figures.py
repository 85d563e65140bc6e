"""The figures of the tracer-size section: <F> against a, and P(F/<F>) and its width.

:func:`_mean_figure` draws each packing's <F>(a) behind the replica means and the power law
through them; :func:`_pdf_figure` draws the pooled P(F/<F>) at every diameter and the width
std(F)/<F> against a.  Notes written on the axes say when a verdict is inconclusive.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colormaps

from analysis.exponents import PowerLawInterval
from analysis.series import GF
from analysis.stats import density_histogram
from experiments.report.verdicts import Verdict

from .sections import figure, note_on
from .tracer_stats import PairedTrend, RunStats, exponent_verdict, trend_verdict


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
