"""The report's figures along the drive rate: DEM counterparts of the paper's Figs. 2-12.

Force series, <F> and std(F), P(F), spectra, C(t) and the avalanche statistics at several rates
and their collapses; each ``fig_*`` takes a :class:`~experiments.comparison.families.ReportData` and
returns a figure or raises :class:`~experiments.report.panels.Skip`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from analysis import avalanches, correlation, plots, spectra
from analysis.series import GF
from experiments.comparison.families import ReportData
from experiments.comparison.run_points import GAMMA, RATE, SIZE

from .panels import AXIS_NAMES, Skip, figure, need, pdfs, series_panels, three, val


def fig_series_rate(d: ReportData) -> Figure:
    """Force series at three rates (paper Fig. 2)."""
    fam = need(d.family(RATE, 2), "a drive-rate axis")
    return series_panels(fam, RATE, fam.label(SIZE, GAMMA))


def fig_mean_rate(d: ReportData) -> Figure:
    """<F> and std(F) against the rate, linear and log-lin (paper Figs. 3, 4)."""
    fams = d.families(RATE, 2)
    if not fams:
        raise Skip("needs a drive-rate axis")
    fig, axes = figure(2, 2)
    for fam in fams:
        label = fam.label(SIZE, GAMMA)
        for row, name in enumerate(("mean", "std")):
            y, err = fam.stat(name)
            for col, log in enumerate((False, True)):
                ax = axes[2 * row + col]
                ax.errorbar(fam.values, y / GF, err / GF, marker="o", capsize=2, label=label)
                if log:
                    ax.set_xscale("log")
    for ax, (name, log) in zip(
        axes, [("<F>", False), ("<F>", True), ("std(F)", False), ("std(F)", True)], strict=True
    ):
        ax.set(xlabel="ω = f [Hz]" + (" (log)" if log else ""), ylabel=f"{name} [gf]")
    axes[0].legend(fontsize=7, title="one curve per rate family", title_fontsize=7)
    return fig


def fig_pdf_rate(d: ReportData) -> Figure:
    """P(F) and P(F/<F>) across rates for the smallest and largest tracers (paper Fig. 5)."""
    fams = sorted(d.families(RATE, 2), key=lambda f: f.fixed(SIZE))
    if not fams:
        raise Skip("needs a drive-rate axis")
    pick = [fams[0], fams[-1]] if len(fams) > 1 else fams
    fig, axes = figure(len(pick), 2)
    for k, fam in enumerate(pick):
        pdfs(axes[2 * k], axes[2 * k + 1], fam, RATE)
        axes[2 * k].set_title(fam.label(SIZE, GAMMA), fontsize=10)
    return fig


def fig_spectra_rate(d: ReportData) -> Figure:
    """Spectra across rates and their collapse omega_0 P against f/omega_0 (paper Fig. 6)."""
    fam = need(d.family(RATE, 2), "a drive-rate axis")
    fig, axes = figure(1, 2)
    for p in fam.points:
        s = p.series()
        spec = spectra.power_spectrum(s.force, s.dt)
        label = val(RATE, p.value(RATE))
        plots.plot_spectrum(spec, axes[0], label, force_unit="gf")
        plots.plot_spectrum(
            spec, axes[1], label, collapse="rate", omega0=p.value(RATE), force_unit="gf"
        )
    _slope_guide(axes[0])
    axes[0].legend(fontsize=7)
    fig.suptitle(fam.label(SIZE, GAMMA))
    return fig


def _slope_guide(ax) -> None:
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    xs = np.geomspace(np.sqrt(x0 * x1), x1 / 1.5, 2)
    ys = np.sqrt(y0 * y1) * (xs / xs[0]) ** -2.0
    ax.plot(xs, ys, "k--", lw=1, label="slope −2")


def fig_correlation(d: ReportData) -> Figure:
    """C(t) across rates and its collapse C(dx), dx = v t (paper Fig. 7)."""
    fam = need(d.family(RATE, 2), "a drive-rate axis")
    fig, axes = figure(1, 2)
    for p in fam.points:
        s = p.series()
        corr = correlation.autocorrelation(s.force, s.dt)
        label = val(RATE, p.value(RATE))
        plots.plot_correlation(corr, axes[0], label)
        plots.plot_correlation(corr, axes[1], label, speed=s.speed)
    diam = fam.points[0].mean_diameter
    axes[1].axvline(diam, color="0.4", ls=":", label=f"one disk diameter ({100 * diam:.2g} cm)")
    axes[1].legend(fontsize=7)
    fig.suptitle(fam.label(SIZE, GAMMA))
    return fig


def fig_avalanches(d: ReportData) -> Figure:
    """Avalanche size and duration distributions and their collapse (paper Fig. 9)."""
    fam = need(d.family(RATE, 2), "a drive-rate axis")
    fig, axes = figure(2, 2)
    for p in fam.points:
        av = p.releases()
        if av.count < 5:
            continue
        label = val(RATE, p.value(RATE))
        plots.plot_avalanches(av, axes[0], label, force_unit="gf", ms=2)
        plots.plot_avalanches(av, axes[1], label, quantity="duration", ms=2)
        plots.plot_avalanches(av, axes[2], label, scaled=True, ms=2)
        plots.plot_avalanches(av, axes[3], label, quantity="duration", scaled=True, ms=2)
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle(fam.label(SIZE, GAMMA))
    return fig


def fig_avalanche_means(d: ReportData) -> Figure:
    """Mean avalanche size and duration, and their ratio, against the rate (paper Fig. 10)."""
    fams = d.families(RATE, 2)
    if not fams:
        raise Skip("needs a drive-rate axis")
    fig, axes = figure(1, 3, (4.2, 3.4))
    for fam in fams:
        size, _ = fam.summary(lambda p: p.releases().mean_size)
        dur, _ = fam.summary(lambda p: p.releases().mean_duration)
        kw = dict(marker="o", label=fam.label(SIZE, GAMMA))
        axes[0].loglog(fam.values, size / GF, **kw)
        axes[1].loglog(fam.values, dur, **kw)
        axes[2].loglog(fam.values, size / dur / GF, **kw)
    axes[0].set(xlabel="ω [Hz]", ylabel="mean size ΔF [gf]")
    axes[1].set(xlabel="ω [Hz]", ylabel="mean duration Δt [s]")
    axes[2].set(xlabel="ω [Hz]", ylabel="ΔF / Δt [gf/s]")
    axes[0].legend(fontsize=7)
    return fig


def fig_size_duration(d: ReportData) -> Figure:
    """2D size-duration histograms at three rates (paper Fig. 11)."""
    fam = need(d.family(RATE, 2), "a drive-rate axis")
    pts = [p for p in three(fam) if p.releases().count >= 5]
    if not pts:
        raise Skip("too few avalanches")
    fig, axes = figure(1, len(pts), (4.2, 3.4))
    for ax, p in zip(axes, pts, strict=True):
        hist = avalanches.size_duration_histogram(p.releases())
        plots.plot_histogram2d(hist, ax, val(RATE, p.value(RATE)), force_unit="gf")
    fig.suptitle(
        f"avalanche size-duration density at {len(pts)} {AXIS_NAMES[RATE]} "
        f"with ≥ 5 avalanches, {fam.label(SIZE, GAMMA)}"
    )
    return fig


def fig_avalanche_rates(d: ReportData) -> Figure:
    """Avalanche-rate distributions and k_eff from their peaks against v (paper Fig. 12)."""
    fam = need(d.family(RATE, 2), "a drive-rate axis")
    fig, axes = figure(1, 2)
    speeds, peaks = [], []
    for p in fam.points:
        av = p.releases()
        if av.count < 5:
            continue
        plots.plot_avalanches(
            av,
            axes[0],
            val(RATE, p.value(RATE)),
            quantity="rate",
            logy=False,
            force_unit="gf",
            ms=2,
        )
        speeds.append(p.series().speed)
        peaks.append(avalanches.rate_peak(av))
    if len(speeds) < 2:
        raise Skip("needs two rates with avalanches")
    plots.plot_k_eff(speeds, peaks, ax=axes[1], label=fam.label(SIZE, GAMMA), force_unit="gf")
    axes[0].legend(fontsize=7)
    return fig
