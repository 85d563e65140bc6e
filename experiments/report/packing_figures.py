"""The report's figures along the packing fraction: the paper's Figs. 1c, 13-16, 19 and 20.

The force network and its photoelastic image, force series, <F>(gamma) with the fitted gamma_c,
P(F), spectra and <F^2> across packing fractions, and P(F/<F>) across rates and packing
fractions together; each ``fig_*`` takes a :class:`~experiments.comparison.families.ReportData`
and returns a figure or raises :class:`~experiments.report.panels.Skip`.
"""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from analysis import plots, spectra, stats
from analysis.critical import reduced_packing
from analysis.series import GF
from experiments.comparison.families import ReportData
from experiments.comparison.run_points import GAMMA, RATE, SIZE

from .panels import Skip, figure, need, pdfs, series_panels, three, val


def fig_network(d: ReportData) -> Figure:
    """Force network at three packing fractions (paper Fig. 1c, photoelastic image)."""
    try:
        from dem_cell.picture import plot_cell, read_snapshot
        from dem_cell.polariscope import plot_photoelastic, snapshot_image
    except ImportError:
        raise Skip("needs the dem_cell package to draw snapshots") from None
    fam = need(d.family(GAMMA, 3), "a packing-fraction axis with ≥ 3 values")
    pts = three(fam)
    fig, axes = figure(1, len(pts) + 1, (4.6, 4.6))
    for ax, p in zip(axes, pts, strict=False):
        try:
            data, attrs, cell = read_snapshot(p.path)
        except Exception as exc:  # not a DEM run, or no snapshot
            raise Skip(f"the runs hold no snapshots to draw ({exc})") from None
        plot_cell(data, attrs, cell, ax)
        ax.set_title(f"γ = {p.value(GAMMA):g}: {int(attrs['chain_count'])} chains", fontsize=10)
    # the densest run once more, as a polariscope shows it: what the paper's Fig. 1c is
    plot_photoelastic(snapshot_image(data, cell, pixels=800), axes[-1])
    axes[-1].set_title(f"γ = {pts[-1].value(GAMMA):g}: photoelastic (dark field)", fontsize=10)
    return fig


def fig_series_gamma(d: ReportData) -> Figure:
    """Force series at three packing fractions (paper Fig. 13)."""
    fam = need(d.family(GAMMA, 2), "a packing-fraction axis")
    return series_panels(fam, GAMMA, fam.label(SIZE, RATE))


def fig_mean_gamma(d: ReportData) -> Figure:
    """<F>(gamma) with the fitted gamma_c, and the power law above it (paper Fig. 14)."""
    fam = need(d.family(GAMMA, 6), "a packing-fraction axis with ≥ 6 values")
    g = d.gamma_fit
    if g is None:
        raise Skip("the γ_c fit failed")
    mean, err = fam.stat("mean")
    fig, axes = figure(1, 2)
    axes[0].errorbar(fam.values, mean / GF, err / GF, marker="o", ls="none", capsize=2, label="DEM")
    grid = np.linspace(fam.values.min(), fam.values.max(), 200)
    model = (
        g.F_c
        + g.slope * np.minimum(grid - g.gamma_c, 0)
        + g.d * np.maximum(grid - g.gamma_c, 0) ** g.beta
    )
    axes[0].plot(grid, model / GF, "k-", label=f"fit: γ_c = {g.gamma_c:.3g}, β = {g.beta:.3g}")
    axes[0].axvline(g.gamma_c, color="0.5", ls=":")
    axes[0].axvline(0.645, color="C3", ls=":", label="paper γ_c = 0.645")
    axes[0].set(xlabel="γ", ylabel="<F> [gf]")
    axes[0].legend(fontsize=7)
    r = reduced_packing(fam.values, g.gamma_c)
    up = (r > 1e-3) & (mean - g.F_c > 0)
    if up.sum() >= 1:
        axes[1].loglog(r[up], (mean[up] - g.F_c) / GF, "o", label="DEM: <F> − F_c")
        rr = np.geomspace(r[up].min(), r[up].max(), 50) if up.sum() > 1 else r[up]
        law = g.d * (rr * g.gamma_c) ** g.beta / GF
        axes[1].loglog(rr, law, "k-", label=f"slope β = {g.beta:.3g}")
        mid = len(rr) // 2
        axes[1].loglog(rr, law[mid] * (rr / rr[mid]) ** 1.53, "C3--", label="slope 1.53 (paper)")
    axes[1].set(xlabel="r = (γ − γ_c)/γ_c", ylabel="<F> − F_c [gf]")
    axes[1].legend(fontsize=7)
    fig.suptitle(fam.label(SIZE, RATE))
    return fig


def fig_pdf_gamma(d: ReportData) -> Figure:
    """P(F) and P(F/<F>) across packing fractions (paper Fig. 15)."""
    fam = need(d.family(GAMMA, 2), "a packing-fraction axis")
    fig, axes = figure(1, 2)
    pdfs(axes[0], axes[1], fam, GAMMA)
    fig.suptitle(fam.label(SIZE, RATE))
    return fig


def fig_pdf_all(d: ReportData) -> Figure:
    """P(F/<F>) across rates and packing fractions together (paper Fig. 16)."""
    rate, gamma = d.family(RATE, 2), d.family(GAMMA, 2)
    if rate is None or gamma is None:
        raise Skip("needs both a drive-rate and a packing-fraction axis")
    fig, axes = figure(1, 1, (6.0, 4.4))
    # two families told apart three ways at once: filled circles on solid blue-green lines
    # (rates) against open squares on dashed orange-red lines (packing fractions)
    styles = (
        (rate, RATE, "viridis", dict(marker="o", ls="-", ms=3.5)),
        (gamma, GAMMA, "autumn", dict(marker="s", ls="--", ms=4.5, mfc="white", mew=1.0)),
    )
    for fam, key, cmap, style in styles:
        pts = [p for p in fam.points if p.series().force.mean() > 0]
        colours = matplotlib.colormaps[cmap](np.linspace(0.0, 0.8, max(len(pts), 2)))
        for p, colour in zip(pts, colours, strict=False):
            plots.plot_distribution(
                stats.force_distribution(p.series().force, bins=30, scaled=True),
                axes[0],
                val(key, p.value(key)),
                logy=True,
                color=colour,
                lw=0.9,
                **style,
            )
    axes[0].plot(np.linspace(0, 5, 50), np.exp(-np.linspace(0, 5, 50)), "k:", label="exp(−x)")
    axes[0].legend(fontsize=6, ncol=2, title="filled: rates; open: packing", title_fontsize=6)
    return fig


def fig_spectra_gamma(d: ReportData) -> Figure:
    """Spectra across packing fractions and their collapse P/<F^2> (paper Fig. 19)."""
    fam = need(d.family(GAMMA, 2), "a packing-fraction axis")
    fig, axes = figure(1, 2)
    for p in fam.points:
        s = p.series()
        spec = spectra.power_spectrum(s.force, s.dt)
        label = val(GAMMA, p.value(GAMMA))
        plots.plot_spectrum(spec, axes[0], label, force_unit="gf")
        plots.plot_spectrum(
            spec, axes[1], label, collapse="amplitude", mean_square=float(np.mean(s.force**2))
        )
    # one key outside both panels: a legend inside each covered the spectra it names
    for ax in axes:
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper", fontsize=7)
    fig.suptitle(fam.label(SIZE, RATE))
    return fig


def fig_mean_square(d: ReportData) -> Figure:
    """<F^2> against the reduced packing fraction, log-log (paper Fig. 20)."""
    law, g = d.mean_square_law, d.gamma_fit
    fam = d.family(GAMMA, 6)
    if law is None or g is None or fam is None:
        raise Skip("needs ≥ 3 packing fractions above the fitted γ_c")
    ms, err = fam.stat("mean_square")
    r = reduced_packing(fam.values, g.gamma_c)
    up = r > 0
    fig, axes = figure(1, 1, (5.5, 4.0))
    ax = axes[0]
    ax.errorbar(
        r[up], ms[up] / GF**2, err[up] / GF**2, marker="o", ls="none", capsize=2, label="DEM"
    )
    rr = np.geomspace(r[up].min(), r[up].max(), 50)
    ax.plot(
        rr,
        law.prefactor * rr**law.exponent / GF**2,
        "k-",
        label=f"fit: exponent {law.exponent:.3g} (2β = {2 * g.beta:.3g})",
    )
    ax.set(xscale="log", yscale="log", xlabel="r = (γ − γ_c)/γ_c", ylabel="<F²> [gf²]")
    ax.legend(fontsize=7)
    return fig
