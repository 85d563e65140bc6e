"""What a DEM run file holds: its columns and their units, and the scene it stores.

The finished layout is that of :class:`analysis.runfile.RunWriter` plus ``/cell``,
``/snapshots`` and ``/checkpoint`` (``docs/dem_cell.md``, "HDF5 run file"); the tables below
give every dataset's unit.  A run stores its full scene table (as JSON ``parameters`` and as
``scene_toml``): from it :func:`stored_scene` rebuilds the scene, and a resume must keep it but
for the run length (a finished run: not even that).  :func:`write_cell`, :func:`write_state`
and :func:`read_state` write and read the ``/cell`` and ``/checkpoint`` groups;
:func:`discard_unfinished` removes an interrupted run's pieces.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import tomli_w

from analysis.atomic import LOCK_NAME, DirLock
from analysis.pipeline import SceneIdentity
from analysis.readers import open_run
from analysis.runfile import partial_dir, partial_path

from .loop import State
from .scene import SceneError, first_difference, scene_from_table
from .sections import Scene

#: Series columns and their units.
COLUMNS = {
    "time": "s",
    "force": "N",
    "plate_angle": "rad",
    "tracer_displacement": "m",
    "contact_force": "N",
    "max_overlap": "m",
    "kinetic_energy": "J",
}
#: Scene keys that may differ when a run is resumed (its length only).
RESUMABLE = {("run", "revolutions"), ("run", "displacement_cm")}
#: What makes a DEM run's scene for the fits across runs (:class:`analysis.pipeline.SceneIdentity`):
#: the stored scene table (:func:`run_parameters`), but for the drive rate the fits are across,
#: the run table (seed, length) and the output intervals that do not change what is simulated.
SCENE_IDENTITY = SceneIdentity(
    "dem",
    "scene.",
    (
        "scene.drive.frequency_hz",
        "scene.run.",
        "scene.output.snapshot_interval_s",
        "scene.output.checkpoint_interval_s",
    ),
)
SNAPSHOT_UNITS = {
    "position": "m",
    "velocity": "m/s",
    "angle": "rad",
    "angular_velocity": "rad/s",
    "radius": "m",
    "chain": "1",
    "major_stress": "N/m",
    "major_direction": "rad",
    "contact_body_a": "1",
    "contact_body_b": "1",
    "contact_point": "m",
    "contact_normal": "1",
    "contact_force": "N",
    "contact_normal_force": "N",
    "contact_tangential_force": "N",
    "contact_overlap": "m",
}
STATE_UNITS = {
    "radii": "m",
    "position": "m",
    "velocity": "m/s",
    "angle": "rad",
    "angular_velocity": "rad/s",
}
#: Freezing's part of the state (:mod:`dem_cell.freeze`), stored when it is on.
FREEZE_UNITS = {"frozen": "1", "idle": "steps"}


def discard_unfinished(path) -> None:
    """Delete the unfinished run of ``path`` (its ``.part`` view and pieces), if any.

    Raises
    ------
    BusyError
        A living process is still writing it.
    """
    if not (partial_path(path).exists() or partial_dir(path).exists()):
        return
    lock = DirLock(partial_dir(path))
    partial_path(path).unlink(missing_ok=True)
    for name in os.listdir(lock.directory):
        if name != LOCK_NAME:
            (lock.directory / name).unlink()
    lock.remove()


def run_parameters(scene: Scene) -> dict[str, Any]:
    """Return the JSON ``parameters`` of a run: the scene table plus derived numbers."""
    from .timescales import substrate_inertial_number

    return {
        "scene": scene.table,
        "scene_source": scene.source,
        "seed": scene.run.seed,
        "count": scene.disks.count,
        "packing_fraction": scene.disks.packing_fraction,
        "speed_m_s": scene.speed,
        "gauge_resonance_hz": scene.gauge_resonance,
        "tracer_mass_kg": scene.tracer_mass,
        "tracer_diameter_m": scene.tracer.diameter,
        "dt_s": scene.solver.dt,
        "substrate_inertial_number": substrate_inertial_number(scene),
    }


def stored_scene(path) -> Scene:
    """Return the scene stored in a run file (complete or ``.part``)."""
    path = Path(path)
    target = path if path.exists() else partial_path(path)
    with open_run(target) as h5:
        params = json.loads(h5.attrs["parameters"])
    return scene_from_table(params["scene"], str(params.get("scene_source", target)))


def scene_toml(table: dict[str, dict[str, Any]]) -> str:
    """Return the scene table as TOML text (flat sections of numbers and lists)."""
    return tomli_w.dumps(table)


def check_same_scene(h5: h5py.File, scene: Scene, path, *, finished: bool = False) -> None:
    """Refuse to resume the run of ``h5`` with a scene that differs but in the run length.

    With ``finished`` (``h5`` is the complete run) not even the length may differ: a finished
    run is not extended.
    """
    stored = json.loads(h5.attrs.get("parameters", "{}")).get("scene")
    if not isinstance(stored, dict):
        raise SceneError(
            f"{path}: not a DEM run file, nothing to resume; choose another --out (or replace "
            "it: without --resume, with --force)"
        )
    diff = first_difference(stored, scene.table, set() if finished else RESUMABLE)
    if diff is not None:
        section, key, old, value = diff
        raise SceneError(
            f"{path}: --resume with {section}.{key} = {value!r}, but the run was "
            + (
                f"finished with {old!r}; choose another --out (or replace it: without "
                "--resume, with --force)"
                if finished
                else f"started with {old!r}; only the run length may change"
            )
        )


@dataclass(frozen=True)
class Counters:
    """Progress stored with a checkpoint: steps, samples and snapshots written, wall time [s]."""

    step: int
    n_samples: int
    n_snapshots: int
    wall_time: float


def write_state(h5: h5py.File, state: State, c: Counters) -> None:
    """Write the ``/checkpoint`` group: the state and the counters ``c`` (docs/hdf5.md)."""
    grp = h5.create_group("checkpoint")
    for name, unit in STATE_UNITS.items():
        grp.create_dataset(name, data=getattr(state, name)).attrs["units"] = unit
    for name, unit in FREEZE_UNITS.items():  # only with freezing: older files stay as they were
        if getattr(state, name) is not None:
            grp.create_dataset(name, data=getattr(state, name)).attrs["units"] = unit
    grp.attrs.update(
        step=state.step, n_samples=c.n_samples, n_snapshots=c.n_snapshots, wall_time=c.wall_time
    )


def read_state(h5: h5py.File) -> tuple[State, Counters]:
    """Return the state and counters of the ``/checkpoint`` group of ``h5``."""
    grp = h5["checkpoint"]
    a = grp.attrs
    state = State(
        int(a["step"]),
        *(grp[k][()] for k in STATE_UNITS),
        *(grp[k][()] if k in grp else None for k in FREEZE_UNITS),
    )
    counters = Counters(
        int(a["step"]), int(a["n_samples"]), int(a["n_snapshots"]), float(a["wall_time"])
    )
    return state, counters


def write_cell(h5: h5py.File, scene: Scene, radii) -> None:
    """Write the ``/cell`` group: radii and masses (the tracer last), pins, ring radii [m]."""
    from .geometry import pin_centres
    from .sections import disk_mass

    s = scene
    pins = np.array([(x, y, s.pin.disk_radius) for x, y in pin_centres(s)]).reshape(-1, 3)
    cell = {
        "radius": (np.append(radii, s.tracer.disk_radius), "m"),
        "mass": (np.array([disk_mass(r, s) for r in radii] + [s.tracer_mass]), "kg"),
        "pins": (pins, "m"),
    }
    grp = h5.create_group("cell")
    for name, (data, unit) in cell.items():
        grp.create_dataset(name, data=data).attrs["units"] = unit
    grp.attrs.update(
        inner_radius=s.cell.inner_radius,
        outer_radius=s.cell.outer_radius,
        count=s.disks.count,
        units="m",
    )
