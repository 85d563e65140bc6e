"""The packing-fraction sweep as a page section: <F> per gamma and its stationarity.

:func:`section` describes the page's packing family (the onset sweep and its top-up,
:func:`~experiments.results.section.packing_family`) (<F> per gamma, replica means and the replicas'
own values, and how <F> changes over each third of the runs, :func:`stationarity_text`); the
onset itself is decided in :mod:`experiments.results.onset`.
"""

from __future__ import annotations

import numpy as np

from analysis.series import GF
from analysis.stats import mean_sem
from experiments.comparison.paper import PAPER
from experiments.comparison.run_points import RunPoint
from experiments.sweeps.grid import GAMMA, MU, RATE

from .section import (
    GRID_GAMMA,
    PACKING_FAMILIES,
    PAPER_GAMMA,
    Section,
    by_value,
    family_progress,
    in_paper_range,
    md_table,
    packing_family,
    run_thirds,
)


def stationarity_text(done: list[RunPoint]) -> str:
    """Return, as prose, <F> over each third of the runs relative to the run's whole mean."""
    bands = ((0.0, PAPER["gamma_c"]), (PAPER["gamma_c"], 0.73), (0.73, 1.0))
    parts = []
    for lo, hi in bands:
        rel = np.array([run_thirds(p) for p in done if lo <= p.scene.disks.packing_fraction < hi])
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


def _values(points: list[RunPoint], key: str, scale: float = 1.0) -> str:
    values = sorted({scale * p.axis(key) for p in points})
    return ", ".join(f"{v:g}" for v in values) if values else "the base scene's"


def section(points: list[RunPoint]) -> Section:
    """Return the section describing the packing family: <F> per gamma and its stationarity.

    The family is :func:`~experiments.results.section.packing_family` (the onset sweep and its
    top-up when they have run).  The onset itself is decided over every run, seeds as blocks,
    in :mod:`experiments.results.onset`; replica means and their standard errors are shown
    here only to describe the data, and the stationarity bands use only the paper's range.
    """
    title = "Packing fraction: the sweep"
    done, sweeps = packing_family(points)
    if not done:
        return Section(
            title,
            f"Not measured yet ({family_progress(points, PACKING_FAMILIES[0])}).  Measure it with "
            + " then ".join(
                f"`dragcell sweep scenes/sweeps/{s}.toml --out RUNS/{s} --workers 2`"
                for s in PACKING_FAMILIES[0]
            )
            + ".",
        )
    table = []
    for value, group in by_value(done, GAMMA).items():
        f = [p.summary["mean"] / GF for p in group]
        mm, ee = mean_sem(f)
        w, _ = mean_sem([p.summary["std"] / p.summary["mean"] for p in group])
        table.append(
            [
                f"{value:.3g}" + ("" if in_paper_range(group) else " (outside)"),
                str(len(group)),
                f"{mm:.2f} ± {ee:.2f}" if len(f) > 1 else f"{mm:.2f}",
                ", ".join(f"{v:.2f}" for v in f),
                f"{w:.2f}",
            ]
        )
    inside = in_paper_range(done)
    files = ", ".join(f"`scenes/sweeps/{s}.toml`" for s in sweeps)
    body = "\n\n".join(
        [
            f"Sweeps {files} ({family_progress(points, sweeps)}): a = 1.25 cm, "
            f"{_values(done, RATE, 1e3)} mHz, mu_b = {_values(done, MU)}, 40 cm analysed per "
            f"run, {len({p.scene.run.seed for p in done})} packings (seeds), each used at every "
            "γ it reaches.  <F> per packing fraction (gf; mean ± standard error over replicas, "
            "the replicas' own values beside it -- the same seeds at every gamma, so the "
            "replicas are blocks, not independent samples; the onset is decided over every run "
            f"below).  The paper's range is γ = {PAPER_GAMMA[0]} .. {PAPER_GAMMA[1]} (Sec. II), "
            f"{GRID_GAMMA[0]:g} .. {GRID_GAMMA[1]:g} on the sweeps' grid: the claims about it "
            f"use only its {len(inside)} runs; the rows marked outside belong to the onset "
            "section (below the range) and to the jamming regime (above it).",
            md_table(["gamma", "runs", "<F> [gf]", "replicas [gf]", "std/<F>"], table),
            *([stationarity_text(inside)] if all(p.path.is_file() for p in inside) else []),
        ]
    )
    return Section(title, body)
