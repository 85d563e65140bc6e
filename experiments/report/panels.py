"""What the report's figures share: the skip signal, the figure record and the panel helpers.

:class:`Skip` says what the sweeps lack for a figure, :class:`FigureSpec` is one entry of
:data:`~experiments.report.figures.FIGURES`; :func:`figure` makes a blank Agg figure, and the
other helpers pick a family's points and draw the panels that several figure families use
(force series, force distributions, the axis-value labels).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from analysis import plots, stats
from analysis.series import GF
from experiments.comparison.families import Family, ReportData
from experiments.sweeps.grid import GAMMA, RATE, SIZE


class Skip(Exception):  # noqa: N818 -- a signal, not an error
    """The sweeps do not hold what a figure needs; the message says what is missing."""


@dataclass(frozen=True)
class FigureSpec:
    """One report figure: file stem, the paper figure it mirrors, caption and maker."""

    name: str
    paper: str
    caption: str
    make: Callable[[ReportData], Figure]

    def draw(self, data: ReportData) -> Figure:
        """Make the figure from ``data`` and tidy its log axes (:func:`tidy_log_axes`)."""
        fig = self.make(data)
        tidy_log_axes(fig)
        return fig


def tidy_log_axes(fig: Figure) -> None:
    """Label log axes so that their tick labels never run into each other.

    matplotlib labels minor ticks (2, 3, 4, 6 x 10^k) on an axis spanning less than about
    two decades, which on a panel of these sizes smears the labels into each other.  Minor
    labels are dropped; an axis of less than 1.5 decades is labelled at 1, 2 and 5 x 10^k,
    one of up to 4 decades at every decade, and a wider one at every other decade or so
    (matplotlib's own choice of at most 6 labels).
    """
    from matplotlib.ticker import LogFormatterSciNotation, LogLocator, NullFormatter

    for ax in fig.axes:
        for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            if axis.get_scale() != "log" or min(lim) <= 0:
                continue
            decades = abs(np.log10(lim[1] / lim[0]))
            subs = (1.0, 2.0, 5.0) if decades < 1.5 else (1.0,)
            axis.set_major_locator(LogLocator(subs=subs, numticks=6 if decades >= 4 else 12))
            # label every major tick (the formatter would otherwise thin them again)
            fmt = LogFormatterSciNotation(labelOnlyBase=False, minor_thresholds=(np.inf, np.inf))
            axis.set_major_formatter(fmt)
            axis.set_minor_formatter(NullFormatter())


def figure(rows: int = 1, cols: int = 1, size=(5.0, 3.6)) -> tuple[Figure, np.ndarray]:
    """Return a blank Agg figure of ``rows`` x ``cols`` panels of ``size`` inches, and its axes."""
    fig = Figure(figsize=(size[0] * cols, size[1] * rows), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()


def need(fam: Family | None, what: str) -> Family:
    """Return ``fam``, or raise :class:`Skip` saying the figure needs ``what``."""
    if fam is None:
        raise Skip(f"needs {what}")
    return fam


def three(fam: Family) -> list:
    """Return the first, middle and last points of ``fam`` (all of them if fewer than three)."""
    pts = fam.points
    return [pts[0], pts[len(pts) // 2], pts[-1]] if len(pts) >= 3 else pts


#: What a family's axis is called in figure titles, in the plural.
AXIS_NAMES = {RATE: "drive rates", GAMMA: "packing fractions", SIZE: "tracer sizes"}


def series_panels(fam: Family, key: str, fixed: str) -> Figure:
    """Draw the force series of three points of ``fam`` along ``key``, one panel each.

    The title counts the panels drawn (and of how many points they were picked) and names
    what ``fixed`` says is held constant, so it is true of the data whatever the sweep held.
    """
    pts = three(fam)
    picked = "" if len(pts) == len(fam.points) else f" (first, middle, last of {len(fam.points)})"
    title = f"force series at {len(pts)} {AXIS_NAMES[key]}{picked}, {fixed}"
    fig, axes = figure(len(pts), 1, (8.0, 2.0))
    for ax, p in zip(axes, pts, strict=True):
        s = p.series()
        ax.plot(s.time - s.time[0], s.force / GF, lw=0.6, color="k")
        ax.set(ylabel="F [gf]", title=f"{val(key, p.axis(key))}")
    axes[-1].set_xlabel("t [s] (after the start-up transient)")
    fig.suptitle(title)
    return fig


def val(key: str, value) -> str:
    """Return the label of one axis value, e.g. ``f = 0.01 Hz``."""
    return {RATE: f"f = {value:g} Hz", GAMMA: f"γ = {value:g}", SIZE: f"a = {value:g} cm"}[key]


def pdfs(ax_raw, ax_scaled, fam: Family, key: str) -> None:
    """Draw P(F) on ``ax_raw`` and P(F/<F>) on ``ax_scaled`` for every point of ``fam``."""
    for p in fam.points:
        f = p.series().force
        label = val(key, p.axis(key))
        plots.plot_distribution(
            stats.force_distribution(f, bins=30), ax_raw, label, force_unit="gf", ms=2
        )
        if f.mean() > 0:
            plots.plot_distribution(
                stats.force_distribution(f, bins=30, scaled=True), ax_scaled, label, logy=True, ms=2
            )
    ax_raw.legend(fontsize=7)
    ax_scaled.legend(fontsize=7)
