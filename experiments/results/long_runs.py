"""Run length as a page section: where <F> levels off in three 120 cm runs of one condition.

Over the programme's 40 cm, <F> at the reference point still grows (its thirds read 0.86, 1.01
and 1.13 of the mean), so the analysed window may not be stationary.  The ``long_runs`` sweep
drives three packings 120 cm each at the shipped defaults; :func:`section` reads them in
windows of :data:`WINDOW`, finds with :func:`analysis.runlength.levelling` the drive from which
<F> no longer changes (over at least :data:`MIN_SPAN`), and says how far the programme's own
window (the start-up then 40 cm) sits from that level -- which says where the analysed window
of the programme should start.
"""

from __future__ import annotations

import math

import numpy as np

from analysis.runlength import Levelling, levelling
from analysis.series import GF
from experiments.comparison.run_points import RunPoint

from .section import Section, figure, finished, md_table, note_on, progress

SWEEP = "long_runs"
#: Window of drive [m]: ~40 correlation lengths (dx_c ~ 0.25 cm), so window means are
#: independent given the drift, and 11 of them fit in 120 cm.
WINDOW = 0.10
#: Drive a level must hold over [m]: the programme's analysed length.
MIN_SPAN = 0.40
#: Drive the programme analyses after its start-up [m].
PROGRAMME_CM = 40.0
#: Deficit of the programme's window the check must be able to see [-]: its first third read
#: 0.86 of the run's mean (docs/results/results.md), so an interval that cannot exclude a
#: 10 % departure from the level cannot answer the question.
RESOLVE = 0.10
TITLE = "Run length: does <F> level off?"


def section(points: list[RunPoint]) -> Section:
    """Return the run-length section from the ``long_runs`` sweep's points.

    Parameters
    ----------
    points : list of RunPoint
        Points of any sweeps; the finished ones of ``long_runs`` are read.

    Returns
    -------
    Section
        The windows' <F> relative to the level, where the level starts, the programme's
        window against it and the figure ``run_length``; no verdict row (the paper states no
        run length: this is the DEM's own check of what the other rows rest on).
    """
    mine = [p for p in points if p.sweep == SWEEP]
    done = finished(mine)
    state = progress(points, SWEEP)
    if len(done) < 2:
        return Section(
            TITLE,
            f"Not measured yet ({state}): needs >= 2 finished runs of "
            "`scenes/sweeps/long_runs.toml`.",
        )
    series = [p.series() for p in done]
    transient = done[0].startup().transient
    lv = levelling(
        [s.speed * s.time for s in series],
        [s.force for s in series],
        window=WINDOW,
        min_span=MIN_SPAN,
        compare=(transient, transient + PROGRAMME_CM / 100),
    )
    sc = done[0].scene
    head = (
        f"Sweep `scenes/sweeps/long_runs.toml` ({state}): γ = {sc.disks.packing_fraction:g}, "
        f"a = {100 * sc.tracer.diameter:g} cm, μ_b = {sc.friction.substrate:g}, "
        f"{1e3 * sc.drive.frequency:g} mHz, one packing per run, driven "
        f"{100 * min(s.speed * s.time[-1] for s in series):.0f} cm after "
        f"{100 * transient:.3g} cm of start-up.  <F> in windows of {100 * WINDOW:g} cm "
        "(each ~40 correlation lengths); the drift is the common slope of ln <F> against "
        "the drive with one intercept per run (the runs are different packings), and <F> is "
        f"level from the first window from which that slope's {100 * lv.level:.0f} % "
        f"interval holds 0 over at least {100 * MIN_SPAN:g} cm to the end "
        "(`analysis.runlength.levelling`)."
    )
    return Section(
        TITLE,
        "\n\n".join([head, _table(lv), finding(lv, transient), f"Per window: `{WINDOWS_CSV}`."]),
        (("run_length", _figure(lv, transient)),),
        tables=((WINDOWS_CSV, windows_csv(lv, done, transient)),),
    )


#: The table of every run's window means, written beside the page.
WINDOWS_CSV = "long_runs-windows.csv"


def windows_csv(lv: Levelling, done: list[RunPoint], transient: float) -> str:
    """Return every run's <F> per window as CSV, its units and the scene in the header.

    One row per (run, window): the point, its seed, the window's start and end of drive [cm]
    and its <F> [gf], so the levelling can be re-derived from the committed table.
    """
    sc = done[0].scene
    lines = [
        "# <F> of each long run in windows of drive (experiments.results.long_runs, "
        "dragcell results).",
        f"# Units: drive in cm, force in gf (1 gf = {GF:g} N).  Scene: gamma = "
        f"{sc.disks.packing_fraction:g}, a = {100 * sc.tracer.diameter:g} cm, mu_b = "
        f"{sc.friction.substrate:g}, {1e3 * sc.drive.frequency:g} mHz; start-up "
        f"{100 * transient:.3g} cm; window {100 * lv.window:g} cm; level from "
        f"{100 * lv.level_from:.3g} cm.",
        "point,seed,start_cm,end_cm,mean_gf",
    ]
    for i, p in enumerate(done):
        for j, start in enumerate(lv.starts):
            lines.append(
                f"{p.id},{p.scene.run.seed},{100 * start:.6g},{100 * (start + lv.window):.6g},"
                f"{lv.means[i, j] / GF:.6g}"
            )
    return "\n".join(lines) + "\n"


def finding(lv: Levelling, transient: float) -> str:
    """Return where <F> levels off and what that says of the programme's analysed window."""
    per = 100 * lv.slope * 0.1  # [% per 10 cm]
    half = 100 * lv.half_width * 0.1
    if not math.isfinite(lv.level_from):
        return (
            f"**Still drifting**: over the last {100 * lv.min_span:g} cm ln <F> changes by "
            f"{per:+.2g} ± {half:.2g} % per 10 cm; no stationary <F> exists at this length, "
            "so the programme's <F> is the mean of a drifting window and the rows that rest "
            "on it carry that drift."
        )
    ratio, lo, hi = lv.compared
    start = 100 * lv.level_from
    window = (
        f"the programme's window ({100 * transient:.3g}-{100 * transient + PROGRAMME_CM:.3g} "
        f"cm) reads <F> = {ratio:.3f} × the level, {100 * lv.level:.0f} % [{lo:.3f}, "
        f"{hi:.3f}] (geometric mean over the runs)"
    )
    inside = lo <= 1 <= hi
    sharp = 1 - RESOLVE <= lo and hi <= 1 + RESOLVE
    advice = (
        "within noise of the level: the programme's window stands."
        if inside and sharp
        else f"**too few runs to tell**: the interval cannot exclude a {100 * RESOLVE:.0f} % "
        "departure from the level."
        if inside
        else f"**off the level**: an analysed window starting at {start:.3g} cm (i.e. a "
        f"start-up of {start:.3g} cm, not {100 * transient:.3g}) reads the level."
    )
    return (
        f"**<F> is level from {start:.3g} cm** of drive on (from there the drift is "
        f"{per:+.2g} ± {half:.2g} % per 10 cm, within noise); {window}: {advice}"
    )


def _table(lv: Levelling) -> str:
    rel = lv.relative
    rows = []
    for j, start in enumerate(lv.starts):
        col = rel[:, j]
        se = col.std(ddof=1) / math.sqrt(col.size)
        rows.append(
            [
                f"{100 * start:.1f}-{100 * (start + lv.window):.1f}",
                f"{col.mean():.3f} ± {se:.3f}",
                ", ".join(f"{v:.3f}" for v in col),
                ", ".join(f"{v / GF:.2f}" for v in lv.means[:, j]),
            ]
        )
    return (
        "<F> per window over each run's <F> from the level's start on (mean ± se over runs; "
        "when <F> never levels, over its last window span):\n\n"
        + md_table(["drive [cm]", "<F>/level", "each run", "<F> each run [gf]"], rows)
    )


def _figure(lv: Levelling, transient: float):
    fig, axes = figure(size=(5.5, 3.6))
    ax = axes[0, 0]
    mid = 100 * (lv.starts + lv.window / 2)
    rel = lv.relative
    for i, row in enumerate(rel):
        ax.plot(mid, row, "o-", alpha=0.4, ms=3, label=f"run {i}")
    se = rel.std(axis=0, ddof=1) / math.sqrt(rel.shape[0])
    ax.errorbar(mid, rel.mean(axis=0), se, fmt="ks-", capsize=3, label="mean ± s.e.")
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.axvspan(
        100 * transient,
        100 * transient + PROGRAMME_CM,
        color="C1",
        alpha=0.1,
        label="programme's window",
    )
    if math.isfinite(lv.level_from):
        ax.axvline(100 * lv.level_from, color="C2", ls="--", label="level from")
    else:
        note_on(ax, "still drifting: no level over the runs")
    ax.set(
        xlabel="drive [cm]",
        ylabel="<F> / level",
        title="<F> along 120 cm runs",
        ylim=(np.nanmin(rel) * 0.95, np.nanmax(rel) * 1.05),
    )
    ax.legend(fontsize=7)
    return fig
