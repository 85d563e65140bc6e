"""Results of the packing-fraction sweep and of the plate-friction fit, as page sections.

:func:`packing_section` describes the packing sweep (<F> per gamma, its stationarity; the
onset is decided in :mod:`experiments.results.onset`);
:func:`friction_section` shows the fit of the one parameter the paper does not give
(:func:`experiments.results.friction.fit_plate_friction`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.series import GF
from analysis.stats import mean_sem
from dem_cell.scene import load_scene
from experiments.comparison.paper import PAPER
from experiments.comparison.run_points import RunPoint

from .friction import PAPER_REFERENCE_GF, fit_plate_friction
from .sections import Section, by_value, figure, finished, md_table, progress

GAMMA, MU = "disks.packing_fraction", "friction.substrate"
#: The shipped paper cell, whose plate friction the fit sets.
PAPER_SCENE = Path(__file__).parents[2] / "scenes" / "paper.toml"
#: Drive analysed by the first mu_b scan (17.5 cm runs, the 3.5 cm transient dropped) [m]: the
#: page refits mu_b on this leading window of the long runs, to show what a short scan misses.
SHORT_WINDOW_M = 0.14


def replica_means(points: list[RunPoint], key: str) -> tuple[np.ndarray, ...]:
    """Per value of ``key``: the value, <F> mean and its standard error over replicas [N].

    A value with one replica gets that run's batch-means error instead.
    """
    x, mean, err = [], [], []
    for value, group in by_value(points, key).items():
        m, e = mean_sem([p.summary["mean"] for p in group])
        if len(group) == 1:
            e = group[0].stat("mean")[1]
        x.append(value), mean.append(m), err.append(e)
    return np.array(x, float), np.array(mean), np.array(err)


def friction_section(points: list[RunPoint]) -> Section:
    """Return the section on mu_b, fitted to the paper's <F> at its reference point."""
    title = "The one unknown: the plate friction mu_b"
    done = finished(points, "friction")
    if len({p.value(MU) for p in done}) < 2:
        return Section(title, f"Not measured yet ({progress(points, 'friction')}).")
    mu = np.array([p.value(MU) for p in done])
    force = np.array([p.summary["mean"] for p in done])
    seeds = np.array([p.record.get("seed", p.value("run.seed")) for p in done])
    fit = fit_plate_friction(mu, force, seeds, PAPER_REFERENCE_GF * GF)
    rows = []
    for value, group in by_value(done, MU).items():
        m, e = mean_sem([p.summary["mean"] / GF for p in group])
        w, we = mean_sem([p.summary["std"] / p.summary["mean"] for p in group])
        rows.append([f"{value:g}", str(len(group)), f"{m:.2f} ± {e:.2f}", f"{w:.2f} ± {we:.2f}"])
    lo, hi = fit.ci
    shipped = load_scene(PAPER_SCENE).friction.substrate
    short = _short_window(done, mu, seeds)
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


def _short_window(done: list[RunPoint], mu: np.ndarray, seeds: np.ndarray) -> str | None:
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
    rel = np.array([[_lead_mean(p) / f, *_thirds(p)] for p, f in zip(done, full, strict=True)])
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
        "(17.5 cm runs at 0.3 .. 0.6) gave 0.386 [0.296, 0.476]: the packing, tracer and "
        "gauge sweeps below ran at its 0.39, and the packing sweep is repeated at the "
        "refit."
    )


def _stationarity(done: list[RunPoint]) -> str:
    """Return, as prose, <F> over each third of the runs relative to the run's whole mean."""
    bands = ((0.0, PAPER["gamma_c"]), (PAPER["gamma_c"], 0.73), (0.73, 1.0))
    parts = []
    for lo, hi in bands:
        rel = np.array([_thirds(p) for p in done if lo <= p.value(GAMMA) < hi])
        if len(rel) < 2:
            continue
        late, late_e = mean_sem(rel[:, 2] - rel[:, 1])
        band = (
            f"gamma < {hi:.3g}"
            if lo == 0
            else f"gamma >= {lo:.3g}"
            if hi == 1
            else f"{lo:.3g} <= gamma < {hi:.3g}"
        )
        parts.append(
            f"{band} ({len(rel)} runs): "
            + ", ".join(f"{m:.2f} ± {e:.2f}" for m, e in map(mean_sem, rel.T))
            + f"; last minus middle {late:+.3f} ± {late_e:.3f}"
            + (" (levels off)" if abs(late) <= 2 * late_e else " (still changing)")
        )
    return (
        "**Stationarity.** <F> over the first, middle and last third of each run, over "
        "its whole mean (mean ± se over runs; levels off when the last third is within "
        "2 se of the middle one): " + "; ".join(parts) + "."
    )


def _thirds(p: RunPoint) -> list[float]:
    """<F> over the first, middle and last third of the analysed run, over its whole mean."""
    f = p.series().force
    return [float(np.mean(t) / np.mean(f)) for t in np.array_split(f, 3)]


def _values(points: list[RunPoint], key: str) -> str:
    values = sorted({p.value(key) for p in points} - {None})
    return ", ".join(f"{v:g}" for v in values) if values else "the base scene's"


def _lead_mean(p: RunPoint) -> float:
    s = p.series()
    n = int(round(SHORT_WINDOW_M / (s.speed * s.dt)))
    return float(np.mean(s.force[:n]))


def packing_section(points: list[RunPoint]) -> Section:
    """Return the section describing the packing sweep: <F> per gamma and its stationarity.

    The onset itself is decided over every run of both packing sweeps, seeds as blocks, in
    :mod:`experiments.results.onset`; replica means and their standard errors are shown here
    only to describe the data.
    """
    title = "Packing fraction: the sweep"
    done = finished(points, "packing")
    state = progress(points, "packing")
    if not done:
        return Section(title, f"Not measured yet ({state}).")
    table = []
    for value, group in by_value(done, GAMMA).items():
        f = [p.summary["mean"] / GF for p in group]
        mm, ee = mean_sem(f)
        w, _ = mean_sem([p.summary["std"] / p.summary["mean"] for p in group])
        table.append(
            [
                f"{value:.3g}",
                str(len(group)),
                f"{mm:.2f} ± {ee:.2f}" if len(f) > 1 else f"{mm:.2f}",
                ", ".join(f"{v:.2f}" for v in f),
                f"{w:.2f}",
            ]
        )
    body = "\n\n".join(
        [
            f"Sweep `scenes/sweeps/packing.toml` ({state}): a = 1.25 cm, 10 mHz, mu_b = "
            f"{_values(done, MU)}, 40 cm analysed per run.  <F> per packing fraction (gf; mean ± "
            "standard error over replicas, the replicas' own values beside it -- the same "
            "seeds at every gamma, so the replicas are blocks, not independent samples; the "
            "onset is decided over every run below):",
            md_table(["gamma", "runs", "<F> [gf]", "replicas [gf]", "std/<F>"], table),
            *([_stationarity(done)] if all(p.path.is_file() for p in done) else []),
        ]
    )
    return Section(title, body)
