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
from experiments.sweeps.grid import GAMMA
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
    causes : tuple of (str, str)
        Key of :data:`experiments.comparison.claims.CAUSES` and the text that replaces it in
        the notes of the table's rows: a cause of a disagreement this section measured.
    """

    title: str
    body: str
    figures: tuple[tuple[str, Figure], ...] = field(default=())
    rows: tuple[Row, ...] = field(default=())
    tables: tuple[tuple[str, str], ...] = field(default=())
    causes: tuple[tuple[str, str], ...] = field(default=())


def finished(points: list[RunPoint], sweep: str | None = None) -> list[RunPoint]:
    """Return the points with a complete run file (of one sweep, if named)."""
    return [p for p in points if p.status == Status.OK and (sweep is None or p.sweep == sweep)]


#: The page's packing family, best first: the sweep through the onset, its top-up and the
#: repeat of the first packing sweep at the shipped plate friction (all at the shipped
#: defaults, mu_b = 0.34, 10 mHz, 40 cm analysed; 5 + 3 + 3 seeds, each shared across gamma),
#: else the first packing sweep (mu_b = 0.39, 3 seeds), kept readable for old run directories.
#: ``packing_mu``'s 3 seeds complete the 11 of docs/onset.md (docs/results/PROGRAMME.md).
PACKING_FAMILIES = (("packing_onset", "packing_onset_topup", "packing_mu"), ("packing",))
#: The paper's range of packing fractions, "from 0.561 to 0.761" (Geng & Behringer, Sec. II,
#: the parameters explored); at the sweeps' two-digit grid it is 0.56 .. 0.76.  Claims about
#: the paper's packing range use only these gamma; below it <F> belongs to the onset section.
PAPER_GAMMA = (0.561, 0.761)
#: The same range on the sweeps' grid (0.01 steps): the paper's ends rounded to it [-].
GRID_GAMMA = (round(PAPER_GAMMA[0], 2), round(PAPER_GAMMA[1], 2))


def packing_family(points: list[RunPoint]) -> tuple[list[RunPoint], tuple[str, ...]]:
    """Return the finished points of the page's packing family and the sweeps they come from.

    The first family of :data:`PACKING_FAMILIES` with a finished point is the family (its
    sweeps share their seeds across gamma); ``([], ())`` when none has one.
    """
    for sweeps in PACKING_FAMILIES:
        done = [p for p in finished(points) if p.sweep in sweeps]
        if done:
            return done, tuple(s for s in sweeps if any(p.sweep == s for p in done))
    return [], ()


def in_paper_range(points: list[RunPoint]) -> list[RunPoint]:
    """Keep the points whose packing fraction lies in the paper's range (:data:`GRID_GAMMA`).

    Examples
    --------
    >>> GRID_GAMMA
    (0.56, 0.76)
    """
    lo, hi = GRID_GAMMA
    return [p for p in points if lo - 1e-9 <= p.axis(GAMMA) <= hi + 1e-9]


def claim_families(points: list[RunPoint]) -> dict[str, list[RunPoint]]:
    """Return the finished points the per-run claims rest on, by family.

    ``packing``: the packing family (:func:`packing_family`) inside the paper's range (below
    it <F> is the onset section's, above it the jamming regime); ``tracer``: the tracer sweep.
    """
    family, _ = packing_family(points)
    return {"packing": in_paper_range(family), "tracer": finished(points, "tracer")}


def family_progress(points: list[RunPoint], sweeps: tuple[str, ...]) -> str:
    """``"packing_onset: 140 of 140 points finished; ..."`` for each sweep of a family."""
    return "; ".join(f"`{s}`: {progress(points, s)}" for s in sweeps)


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
