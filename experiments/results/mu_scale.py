"""What the plate friction changes: the packing sweep run at two mu_b on the same packings.

The packing sweep (``scenes/sweeps/packing.toml``) ran at the first fit of mu_b; its repeat
``packing_mu.toml`` runs at the refit, with the same seeds, so every (gamma, packing) is a
pair.  :func:`section` reads the pairs' force ratio against gamma -- constant if mu_b only
sets the force scale, the assumption under which :mod:`experiments.results.onset` fits the
two sweeps as one experiment with mu_b as a factor.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from analysis.series import GF
from analysis.stats import mean_sem
from experiments.comparison.paper import PAPER
from experiments.comparison.run_points import RunPoint
from experiments.sweeps.grid import GAMMA, MU

from .friction import paper_eq3_gf
from .section import Section, figure, finished, md_table, note_on, progress, replica_means

#: Sweep names: the packing sweep at the first fit, and its repeat at the refit.
BASE, REPEAT = "packing", "packing_mu"


def pair_ratios(base: list[RunPoint], repeat: list[RunPoint]) -> tuple[np.ndarray, np.ndarray]:
    """Gamma and ``<F>(repeat) / <F>(base)`` of every (gamma, seed) finished in both [-]."""
    first = {(p.axis(GAMMA), p.record.get("seed")): p.summary["mean"] for p in base}
    g, r = [], []
    for p in repeat:
        key = (p.axis(GAMMA), p.record.get("seed"))
        if key in first:
            g.append(key[0]), r.append(p.summary["mean"] / first[key])
    return np.array(g, float), np.array(r, float)


def section(points: list[RunPoint]) -> Section:
    """Return the section on the packing sweep at two mu_b."""
    title = "What the plate friction changes: the packing sweep at two mu_b"
    base, repeat = finished(points, BASE), finished(points, REPEAT)
    g, ratio = pair_ratios(base, repeat)
    if g.size < 3 or len(set(g)) < 2:
        return Section(
            title,
            f"Not measured yet ({progress(points, BASE)}; {progress(points, REPEAT)}; needs "
            "pairs at >= 2 packing fractions): `dragcell sweep scenes/sweeps/packing.toml "
            "--out RUNS/packing --workers 2`, then `packing_mu.toml` (the same seeds at mu_b "
            "= 0.39 and 0.34).  No row of the page needs it while every sweep runs at the "
            "shipped mu_b (the section on the plate friction behind each sweep).",
        )
    mu0, mu1 = _one(base, MU), _one(repeat, MU)
    log = np.log(ratio)
    mean, sem = mean_sem(log)
    trend = stats.linregress(g, log)
    scale_only = abs(trend.slope) <= 2 * trend.stderr
    rows = []
    for value in sorted(set(g)):
        m, e = mean_sem(ratio[g == value])
        rows.append(
            [
                f"{value:.3g}",
                str(int(np.sum(g == value))),
                f"{m:.3f} ± {e:.3f}" if np.isfinite(e) else f"{m:.3f}",
            ]
        )
    body = [
        f"The packing sweep at mu_b = {mu1:g} (`scenes/sweeps/packing_mu.toml`, "
        f"{progress(points, REPEAT)}) against the same packings at mu_b = {mu0:g} "
        f"(`packing.toml`): the force ratio of each pair, <F>({mu1:g}) / <F>({mu0:g}):",
        md_table(["gamma", "pairs", "ratio"], rows),
        f"Over all {g.size} pairs the ratio is {np.exp(mean):.3f} (geometric mean; ln ratio "
        f"{mean:.3f} ± {sem:.3f}); a power law <F> ~ mu_b^p through it gives p = "
        f"{mean / np.log(mu1 / mu0):.2f} ± {sem / abs(np.log(mu1 / mu0)):.2f}.  Its trend "
        f"with gamma, d ln(ratio)/d gamma = {trend.slope:.2f} ± {trend.stderr:.2f} "
        "(least squares over the pairs), is "
        + (
            "within 2 standard errors of zero: **mu_b sets the force scale only** at this "
            "resolution, so the two sweeps are one experiment, analysed together with mu_b "
            "as a factor in the onset section."
            if scale_only
            else "beyond 2 standard errors: the ratio drifts with gamma, so **mu_b changes the "
            "shape of <F>(gamma) a little**, not only its scale: the onset section's factor "
            "model (mu_b scales the force) is then only an approximation."
        ),
    ]
    fig = _figure(base, repeat, g, ratio, mu0, mu1, trend, scale_only)
    return Section(title, "\n\n".join(body), (("packing_mu", fig),))


def _one(points: list[RunPoint], key: str) -> float:
    values = {p.axis(key) for p in points}
    return values.pop() if len(values) == 1 else float("nan")


def _figure(base, repeat, g, ratio, mu0, mu1, trend, scale_only):
    fig, axes = figure(1, 2, size=(10, 4.2))
    ax, axr = axes[0]
    for pts, mu, colour in ((base, mu0, "C0"), (repeat, mu1, "C1")):
        ax.plot(
            [p.axis(GAMMA) for p in pts],
            [p.summary["mean"] / GF for p in pts],
            "o",
            color=colour,
            alpha=0.3,
            ms=3,
            zorder=1,
        )
        x, m, e = replica_means(pts, GAMMA)
        ax.errorbar(
            x,
            m / GF,
            e / GF,
            fmt="o-",
            color=colour,
            capsize=2,
            ms=4,
            zorder=3,
            label=f"mu_b = {mu:g}: mean ± se (replicas light)",
        )
    grid = np.linspace(PAPER["gamma_c"], max(g.max(), 0.8), 200)
    ax.plot(
        grid,
        paper_eq3_gf(grid),
        color="C3",
        lw=2.5,
        alpha=0.45,
        zorder=2,
        label="paper Eq. 3 (ω = 5e-4 Hz)",
    )
    ax.set(
        xlabel="packing fraction γ [-]",
        ylabel="<F> [gf]",
        title="(a) <F> against γ at two plate frictions",
    )
    axr.plot(g, ratio, "o", color="0.6", ms=4, label="one packing")
    xs = np.array(sorted(set(g)))
    ms = [np.mean(ratio[g == v]) for v in xs]
    axr.plot(xs, ms, "s", color="k", ms=5, label="mean over packings")
    axr.plot(
        xs,
        np.exp(trend.intercept + trend.slope * xs),
        "-",
        color="C2",
        label=f"trend: d ln(ratio)/dγ = {trend.slope:.2f} ± {trend.stderr:.2f}",
    )
    axr.set(
        xlabel="packing fraction γ [-]",
        ylabel=f"<F>({mu1:g}) / <F>({mu0:g}) [-]",
        title="(b) paired force ratio",
    )
    lo, hi = axr.get_ylim()
    axr.set_ylim(lo, hi + 0.2 * (hi - lo))  # headroom: the note must not cover a point
    note_on(
        axr,
        "trend within 2 se of zero: a scale factor only"
        if scale_only
        else "trend beyond 2 se: the ratio drifts with γ",
    )
    handles = [h for a in (ax, axr) for h in a.get_legend_handles_labels()[0]]
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=8)
    return fig
