"""The packing-fraction sweep as a page section: <F> per gamma and its stationarity.

:func:`section` describes the packing sweep (<F> per gamma, replica means and the replicas'
own values, and how <F> changes over each third of the runs, :func:`stationarity_text`); the
onset itself is decided in :mod:`experiments.results.onset`.
"""

from __future__ import annotations

import numpy as np

from analysis.series import GF
from analysis.stats import mean_sem
from experiments.comparison.paper import PAPER
from experiments.comparison.run_points import RunPoint
from experiments.sweeps.grid import GAMMA, MU

from .section import Section, by_value, finished, md_table, progress, run_thirds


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


def _values(points: list[RunPoint], key: str) -> str:
    values = sorted({p.axis(key) for p in points})
    return ", ".join(f"{v:g}" for v in values) if values else "the base scene's"


def section(points: list[RunPoint]) -> Section:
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
            *([stationarity_text(done)] if all(p.path.is_file() for p in done) else []),
        ]
    )
    return Section(title, body)
