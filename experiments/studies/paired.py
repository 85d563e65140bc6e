"""Paired seed families: labelled settings run on the same seeds, as one generated sweep.

A study of the DEM (:mod:`~experiments.studies.accuracy`, :mod:`~experiments.studies.rate`)
compares *settings* -- each a label and ``section.key=value`` overrides of one base scene --
on the same prepared packings (seeds 1..R, ``run.seed``), so that a difference between two
settings is not blurred by different packings.  :func:`study_sweep` writes that design as an
ordinary :class:`~experiments.sweeps.file.Sweep` (one point per setting and seed, id
``LABEL_seedK``), which :func:`experiments.sweeps.execution.run_sweep` runs like every other
sweep: point fingerprints, resume, a local Dask cluster or ``--scheduler``, progress, the
directory's run lock and fault handling.  :func:`read_families` is the post-processing step's
input: every finished point of such a directory, read back by setting and seed.

The design is data: :func:`settings` makes one :class:`Setting` per label of a
``{label: overrides}`` table, and :func:`axis` adds one setting per value of a scene key, so
a new axis of a study is one line of its table.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from analysis.errors import InputError
from analysis.readers import open_run, read_series
from dem_cell.scene import scene_from_table
from dem_cell.sections import Scene
from experiments.sweeps.file import Sweep
from experiments.sweeps.grid import build_points
from experiments.sweeps.layout import Status, SweepDir, read_declaration
from experiments.sweeps.points import resolve_point_name


@dataclass(frozen=True)
class Setting:
    """One setting of a study: overrides of the base scene, run on paired seeds.

    Attributes
    ----------
    label : str
        Name of the setting (point ids ``LABEL_seedK``, the table's rows).
    overrides : tuple of str
        ``section.key=value`` overrides of the base scene (TOML units) that make the setting.
    seeds : tuple of int
        Preparation seeds (``run.seed``) it runs on; the same seeds at every setting pair
        the runs.
    common : tuple of str
        The study's run plan (length, sampling, snapshots), applied after ``overrides``.
    """

    label: str
    overrides: tuple[str, ...]
    seeds: tuple[int, ...]
    common: tuple[str, ...] = ()


def settings(
    table: Mapping[str, Iterable[str]], seeds: Iterable[int], common: Iterable[str] = ()
) -> tuple[Setting, ...]:
    """One :class:`Setting` per label of ``table`` (label -> overrides), ``common`` after each."""
    seeds, common = tuple(seeds), tuple(common)
    return tuple(Setting(lab, tuple(over), seeds, common) for lab, over in table.items())


def axis(key: str, values: Iterable[Any], name: str | None = None) -> dict[str, tuple[str]]:
    """One setting per value of scene key ``key``, the rest of the scene as the study's base.

    Labels are ``NAME`` + the value as written (``name`` defaults to the key's name), so an
    axis is one line of a study's table::

        POINTS = {..., **axis("solver.slop_fraction", ["1e-3", "1e-2"], "slop")}

    Examples
    --------
    >>> axis("gauge.moving_mass_g", ["4", "16"], "mass")
    {'mass4': ('gauge.moving_mass_g=4',), 'mass16': ('gauge.moving_mass_g=16',)}
    """
    name = key.partition(".")[2] if name is None else name
    return {f"{name}{v}": (f"{key}={v}",) for v in values}


def study_sweep(
    name: str,
    base: str | Path,
    design: Iterable[Setting],
    *,
    description: str = "",
    point: str = "dem",
    run_order: Iterable[str] = (),
) -> Sweep:
    """Return the sweep of a study: every setting on each of its seeds.

    Parameters
    ----------
    name : str
        The sweep's name (``sweep.json``; a directory holds one study).
    base : path-like
        Base scene file.
    design : iterable of Setting
        The settings, in the order of the study's tables.
    description : str
        What the study is, for the directory's ``sweep.toml`` and reports.
    point : str
        Point function (``"dem"``, ``"model"`` or ``"module:function"``).
    run_order : iterable of str
        Labels whose points run first, in this order (the costliest, so that the workers'
        last points are short ones); the other settings' follow in ``design`` order.

    Returns
    -------
    Sweep
        Points ``LABEL_seedK`` with params ``{"setting": LABEL, "run.seed": K}``, each scene
        validated and fingerprinted as :func:`experiments.sweeps.grid.build_points` does for
        any sweep (no ``transient_cm``: the study's analysis chooses its own).

    Raises
    ------
    SceneError
        An override or a seed the scene refuses, naming the setting; a point function that
        cannot be imported.
    InputError
        Labels that repeat or cannot name a file.
    """
    base = Path(base).resolve()
    design = tuple(design)
    labels = [s.label for s in design]
    if len(set(labels)) != len(labels) or not design:
        raise InputError(f"{name}: settings {labels} must be one or more distinct labels")
    for lab in labels:  # a label names the points' files
        if not re.fullmatch(r"[A-Za-z0-9_.+-]+", lab):
            raise InputError(f"{name}: setting label {lab!r} may hold only letters, digits, _.+-")
    func = resolve_point_name(point, f"{name} study")
    first = {lab: i for i, lab in enumerate(run_order)}
    points = []
    for s in sorted(design, key=lambda s: first.get(s.label, len(first))):
        seeds = (("run.seed", tuple(s.seeds)),)
        fixed = (*s.overrides, *s.common)
        _check_setting(base, s.label, fixed)
        made = build_points(seeds, (), fixed, 1, 0, base, func, None, f"{base}: {s.label}")
        for p, seed in zip(made, s.seeds, strict=True):
            pid = f"{s.label}_seed{seed}"
            points.append(
                dataclasses.replace(p, id=pid, params={"setting": s.label, "run.seed": seed})
            )
    every_seed = tuple(sorted({k for s in design for k in s.seeds}))
    return Sweep(
        Path(f"<{name} study>"),
        _declaration_text(name, description, base, point, design),
        name=name,
        description=description,
        base=base,
        axes=(("setting", tuple(labels)), ("run.seed", every_seed)),
        fixed=(),
        replicas=1,
        seed=0,
        transient=None,
        point=func,
        points=tuple(points),
    )


def sweep_cost(sweep: Sweep) -> dict[str, Any]:
    """Estimated single-core cost of every point of a study's sweep, by point id.

    Returns
    -------
    dict
        Point id -> :class:`dem_cell.cost.RunCost` (steps exact, core-hours modelled) of the
        point's scene, as ``dragcell sweep --list`` estimates a DEM point.
    """
    from dem_cell.cost import run_cost

    return {p.id: run_cost(p.scene) for p in sweep.points}  # validated when the sweep was built


def paired_spread(se_over_noise: float, seeds: int) -> float:
    """Spread of one seed's paired difference in units of one run's noise, rho [-].

    A study table's ``k_se_over_noise`` is rho / sqrt(seeds); rho = sqrt(2) for independent
    runs, less when the packing carries the observable through both settings.

    Examples
    --------
    >>> round(paired_spread(0.17, 6), 2)  # <F> at 10 mHz in docs/figures/rate.csv
    0.42
    """
    if not (se_over_noise >= 0 and seeds >= 2):
        raise InputError(f"se_over_noise = {se_over_noise!r}, seeds = {seeds!r}: need >= 0, >= 2")
    return float(se_over_noise * math.sqrt(seeds))


def detectable_bias(rho: float, seeds: int) -> float:
    """Paired bias [noise units] at 2 standard errors with ``seeds`` seeds: 2 rho / sqrt(R).

    A bias this large is flagged as significant half the time, one of 1.5x it 84 % and one of
    2x it 98 % of the time (normal errors, se = rho / sqrt(R)).

    Examples
    --------
    >>> round(detectable_bias(0.42, 6), 2), round(detectable_bias(1.41, 6), 2)
    (0.34, 1.15)
    """
    if not (rho > 0 and seeds >= 2):
        raise InputError(f"rho = {rho!r}, seeds = {seeds!r}: need > 0 and >= 2")
    return float(2 * rho / math.sqrt(seeds))


def seeds_to_detect(rho: float, bias: float) -> int:
    """Seeds a paired study needs for :func:`detectable_bias` to reach ``bias`` [noise units].

    Examples
    --------
    >>> seeds_to_detect(0.42, 1.0), seeds_to_detect(1.41, 1.0)
    (3, 8)
    """
    if not (rho > 0 and bias > 0):
        raise InputError(f"rho = {rho!r}, bias = {bias!r}: both must be > 0")
    return max(3, math.ceil((2 * rho / bias) ** 2))


def _check_setting(base: Path, label: str, overrides: tuple[str, ...]) -> None:
    """Refuse a setting the scene refuses, in one line naming the setting (not a point id)."""
    import warnings

    from dem_cell.scene import SceneError, load_scene

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # rounding notes repeat per point; the run warns
            load_scene(base, list(overrides))
    except SceneError as exc:
        raise SceneError(f"setting {label}: {exc}") from None


def _declaration_text(name, description, base, point, design) -> str:
    """Return the study's design as TOML, the directory's ``sweep.toml`` (what ran)."""
    lines = [
        f"# The generated sweep of the {name} study: every setting on its paired seeds.",
        "# Resume it with the study's own command and the same --out.",
        f"name = {json.dumps(name)}",
        f"description = {json.dumps(description)}",
        f"base = {json.dumps(str(base))}",
        f"point = {json.dumps(point)}",
    ]
    for s in design:
        lines += [
            f"[settings.{json.dumps(s.label)}]",
            f"overrides = {_strings(s.overrides)}",
            f"seeds = [{', '.join(map(str, s.seeds))}]",
            f"common = {_strings(s.common)}",
        ]
    return "\n".join(lines) + "\n"


def _strings(items) -> str:
    return "[" + ", ".join(json.dumps(i) for i in items) + "]"


@dataclass(frozen=True)
class Families:
    """The finished runs of a study directory, by setting and seed.

    Attributes
    ----------
    runs : dict
        ``runs[label][seed]``: the record of :func:`read_point`; labels in the study's
        table order, seeds ascending.
    scenes : dict
        ``scenes[label]``: the validated scene of the setting's first seed.
    base : Path
        The base scene file the study ran from.
    description : str
        The study's description (:func:`study_sweep`).
    settings : dict
        ``settings[label]``: the :class:`Setting` as the study declared it.
    failed : dict
        ``failed[label]``: the errors of the setting's runs that failed (a monitor stopped
        them, or the scene refused); such a setting has no entry in ``runs``: it is a
        result -- the setting does not run -- not a bias to judge.
    """

    runs: dict[str, dict[int, dict]]
    scenes: dict[str, Scene]
    base: Path
    description: str
    settings: dict[str, Setting]
    failed: dict[str, list[str]] = field(default_factory=dict)


def read_families(out: str | Path, transient_m: float, observe: Callable[..., dict]) -> Families:
    """Read every point of a study's sweep directory; refuse one that is not finished.

    Parameters
    ----------
    out : path-like
        A directory written by :func:`~experiments.sweeps.execution.run_sweep` from
        :func:`study_sweep`.
    transient_m : float
        Plate displacement dropped at the start of every run [m].
    observe : callable
        ``observe(force [N], dt [s], speed [m/s], scene) -> dict`` of the observables
        (:func:`read_point`).

    Raises
    ------
    InputError
        ``out`` is not a study directory, or one of its points has not finished ok.
    """
    layout = SweepDir(Path(out))
    decl = read_declaration(out)
    runs: dict[str, dict[int, dict]] = {}
    scenes: dict[str, Scene] = {}
    unfinished, failed = [], {}
    for p in decl["points"]:
        label, seed = p["params"].get("setting"), p["params"].get("run.seed")
        if label is None:
            raise InputError(f"{out}: point {p['point']} has no setting; not a study directory")
        record = layout.read_record(p["point"])
        path = layout.run_file(p["point"])
        if record is not None and record.get("status") == Status.FAILED:
            failed.setdefault(label, []).append(str(record.get("error") or "no error recorded"))
            continue
        if record is None or record.get("status") != Status.OK or not path.exists():
            unfinished.append(p["point"])
            continue
        scene = scenes.setdefault(label, scene_from_table(p["scene"], f"{out}: {p['point']}"))
        runs.setdefault(label, {})[int(seed)] = read_point(
            path, record, scene, transient_m, observe
        )
    if unfinished:
        raise InputError(
            f"{out}: {len(unfinished)} of {len(decl['points'])} points not finished "
            f"({', '.join(unfinished[:3])}{', ...' if len(unfinished) > 3 else ''}); "
            "rerun the study to run them (summary.csv has their errors)"
        )
    declared = _settings(layout.root / "sweep.toml")
    runs = {
        lab: dict(sorted(runs[lab].items()))
        for lab in declared
        if lab in runs and lab not in failed
    }
    return Families(runs, scenes, Path(decl["base"]), decl.get("description", ""), declared, failed)


def _settings(path: Path) -> dict[str, Setting]:
    """Return the settings of a study's ``sweep.toml`` (:func:`study_sweep`), in its order."""
    import tomllib

    try:
        table = tomllib.loads(path.read_text()).get("settings", {})
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{path}: not a study's sweep.toml ({exc})") from None
    return {
        lab: Setting(lab, tuple(s["overrides"]), tuple(s["seeds"]), tuple(s["common"]))
        for lab, s in table.items()
    }


def read_point(
    path: Path,
    record: dict,
    scene: Scene,
    transient_m: float,
    observe: Callable[..., dict],
) -> dict:
    """Force after the transient, observables, mean contact overlap and cost of one point.

    Parameters
    ----------
    path : Path
        The point's run file.
    record : dict
        Its record in the sweep directory (``cpu_time_s``, ``metadata``).
    scene : Scene
        Its scene (the tracer's orbit turns the plate angle into displacement).
    transient_m : float
        Plate displacement dropped at the start [m]: of the plate angle at the tracer's
        orbit, or ``v t`` for a series that stores no plate angle (a stand-in point).
    observe : callable
        ``observe(force [N], dt [s], speed [m/s], scene) -> dict`` of the observables.

    Returns
    -------
    dict
        ``force`` [N] after the transient, ``obs`` (the observables and ``mean_overlap``
        [m], the mean contact overlap of the snapshots after the transient, NaN without
        snapshots), ``cpu_s`` [s]
        (CPU time of the run; its wall time if the record has none), ``steps``,
        ``cost_s_per_cm`` [s/cm of plate displacement], ``dt`` [s] and ``speed`` [m/s].
    """
    s = read_series(path)
    angle = s.extra.get("plate_angle")
    x = s.time * s.speed if angle is None else angle * scene.tracer.orbit_radius
    force = s.force[x > transient_m]
    obs = observe(force, s.dt, s.speed, scene)
    with open_run(path) as h5:
        snaps = h5.get("snapshots", {})
        overlaps = [
            snaps[k]["contact_overlap"][()]
            for k in snaps
            if snaps[k].attrs["time"] * s.speed > transient_m
        ]
    meta = record.get("metadata") or {}
    cpu = record.get("cpu_time_s")
    cpu = float(meta["wall_time_s"] if cpu is None else cpu)
    ov = np.concatenate(overlaps) if overlaps else np.zeros(0)
    obs["mean_overlap"] = float(ov.mean()) if ov.size else math.nan
    return {
        "force": force,
        "obs": obs,
        "cpu_s": cpu,
        "steps": meta.get("steps"),
        "cost_s_per_cm": cpu / (100 * float(x[-1])),
        "dt": s.dt,
        "speed": s.speed,
    }
