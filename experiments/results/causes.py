"""Causes of the disagreements, measured: where the drag goes, and whether the DEM ages.

Two measurements the lab cannot make and the DEM can:

- *Where the drag goes* (:func:`dem_cell.load_paths.run_load_split`): the tracer's load split,
  snapshot by snapshot, into what the walls take through the pushed cluster, what passes to the
  rest of the medium, and what the plate friction of the pushed cluster carries, with the
  fraction of snapshots in which a strong chain spans from the tracer to a ring.  Per packing
  fraction it is a candidate for gamma_c from the contact network.  It needs runs with several
  snapshots; the sweep it reads is :data:`SPLIT_SWEEP` (``scenes/sweeps/packing_onset.toml``,
  a snapshot every 5 s).
- *Ageing* (:mod:`dem_cell.hold`): slide-hold-slide, the restart peak against the hold time.
  The page gives its cost in the paper cell and the tiny scene's result; the paper cell has
  not been run.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from analysis.errors import InputError
from analysis.stats import mean_sem
from dem_cell.hold import protocol_cost
from dem_cell.load_paths import run_load_split
from dem_cell.scene import load_scene
from experiments.report.data import RunPoint

from .sections import Section, finished, md_table, progress

#: The sweep whose snapshots the load split reads.
SPLIT_SWEEP = "packing_onset"
#: The slide-hold-slide protocol priced for the paper cell: slide, holds, restart window [s].
PAPER_PROTOCOL = {"slide": 20.0, "holds": (1.0, 10.0, 100.0, 1000.0), "window": 1.0}
PAPER_SCENE = Path(__file__).resolve().parents[2] / "scenes" / "paper.toml"
TITLE = "Causes, measured: where the drag goes, and ageing"


def split_rows(points: list[RunPoint]) -> list[list[str]]:
    """Per packing fraction: shares of the summed drag, span fraction, cluster size."""
    per_gamma: dict[float, list] = defaultdict(list)
    for p in points:
        try:
            s = run_load_split(p.path)
        except InputError:
            continue
        d = s.drag.sum()
        if d:
            per_gamma[p.value("disks.packing_fraction")].append(
                (
                    s.plate.sum() / d,
                    (s.inner_ring + s.outer_ring + s.pins).sum() / d,
                    s.outside.sum() / d,
                    s.spans.mean(),
                    s.cluster.mean(),
                    s.time.size,
                )
            )
    rows = []
    for g, runs in sorted(per_gamma.items()):
        cols = np.array(runs)
        rows.append(
            [f"{g:g}", str(len(runs)), str(int(cols[:, 5].sum()))]
            + [_pm(cols[:, i], d) for i, d in ((0, 2), (1, 2), (2, 2), (3, 2), (4, 1))]
        )
    return rows


def _pm(values: np.ndarray, digits: int) -> str:
    m, e = mean_sem(values)
    return f"{m:.{digits}f}" + (f" ± {e:.{digits}f}" if np.isfinite(e) else "")


def section(points: list[RunPoint]) -> Section:
    """Return the causes section: the load split of the snapshot sweep, and ageing's cost."""
    done = finished(points, SPLIT_SWEEP)
    rows = split_rows(done) if done else []
    if rows:
        split = (
            f"`{SPLIT_SWEEP}` ({progress(points, SPLIT_SWEEP)}), per packing fraction, mean ± "
            "se over packings of each run's shares of its summed drag:\n\n"
            + md_table(
                [
                    "γ",
                    "runs",
                    "snapshots",
                    "plate",
                    "walls",
                    "outside disks",
                    "spans to a ring",
                    "cluster [disks]",
                ],
                rows,
            )
        )
    else:
        split = (
            f"Not measured yet: needs finished runs of `{SPLIT_SWEEP}` with snapshots "
            f"({progress(points, SPLIT_SWEEP)}); `dem_cell.load_paths.run_load_split(RUN.h5)` "
            "gives it per run."
        )
    cost = protocol_cost(
        load_scene("scenes/paper.toml"),
        PAPER_PROTOCOL["holds"],
        slide=PAPER_PROTOCOL["slide"],
        window=PAPER_PROTOCOL["window"],
    )
    holds = " ".join(f"{h:g}" for h in PAPER_PROTOCOL["holds"])
    body = "\n\n".join(
        [
            "**Where the drag goes** (`dem_cell.load_paths`, docs/dem_cell.md).  Snapshot by "
            "snapshot, the pushed cluster (disks on the tracer and those linked to them by "
            "contacts above the snapshot's mean contact force) balances its torque about the "
            "cell's centre exactly: the drag = walls + outside disks + plate friction of the "
            "cluster (+ the contact torque about the tracer's centre).  A plowing tracer has its "
            "load on the plate; a chain-carried one on the walls.  'Spans to a ring' is the "
            "fraction of snapshots in which the strong cluster touches a ring: its rise with γ "
            "is a microscopic candidate for γ_c.",
            split,
            "**Ageing** (`dem_cell.hold`, `dragcell slide-hold-slide`).  Drive, stop the plate "
            "for t_w, restart, record the force peak against t_w (Dieterich; Marone 1998).  The "
            "paper ascribes its 0.18 <F> per decade to ageing; rigid Coulomb contacts carry no "
            "state, so the DEM's peak should not grow with t_w.  On the tiny scene "
            "(tests/dem_cell/test_hold.py) the restart peaks after 0.05 s and 1 s holds agree to "
            "1e-8 N against a 0.6 mN spread of the force's window maxima: flat.  In the paper "
            f"cell (`dragcell slide-hold-slide scenes/paper.toml --holds {holds} --slide-s "
            f"{PAPER_PROTOCOL['slide']:g} --window-s {PAPER_PROTOCOL['window']:g}`) the estimate "
            f"is {cost.steps} steps, ~{cost.core_hours:.2g} core-hours; not run yet.",
        ]
    )
    return Section(TITLE, body)
