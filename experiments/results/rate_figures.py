"""The figure of the rate section: <F> against the rotation rate, with both laws.

:func:`_figure` (``rate_law.png``) draws each packing's <F> against the rate behind the means
over packings, the quasi-static range that the law is fitted on, the paper's f2 scaled to the
DEM at its slowest rate and the DEM's paired growth per decade.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.ticker import NullLocator

from analysis.series import GF
from experiments.report.paper import PAPER
from experiments.report.verdicts import Verdict

from .rate_law import (
    QUASI_STATIC_TOP_HZ,
    RateGrowth,
    RateMeans,
    _verdict,
    paper_growth,
)
from .sections import figure, note_on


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
