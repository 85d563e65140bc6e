"""Sizing a packing-fraction sweep before it runs: a pilot's laws and scatter, a design's power.

:func:`read_pilot` reads the summary tables of finished packing sweeps (a sweep directory's
``summary.csv`` or a committed copy) into packings with their seeds as blocks
(:func:`analysis.blocks.blocked_runs`, the plate friction as a factor), with what each run
cost.  :func:`plan` fits the pilot, measures its scatter (:mod:`analysis.design`), and for a
candidate sweep file at each number of seeds asks, under two truths fitted to the pilot -- its
best transition law and its best smooth law --: how often is the results page's verdict on
transition against smooth (every candidate law, ΔAICc beyond 4, the pre-stated refits) decisive
each way, how wide is the 95 % interval on gamma_c and beta, and how many core-hours will it
take -- the sweep's own cost model (:mod:`dem_cell.cost`, as ``dragcell sweep --list``)
scaled by what the pilot's runs really cost at each gamma, counting only runs not yet made.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.blocks import BlockedRuns, blocked_runs
from analysis.design import DesignPower, Scatter, design_power, measured_scatter, new_packings
from analysis.errors import InputError, require
from analysis.laws import SMOOTH, TRANSITION, LawFit, fit_law
from dem_cell.cost import run_cost
from dem_cell.scene import load_scene
from experiments.sweeps.file import Sweep
from experiments.sweeps.grid import GAMMA, replica_seed
from experiments.sweeps.layout import read_summary

#: The top of the paper's range of gamma (0.561 .. 0.761) with the DEM's 0.78 in it; above it
#: the jamming upturn is its own regime, and neither the pilot fit nor the design's power uses it.
GAMMA_MAX = 0.785


@dataclass(frozen=True)
class Pilot:
    """Finished runs of one or more packing sweeps, as packings with seeds as blocks.

    Attributes
    ----------
    runs : BlockedRuns
        The packings with gamma <= ``GAMMA_MAX`` (plate friction as a factor).
    length_cm : float
        Median drive analysed per run [cm].
    cost_gamma, cost_hours_per_cm : ndarray
        Each run's packing fraction [-] and measured wall time per cm of drive [core-h/cm].
    n_runs : int
        Runs read [-].
    sources : tuple of str
        The tables read.
    made : frozenset of (float, str)
        (gamma rounded to 1e-9, seed label) of every finished run, above ``GAMMA_MAX`` too:
        the points a top-up reuses instead of running again.
    """

    runs: BlockedRuns
    length_cm: float
    cost_gamma: np.ndarray
    cost_hours_per_cm: np.ndarray
    n_runs: int
    sources: tuple[str, ...]
    made: frozenset[tuple[float, str]] = frozenset()


def read_pilot(paths: Sequence[str | Path], *, gamma_max: float = GAMMA_MAX) -> Pilot:
    """Read the finished points of packing sweeps' summary tables.

    Parameters
    ----------
    paths : sequence of path-like
        ``summary.csv`` files, or sweep directories holding one.
    gamma_max : float
        Highest packing fraction fitted [-].

    Returns
    -------
    Pilot
    """
    rows, sources = [], []
    for p in map(Path, paths):
        table = p / "summary.csv" if p.is_dir() else p
        if not table.is_file():
            raise InputError(f"{p}: no summary table (a sweep's summary.csv or its directory)")
        got = [r for r in read_summary(table) if r.get("status") == "ok"]
        for key in (GAMMA, "seed", "mean", "n_samples", "wall_time_s"):
            require(
                not got or key in got[0],
                f"{table}: no column '{key}': not the summary table of a packing sweep",
            )
        rows += got
        sources.append(str(table))
    require(rows, f"{', '.join(map(str, paths))}: no finished points")
    gamma = np.array([float(r[GAMMA]) for r in rows])
    length = np.array(
        [
            float(r["n_samples"]) * float(r.get("scene.output.sample_displacement_mm") or 0) / 10
            for r in rows
        ]
    )
    drive = np.array([float(r.get("scene.run.displacement_cm") or np.nan) for r in rows])
    wall = np.array([float(r["wall_time_s"] or np.nan) for r in rows]) / 3600.0
    require(
        bool(np.all(length > 0)),
        "the tables give no analysed length (n_samples x scene.output.sample_displacement_mm)",
    )
    keep = gamma <= gamma_max
    require(int(keep.sum()) > 0, f"no finished point at gamma <= {gamma_max}")
    runs = blocked_runs(
        gamma[keep],
        [float(r["mean"]) for r, k in zip(rows, keep, strict=True) if k],
        [seed_label(r["seed"]) for r, k in zip(rows, keep, strict=True) if k],
        factor=[
            str(r.get("scene.friction.substrate")) for r, k in zip(rows, keep, strict=True) if k
        ],
    )
    ok = np.isfinite(wall) & np.isfinite(drive) & (drive > 0)
    return Pilot(
        runs,
        float(np.median(length)),
        gamma[ok],
        wall[ok] / drive[ok],
        len(rows),
        tuple(sources),
        frozenset(
            (round(float(g), 9), seed_label(r["seed"])) for g, r in zip(gamma, rows, strict=True)
        ),
    )


@dataclass(frozen=True)
class DesignRow:
    """One candidate design: the sweep file at a number of seeds.

    Attributes
    ----------
    seeds : int
        Packings per gamma the design declares [-] (with ``Plan.top_up``, those already
        made among them are reused).
    points : int
        New runs the design makes, every gamma of the sweep file (the regime above
        ``GAMMA_MAX`` included) [-].
    core_hours : float
        Their estimated single-core cost [h].
    power : DesignPower
        What the design is expected to decide (the gamma <= ``GAMMA_MAX`` part) if the
        pilot's best transition law is the truth: the verdicts and the intervals.
    smooth : DesignPower
        The verdicts if the pilot's best smooth law is the truth (no intervals: there is no
        gamma_c to find).
    """

    seeds: int
    points: int
    core_hours: float
    power: DesignPower
    smooth: DesignPower


@dataclass(frozen=True)
class Plan:
    """The pilot's fits and scatter, and each candidate design's power and cost.

    Attributes
    ----------
    pilot : Pilot
        The pilot read.
    truth : LawFit
        The transition law the synthetic sweeps are drawn from.
    scatter : Scatter
        The scatter they are drawn with (measured about ``truth``'s unconstrained fit).
    smooth_truth : LawFit
        The smooth law the second set of synthetic sweeps is drawn from.
    smooth_scatter : Scatter
        Their scatter (measured about ``smooth_truth``).
    gamma : ndarray
        The design's packing fractions that are fitted [-].
    length_cm : float
        Drive analysed per design run [cm].
    cost_factor : float
        Median of the pilot's measured cost over the cost model's estimate [-].
    rows : tuple of DesignRow
        One per number of seeds asked for.
    top_up : bool
        The designs were simulated added to the pilot's packings (:func:`plan`).
    """

    pilot: Pilot
    truth: LawFit
    scatter: Scatter
    smooth_truth: LawFit
    smooth_scatter: Scatter
    gamma: np.ndarray
    length_cm: float
    cost_factor: float
    rows: tuple[DesignRow, ...]
    top_up: bool = False


def plan(
    pilot: Pilot,
    design: Sweep,
    seeds: Sequence[int],
    *,
    n_sim: int = 100,
    law: str | None = None,
    gamma_c: float | None = None,
    seed: int = 0,
    top_up: bool = False,
) -> Plan:
    """Predict the verdicts and intervals a sweep file would give at each number of seeds.

    Parameters
    ----------
    pilot : Pilot
        From :func:`read_pilot`.
    design : Sweep
        The candidate sweep file (its ``gamma`` axis, base scene, ``[set]``, transient and
        root seed; its own ``replicas`` are replaced by each of ``seeds``).
    seeds : sequence of int
        Numbers of seeds to evaluate, each >= 2 (>= 0 for a top-up: 0 is the pilot as it is).
    n_sim : int
        Synthetic sweeps per design and truth (the fractions' binomial error is
        <= 0.5 / sqrt(n_sim)).
    law : str, optional
        Transition law to draw from (one of ``analysis.laws.TRANSITION``); default the best
        transition law on the pilot by AICc.  The smooth truth is always the best smooth law.
    gamma_c : float, optional
        Draw from that law with gamma_c moved here (its other parameters refitted to the
        pilot with gamma_c fixed): what the design gives if the onset lies elsewhere.
    seed : int
        Seed of the synthetic sweeps (the same for every design: common random numbers).
    top_up : bool
        The design adds to the pilot: each synthetic sweep is the pilot's own packings (drawn
        again at their gamma, seed and runs) plus the design's, analysed as one experiment.
        The design's seeds are its sweep file's own (root ``seed``, replica k): a seed the
        pilot holds is that seed, and a (gamma, seed) the pilot has run is reused, not run
        again.  The rows' runs and core-hours are then the new runs' only.

    Returns
    -------
    Plan
    """
    least = 0 if top_up else 2
    require(len(seeds) > 0 and all(int(s) >= least for s in seeds), f"seeds: integers >= {least}")
    axis = dict(design.axes).get(GAMMA)
    require(axis is not None, f"{design.source}: no gamma axis: not a packing sweep")
    gamma_all = np.array(sorted(axis), dtype=float)
    gamma = gamma_all[gamma_all <= GAMMA_MAX]
    require(np.unique(gamma).size >= 5, f"{design.source}: fewer than 5 gamma <= {GAMMA_MAX}")
    truth, best = _truth(pilot.runs, law, gamma_c)
    scatter = measured_scatter(pilot.runs, best, pilot.length_cm)  # not a constrained misfit
    smooth_truth = min((fit_law(pilot.runs, name) for name in SMOOTH), key=lambda f: f.aicc)
    smooth_scatter = measured_scatter(pilot.runs, smooth_truth, pilot.length_cm)
    scenes = [_scene(design, g) for g in gamma_all]
    length = scenes[0].run.displacement * 100 - design.transient * 100
    model = np.array([run_cost(s).core_hours for s in scenes])
    factor = _cost_factor(pilot, design, gamma_all, model)
    cost = dict(zip(np.round(gamma_all, 9), model * factor, strict=True))
    existing = pilot.runs if top_up else None
    rows = []
    for s in map(int, seeds):
        labels = [seed_label(replica_seed(design.seed, k)) for k in range(s)] if top_up else s
        new, _ = new_packings(gamma_all, labels, pilot.made if top_up else ())
        common = dict(n_sim=n_sim, seed=seed, existing=existing)
        rows.append(
            DesignRow(
                s,
                int(new.size),
                float(sum(cost[round(float(g), 9)] for g in new)),
                design_power(truth, scatter, gamma, labels, length, **common),
                design_power(
                    smooth_truth, smooth_scatter, gamma, labels, length, intervals=False, **common
                ),
            )
        )
    return Plan(
        pilot,
        truth,
        scatter,
        smooth_truth,
        smooth_scatter,
        gamma,
        float(length),
        float(np.median(factor)),
        tuple(rows),
        top_up,
    )


def seed_label(seed: int | float) -> str:
    """Return a preparation seed as the pilot's blocks are labelled.

    Summary tables store seeds as numbers that are read back as floats (their last digits
    rounded), so a sweep file's seed is matched to a pilot's by the same rounding.
    """
    return str(float(seed))


def _truth(runs: BlockedRuns, law: str | None, gamma_c: float | None) -> tuple[LawFit, LawFit]:
    """Return the law to draw from and its unconstrained fit (whose scatter is measured)."""
    fits = {name: fit_law(runs, name) for name in TRANSITION}
    if law is None:
        law = min(fits.values(), key=lambda f: f.aicc).law
    require(law in TRANSITION, f"law {law!r}: one of {', '.join(TRANSITION)}")
    if gamma_c is None:
        return fits[law], fits[law]
    return fit_law(runs, law, fixed={"gamma_c": float(gamma_c)}), fits[law]


def _scene(design: Sweep, gamma: float):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_scene(design.base, [*design.fixed, f"{GAMMA}={float(gamma)!r}"])


def _cost_factor(pilot: Pilot, design: Sweep, gamma: np.ndarray, model: np.ndarray) -> np.ndarray:
    """Measured over modelled cost, per design gamma (interpolated; 1 with no pilot times)."""
    if pilot.cost_gamma.size == 0:
        return np.ones_like(gamma)
    drive = _scene(design, float(gamma[0])).run.displacement * 100
    ug = np.unique(pilot.cost_gamma)
    measured = np.array([np.median(pilot.cost_hours_per_cm[pilot.cost_gamma == g]) for g in ug])
    modelled = np.interp(ug, gamma, model / drive)
    return np.interp(gamma, ug, measured / modelled)
