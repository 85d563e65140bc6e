"""The points of a sweep: the product of its axes, each point's id, seed, overrides and scene.

:func:`build_points` turns the axes of a loaded sweep file (:mod:`experiments.sweeps.file`) into
:class:`Point` objects: ids from the axis values alone (``a1.93_rate0.005_r1``), the replica seed
of :func:`replica_seed` (common random numbers along every axis), the ``section.key=value``
overrides that make the point's scene, the scene itself (validated once, up front: the worker
runs this very object) and the fingerprint a rerun checks a stored point against.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from dataclasses import dataclass, field
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from dem_cell.scene import SceneError, comparable_table, load_scene
from dem_cell.sections import Scene

from .points import hashed_name

#: Scene keys (TOML names and units) of the axes the programme varies: the paper's three control
#: parameters -- packing fraction gamma, tracer diameter a [cm], drive rate omega [Hz] -- and the
#: plate friction mu_b and the gauge's stiffness [N/m] and moving mass [g].  Every module that
#: names an axis takes it from here.
GAMMA, SIZE, RATE = "disks.packing_fraction", "tracer.diameter_cm", "drive.frequency_hz"
MU = "friction.substrate"
STIFFNESS, MASS = "gauge.stiffness_N_per_m", "gauge.moving_mass_g"
#: Axis aliases of the paper's three control parameters.
ALIASES = {"gamma": GAMMA, "a": SIZE, "rate": RATE}
#: Largest number of points a sweep may declare.
MAX_POINTS = 100_000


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
    scene : Scene
        The point's validated scene (SI); ``scene.table`` is the full table (TOML units) that
        the records and ``sweep.json`` store.
    notes : tuple of Warning
        Warnings loading the scene raised (a rounded sample interval); the worker raises them
        again, so they reach the point's record as when the worker loaded the scene itself.
    """

    id: str
    replica: int
    seed: int
    params: dict[str, Any]
    overrides: tuple[str, ...]
    fingerprint: str
    scene: Scene = field(repr=False, compare=False)
    notes: tuple[Warning, ...] = field(default=(), repr=False, compare=False)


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


def value_label(value: Any) -> str:
    """Return a value as point ids show it (6 significant digits; a list joined by ``x``)."""
    if isinstance(value, list):
        return "x".join(value_label(v) for v in value)
    return str(value) if isinstance(value, int) else f"{value:.6g}"


def _toml(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def override(key: str, value: Any) -> str:
    """Return the ``section.key=value`` override that sets ``key`` to ``value``."""
    return f"{key}={_toml(value)}"


def _labels(keys: list[str]) -> dict[str, str]:
    """Short label of each axis in point ids: its alias, else its key name, else section-key."""
    short = {v: k for k, v in ALIASES.items()}
    names = {k: short.get(k, k.partition(".")[2]) for k in keys}
    counts = {n: list(names.values()).count(n) for n in names.values()}
    return {k: (n if counts[n] == 1 else k.replace(".", "-")) for k, n in names.items()}


def build_points(
    axes, zipped, fixed, replicas, seed, base, point, transient, src
) -> tuple[Point, ...]:
    """Return every point of a sweep: the axes' product (zipped lists as one axis) x replicas."""
    keys = [k for k, _ in (*axes, *zipped)]
    labels = _labels(keys)
    rows = list(zip(*(values for _, values in zipped), strict=True)) if zipped else [()]
    combos = [c + r for c in product(*(values for _, values in axes)) for r in rows]
    if len(combos) * replicas > MAX_POINTS:
        raise SceneError(f"{src}: {len(combos) * replicas} points; at most {MAX_POINTS}")
    out = []
    for combo in combos:
        params = dict(zip(keys, combo, strict=True))
        stem = "_".join(f"{labels[k]}{value_label(v)}" for k, v in params.items())
        for rep in range(replicas):
            rseed = replica_seed(seed, rep) if "run.seed" not in params else params["run.seed"]
            pid = f"{stem}_r{rep}" if stem else f"r{rep}"
            overrides = (
                *fixed,
                *(override(k, v) for k, v in params.items()),
                *(() if "run.seed" in params else (f"run.seed={rseed}",)),
            )
            scene, notes = _scene(base, overrides, f"{src}: point {pid}")
            # late keys at their defaults stay out: points run before they existed still match;
            # a moved point function hashes under its old name, so its points still match too
            digest = hashlib.sha256(
                json.dumps(
                    [comparable_table(scene.table), hashed_name(point), transient], sort_keys=True
                ).encode()
            ).hexdigest()[:16]
            out.append(Point(pid, rep, rseed, params, overrides, digest, scene, notes))
    return tuple(out)


def _scene(base: Path, overrides: tuple[str, ...], where: str) -> tuple[Scene, tuple[Warning, ...]]:
    try:
        # kept, not shown: rounding notes would repeat per point here; the worker raises them
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            scene = load_scene(base, list(overrides))
    except SceneError as exc:
        raise SceneError(f"{where}: {exc}") from None
    return scene, tuple(w.message for w in caught)
