"""The report's figures: DEM counterparts of the paper's experimental figures (Figs. 1c-20).

Each ``fig_*`` function takes a :class:`~experiments.comparison.families.ReportData` and returns a
matplotlib :class:`~matplotlib.figure.Figure` (Agg canvas, no pyplot), or raises
:class:`~experiments.report.panels.Skip` naming what the sweeps lack.  :data:`FIGURES` lists them
with the paper figure they mirror, in the paper's order (figure numbers follow the order of the
paper's figure environments).  The functions come in three families, in this order: along the
drive rate (force series, <F> and std(F), P(F), spectra, C(t) and the avalanche statistics at
several rates and their collapses; Figs. 2-12), along the packing fraction (the force network
and its photoelastic image, series, <F>(gamma) with the fitted gamma_c, P(F), spectra and <F^2>
across packing fractions, P(F/<F>) across rates and packing fractions together; Figs. 1c,
13-16, 19, 20) and the tracer size with the product form (Figs. 17, 18); what they share is in
:mod:`~.panels`.  Forces are drawn in grams-force, as in the paper, and labelled so.  Draw a
figure with :meth:`FigureSpec.draw <experiments.report.panels.FigureSpec.draw>`, which also
tidies its log axes.
"""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from analysis import avalanches, correlation, plots, spectra, stats
from analysis.critical import reduced_packing
from analysis.series import GF
from experiments.comparison.families import ReportData
from experiments.sweeps.grid import GAMMA, RATE, SIZE

from .panels import AXIS_NAMES, FigureSpec, Skip, figure, need, pdfs, series_panels, three, val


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
        label = val(RATE, p.scene.drive.frequency)
        plots.plot_spectrum(spec, axes[0], label, force_unit="gf")
        plots.plot_spectrum(
            spec, axes[1], label, collapse="rate", omega0=p.scene.drive.frequency, force_unit="gf"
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
        label = val(RATE, p.scene.drive.frequency)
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
        label = val(RATE, p.scene.drive.frequency)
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
        plots.plot_histogram2d(hist, ax, val(RATE, p.scene.drive.frequency), force_unit="gf")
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
            val(RATE, p.scene.drive.frequency),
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
        ax.set_title(f"γ = {p.axis(GAMMA):g}: {int(attrs['chain_count'])} chains", fontsize=10)
    # the densest run once more, as a polariscope shows it: what the paper's Fig. 1c is
    plot_photoelastic(snapshot_image(data, cell, pixels=800), axes[-1])
    axes[-1].set_title(f"γ = {pts[-1].axis(GAMMA):g}: photoelastic (dark field)", fontsize=10)
    return fig


def fig_series_gamma(d: ReportData) -> Figure:
    """Force series at three packing fractions (paper Fig. 13)."""
    fam = need(d.family(GAMMA, 2), "a packing-fraction axis")
    return series_panels(fam, GAMMA, fam.label(SIZE, RATE))


def fig_mean_gamma(d: ReportData) -> Figure:
    """<F>(gamma) with the fitted gamma_c, and the power law above it (paper Fig. 14)."""
    fam = need(d.family(GAMMA, 6), "a packing-fraction axis with ≥ 6 values")
    if d.onset is not None:
        raise Skip(f"γ_c is decided with the packings as blocks in {d.onset.source}")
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
                val(key, p.axis(key)),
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
        label = val(GAMMA, p.axis(GAMMA))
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
    law, fam = d.mean_square_law, d.family(GAMMA, 6)
    if law is None or fam is None:
        raise Skip(
            "needs ≥ 3 packing fractions above the fitted γ_c"
            if d.onset is None or not d.onset.problem
            else f"r needs γ_c: {d.onset.problem}"
        )
    beta = d.onset.beta if d.onset is not None else d.gamma_fit.beta
    ms, err = fam.stat("mean_square")
    r = reduced_packing(fam.values, d.gamma_c)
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
        label=f"fit: exponent {law.exponent:.3g} (2β = {2 * beta:.3g})",
    )
    ax.set(xscale="log", yscale="log", xlabel="r = (γ − γ_c)/γ_c", ylabel="<F²> [gf²]")
    ax.legend(fontsize=7)
    return fig


def fig_product(d: ReportData) -> Figure:
    """Fit the product form F = f1(a) f2(omega) f3(r) to the DEM (paper Fig. 17)."""
    fit = d.product_fit
    if fit is None or len(fit.fitted) < 2:
        raise Skip("needs points above γ_c that vary along at least two of a, ω and γ")
    pts = fit.points
    # the law's variables as fit_product takes them: a [cm] and gamma as swept, omega [Hz]
    a = np.array([p.axis(SIZE) for p in pts])
    w = np.array([p.scene.drive.frequency for p in pts])
    r = reduced_packing(np.array([p.axis(GAMMA) for p in pts]), fit.gamma_c)
    f = np.array([p.stat("mean")[0] for p in pts])
    pred = fit.predict(a, w, r)
    fig, axes = figure(1, 1 + len(fit.fitted), (4.2, 3.6))
    axes[0].loglog(pred / GF, f / GF, "o", ms=4)
    lim = [min(pred.min(), f.min()) / GF, max(pred.max(), f.max()) / GF]
    axes[0].plot(lim, lim, "k-", lw=0.8)
    axes[0].set(
        xlabel="product-form fit [gf]",
        ylabel="DEM <F> [gf]",
        title=f"rms misfit {100 * fit.rms:.2g}%",
    )
    pr = fit.params
    factors = {
        "a": (a, a / fit.a_ref, lambda x: x ** pr["p"], "a [cm]", "f1(a)/f1(a_ref)"),
        "omega": (
            w,
            np.log10(w / fit.omega_ref),
            lambda x: 1 + pr["b"] * x,
            "ω [Hz]",
            "f2(ω)/f2(ω_ref)",
        ),
        "r": (
            r,
            r,
            lambda x: 1 + pr["d"] * np.clip(x, 0, None) ** pr["beta"],
            "r = (γ − γ_c)/γ_c",
            "f3(r)",
        ),
    }
    for ax, name in zip(axes[1:], fit.fitted, strict=True):
        x, arg, func, xlabel, ylabel = factors[name]
        full = np.array([factors[n][2](factors[n][1]) for n in fit.fitted])
        others = np.prod([full[i] for i, n in enumerate(fit.fitted) if n != name], axis=0)
        ax.plot(x, f / (pr["K"] * others), "o", ms=4, label="DEM / other factors")
        order = np.argsort(x)
        ax.plot(x[order], func(arg[order]), "k-", label="fit")
        ax.set(xlabel=xlabel, ylabel=ylabel)
        if name == "omega":
            ax.set_xscale("log")
        ax.legend(fontsize=7)
    return fig


def fig_mean_size(d: ReportData) -> Figure:
    """<F> against the tracer diameter at each rate (paper Fig. 18)."""
    fams = d.families(SIZE, 2)
    if not fams:
        raise Skip("needs a tracer-size axis")
    fig, axes = figure(1, 1, (5.5, 4.0))
    ax = axes[0]
    for fam in fams:
        mean, err = fam.stat("mean")
        ax.errorbar(
            fam.values, mean / GF, err / GF, marker="o", capsize=2, label=fam.label(RATE, GAMMA)
        )
    for fam, law, _ in d.size_exponents:
        aa = np.linspace(fam.values.min(), fam.values.max(), 50)
        ax.plot(aa, law.prefactor * aa**law.exponent / GF, "k--", lw=0.8)
    ax.set(xlabel="tracer diameter a [cm]", ylabel="<F> [gf]")
    ax.legend(fontsize=7, title="dashed: a^p fits, packings as blocks", title_fontsize=7)
    return fig


FIGURES = [
    FigureSpec(
        "network",
        "Fig. 1c",
        "force network of the cell at three packing fractions "
        "(line width ∝ contact normal force; force-chain members outlined), and the "
        "densest as a dark-field polariscope shows it",
        fig_network,
    ),
    FigureSpec(
        "series_rate",
        "Fig. 2",
        "force time series at up to three drive rates (the first, middle and last)",
        fig_series_rate,
    ),
    FigureSpec(
        "mean_rate",
        "Figs. 3, 4",
        "<F> and std(F) against the rate, linear and log-lin, one curve per rate family "
        "(its tracer size a and packing fraction γ in the legend)",
        fig_mean_rate,
    ),
    FigureSpec(
        "pdf_rate",
        "Fig. 5",
        "P(F) and the collapse P(F/<F>) across rates, smallest and largest tracer",
        fig_pdf_rate,
    ),
    FigureSpec(
        "spectra_rate",
        "Fig. 6",
        "power spectra across rates and their collapse ω₀P against f/ω₀",
        fig_spectra_rate,
    ),
    FigureSpec(
        "correlation",
        "Fig. 7",
        "C(t) across rates and its collapse C(Δx), Δx = v t",
        fig_correlation,
    ),
    FigureSpec(
        "avalanches",
        "Fig. 9",
        "avalanche size and duration distributions, raw and scaled by their means (log-lin)",
        fig_avalanches,
    ),
    FigureSpec(
        "avalanche_means",
        "Fig. 10",
        "mean avalanche size and duration, and their ratio, against the rate",
        fig_avalanche_means,
    ),
    FigureSpec(
        "size_duration",
        "Fig. 11",
        "2D size-duration histograms at up to three drive rates with ≥ 5 avalanches",
        fig_size_duration,
    ),
    FigureSpec(
        "avalanche_rates",
        "Fig. 12",
        "avalanche-rate distributions and k_eff from their peaks",
        fig_avalanche_rates,
    ),
    FigureSpec(
        "series_gamma",
        "Fig. 13",
        "force time series at up to three packing fractions (the first, middle and last)",
        fig_series_gamma,
    ),
    FigureSpec(
        "mean_gamma",
        "Fig. 14",
        "<F>(γ) with the fitted γ_c, and <F> − F_c against r on log-log axes",
        fig_mean_gamma,
    ),
    FigureSpec("pdf_gamma", "Fig. 15", "P(F) and P(F/<F>) across packing fractions", fig_pdf_gamma),
    FigureSpec(
        "pdf_all",
        "Fig. 16",
        "P(F/<F>) across rates (filled circles, solid lines) and packing fractions (open "
        "squares, dashed lines) together",
        fig_pdf_all,
    ),
    FigureSpec(
        "product",
        "Fig. 17",
        "the product form F = f1(a) f2(ω) f3(r) fitted to every run above γ_c, and each factor",
        fig_product,
    ),
    FigureSpec(
        "mean_size", "Fig. 18", "<F> against the tracer diameter at each rate", fig_mean_size
    ),
    FigureSpec(
        "spectra_gamma",
        "Fig. 19",
        "power spectra across packing fractions and their collapse P/<F²>",
        fig_spectra_gamma,
    ),
    FigureSpec(
        "mean_square", "Fig. 20", "<F²> against the reduced packing fraction", fig_mean_square
    ),
]
