"""The report's figures of the tracer size and the product form: the paper's Figs. 17 and 18.

The product form F = f1(a) f2(omega) f3(r) fitted to the DEM with each of its factors, and <F>
against the tracer diameter at each rate; each ``fig_*`` takes a
:class:`~experiments.comparison.families.ReportData` and returns a figure or raises
:class:`~experiments.report.panels.Skip`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from analysis.critical import reduced_packing
from analysis.series import GF
from experiments.comparison.families import ReportData
from experiments.comparison.run_points import GAMMA, RATE, SIZE

from .panels import Skip, figure


def fig_product(d: ReportData) -> Figure:
    """Fit the product form F = f1(a) f2(omega) f3(r) to the DEM (paper Fig. 17)."""
    fit = d.product_fit
    if fit is None or len(fit.fitted) < 2:
        raise Skip("needs points above γ_c that vary along at least two of a, ω and γ")
    pts = fit.points
    a = np.array([p.value(SIZE) for p in pts])
    w = np.array([p.value(RATE) for p in pts])
    r = reduced_packing(np.array([p.value(GAMMA) for p in pts]), fit.gamma_c)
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
    for fam, law in d.size_exponents:
        aa = np.linspace(fam.values.min(), fam.values.max(), 50)
        ax.plot(aa, law.prefactor * aa**law.exponent / GF, "k--", lw=0.8)
    ax.set(xlabel="tracer diameter a [cm]", ylabel="<F> [gf]")
    ax.legend(fontsize=7, title="dashed: a^p fits", title_fontsize=7)
    return fig
