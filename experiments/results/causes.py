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

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.atomic import replacing
from analysis.errors import InputError, require
from analysis.onset import MIN_BOOT_BLOCKS, Interval
from analysis.percolation import span_onset
from analysis.series import GF
from analysis.stats import mean_sem
from dem_cell.hold import protocol_cost
from dem_cell.load_paths import run_load_split
from dem_cell.scene import load_scene
from experiments.comparison.run_points import RunPoint

from .section import Section, figure, finished, md_table, note_on, progress

#: The sweep whose snapshots the load split reads.
SPLIT_SWEEP = "packing_onset"
#: The slide-hold-slide protocol priced for the paper cell: slide, holds, restart window [s].
PAPER_PROTOCOL = {"slide": 20.0, "holds": (1.0, 10.0, 100.0, 1000.0), "window": 1.0}
PAPER_SCENE = Path(__file__).resolve().parents[2] / "scenes" / "paper.toml"
TITLE = "Causes, measured: where the drag goes, and ageing"


@dataclass(frozen=True)
class SplitRuns:
    """The load split of every finished run of the snapshot sweep: one entry per run.

    Shares are of the run's summed drag over its snapshots after the start-up.

    Attributes
    ----------
    gamma : (r,) ndarray
        Packing fraction [-].
    seed : (r,) ndarray of str
        Packing (seed) of the run.
    snapshots, spanning : (r,) ndarray of int
        Snapshots analysed, and those in which strong chains link the tracer to a ring [-].
    drag : (r,) ndarray
        Mean contact drag on the tracer over the snapshots [N].
    plate, walls, outside : (r,) ndarray
        Shares of the drag carried by the plate friction of the pushed cluster, by the walls
        through it, and by the disks outside it [-].
    cluster : (r,) ndarray
        Mean size of the pushed cluster [disks].
    """

    gamma: np.ndarray
    seed: np.ndarray
    snapshots: np.ndarray
    spanning: np.ndarray
    drag: np.ndarray
    plate: np.ndarray
    walls: np.ndarray
    outside: np.ndarray
    cluster: np.ndarray

    #: Column names of the stored table, units in the names.
    COLUMNS = (
        ("gamma", "packing_fraction"),
        ("seed", "seed"),
        ("snapshots", "snapshots"),
        ("spanning", "spanning_snapshots"),
        ("drag", "drag_mean_N"),
        ("plate", "plate_share"),
        ("walls", "walls_share"),
        ("outside", "outside_share"),
        ("cluster", "cluster_disks"),
    )

    @property
    def n(self) -> int:
        """Runs [-]."""
        return int(self.gamma.size)

    def write(self, path: Path, source: str) -> None:
        """Write the table as CSV, a comment line first naming what made it and its units."""
        frame = pd.DataFrame({col: getattr(self, f) for f, col in self.COLUMNS})
        with replacing(path) as tmp, open(tmp, "w", newline="") as fh:
            fh.write(
                f"# load split of {source} (dem_cell.load_paths, link threshold = the "
                "snapshot's mean disk-disk contact force; snapshots after the start-up); "
                "drag in N, shares of the summed drag, cluster in disks\n"
            )
            frame.to_csv(fh, index=False, float_format="%.6g")


def read_split(path: Path) -> SplitRuns:
    """Read a table written by :meth:`SplitRuns.write`."""
    try:
        frame = pd.read_csv(path, comment="#", dtype={"seed": str})
    except (OSError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a load-split table ({exc.__class__.__name__})") from None
    missing = [col for _, col in SplitRuns.COLUMNS if col not in frame.columns]
    require(not missing, f"{path}: not a load-split table (no column {', '.join(missing)})")
    return SplitRuns(
        **{f: frame[col].to_numpy(str if f == "seed" else float) for f, col in SplitRuns.COLUMNS}
    )


def split_runs(points: list[RunPoint]) -> SplitRuns:
    """Return the load split of every finished run among ``points`` with contact snapshots."""
    rows = []
    for p in finished(points):
        try:
            s = run_load_split(p.path)
            start = float(p.startup().series.time[0])
        except InputError:
            continue
        keep = s.time >= start
        d = s.drag[keep].sum()
        if not keep.any() or not d:
            continue
        rows.append(
            (
                p.scene.disks.packing_fraction,
                str(p.record.get("seed")),
                int(keep.sum()),
                int(s.spans[keep].sum()),
                float(s.drag[keep].mean()),
                float(s.plate[keep].sum() / d),
                float((s.inner_ring + s.outer_ring + s.pins)[keep].sum() / d),
                float(s.outside[keep].sum() / d),
                float(s.cluster[keep].mean()),
            )
        )
    cols = list(zip(*rows, strict=True)) if rows else [[]] * len(SplitRuns.COLUMNS)
    return SplitRuns(
        *(
            np.array(c, dtype=str if f == "seed" else float)
            for (f, _), c in zip(SplitRuns.COLUMNS, cols, strict=True)
        )
    )


def split_rows(split: SplitRuns) -> list[list[str]]:
    """Per packing fraction: runs, snapshots, shares of the drag, span fraction, cluster."""
    rows = []
    for g in np.unique(split.gamma):
        at = split.gamma == g
        rows.append(
            [f"{g:g}", str(int(at.sum())), str(int(split.snapshots[at].sum()))]
            + [
                _pm(getattr(split, f)[at], d)
                for f, d in (("plate", 2), ("walls", 2), ("outside", 2))
            ]
            + [
                f"{split.spanning[at].sum() / split.snapshots[at].sum():.2f}",
                _pm(split.cluster[at], 1),
                _pm(split.drag[at] / GF, 2),
            ]
        )
    return rows


def _pm(values: np.ndarray, digits: int) -> str:
    m, e = mean_sem(values)
    return f"{m:.{digits}f}" + (f" ± {e:.{digits}f}" if np.isfinite(e) else "")


def network(split: SplitRuns, *, gamma_c: Interval | None = None, n_boot: int = 200, onset=None):
    """Return the contact network's onset beside gamma_c: markdown and a figure.

    Parameters
    ----------
    split : SplitRuns
        The load split per run.
    gamma_c : Interval, optional
        The onset of <F>(gamma) (:func:`analysis.onset.onset_analysis`), to set beside it.
    n_boot : int
        Seed-bootstrap resamples of gamma_p (0 or >= 40).
    onset : analysis.percolation.SpanOnset, optional
        The fit of ``split``, if already computed (then ``n_boot`` is not used).

    Returns
    -------
    text : str
        The per-gamma table and the onset of spanning in words.
    fig : Figure or None
        Span fraction and shares against gamma (None when the onset cannot be fitted).
    """
    table = md_table(
        [
            "γ",
            "runs",
            "snapshots",
            "plate",
            "walls",
            "outside disks",
            "spans to a ring",
            "cluster [disks]",
            "drag [gf]",
        ],
        split_rows(split),
    )
    if np.unique(split.gamma).size < 4:
        return table + "\n\nThe onset of spanning needs >= 4 packing fractions.", None
    if onset is None:
        onset = span_onset(split.gamma, split.seed, split.spanning, split.snapshots, n_boot=n_boot)
    iv = onset.gamma_p
    lo, hi = onset.boot_interval()
    boot = (
        f"seed bootstrap [{lo:.3f}, {hi:.3f}]"
        if np.isfinite(lo)
        else "no seed bootstrap (not asked)"
        if n_boot == 0
        else f"no seed bootstrap ({onset.seeds} seeds; it needs >= {MIN_BOOT_BLOCKS})"
    )
    beside = ""
    if np.isfinite(onset.width):
        # gamma_p is the crossover's middle; its start is the like-for-like onset to set
        # beside gamma_c, the point where <F> starts to rise
        start = onset.centre - onset.width * np.log(9.0)
        beside = (
            f"  Spanning starts below γ_p: the logistic gives 10 % of snapshots at γ = {start:.3f}."
        )
    if gamma_c is not None:
        beside += f"  The onset of <F>(γ) is γ_c {gamma_c.text()}: the two sets " + (
            "overlap." if _overlap(iv, gamma_c) else "do not overlap."
        )
        if np.isfinite(onset.width) and np.isfinite(gamma_c.estimate):
            share = 1.0 / (1.0 + np.exp(-(gamma_c.estimate - onset.centre) / onset.width))
            beside += f"  At γ_c = {gamma_c.estimate:.3f} the logistic gives {share:.0%} spanning."
    text = (
        f"{table}\n\nThe shares are of the drag the gauge reads: 'plate' is the plate friction "
        "on the pushed cluster, 'walls' the rings' and pins' contacts with it (negative: the "
        "rings hold part of the cluster against the plate, beside the tracer), 'outside "
        "disks' what passes on to the rest of the medium.  'drag' is the mean contact force "
        "on the tracer over the snapshots."
        f"\n\n**Onset of spanning.** Strong chains (every contact >= the snapshot's mean "
        "contact force) link the tracer to a ring in half the snapshots at "
        f"**γ_p {iv.text()}** (logistic in γ fitted to {onset.runs} runs of "
        f"{onset.seeds} seeds, quasi-binomial with dispersion {onset.dispersion:.2f}, profile "
        f"set against F(1, runs − 2); {boot}; width {onset.width:.3f}).{beside}"
    )
    return text, _network_figure(split, onset, gamma_c)


def _overlap(a: Interval, b: Interval) -> bool:
    # an open end is no end: the set runs on beyond the data
    lo = [-np.inf if iv.open_lo else iv.lo for iv in (a, b)]
    hi = [np.inf if iv.open_hi else iv.hi for iv in (a, b)]
    return bool(lo[0] <= hi[1] and lo[1] <= hi[0])


def _network_figure(split: SplitRuns, onset, gamma_c: Interval | None):
    fig, ax = figure(1, 2, size=(10.5, 4.0))
    left, right = ax[0, 0], ax[0, 1]
    per = [
        (g, split.spanning[split.gamma == g].sum() / split.snapshots[split.gamma == g].sum())
        for g in np.unique(split.gamma)
    ]
    left.plot(split.gamma, split.spanning / split.snapshots, ".", color="0.6", label="runs")
    left.plot(*zip(*per, strict=True), "o", color="C0", label="all snapshots at γ")
    iv = onset.gamma_p
    if np.isfinite(onset.width):
        g = np.linspace(split.gamma.min(), split.gamma.max(), 200)
        left.plot(
            g,
            1 / (1 + np.exp(-(g - onset.centre) / onset.width)),
            "-",
            color="C0",
            label="logistic fit",
        )
    left.axvspan(iv.lo, iv.hi, color="C0", alpha=0.15, label="γ_p, 95 % set")
    if gamma_c is not None:
        left.axvspan(gamma_c.lo, gamma_c.hi, color="C3", alpha=0.12, label="γ_c of <F>")
    if iv.open_lo or iv.open_hi:
        note_on(left, "γ_p only bounded: the 95 % set reaches the edge of the data")
    left.set(
        xlabel="packing fraction γ", ylabel="snapshots spanning tracer → ring", ylim=(-0.03, 1.03)
    )
    left.legend(fontsize=7, loc="upper left")
    for f, c in (("plate", "C2"), ("walls", "C1"), ("outside", "C4")):
        means = [getattr(split, f)[split.gamma == g].mean() for g in np.unique(split.gamma)]
        right.plot(split.gamma, getattr(split, f), ".", color=c, alpha=0.3)
        right.plot(np.unique(split.gamma), means, "-o", color=c, ms=3, label=f)
    right.axhline(0, color="0.5", lw=0.5)
    right.set(xlabel="packing fraction γ", ylabel="share of the tracer's drag")
    right.legend(fontsize=7)
    return fig


def section(points: list[RunPoint]) -> Section:
    """Return the causes section: the load split of the snapshot sweep, and ageing's cost."""
    split = split_runs([p for p in points if p.sweep == SPLIT_SWEEP])
    fig = None
    if split.n:
        text, fig = network(split)
        split_text = (
            f"`{SPLIT_SWEEP}` ({progress(points, SPLIT_SWEEP)}), per packing fraction, mean ± "
            "se over packings of each run's shares of its summed drag (the onset of <F>, "
            "γ_c, is in the onset section; `dragcell gamma-c ... --network` sets the two side "
            f"by side):\n\n{text}"
        )
    else:
        split_text = (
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
            split_text,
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
    return Section(TITLE, body, (("network", fig),) if fig is not None else ())
