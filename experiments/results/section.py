"""A section of the results page (:class:`Section`) and the small pieces every section uses.

Every part of the programme (:mod:`experiments.results.page`) is a function of the finished points
of its sweeps that returns a :class:`Section`: a Markdown body, figures (matplotlib ``Figure``
objects drawn without pyplot, saved by the page) and rows of the paper-vs-DEM table
(:class:`experiments.comparison.verdicts.Row`).  A section whose sweep is missing or unfinished
still returns one, saying so, so the page always shows what has and has not been measured.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure

from analysis.stats import mean_sem
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import Row
from experiments.sweeps.layout import Status


@dataclass(frozen=True)
class Section:
    """One part of the results page.

    Attributes
    ----------
    title : str
        Heading of the section.
    body : str
        Markdown below the heading (tables, numbers, the criterion of every verdict).
    figures : tuple of (str, Figure)
        File stem (``docs/results/<stem>.png``) and figure, in page order.
    rows : tuple of Row
        Rows this section adds to the paper-vs-DEM table.
    tables : tuple of (str, str)
        File name (``docs/results/<name>``) and text of the tables the section rests on,
        written beside the page (e.g. a cache that rebuilds the section without run files).
    """

    title: str
    body: str
    figures: tuple[tuple[str, Figure], ...] = field(default=())
    rows: tuple[Row, ...] = field(default=())
    tables: tuple[tuple[str, str], ...] = field(default=())


def finished(points: list[RunPoint], sweep: str | None = None) -> list[RunPoint]:
    """Return the points with a complete run file (of one sweep, if named)."""
    return [p for p in points if p.status == Status.OK and (sweep is None or p.sweep == sweep)]


def progress(points: list[RunPoint], sweep: str) -> str:
    """``"k of n points finished"`` for one sweep (the page says what it rests on)."""
    mine = [p for p in points if p.sweep == sweep]
    if not mine:
        return f"sweep {sweep} not run yet"
    return f"{len(finished(mine))} of {len(mine)} points finished"


def by_value(points: list[RunPoint], key: str) -> dict[float, list[RunPoint]]:
    """Points grouped by their value of the axis ``section.key`` (sweep-file units), sorted."""
    groups: dict[float, list[RunPoint]] = defaultdict(list)
    for p in points:
        groups[p.axis(key)].append(p)
    return dict(sorted(groups.items()))


def figure(rows: int = 1, cols: int = 1, size=(5.5, 3.8)) -> tuple[Figure, np.ndarray]:
    """Return a pyplot-free figure and its axes array (always 2-d)."""
    fig = Figure(figsize=size, layout="constrained")
    return fig, np.atleast_2d(fig.subplots(rows, cols, squeeze=False))


def note_on(ax, text: str) -> None:
    """Write ``text`` on the axes, where a reader of the figure alone will see it."""
    ax.text(
        0.02,
        0.98,
        text,
        transform=ax.transAxes,
        va="top",
        ha="left",
        fontsize=8,
        color="#a00",
        bbox=dict(boxstyle="round", fc="white", ec="#a00", alpha=0.9),
    )


def md_table(header: list[str], rows: list[list[str]]) -> str:
    """Return a Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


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


def run_thirds(p: RunPoint) -> list[float]:
    """<F> over the first, middle and last third of the analysed run, over its whole mean."""
    f = p.series().force
    return [float(np.mean(t) / np.mean(f)) for t in np.array_split(f, 3)]
