"""Causes of the disagreements, measured: where the drag goes, single contacts, ageing.

Three measurements the lab cannot make and the DEM can:

- *Where the drag goes* (:func:`dem_cell.load_paths.run_load_split`): the tracer's load split,
  snapshot by snapshot, into what the walls take through the pushed cluster, what passes to the
  rest of the medium, and what the plate friction of the pushed cluster carries, with the
  fraction of snapshots in which a strong chain spans from the tracer to a ring.  Per packing
  fraction it is a candidate for gamma_c from the contact network.  It needs runs with several
  snapshots; the sweeps it reads are :data:`SPLIT_SWEEPS` (the page's packing family,
  ``scenes/sweeps/packing_onset.toml``, its top-up and ``packing_mu``, a snapshot every 5 s).
- *The tracer's single contacts* (:func:`tail_section`,
  :func:`dem_cell.load_paths.run_tracer_contacts`): the excess CV of the individual contact
  forces on the tracer, of their instantaneous sums and of a sum of n independent exponentials
  (:func:`analysis.tails.gamma_sum_cv`), beside the gauge's, on the runs of the tail row of
  P(F/<F>); it gives that row's note its measured cause.
- *Ageing or relaxation at rest* (:mod:`dem_cell.hold`, :func:`ageing_section`):
  slide-hold-slide, the restart peak and the force the resting network still holds against
  the hold time, read from the JSON files ``dragcell slide-hold-slide`` writes (the page reads
  them from ``RUNS/ageing/*.json``), judged against the paper's mechanism for its rate growth
  (thresholds decaying ~ log t, 0.18 <F> per decade).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from analysis.atomic import replacing
from analysis.errors import InputError, require
from analysis.inference import ClusterEstimate, cluster_bootstrap
from analysis.laws import Interval
from analysis.onset import MIN_BOOT_BLOCKS
from analysis.percolation import span_onset
from analysis.series import GF
from analysis.stats import mean_sem
from analysis.tails import gamma_sum_cv, tail_shape
from dem_cell.hold import SlideHoldSlide, protocol_cost
from dem_cell.load_paths import run_load_split, run_tracer_contacts
from dem_cell.scene import load_scene
from experiments.comparison.blocked import centre, run_values, tail_cv
from experiments.comparison.paper import PAPER_RATE_PER_DECADE
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import TOL

from .long_runs import PROGRAMME_CM
from .long_runs import SWEEP as LONG_SWEEP
from .section import (
    PACKING_FAMILIES,
    Section,
    claim_families,
    family_progress,
    figure,
    finished,
    md_table,
    note_on,
)

#: The sweeps whose snapshots the load split reads: the page's packing family (one experiment,
#: their seeds shared across gamma), the first named in the texts.
SPLIT_SWEEPS = PACKING_FAMILIES[0]
SPLIT_SWEEP = SPLIT_SWEEPS[0]
#: The slide-hold-slide protocol priced for the paper cell: slide, holds, restart window [s].
PAPER_PROTOCOL = {"slide": 20.0, "holds": (0.3, 3.0, 30.0, 300.0), "window": 1.0}
PAPER_SCENE = Path(__file__).resolve().parents[2] / "scenes" / "paper.toml"
TITLE = "Causes, measured: where the drag goes"
AGEING_TITLE = "Causes, measured: ageing and relaxation at rest (slide-hold-slide)"
#: Where the page's runs directory keeps the slide-hold-slide results.
AGEING_DIR = "ageing"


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
    """Return the causes section: the load split of the snapshot sweeps."""
    split = split_runs([p for p in points if p.sweep in SPLIT_SWEEPS])
    state = family_progress(points, SPLIT_SWEEPS)
    fig = None
    if split.n:
        text, fig = network(split)
        split_text = (
            f"{state}; per packing fraction, mean ± "
            "se over packings of each run's shares of its summed drag (the onset of <F>, "
            "γ_c, is in the onset section; `dragcell gamma-c ... --network` sets the two side "
            f"by side):\n\n{text}"
        )
    else:
        split_text = (
            f"Not measured yet: needs finished runs of `{SPLIT_SWEEP}` with snapshots "
            f"({state}; `dragcell sweep scenes/sweeps/{SPLIT_SWEEP}.toml --out "
            f"RUNS/{SPLIT_SWEEP} --workers 2`); `dem_cell.load_paths.run_load_split(RUN.h5)` "
            "gives it per run."
        )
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
        ]
    )
    return Section(TITLE, body, (("network", fig),) if fig is not None else ())


def read_ageing(path: Path) -> tuple[SlideHoldSlide, dict]:
    """Read one ``dragcell slide-hold-slide`` result: the protocol's numbers and its scene."""
    try:
        data = json.loads(Path(path).read_text())
        r = SlideHoldSlide(
            np.asarray(data["hold"], float),
            np.asarray(data["peak"], float),
            float(data["steady"]),
            float(data["steady_peak"]),
            float(data["noise"]),
            int(data["windows"]),
            float(data["window"]),
            float(data["slope"]),
            float(data["stopped"]),
            np.asarray(data["held"], float),
            float(data["relaxation"]),
        )
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{path}: not a slide-hold-slide result ({exc})") from None
    return r, data.get("scene_table") or {}


def ageing_section(paths: list[Path]) -> Section:
    """Return the slide-hold-slide section: restart peaks and held forces against t_w.

    Parameters
    ----------
    paths : list of Path
        Result files of ``dragcell slide-hold-slide`` (one packing each); none gives the
        protocol's cost and command.

    Returns
    -------
    Section
        Per packing: the restart peak's and the held force's change per decade of t_w, in
        units of the steady <F>, against the noise and against the paper's mechanism; the
        figure ``ageing``.  No verdict row: the paper proposes relaxation as a possible cause
        of its rate growth (Sec. IV), it does not measure it; the rate row points here.
    """
    holds = " ".join(f"{h:g}" for h in PAPER_PROTOCOL["holds"])
    command = (
        f"`dragcell slide-hold-slide scenes/paper.toml --holds {holds} --slide-s "
        f"{PAPER_PROTOCOL['slide']:g} --window-s {PAPER_PROTOCOL['window']:g} --set "
        f"run.seed=K --out RUNS/{AGEING_DIR}/seedK.json`"
    )
    intro = (
        "Drive, stop the plate for t_w, restart; record the force the resting network still "
        "holds at the end of the hold (Hartley et al.'s measurement, which the paper cites) "
        "and the force peak on restart (Dieterich; Marone 1998), each from the same sheared "
        "state, so the holds differ in t_w only.  The paper ascribes its 0.18 <F> per decade "
        "of rate to a network that relaxes: thresholds decaying as 1 - log t / log t_0 "
        "(Sec. IV), under which the held force and the restart peak fall by ~"
        f"{PAPER_RATE_PER_DECADE:.2f} <F> per decade of t_w.  Dieterich ageing would make the "
        "peak rise instead.  Rigid Coulomb contacts carry no state, so the DEM's should stay "
        "flat.  The noise of one peak is the spread of the largest force in windows of the "
        "restart's length during the steady slide; a change counts when it exceeds 2 noise."
    )
    if not paths:
        cost = protocol_cost(
            load_scene(PAPER_SCENE),
            PAPER_PROTOCOL["holds"],
            slide=PAPER_PROTOCOL["slide"],
            window=PAPER_PROTOCOL["window"],
        )
        return Section(
            AGEING_TITLE,
            f"{intro}\n\nNot measured yet in the paper cell: {command} (estimate "
            f"{cost.steps} steps, ~{cost.core_hours:.2g} core-hours per packing).",
        )
    results = [(Path(p).stem, *read_ageing(p)) for p in paths]
    rows, findings = [], []
    for name, r, table in results:
        f = r.steady
        predicted = -PAPER_RATE_PER_DECADE * f * r.decades  # the paper's mechanism [N]
        held_out = abs(r.relaxation_change - predicted) > 2 * r.noise
        peak_out = abs(r.change - predicted) > 2 * r.noise
        findings.append((r.flat, abs(r.relaxation_change) <= 2 * r.noise, held_out, peak_out))
        gamma = (table.get("disks") or {}).get("packing_fraction", math.nan)
        rows.append(
            [
                name,
                f"{gamma:g}",
                ", ".join(f"{h:g}" for h in r.hold),
                f"{f / GF:.2f}",
                f"{r.noise / f:.3f}",
                ", ".join(f"{v / f:.3f}" for v in r.peak),
                f"{r.change / f:+.3f}",
                ", ".join(f"{v / f:.3f}" for v in r.held),
                f"{r.relaxation_change / f:+.3f}",
                f"{predicted / f:+.3f}",
            ]
        )
    table = md_table(
        [
            "packing",
            "γ",
            "t_w [s]",
            "steady <F> [gf]",
            "noise/<F>",
            "restart peak/<F>",
            "peak change/<F>",
            "held/<F>",
            "held change/<F>",
            "paper's mechanism/<F>",
        ],
        rows,
    )
    n = len(findings)
    flat = sum(a and b for a, b, _, _ in findings)
    excluded = sum(c and d for _, _, c, d in findings)
    # every hold restarts from the same sheared state of a deterministic code: the holds are a
    # paired comparison with no sampling noise between them, so their spread is the yardstick
    spreads = [float(max(np.ptp(r.peak), np.ptp(r.held)) / r.steady) for _, r, _ in results]
    paired_out = 0
    for (_, r, _), sp in zip(results, spreads, strict=True):
        predicted = -PAPER_RATE_PER_DECADE * r.steady * r.decades  # [N]
        paired_out += all(
            abs(change - predicted) > 2 * sp * r.steady
            for change in (r.change, r.relaxation_change)
        )
    drops = ", ".join(f"{(r.stopped - r.held[0]) / r.steady:.2f}" for _, r, _ in results)
    shortest = min(float(r.hold[0]) for _, r, _ in results)
    drop = (
        "The force does relax at rest, fast: from the plate's stop to the end of the "
        f"shortest hold ({shortest:g} s) it falls by {drops} <F>, a drop the protocol does "
        "not resolve in t_w.  "
        if all(math.isfinite(r.stopped) for _, r, _ in results)
        else ""
    )
    summary = (
        f"**{flat} of {n} packings flat**: the holds of one packing agree to {max(spreads):.1e} "
        "<F> at most (peak and held force), and every hold restarts from the same sheared "
        "state, so that spread is the comparison's own noise.  Against it the paper's "
        f"relaxation (both falling by {PAPER_RATE_PER_DECADE:.2f} <F> per decade) is "
        f"excluded in {paired_out} of {n}.  Against the spread of the force maxima in the "
        "steady slide (a yardstick for states that differ, which these do not) it is "
        f"excluded beyond 2 noise in {excluded} of {n}.  "
        + drop
        + (
            f"Between {shortest:g} s and {max(float(r.hold[-1]) for _, r, _ in results):g} s "
            "of rest the DEM's network neither ages nor relaxes: the slow relaxation the "
            "paper proposes for its rate growth is absent from the DEM -- the measured cause "
            "of the rate row's disagreement."
            if flat == n
            else "The holds do not all agree with a network without time dependence: see the table."
        )
    )
    return Section(
        AGEING_TITLE,
        "\n\n".join([intro, f"Runs: {command}.", table, summary]),
        (("ageing", _ageing_figure(results)),),
    )


def _ageing_figure(results):
    fig, axes = figure(size=(5.5, 3.6))
    ax = axes[0, 0]
    for i, (name, r, _) in enumerate(results):
        color = f"C{i}"
        ax.plot(r.hold, r.peak / r.steady, "o-", color=color, label=f"{name}: restart peak")
        ax.plot(r.hold, r.held / r.steady, "s--", color=color, label=f"{name}: held force")
        ax.axhspan(
            (r.steady_peak - 2 * r.noise) / r.steady,
            (r.steady_peak + 2 * r.noise) / r.steady,
            color=color,
            alpha=0.08,
        )
    r0 = results[0][1]
    t = np.geomspace(r0.hold[r0.hold > 0].min(), r0.hold.max(), 20)
    start = r0.held[0] / r0.steady
    ax.plot(
        t,
        start - PAPER_RATE_PER_DECADE * np.log10(t / t[0]),
        ":",
        color="k",
        label=f"paper's relaxation, -{PAPER_RATE_PER_DECADE:.2f} <F>/decade",
    )
    ax.set(
        xscale="log",
        xlabel="hold time t_w [s]",
        ylabel="force / steady <F>",
        title="Slide-hold-slide in the paper cell",
    )
    ax.legend(fontsize=6)
    return fig


TAIL_TITLE = "Causes, measured: the tracer's single contacts and the light tail of P(F/<F>)"


@dataclass(frozen=True)
class ContactTail:
    """The excess CV above 1 of the tracer's contact forces, pooled over the packing family.

    Every estimate pools the runs' values (each scaled by its run mean) and resamples whole
    packings (seeds): a run has ~7 snapshots of 2-3 contacts, too few for a tail of its own.

    Attributes
    ----------
    single : ClusterEstimate
        Single contacts' drag components f/<f> [-].
    normal : ClusterEstimate
        The same contacts' normal force magnitudes over their run mean [-].
    summed : ClusterEstimate
        The instantaneous sum over a snapshot's contacts, D/<D> [-].
    gauge_at : ClusterEstimate
        The gauge's F/<F> at the snapshot times (linear interpolation in its series) [-].
    gamma : ClusterEstimate
        A sum of n independent exponentials at the measured distribution of n
        (:func:`analysis.tails.gamma_sum_cv`) [-].
    gauge : ClusterEstimate
        The tail row's statistic on the same runs: the mean over runs of each run's excess CV
        of its gauge series F/<F> [-].
    gauge_pooled : float
        The gauge's whole series F/<F> pooled over the runs, like the contacts (no interval:
        a resample of every sample of every run is costly) [-].
    counts : (k,) ndarray of int
        Snapshots with n = 0, 1, 2, ... contacts on the tracer [-].
    runs, contacts : int
        Runs and contacts pooled [-].
    per_gamma : tuple of (float, int, float, float, float, float)
        Per packing fraction: gamma, contacts, excess CV of f/<f> and its bootstrap error
        over contacts, mean n, Gamma(n) prediction [-].
    """

    single: ClusterEstimate
    normal: ClusterEstimate
    summed: ClusterEstimate
    gauge_at: ClusterEstimate
    gamma: ClusterEstimate
    gauge: ClusterEstimate
    gauge_pooled: float
    counts: np.ndarray
    runs: int
    contacts: int
    per_gamma: tuple[tuple[float, int, float, float, float, float], ...]

    @property
    def mean_n(self) -> float:
        """Mean contacts on the tracer per snapshot [-]."""
        return float((np.arange(self.counts.size) * self.counts).sum() / self.counts.sum())


def _pooled_cv(x: np.ndarray) -> float:
    return tail_shape(x, threshold=1.0, n_boot=2).cv


def contact_tail(points: list[RunPoint], *, n_boot: int = 1000) -> ContactTail | None:
    """Measure the tail of the tracer's single and summed contact forces on ``points``.

    Parameters
    ----------
    points : list of RunPoint
        The runs of the tail row (the page's packing family in the paper's range).
    n_boot : int
        Seed-bootstrap resamples (>= 100).

    Returns
    -------
    ContactTail or None
        None when fewer than two runs with snapshots after the start-up are among ``points``.
    """
    runs = []
    for p in finished(points):
        series = p.series()
        try:
            c = run_tracer_contacts(p.path, start=float(series.time[0]))
        except InputError:
            continue
        if c.drag.size:
            f = series.force / series.force.mean()
            runs.append((p, c, np.interp(c.time, series.time, f), f))
    if len(runs) < 2:
        return None
    whole = _pooled_cv(np.concatenate([f for *_, f in runs]))
    runs = [r[:3] for r in runs]
    seeds = [p.scene.run.seed for p, _, _ in runs]

    def pooled(get, statistic=_pooled_cv):
        values = np.concatenate([get(c, at) for _, c, at in runs])
        blocks = np.concatenate(
            [np.full(get(c, at).size, s) for s, (_, c, at) in zip(seeds, runs, strict=True)]
        )
        return cluster_bootstrap(values, blocks, statistic, n_boot=n_boot)

    counts = np.concatenate([c.count for _, c, _ in runs])
    per_gamma = []
    gammas = np.array([p.scene.disks.packing_fraction for p, _, _ in runs])
    for g in np.unique(gammas):
        mine = [c for (_, c, _), gg in zip(runs, gammas, strict=True) if gg == g]
        f = np.concatenate([c.drag for c in mine])
        n = np.concatenate([c.count for c in mine])
        shape = tail_shape(f, threshold=1.0, n_boot=200)
        per_gamma.append(
            (float(g), int(f.size), shape.cv, shape.cv_err, float(n.mean()), gamma_sum_cv(n))
        )
    return ContactTail(
        single=pooled(lambda c, at: c.drag),
        normal=pooled(lambda c, at: c.normal),
        summed=pooled(lambda c, at: c.total),
        gauge_at=pooled(lambda c, at: at),
        gamma=pooled(lambda c, at: c.count.astype(float), gamma_sum_cv),
        gauge=centre(run_values([p for p, _, _ in runs], lambda p: tail_cv(p.series().force))),
        gauge_pooled=whole,
        counts=np.bincount(counts),
        runs=len(runs),
        contacts=int(sum(c.drag.size for _, c, _ in runs)),
        per_gamma=tuple(per_gamma),
    )


@dataclass(frozen=True)
class RunLengthTail:
    """The gauge's excess CV over whole long runs against windows of the programme's length.

    Attributes
    ----------
    ids : tuple of str
        The long runs [-].
    window_cm : float
        Window of drive, the programme's analysed length [cm].
    whole, windowed : (r,) ndarray
        Per run: excess CV of F/<F> over the whole analysed run, and the mean over its
        windows (each scaled by its own mean, as a programme run is) [-].
    drive_cm : float
        Shortest analysed drive of the runs [cm].
    gamma : float
        Packing fraction of the runs (the sweep's one condition) [-].
    """

    ids: tuple[str, ...]
    window_cm: float
    whole: np.ndarray
    windowed: np.ndarray
    drive_cm: float
    gamma: float

    def change(self) -> tuple[float, float]:
        """Mean over runs of whole - windowed, and its 95 % Student half-width [-]."""
        d = self.whole - self.windowed
        if d.size < 2:
            return float(d.mean()), float("nan")
        return float(d.mean()), float(
            stats.t.ppf(0.975, d.size - 1) * d.std(ddof=1) / np.sqrt(d.size)
        )


def run_length_tail(points: list[RunPoint]) -> RunLengthTail | None:
    """Measure the tail CV against run length on the finished ``long_runs`` points.

    Returns None with fewer than two runs at least twice the programme's length.
    """
    ids, whole, windowed, drives, gammas = [], [], [], [], []
    for p in finished(points, LONG_SWEEP):
        s = p.series()
        drive = 100 * s.speed * (s.time - s.time[0])  # [cm]
        k = int(drive[-1] // PROGRAMME_CM)
        if k < 2:
            continue
        cuts = [
            tail_cv(s.force[(drive >= i * PROGRAMME_CM) & (drive < (i + 1) * PROGRAMME_CM)])
            for i in range(k)
        ]
        ids.append(p.id)
        whole.append(tail_cv(s.force))
        windowed.append(float(np.nanmean(cuts)))
        drives.append(float(drive[-1]))
        gammas.append(p.scene.disks.packing_fraction)
    if len(ids) < 2:
        return None
    return RunLengthTail(
        tuple(ids),
        PROGRAMME_CM,
        np.array(whole),
        np.array(windowed),
        min(drives),
        float(np.mean(gammas)),
    )


def _ci(est: ClusterEstimate) -> str:
    return f"{est.estimate:.3f} [{est.ci[0]:.3f}, {est.ci[1]:.3f}]"


def _apart(a: ClusterEstimate, b: ClusterEstimate) -> bool:
    return bool(a.ci[1] < b.ci[0] or b.ci[1] < a.ci[0])


def tail_section(points: list[RunPoint]) -> Section:
    """Return the section on the tracer's single contacts and the light tail of P(F/<F>).

    Reads the runs of the tail row (``claim_families(points)["packing"]``); when it measures,
    it gives the tail row's note its measured cause (:attr:`Section.causes`, key ``light``).
    """
    return tail_text(contact_tail(claim_families(points)["packing"]), run_length_tail(points))


def tail_text(t: ContactTail | None, length: RunLengthTail | None = None) -> Section:
    """Return the section of :func:`tail_section` from its measurements (None: not measured)."""
    untested = (
        "Possible cause not tested here: a few diameters of drive per run sample few chain "
        "failures, which cuts the tail short."
    )
    length_par = (
        "**Run length** (the second possible cause, a few chain failures per run): not "
        f"measured yet; needs >= 2 finished runs of `{LONG_SWEEP}` at least "
        f"{2 * PROGRAMME_CM:g} cm long."
    )
    if length is not None:
        d, h = length.change()
        gap = 1 - (t.gauge.estimate if t is not None else float("nan"))
        reaches = np.isfinite(h) and np.isfinite(gap) and d + h >= gap
        words = (
            "cannot be judged without the row's runs"
            if not np.isfinite(gap) or not np.isfinite(h)
            else "could account for the gap"
            if reaches
            else f"does not close the gap of {gap:.3f} to 1 at this length"
        )
        length_par = (
            f"**Run length** (the second possible cause, a few chain failures per run): in "
            f"the {len(length.ids)} runs of `{LONG_SWEEP}` ({length.drive_cm:.0f} cm of drive "
            f"each, one condition: γ = {length.gamma:g}), the gauge's excess CV over the "
            "whole run is "
            f"{', '.join(f'{v:.3f}' for v in length.whole)} and the mean over its "
            f"{length.window_cm:g} cm windows (the programme's length) "
            f"{', '.join(f'{v:.3f}' for v in length.windowed)}: a run "
            f"{length.drive_cm / length.window_cm:.1f}x longer changes it by {d:+.3f} ± {h:.3f} "
            f"(95 %, Student over runs).  Criterion: run length accounts for the light tail "
            f"when the interval of that change reaches the gap from the row's value to 1; it "
            f"{words}."
        )
        untested = (
            f"Run length measured too (same section, at γ = {length.gamma:g} only): "
            f"{length.drive_cm / length.window_cm:.1f}x longer runs change the gauge's excess "
            f"CV by {d:+.3f} ± {h:.3f}, "
            + ("enough to reach 1." if reaches else "not enough to reach 1.")
        )
    intro = (
        "The gauge force sums the contacts on the tracer, and a sum of a few independent "
        "exponentials has a lighter tail than one: does that make the DEM's P(F/<F>) lighter "
        "than exponential?  From every contact snapshot of the tail row's runs "
        "(`dem_cell.load_paths.run_tracer_contacts`), each contact's force on the tracer along "
        "the drive -- the terms whose sum is the drag the gauge reads -- scaled by its run's "
        "mean, and n, the contacts per snapshot.  The normal force magnitudes (the quantity of "
        "the exponential law of Radjai et al. and Mueth et al.) are shown beside them.  Every "
        "excess CV is the tail row's statistic (`analysis.tails.tail_shape` above 1) on the "
        "runs' values pooled, since a run holds only ~7 snapshots of 2-3 contacts; 95 % "
        "intervals resample whole packings (seeds).  The prediction for a sum of n independent "
        "exponentials is exact (`analysis.tails.gamma_sum_cv`: a Gamma(n) variable, n drawn "
        "from the measured counts)."
    )
    if t is None:
        return Section(
            TAIL_TITLE,
            f"{intro}\n\nNot measured yet: needs finished runs of the packing family with "
            f"contact snapshots.\n\n{length_par}",
        )
    estimates = (t.single, t.normal, t.summed, t.gauge_at, t.gamma, t.gauge)
    if not all(np.isfinite(e.ci).all() for e in estimates):
        # one packing: no packing-to-packing scatter to set an interval, so no judgement
        return Section(
            TAIL_TITLE,
            f"{intro}\n\nNot judged: {t.runs} runs of "
            f"{t.single.clusters} packing(s); the intervals resample packings and need >= 2 "
            f"(single contacts {t.single.estimate:.3f}, Gamma(n) {t.gamma.estimate:.3f}, "
            f"gauge {t.gauge.estimate:.3f}, no interval).\n\n{length_par}",
        )
    single_exp = t.single.ci[1] < 1 or t.single.ci[0] > 1
    lo, hi = 1 - TOL["tail_cv"], 1 + TOL["tail_cv"]
    band = (
        f"inside the row's band 1 ± {TOL['tail_cv']}"
        if lo <= t.single.ci[0] and t.single.ci[1] <= hi
        else f"outside the row's band 1 ± {TOL['tail_cv']}"
        if t.single.ci[1] < lo or t.single.ci[0] > hi
        else f"reaching into the row's band 1 ± {TOL['tail_cv']} (undecided by its rule)"
    )
    # like for like: the prediction is a distribution's, so beside the row's per-run mean it is
    # also set beside the gauge pooled at the snapshot times, as the contacts are
    overlaps = {"row": not _apart(t.gamma, t.gauge), "pooled": not _apart(t.gamma, t.gauge_at)}
    accounts = all(overlaps.values())
    partly = any(overlaps.values()) and not accounts
    light_singles = single_exp and t.single.estimate < 1 and not _apart(t.summed, t.single)
    dist = ", ".join(f"{k}: {int(c)}" for k, c in enumerate(t.counts) if c)
    table = md_table(
        ["quantity", "excess CV above 1, 95 %"],
        [
            ["single contacts, drag component f/<f>", _ci(t.single)],
            ["single contacts, normal force", _ci(t.normal)],
            [
                f"sum of n exponentials, Gamma(n) at the measured n (mean {t.mean_n:.2f})",
                _ci(t.gamma),
            ],
            ["instantaneous sum over a snapshot's contacts D/<D>", _ci(t.summed)],
            ["gauge F/<F> at the snapshot times, pooled", _ci(t.gauge_at)],
            ["gauge, the tail row (mean over runs of each run's CV)", _ci(t.gauge)],
        ],
    )
    trend = md_table(
        ["γ", "contacts", "excess CV of f/<f>", "mean n", "Gamma(n) prediction"],
        [
            [f"{g:g}", str(k), f"{cv:.2f} ± {err:.2f}", f"{n:.2f}", f"{pred:.3f}"]
            for g, k, cv, err, n, pred in t.per_gamma
        ],
    )
    sum_words = (
        "it does"
        if accounts
        else "only beside the "
        + ("row's value" if overlaps["row"] else "pooled gauge")
        + ": undecided"
        if partly
        else "it does not: summing so few exponential contacts narrows the tail much less "
        "than the gauge's is narrowed"
    )
    verdict = (
        f"**Single contacts**: excess CV {_ci(t.single)}, "
        + (
            "not exponential at 95 % (the interval excludes 1), "
            if single_exp
            else "consistent with exponential (the interval holds 1), "
        )
        + f"{band}; the normal forces give {_ci(t.normal)}.  **Summing them**: n = "
        f"{t.mean_n:.2f} independent exponential contacts predict {_ci(t.gamma)} (the interval "
        "carries only the sampling of n); the gauge reads "
        f"{_ci(t.gauge)} in the row and {_ci(t.gauge_at)} pooled at the snapshot times.  "
        "Criterion: summing accounts for the gauge's lighter tail when the prediction's "
        f"interval overlaps both of the gauge's; {sum_words}.  The measured instantaneous "
        f"sum over a snapshot's contacts, {_ci(t.summed)}, "
        + ("is apart from" if _apart(t.summed, t.single) else "overlaps")
        + " the single contacts"
        + (": the light tail is already in the single contacts." if light_singles else ".")
    )
    spring = (
        "The gauge reads the summed drag through a spring (the gauge series), the snapshots "
        "are instantaneous contact forces: the spring follows the drag within its response "
        "time and averages faster changes, which tends to narrow the tail further.  Read at "
        f"the snapshot times and pooled like the contacts, the gauge gives {_ci(t.gauge_at)}, "
        + (
            "overlapping the instantaneous sum: at one instant the spring does not change the "
            "distribution measurably"
            if not _apart(t.gauge_at, t.summed)
            else "apart from the instantaneous sum: the spring changes the distribution"
        )
        + f"; the whole gauge series pooled gives {t.gauge_pooled:.3f}.  "
        f"The row's lower {t.gauge.estimate:.3f} is a different estimator -- the mean of each "
        "run's CV from its own series -- not a different force; "
        "pooled statistics and per-run means are not interchangeable for a tail (a run's few "
        "large events bound its CV; a pool mixes runs of different decay lengths)."
    )
    body = "\n\n".join(
        [
            intro,
            f"{t.runs} runs, {t.contacts} contacts, {int(t.counts.sum())} snapshots after the "
            f"start-up (snapshots with n contacts, n: count -- {dist}).",
            table,
            verdict,
            spring,
            length_par,
            "Per packing fraction, pooled (± the bootstrap error over contacts, which "
            "ignores the packings' shared scatter):\n\n" + trend,
        ]
    )
    cause = (
        f"Cause measured (section '{TAIL_TITLE}'): summing the tracer's n = {t.mean_n:.2f} "
        f"contacts as independent exponentials predicts an excess CV of {_ci(t.gamma)}; "
        + (
            "that accounts for the gauge's"
            if accounts
            else "undecided beside the gauge's"
            if partly
            else "it does not account for the gauge's"
        )
        + f" (pooled at the snapshot times {_ci(t.gauge_at)}).  Single contacts are "
        + (
            "already lighter than exponential"
            if single_exp and t.single.estimate < 1
            else "heavier than exponential"
            if single_exp
            else "consistent with exponential"
        )
        + f" (excess CV {_ci(t.single)}).  "
        + untested
    )
    return Section(TAIL_TITLE, body, causes=(("light", cause),))
