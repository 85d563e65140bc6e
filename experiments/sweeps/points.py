"""Point functions of a sweep: the built-in ones, and finding one by its ``module:function`` name.

A point function ``f(scene, out)`` runs one point's scene and writes its run file to ``out``:
:func:`dem_point` runs the DEM, :func:`model_point` a cheap spring-model stand-in for dry runs
and tests.  Sweep files name them ``"dem"``, ``"model"`` or ``"package.module:function"``; the
names the built-in ones had before they moved here (:data:`MOVED`) still resolve, and the point
fingerprints hash them under those names (:func:`hashed_name`), so existing sweep directories
resume as before.
"""

from __future__ import annotations

import importlib
import inspect
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from analysis.runfile import partial_dir, partial_path, write_series
from dem_cell.scene import InstabilityError, SceneError
from dem_cell.sections import Scene

#: Built-in point functions: the sweep file's short name -> ``module:function``.
POINTS = {
    "dem": "experiments.sweeps.points:dem_point",
    "model": "experiments.sweeps.points:model_point",
}
#: Names of the built-in point functions before they moved here -> today's names.  Sweep
#: directories written before the move hold them (``sweep.json``, and in every point's
#: fingerprint).
MOVED = {"dem_cell.sweep:dem_point": POINTS["dem"], "dem_cell.sweep:model_point": POINTS["model"]}
_HASHED = {new: old for old, new in MOVED.items()}

PointFunction = Callable[[Scene, Path], None]


def hashed_name(name: str) -> str:
    """Return the name a point's fingerprint hashes for point function ``name``.

    A moved built-in hashes under its old name (:data:`MOVED`), so a point run before the
    move keeps its fingerprint and a rerun into its directory skips it.

    Examples
    --------
    >>> hashed_name(POINTS["dem"])
    'dem_cell.sweep:dem_point'
    >>> hashed_name("tests.points:mine")
    'tests.points:mine'
    """
    return _HASHED.get(name, name)


def resolve_point(name: str) -> PointFunction:
    """Import the point function ``"module:function"`` (or a built-in or moved name)."""
    name = POINTS.get(name, name)
    module, _, func = MOVED.get(name, name).partition(":")
    return getattr(importlib.import_module(module), func)


def resolve_point_name(name: Any, src: str = "<sweep>") -> str:
    """Check that ``name`` names an importable callable; return it as ``module:function``.

    A built-in name (``"dem"``) or a name from before a move (:data:`MOVED`) gives today's.

    Examples
    --------
    >>> resolve_point_name("dem") == resolve_point_name("dem_cell.sweep:dem_point")
    True
    """
    if isinstance(name, str) and name in POINTS:
        return POINTS[name]
    if isinstance(name, str) and name in MOVED:
        return MOVED[name]
    if not isinstance(name, str) or name.count(":") != 1:
        raise SceneError(
            f"{src}: point = {name!r} must be 'dem', 'model' or 'package.module:function'"
        )
    try:
        func = resolve_point(name)
    except (ImportError, AttributeError) as exc:
        raise SceneError(f"{src}: point = {name!r} cannot be imported ({exc})") from None
    if not callable(func):
        raise SceneError(f"{src}: point = {name!r} is not callable")
    try:
        inspect.signature(func).bind("scene", "out")
    except (TypeError, ValueError):  # ValueError: a builtin without a signature
        raise SceneError(
            f"{src}: point = {name!r} does not take (scene, out) as a point function must"
        ) from None
    return name


def dem_point(scene: Scene, out: Path) -> None:
    """Point function ``"dem"``: run the DEM scene to ``out``.

    An ``out.part`` left by a worker that died is continued from its last checkpoint; if it
    cannot be (damaged, or another scene), it is deleted and the run starts afresh.
    """
    from analysis.atomic import BusyError
    from dem_cell.runner import run_scene

    part = partial_path(out)
    if part.exists() or partial_dir(out).exists():
        try:
            run_scene(scene, out, resume=True)
            return
        except (InstabilityError, BusyError):
            raise
        except Exception as exc:  # a damaged or foreign .part: start again
            warnings.warn(f"{part}: cannot resume ({exc}); starting the point afresh", stacklevel=2)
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
    model = SpringModel(
        n=10, k0=mean / scene.disks.diameters[0], v=scene.speed, thresholds=Exponential(mean)
    )
    run = simulate(
        model, duration=scene.duration, sample_dt=scene.output.sample_interval, seed=scene.run.seed
    )
    write_series(out, run.series, force=True)
