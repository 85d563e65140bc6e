"""Sweep files: a base scene plus axes, declared in TOML, read into the points they declare.

A sweep file (see ``docs/sweeps.md`` and ``scenes/sweeps/``)::

    name = "rate-quick"
    base = "../demo.toml"            # scene file, relative to this file
    replicas = 2                     # independent preparations per parameter set
    seed = 2024                      # root seed of the replicas
    transient_cm = 1.75              # start-up drive left out of the analysis (default: the
                                     # rule of analysis.series.startup_cut, 3.5 cm of a DEM run)
    point = "dem"                    # "dem", "model" or "package.module:function"

    [set]                            # overrides applied to every point
    "run.displacement_cm" = 4.0

    [axes]                           # lists of values; the points are their product
    a = [0.744, 1.93]                # alias of tracer.diameter_cm
    "drive.frequency_hz" = [0.00125, 0.0025, 0.005, 0.01]

    [zip]                            # lists of one length varied together: one more axis
    "gauge.stiffness_N_per_m" = [1000.0, 4000.0]
    "gauge.moving_mass_g" = [4.0, 16.0]

Axis names are scene keys (``section.key``) or the aliases ``gamma``
(``disks.packing_fraction``), ``a`` (``tracer.diameter_cm``) and ``rate``
(``drive.frequency_hz``).  The points are the Cartesian product of the axes (the ``[zip]``
lists counting as one axis whose i-th value sets every key's i-th value) times the replicas.
Point ids are built from the axis values alone (``a1.93_rate0.005_r1``), so they do not change
when values are added to an axis and a rerun into the same directory skips what is done.

Replica ``k`` gets the preparation seed ``SeedSequence(seed, spawn_key=(k,))`` -- the same for
every parameter set, so differences along an axis are not blurred by different packings
(common random numbers) while replicas are independent.  :func:`load_sweep` builds and
validates the scene of every point up front, so a bad value fails before anything runs.
The points are built in :mod:`experiments.sweeps.grid`, the point functions are in
:mod:`experiments.sweeps.points`; :func:`run_sweep
<experiments.sweeps.execution.run_sweep>` runs the points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dem_cell.scene import SceneError
from dem_cell.schema import did_you_mean, read_toml
from dem_cell.sections import SCHEMA

from .grid import ALIASES, Point, build_points, override, value_label
from .points import POINTS, resolve_point_name

#: Top-level keys of a sweep file.
TOP_KEYS = (
    "name",
    "description",
    "base",
    "replicas",
    "seed",
    "transient_cm",
    "point",
    "set",
    "axes",
    "zip",
)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep declaration.

    Attributes
    ----------
    source : Path
        The sweep file.
    text : str
        Its text, copied into the output directory.
    name, description : str
        Labels for reports.
    base : Path
        Base scene file (absolute).
    axes : tuple of (str, tuple)
        Scene key -> values, in declaration order.
    zipped : tuple of (str, tuple)
        Scene key -> values of the ``[zip]`` table (one length; varied together).
    fixed : tuple of str
        Overrides from ``[set]``.
    replicas, seed : int
        Replicas per parameter set and the root seed.
    transient : float or None
        Start-up drive dropped before the analysis [m]; ``None`` (no ``transient_cm``) is
        the rule every command uses (:func:`analysis.series.startup_cut`).
    point : str
        Point function, ``"module:function"``.
    points : tuple of Point
        Every point, axes varying slowest-first in declaration order, replicas fastest.
    """

    source: Path
    text: str
    name: str
    description: str
    base: Path
    axes: tuple[tuple[str, tuple[Any, ...]], ...]
    fixed: tuple[str, ...]
    replicas: int
    seed: int
    transient: float | None
    point: str
    points: tuple[Point, ...]
    zipped: tuple[tuple[str, tuple[Any, ...]], ...] = ()

    @property
    def keys(self) -> list[str]:
        """Every varied scene key: the axes, then the zipped keys."""
        return [k for k, _ in (*self.axes, *self.zipped)]

    def declaration(self) -> dict[str, Any]:
        """Return the resolved declaration, as written to ``DIR/sweep.json``."""
        return {
            "name": self.name,
            "description": self.description,
            "source": str(self.source),
            "base": str(self.base),
            "axes": {k: list(v) for k, v in self.axes},
            "zip": {k: list(v) for k, v in self.zipped},
            "fixed": list(self.fixed),
            "replicas": self.replicas,
            "seed": self.seed,
            "transient_m": self.transient,
            "point_function": self.point,
            "points": [
                {
                    "point": p.id,
                    "replica": p.replica,
                    "seed": p.seed,
                    "params": p.params,
                    "fingerprint": p.fingerprint,
                    "scene": p.scene.table,
                }
                for p in self.points
            ],
        }


def load_sweep(path: str | Path, overrides: tuple[str, ...] | list[str] = ()) -> Sweep:
    """Read and validate a sweep file; build every point's scene.

    Parameters
    ----------
    path : path-like
        Sweep TOML file (module docstring).
    overrides : sequence of str
        ``section.key=value`` overrides of the base scene for every point (``dragcell sweep
        --set``), after the file's ``[set]`` (replacing an entry of the same key); a key the
        sweep varies is refused.  They enter every point's scene, so its fingerprint.

    Returns
    -------
    Sweep

    Raises
    ------
    SceneError
        One line naming the file, the key or point, the value and what is allowed.
    """
    path = Path(path)
    text, table = read_toml(path, "sweep")
    src = str(path)
    for key in table:
        if key not in TOP_KEYS:
            raise SceneError(f"{src}: unknown key '{key}'{did_you_mean(key, TOP_KEYS)}")
    base = _base(table, path)
    axes = _axes(table.get("axes", {}), src)
    zipped = _zipped(table.get("zip", {}), src, dict(axes))
    fixed = tuple(override(k, v) for k, v in _flat(_table(table, "set", src)).items())
    for item in fixed:
        _scene_key(item.split("=", 1)[0], f"{src}: [set]")
    fixed = _with_overrides(fixed, overrides, dict(axes) | dict(zipped))
    replicas = _integer(table, "replicas", 1, 1, 10_000, src)
    seed = _integer(table, "seed", 0, 0, 2**63 - 1, src)
    if replicas > 1 and "run.seed" in dict(axes) | dict(zipped):
        raise SceneError(
            f"{src}: replicas = {replicas} with a run.seed axis; give the seeds "
            "on the axis or use replicas, not both"
        )
    transient = _number(table, "transient_cm", 0.0, src) * 1e-2 if "transient_cm" in table else None
    point = resolve_point_name(table.get("point", "dem"), src)
    info = dict(
        name=str(table.get("name", path.stem)), description=str(table.get("description", ""))
    )
    points = build_points(axes, zipped, fixed, replicas, seed, base, point, transient, src)
    if point == POINTS["dem"]:
        _check_transient(points, transient, src)
    return Sweep(
        path,
        text,
        base=base,
        axes=axes,
        fixed=fixed,
        replicas=replicas,
        seed=seed,
        transient=transient,
        point=point,
        points=points,
        zipped=zipped,
        **info,
    )


def _check_transient(points, transient: float | None, src: str) -> None:
    """Refuse a transient that leaves a DEM point fewer than 16 samples, before it runs.

    ``None`` is the analysis' default rule (:func:`analysis.series.capped_transient`).
    """
    from analysis.series import capped_transient

    for p in points:
        scene = p.scene
        drop = capped_transient(scene.duration * scene.speed) if transient is None else transient
        left = (scene.duration - drop / scene.speed) / scene.output.sample_interval
        if left < 16:
            raise SceneError(
                f"{src}: transient_cm = {100 * drop:g} leaves point {p.id} "
                f"{max(left, 0):.0f} samples of its {100 * scene.duration * scene.speed:.3g} cm "
                "of drive; a series needs >= 16 (lower transient_cm or lengthen the run)"
            )


def _base(table: dict, path: Path) -> Path:
    if "base" not in table:
        raise SceneError(
            f"{path}: missing key 'base' (the scene file the points start from, "
            "relative to the sweep file)"
        )
    if not isinstance(table["base"], str):
        raise SceneError(f"{path}: base = {table['base']!r} must be a file name")
    base = (path.parent / table["base"]).resolve()
    if not base.is_file():
        raise SceneError(f"{path}: base = {table['base']!r}: no such scene file ({base})")
    return base


def _table(table: dict, key: str, src: str) -> dict:
    value = table.get(key, {})
    if not isinstance(value, dict):
        raise SceneError(f"{src}: [{key}] must be a table, got {value!r}")
    return value


def _flat(table: dict, prefix: str = "") -> dict[str, Any]:
    """Nested tables to dotted keys: ``{disks: {packing_fraction: x}}`` -> ``disks.packing...``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flat(value, f"{name}."))
        else:
            out[name] = value
    return out


def _axes(table: Any, src: str, section: str = "axes") -> tuple[tuple[str, tuple[Any, ...]], ...]:
    if not isinstance(table, dict):
        raise SceneError(f"{src}: [{section}] must be a table of lists, got {table!r}")
    axes: dict[str, tuple[Any, ...]] = {}
    for name, values in _flat(table).items():
        key = ALIASES.get(name, name)
        where = f"{src}: {section}.{name}"
        _scene_key(key, where)
        if key in axes:
            raise SceneError(f"{where}: {key} is given twice (once by its alias)")
        if not isinstance(values, list) or not values:
            raise SceneError(f"{where} = {values!r} must be a non-empty list of values")
        for value in values:
            items = value if isinstance(value, list) else [value]  # list-valued keys: numbers
            if not items or any(
                isinstance(v, bool) or not isinstance(v, int | float) for v in items
            ):
                raise SceneError(f"{where}: value {value!r} must be a number (or list of numbers)")
        labels = [value_label(v) for v in values]
        if len(set(labels)) != len(labels):
            raise SceneError(f"{where} = {values!r} repeats a value (to 6 significant digits)")
        axes[key] = tuple(values)
    return tuple(axes.items())


def _zipped(table: Any, src: str, axes: dict[str, Any]) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    zipped = _axes(table, src, "zip")
    lengths = {len(values) for _, values in zipped}
    if len(lengths) > 1:
        raise SceneError(
            f"{src}: [zip] lists have lengths {sorted(lengths)}; they are varied "
            "together, so they must have one length"
        )
    for key, _ in zipped:
        if key in axes:
            raise SceneError(f"{src}: zip.{key} is also an axis; give it in one table")
    return zipped


def _scene_key(key: str, where: str) -> None:
    section, _, name = key.partition(".")
    if section not in SCHEMA:
        raise SceneError(
            f"{where}: '{key}' is not a scene key (section.key or one of "
            f"{', '.join(ALIASES)}){did_you_mean(section, SCHEMA)}"
        )
    if name not in SCHEMA[section]:
        raise SceneError(
            f"{where}: unknown scene key '{key}'{did_you_mean(name, SCHEMA[section], section)}"
        )


def _with_overrides(fixed: tuple[str, ...], overrides, varied: dict) -> tuple[str, ...]:
    """Return the file's ``[set]`` with the ``--set`` overrides replacing or added."""
    for item in overrides:
        key, eq, value = item.partition("=")
        key = ALIASES.get(key.strip(), key.strip())
        if not eq or not value.strip():
            raise SceneError(f"--set {item!r}: expected SECTION.KEY=VALUE")
        _scene_key(key, f"--set {item}")
        if key in varied:
            raise SceneError(f"--set {item}: {key} is an axis of the sweep; edit the sweep file")
        fixed = (*(f for f in fixed if f.split("=", 1)[0] != key), f"{key}={value.strip()}")
    return fixed


def _integer(table: dict, key: str, default: int, lo: int, hi: int, src: str) -> int:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise SceneError(f"{src}: {key} = {value!r} must be an integer in [{lo}, {hi}]")
    return value


def _number(table: dict, key: str, default: float, src: str) -> float:
    value = table.get(key, default)
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not (math.isfinite(value) and value >= 0)
    ):
        raise SceneError(f"{src}: {key} = {value!r} must be a number >= 0")
    return float(value)
