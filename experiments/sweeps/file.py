"""Sweeps: a base scene plus axes, declared in TOML, run as independent points.

A sweep file (see ``docs/sweeps.md`` and ``scenes/sweeps/``)::

    name = "rate-quick"
    base = "../demo.toml"            # scene file, relative to this file
    replicas = 2                     # independent preparations per parameter set
    seed = 2024                      # root seed of the replicas
    transient_cm = 1.75              # start-up displacement left out of the analysis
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
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import json
import math
import signal
import sys
import threading
import time
import tomllib
import warnings
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from analysis.io import jsonable, partial_dir, partial_path, write_series

from .scene import (
    SCHEMA,
    InstabilityError,
    Scene,
    SceneError,
    comparable_table,
    did_you_mean,
    first_difference,
    load_scene,
)

#: Axis aliases of the paper's three control parameters.
ALIASES = {"gamma": "disks.packing_fraction", "a": "tracer.diameter_cm",
           "rate": "drive.frequency_hz"}
#: Top-level keys of a sweep file.
TOP_KEYS = ("name", "description", "base", "replicas", "seed", "transient_cm", "point", "set",
            "axes", "zip")
#: Built-in point functions.
POINTS = {"dem": "dem_cell.sweep:dem_point", "model": "dem_cell.sweep:model_point"}
#: Largest number of points a sweep may declare.
MAX_POINTS = 100_000

PointFunction = Callable[[Scene, Path], None]


@dataclass(frozen=True)
class Point:
    """One point of a sweep: a parameter set and a replica.

    Attributes
    ----------
    id : str
        Stable, human-readable id (file names in the output directory).
    replica : int
        Replica index [-].
    seed : int
        Preparation seed (``run.seed``) [-].
    params : dict
        Axis key -> value, in the scene file's units (cm, Hz, ...).
    overrides : tuple of str
        ``section.key=value`` overrides that make the point's scene from the base.
    fingerprint : str
        Hash of the full scene table, the point function and the transient; a rerun refuses
        a directory whose record of this id has another fingerprint.
    scene : dict
        The full scene table (TOML units).
    """

    id: str
    replica: int
    seed: int
    params: dict[str, Any]
    overrides: tuple[str, ...]
    fingerprint: str
    scene: dict[str, dict[str, Any]] = field(repr=False, compare=False)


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
    transient : float
        Start-up displacement dropped before the analysis [m].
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
    transient: float
    point: str
    points: tuple[Point, ...]
    zipped: tuple[tuple[str, tuple[Any, ...]], ...] = ()

    @property
    def keys(self) -> list[str]:
        """Every varied scene key: the axes, then the zipped keys."""
        return [k for k, _ in (*self.axes, *self.zipped)]

    def declaration(self) -> dict[str, Any]:
        """Return the resolved declaration, as written to ``DIR/sweep.json``."""
        return {"name": self.name, "description": self.description, "source": str(self.source),
                "base": str(self.base), "axes": {k: list(v) for k, v in self.axes},
                "zip": {k: list(v) for k, v in self.zipped},
                "fixed": list(self.fixed), "replicas": self.replicas, "seed": self.seed,
                "transient_m": self.transient, "point_function": self.point,
                "points": [{"point": p.id, "replica": p.replica, "seed": p.seed,
                            "params": p.params, "fingerprint": p.fingerprint, "scene": p.scene}
                           for p in self.points]}


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; build every point's scene.

    Parameters
    ----------
    path : path-like
        Sweep TOML file (module docstring).

    Returns
    -------
    Sweep

    Raises
    ------
    SceneError
        One line naming the file, the key or point, the value and what is allowed.
    """
    path = Path(path)
    text, table = _read(path)
    src = str(path)
    for key in table:
        if key not in TOP_KEYS:
            raise SceneError(f"{src}: unknown key '{key}'{did_you_mean(key, TOP_KEYS)}")
    base = _base(table, path)
    axes = _axes(table.get("axes", {}), src)
    zipped = _zipped(table.get("zip", {}), src, dict(axes))
    fixed = tuple(_override(k, v) for k, v in _flat(_table(table, "set", src)).items())
    for item in fixed:
        _scene_key(item.split("=", 1)[0], f"{src}: [set]")
    replicas = _integer(table, "replicas", 1, 1, 10_000, src)
    seed = _integer(table, "seed", 0, 0, 2**63 - 1, src)
    if replicas > 1 and "run.seed" in dict(axes) | dict(zipped):
        raise SceneError(f"{src}: replicas = {replicas} with a run.seed axis; give the seeds "
                         "on the axis or use replicas, not both")
    transient = _number(table, "transient_cm", 0.0, src) * 1e-2
    point = resolve_point_name(table.get("point", "dem"), src)
    info = dict(name=str(table.get("name", path.stem)),
                description=str(table.get("description", "")))
    points = _points(axes, zipped, fixed, replicas, seed, base, point, transient, src)
    return Sweep(path, text, base=base, axes=axes, fixed=fixed, replicas=replicas, seed=seed,
                 transient=transient, point=point, points=points, zipped=zipped, **info)


def replica_seed(root: int, replica: int) -> int:
    """Return the preparation seed of replica ``replica`` of root seed ``root``.

    It is ``SeedSequence(root, spawn_key=(replica,))`` reduced to 63 bits.

    Examples
    --------
    >>> replica_seed(0, 0) == replica_seed(0, 0) != replica_seed(0, 1)
    True
    """
    state = np.random.SeedSequence(root, spawn_key=(replica,)).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))  # < 2**63, as run.seed requires


def resolve_point(name: str) -> PointFunction:
    """Import the point function ``"module:function"`` (or a built-in name)."""
    module, _, func = POINTS.get(name, name).partition(":")
    return getattr(importlib.import_module(module), func)


def resolve_point_name(name: Any, src: str = "<sweep>") -> str:
    """Check that ``name`` names an importable callable; return it as ``module:function``."""
    if isinstance(name, str) and name in POINTS:
        return POINTS[name]
    if not isinstance(name, str) or name.count(":") != 1:
        raise SceneError(f"{src}: point = {name!r} must be 'dem', 'model' or "
                         "'package.module:function'")
    try:
        func = resolve_point(name)
    except (ImportError, AttributeError) as exc:
        raise SceneError(f"{src}: point = {name!r} cannot be imported ({exc})") from None
    if not callable(func):
        raise SceneError(f"{src}: point = {name!r} is not callable")
    try:
        inspect.signature(func).bind("scene", "out")
    except (TypeError, ValueError):  # ValueError: a builtin without a signature
        raise SceneError(f"{src}: point = {name!r} does not take (scene, out) as a point "
                         "function must") from None
    return name


def dem_point(scene: Scene, out: Path) -> None:
    """Point function ``"dem"``: run the DEM scene to ``out``.

    An ``out.part`` left by a worker that died is continued from its last checkpoint; if it
    cannot be (damaged, or another scene), it is deleted and the run starts afresh.
    """
    from analysis.atomic import BusyError

    from .runner import run_scene

    part = partial_path(out)
    if part.exists() or partial_dir(out).exists():
        try:
            run_scene(scene, out, resume=True)
            return
        except (InstabilityError, BusyError):
            raise
        except Exception as exc:  # a damaged or foreign .part: start again
            warnings.warn(f"{part}: cannot resume ({exc}); starting the point afresh",
                          stacklevel=2)
        run_scene(scene, out, force=True)
        return
    run_scene(scene, out)


def model_point(scene: Scene, out: Path) -> None:
    """Point function ``"model"``: a cheap stand-in for the DEM, for dry runs and tests.

    The spring-failure model (:mod:`spring_model`) with n = 10 springs and exponential
    thresholds of mean 10 mN whose stiffness k0 loads a spring to its mean threshold over
    one small-disk diameter of displacement, driven at the scene's speed for the scene's
    duration, sampled at ``output.sample_interval_s`` and seeded by ``run.seed``.  It knows
    nothing of the packing fraction or the tracer size.
    """
    from spring_model import Exponential, SpringModel, simulate

    mean = 0.01
    model = SpringModel(n=10, k0=mean / scene.diameters[0], v=scene.speed,
                        thresholds=Exponential(mean))
    run = simulate(model, duration=scene.duration, sample_dt=scene.sample_interval,
                   seed=scene.seed)
    write_series(out, run.series, force=True)


def _read(path: Path) -> tuple[str, dict]:
    try:
        text = path.read_text()
        return text, tomllib.loads(text)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such sweep file") from None
    except IsADirectoryError:
        raise SceneError(f"{path}: is a directory, not a sweep file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None


def _base(table: dict, path: Path) -> Path:
    if "base" not in table:
        raise SceneError(f"{path}: missing key 'base' (the scene file the points start from, "
                         "relative to the sweep file)")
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
            if isinstance(value, bool) or not isinstance(value, int | float | list):
                raise SceneError(f"{where}: value {value!r} must be a number")
        labels = [_format(v) for v in values]
        if len(set(labels)) != len(labels):
            raise SceneError(f"{where} = {values!r} repeats a value (to 6 significant digits)")
        axes[key] = tuple(values)
    return tuple(axes.items())


def _zipped(table: Any, src: str, axes: dict[str, Any]) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    zipped = _axes(table, src, "zip")
    lengths = {len(values) for _, values in zipped}
    if len(lengths) > 1:
        raise SceneError(f"{src}: [zip] lists have lengths {sorted(lengths)}; they are varied "
                         "together, so they must have one length")
    for key, _ in zipped:
        if key in axes:
            raise SceneError(f"{src}: zip.{key} is also an axis; give it in one table")
    return zipped


def _scene_key(key: str, where: str) -> None:
    section, _, name = key.partition(".")
    if section not in SCHEMA:
        raise SceneError(f"{where}: '{key}' is not a scene key (section.key or one of "
                         f"{', '.join(ALIASES)}){did_you_mean(section, SCHEMA)}")
    if name not in SCHEMA[section]:
        raise SceneError(f"{where}: unknown scene key '{key}'"
                         f"{did_you_mean(name, SCHEMA[section], section)}")


def _integer(table: dict, key: str, default: int, lo: int, hi: int, src: str) -> int:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise SceneError(f"{src}: {key} = {value!r} must be an integer in [{lo}, {hi}]")
    return value


def _number(table: dict, key: str, default: float, src: str) -> float:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
            math.isfinite(value) and value >= 0):
        raise SceneError(f"{src}: {key} = {value!r} must be a number >= 0")
    return float(value)


def _format(value: Any) -> str:
    if isinstance(value, list):
        return "x".join(_format(v) for v in value)
    return str(value) if isinstance(value, int) else f"{value:.6g}"


def _toml(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def _override(key: str, value: Any) -> str:
    return f"{key}={_toml(value)}"


def _labels(keys: list[str]) -> dict[str, str]:
    """Short label of each axis in point ids: its alias, else its key name, else section-key."""
    short = {v: k for k, v in ALIASES.items()}
    names = {k: short.get(k, k.partition(".")[2]) for k in keys}
    counts = {n: list(names.values()).count(n) for n in names.values()}
    return {k: (n if counts[n] == 1 else k.replace(".", "-")) for k, n in names.items()}


def _points(axes, zipped, fixed, replicas, seed, base, point, transient, src
            ) -> tuple[Point, ...]:
    keys = [k for k, _ in (*axes, *zipped)]
    labels = _labels(keys)
    rows = list(zip(*(values for _, values in zipped), strict=True)) if zipped else [()]
    combos = [c + r for c in product(*(values for _, values in axes)) for r in rows]
    if len(combos) * replicas > MAX_POINTS:
        raise SceneError(f"{src}: {len(combos) * replicas} points; at most {MAX_POINTS}")
    out = []
    for combo in combos:
        params = dict(zip(keys, combo, strict=True))
        stem = "_".join(f"{labels[k]}{_format(v)}" for k, v in params.items())
        for rep in range(replicas):
            rseed = replica_seed(seed, rep) if "run.seed" not in params else params["run.seed"]
            pid = f"{stem}_r{rep}" if stem else f"r{rep}"
            overrides = (*fixed, *(_override(k, v) for k, v in params.items()),
                         *(() if "run.seed" in params else (f"run.seed={rseed}",)))
            scene = _scene(base, overrides, f"{src}: point {pid}")
            # late keys at their defaults stay out: points run before they existed still match
            digest = hashlib.sha256(json.dumps([comparable_table(scene.table), point, transient],
                                               sort_keys=True).encode()).hexdigest()[:16]
            out.append(Point(pid, rep, rseed, params, overrides, digest, scene.table))
    return tuple(out)


def _scene(base: Path, overrides: tuple[str, ...], where: str) -> Scene:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # rounding notes repeat per point; the run warns
            return load_scene(base, list(overrides))
    except SceneError as exc:
        raise SceneError(f"{where}: {exc}") from None


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    out : Path
        The output directory.
    total, ok, failed, skipped : int
        Points declared; finished ok (including skipped ones); failed; skipped because an
        earlier run had finished them.
    failed_points : tuple of str
        Ids of the failed points.
    wall_time : float
        Wall time of this call [s].
    """

    out: Path
    total: int
    ok: int
    failed: int
    skipped: int
    failed_points: tuple[str, ...]
    wall_time: float


def run_sweep(sweep: Sweep, out: str | Path, *, workers: int = 1, scheduler: str | None = None,
              progress: bool = False, retry_failed: bool = True) -> SweepResult:
    """Run every point of ``sweep`` not finished in ``out``; keep ``out/summary.csv`` current.

    Parameters
    ----------
    sweep : Sweep
        The declaration (:func:`load_sweep`).
    out : path-like
        Output directory (layout in :mod:`analysis.sweeps`); created if missing.  A rerun
        into the same directory skips the finished points.
    workers : int
        Local worker processes (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``); the points run on its workers.
    progress : bool or str
        ``True`` or ``"bar"``: one tqdm bar for the sweep (points done, ok / failed / running,
        ETA); ``"lines"``: one line on stderr per finished point (id, status, wall time), for
        logs; ``False``: nothing.
    retry_failed : bool
        Rerun points an earlier run recorded as failed (default); else leave them failed.

    Returns
    -------
    SweepResult

    Raises
    ------
    SceneError
        ``out`` is not a sweep directory, or holds a point of the same id run with another
        scene (the message names the point and the first key that differs).
    BusyError
        Another living sweep holds ``out`` (``out/lock``, an ``flock`` kept for the whole
        call and dropped by the kernel when its process dies).
    Terminated
        The process received SIGTERM (only when called from the main thread with the default
        SIGTERM handler): the workers were stopped and ``summary.csv`` shows the points that
        were running as pending again.

    Notes
    -----
    Points whose worker was still running when a coordinator died (SIGKILL) keep the status
    ``running`` in ``summary.csv`` until the next call, which derives every status from the
    records and so runs them again.
    """
    from analysis.sweeps import SweepDir

    started = time.perf_counter()
    layout = SweepDir(Path(out))
    _check_out(layout)  # before the lock, which would leave a file in a foreign directory
    lock = _lock(layout.root)
    try:
        with _sigterm_raises():
            return _run_locked(sweep, layout, workers, scheduler, progress, retry_failed,
                               started)
    finally:
        lock.release()


def _run_locked(sweep: Sweep, layout, workers: int, scheduler: str | None,
                progress: bool | str, retry_failed: bool, started: float) -> SweepResult:
    from analysis.sweeps import summary_row, write_atomic, write_summary

    from . import workers as backends

    records = _prepare(sweep, layout)
    status = {p.id: _status(records.get(p.id), layout.run_file(p.id), retry_failed)
              for p in sweep.points}
    todo = [p for p in sweep.points if status[p.id] == "pending"]
    skipped = len(sweep.points) - len(todo)
    by_id = {p.id: p for p in sweep.points}
    axes = sweep.keys
    decl = {p["point"]: p for p in sweep.declaration()["points"]}

    def table() -> None:
        write_summary(layout.summary, [summary_row(decl[p.id], records.get(p.id), status[p.id])
                                       for p in sweep.points], axes)

    tasks = [backends.Task(p.id, str(sweep.base), p.overrides, sweep.point, sweep.transient,
                           None if scheduler else str(layout.run_file(p.id))) for p in todo]
    events = (backends.dask_events(tasks, scheduler) if scheduler
              else backends.local_events(tasks, workers))
    table()
    bar = _Progress(sweep.name, len(sweep.points), skipped, workers, progress)
    try:
        for kind, value in events:
            if kind == "threads":
                bar.threads = value
                continue
            if kind in ("start", "queued", "pending"):
                status[value] = {"start": "running"}.get(kind, kind)
            else:
                point = by_id[value["point"]]
                if value.get("data") is not None:
                    write_atomic(layout.run_file(point.id), value["data"])
                records[point.id] = _record(point, value)
                layout.write_record(records[point.id])
                status[point.id] = value["status"]
                bar.finished(value, status)
            table()
            bar.show(status)
    finally:
        events.close()
        for pid, state in status.items():
            if state in ("running", "queued"):
                status[pid] = "pending"
        table()
        bar.close()
    failed = tuple(p for p, s in status.items() if s == "failed")
    return SweepResult(layout.root, len(sweep.points), sum(s == "ok" for s in status.values()),
                       len(failed), skipped, failed, time.perf_counter() - started)


def _prepare(sweep: Sweep, layout) -> dict[str, dict]:
    """Create or check the output directory; write the declaration; return the records."""
    from analysis.sweeps import write_atomic

    root = layout.root
    _check_out(layout)
    if layout.declaration.exists():
        try:
            before = json.loads(layout.declaration.read_text()).get("name")
        except json.JSONDecodeError:
            before = None
        if before != sweep.name:
            raise SceneError(f"--out {root}: holds the sweep {before!r}, this one is "
                             f"{sweep.name!r}; give each sweep its own directory")
    layout.points.mkdir(parents=True, exist_ok=True)
    records = {}
    for p in sweep.points:
        rec = layout.read_record(p.id)
        if rec is None:
            continue
        if rec.get("fingerprint") != p.fingerprint:
            raise SceneError(f"--out {root}: point {p.id} was run with {_difference(rec, p)}; "
                             "use another --out or delete that point's files")
        records[p.id] = rec
    for p in sweep.points:  # a run file without a matching record cannot be vouched for
        if p.id not in records:
            layout.run_file(p.id).unlink(missing_ok=True)
    write_atomic(root / "sweep.toml", sweep.text)
    write_atomic(layout.declaration, json.dumps(jsonable(sweep.declaration()), indent=1))
    return records


def _check_out(layout) -> None:
    """Refuse an ``--out`` that is a file, or a non-empty directory holding no sweep."""
    from analysis.atomic import LOCK_NAME

    root = layout.root
    if root.exists() and not root.is_dir():
        raise SceneError(f"--out {root}: exists and is not a directory")
    if (root.is_dir() and any(p.name != LOCK_NAME for p in root.iterdir())
            and not layout.declaration.exists()):
        raise SceneError(f"--out {root}: is not empty and holds no sweep (no sweep.json); "
                         "choose another directory")


def _lock(root: Path):
    """Own ``root`` for this sweep, or refuse at once if another sweep is running into it."""
    from analysis.atomic import LOCK_NAME, BusyError, DirLock

    try:
        return DirLock(root)
    except BusyError:
        try:  # the owner wrote its pid into the lock file
            pid = (root / LOCK_NAME).read_text().strip() or "?"
        except OSError:
            pid = "?"
        raise BusyError(f"--out {root}: another sweep is running into it (pid {pid}); wait "
                        "for it to finish or stop it") from None


class Terminated(BaseException):  # noqa: N818 -- a signal, like KeyboardInterrupt
    """SIGTERM arrived during :func:`run_sweep` (a BaseException, so no handler swallows it)."""


@contextmanager
def _sigterm_raises() -> Iterator[None]:
    """Turn SIGTERM into :class:`Terminated`, so the sweep's cleanup runs before it exits.

    The default action ends the process at once: the workers lost their coordinator and
    ``summary.csv`` kept saying ``running``.  A second SIGTERM during the cleanup is ignored.
    Left alone off the main thread and when someone else installed a handler.
    """
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL):
        yield
        return

    def handler(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise Terminated(f"terminated by signal {signum}")

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _difference(record: dict, point: Point) -> str:
    diff = first_difference(record.get("scene") or {}, point.scene)
    if diff is not None:
        section, key, was, value = diff
        return f"{section}.{key} = {was!r}, this sweep has {value!r}"
    return "another point function or transient_cm"


def _status(record: dict | None, run_file: Path, retry_failed: bool) -> str:
    if record is None:
        return "pending"
    if record.get("status") == "ok" and run_file.exists():
        return "ok"
    if record.get("status") == "failed" and not retry_failed:
        return "failed"
    return "pending"


def _record(point: Point, outcome: dict) -> dict:
    from datetime import UTC, datetime

    keep = {k: v for k, v in outcome.items() if k != "data"}
    return {**keep, "point": point.id, "replica": point.replica, "seed": point.seed,
            "params": point.params, "scene": point.scene, "fingerprint": point.fingerprint,
            "finished": datetime.now(UTC).isoformat(timespec="seconds")}


class _Progress:
    """The sweep's progress: a bar, a line per finished point (for logs), or nothing.

    The bar shows points done, ok / failed / running and the ETA.
    """

    def __init__(self, name: str, total: int, done: int, workers: int, mode: bool | str):
        self.threads = workers
        self.name, self.total, self.started = name, total, time.perf_counter()
        self.lines = mode == "lines"
        self.bar = None
        if mode is True or mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, desc=name, unit="pt",
                            dynamic_ncols=True, smoothing=0.1)

    def finished(self, outcome: dict, status: dict[str, str]) -> None:
        if not self.lines:
            return
        print(point_line(self.name, outcome, status, time.perf_counter() - self.started),
              file=sys.stderr, flush=True)

    def show(self, status: dict[str, str]) -> None:
        if self.bar is None:
            return
        counts = Counter(status.values())
        done = counts["ok"] + counts["failed"]
        running = counts["running"] + min(counts["queued"], self.threads or counts["queued"])
        self.bar.set_postfix_str(f"ok {counts['ok']}, failed {counts['failed']}, "
                                 f"running {running}", refresh=False)
        self.bar.update(done - self.bar.n)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def point_line(name: str, outcome: dict, status: dict[str, str], elapsed: float) -> str:
    """One log line for a finished point: id, status, its wall time, the sweep's progress.

    Examples
    --------
    >>> point_line("rate", {"point": "r0", "status": "ok", "wall_time_s": 2.0},
    ...            {"r0": "ok", "r1": "running"}, 65.0)
    'rate: r0 ok in 2.0 s (1/2 points done, 1.1 min elapsed)'
    """
    counts = Counter(status.values())
    wall = outcome.get("wall_time_s")
    took = "" if wall is None else f" in {_duration(wall)}"
    error = f": {outcome['error']}" if outcome.get("status") == "failed" else ""
    return (f"{name}: {outcome['point']} {outcome['status']}{took} "
            f"({counts['ok'] + counts['failed']}/{len(status)} points done, "
            f"{_duration(elapsed)} elapsed){error}")


def _duration(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.1f} s"
    if seconds < 3600:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"
