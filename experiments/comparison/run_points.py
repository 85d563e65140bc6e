"""The points a report is computed from: every point of one or more sweep directories.

:func:`load_points` reads sweep output directories (:mod:`experiments.sweeps.layout`) into
:class:`RunPoint` objects -- a point's record, status and, read once on demand, its analysed
force series (start-up transient dropped) -- finished or not; :func:`unique_runs` counts a run
that appears twice (the same scene and seed in two directories) once.  A point's scene is the
typed :class:`~dem_cell.sections.Scene` (SI, ``p.scene.tracer.diameter``), built once from the
stored table; the stored table itself is ``p.table`` (TOML units).  The control parameters
are named by their scene keys (:data:`experiments.sweeps.grid.RATE`, ``GAMMA``, ``SIZE``), and
``p.axis(key)`` reads one as the sweep file gave it.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from analysis import avalanches as av_mod
from analysis.readers import read_series
from analysis.series import ForceSeries, StartupCut, startup_cut
from analysis.stats import batch_means
from dem_cell import timescales
from dem_cell.scene import scene_from_table
from dem_cell.sections import Scene
from experiments.sweeps.layout import Status, SweepDir, read_declaration


@dataclass
class RunPoint:
    """One point of a sweep as the report sees it: its record and, lazily, its series."""

    sweep: str
    id: str
    status: Status
    record: dict[str, Any]
    path: Path
    transient: float | None
    # not an init field, so dataclasses.replace gives the copy its own cache: a copy whose
    # record changed must not read (or fill) the scene and series of the original
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, init=False, compare=False)

    @property
    def table(self) -> dict[str, dict[str, Any]]:
        """The scene table as the record stores it (TOML units)."""
        return self.record.get("scene") or {}

    @property
    def scene(self) -> Scene:
        """The point's validated scene (SI), built once from :attr:`table`.

        Keys a record lacks (late keys stored before they existed) take their defaults, as
        :func:`dem_cell.scene.scene_from_table` gives them.
        """
        if "scene" not in self._cache:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the sampling note was the run's to give
                self._cache["scene"] = scene_from_table(self.table, f"{self.sweep}: {self.id}")
        return self._cache["scene"]

    def axis(self, key: str) -> Any:
        """Value of the sweep axis ``key`` (``section.key``) in the sweep file's units.

        For grouping points into families and labelling them: the value exactly as the sweep
        file gave it (``a = 1.93`` cm, which ``1e2 * scene.tracer.diameter`` misses in the
        last bit).  Physics reads :attr:`scene`.
        """
        section, _, name = key.partition(".")
        return self.scene.table[section][name]

    @property
    def summary(self) -> dict[str, Any]:
        """``RunSummary.to_dict()`` of the point (empty if it failed)."""
        return self.record.get("summary") or {}

    @property
    def mean_diameter(self) -> float:
        """Number-mean disk diameter [m] (:func:`dem_cell.timescales.mean_diameter`)."""
        return timescales.mean_diameter(self.scene)

    def startup(self) -> StartupCut:
        """Return the run with its start-up left out, and what was left out; read once.

        The sweep's ``transient_cm``, else the rule of :func:`analysis.series.startup_cut`.
        """
        if "cut" not in self._cache:
            cut = startup_cut(read_series(self.path), self.transient)
            self._cache.update(cut=cut, series=cut.series)
        return self._cache["cut"]

    def series(self) -> ForceSeries:
        """Return the analysed force series (start-up transient dropped), read once."""
        if "series" not in self._cache:
            self.startup()
        return self._cache["series"]

    def releases(self) -> av_mod.Avalanches:
        """Return the paper's avalanches (force drops) of the analysed series."""
        if "releases" not in self._cache:
            s = self.series()
            self._cache["releases"] = av_mod.find_avalanches(s.force, s.dt)
        return self._cache["releases"]

    def stat(self, name: str) -> tuple[float, float]:
        """(value, error) of ``mean``, ``std`` [N] or ``mean_square`` [N^2] of this run.

        The error is the batch-means standard error over 10 contiguous blocks.
        """
        func = {"mean": np.mean, "std": np.std, "mean_square": lambda x: np.mean(x * x)}[name]
        return batch_means(self.series().force, 10, func)


def load_points(dirs: list[str | Path]) -> list[RunPoint]:
    """Every declared point of the sweep directories ``dirs`` (finished or not)."""
    out = []
    for root in dirs:
        decl = read_declaration(root)
        layout = SweepDir(Path(root))
        for p in decl["points"]:
            rec = layout.read_record(p["point"])
            status = Status.PENDING if rec is None else Status(rec.get("status", Status.PENDING))
            if status == Status.OK and not layout.run_file(p["point"]).exists():
                status = Status.PENDING
            record = rec or {"scene": p.get("scene"), "params": p["params"]}
            out.append(
                RunPoint(
                    decl["name"],
                    p["point"],
                    status,
                    record,
                    layout.run_file(p["point"]),
                    decl.get("transient_m"),
                )
            )
    return out


def unique_runs(points: list[RunPoint]) -> list[RunPoint]:
    """Drop repeats of a run: equal scenes, seed included (e.g. in two sweeps), are one run."""
    seen, out = set(), []
    for p in points:
        key = json.dumps(p.table, sort_keys=True)
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out
