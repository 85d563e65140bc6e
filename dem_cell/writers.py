"""The DEM run file: the shared series layout of :mod:`analysis.io`, plus cell and snapshots.

A checkpoint group makes runs resumable.

Layout (schema of :class:`analysis.io.RunWriter`, ``source = "dem"``; every dataset has ``units``)

``/``  attrs ``parameters`` (JSON: scene table, seed, derived numbers), ``scene_toml`` (the full
scene as TOML), ``seed``, ``run_metadata`` (JSON, written at close: wall time, steps,
steps per second, inertial numbers, diagnostics).

``/series``  ``time`` [s], ``force`` [N] (gauge, tangential, positive = resisting the drive),
``plate_angle`` [rad], ``tracer_displacement`` [m] (tangential gauge deflection),
``contact_force`` [N] (sum of the tracer's contact forces along the drive), ``max_overlap`` [m],
``kinetic_energy`` [J] (disks, relative to the plate); attr ``speed`` = 2 pi f r_tracer [m/s].

``/cell``  ``radius`` (n+1,) [m] (disks, then the tracer), ``mass`` (n+1,) [kg], ``pins`` (p, 3)
[m] (x, y, radius, lab frame); attrs ``inner_radius``, ``outer_radius`` [m], ``count``.

``/snapshots/NNNNN``  (lab frame) ``position`` (n+1, 2) [m], ``velocity`` (n+1, 2) [m/s],
``angle`` [rad], ``angular_velocity`` [rad/s], ``radius`` [m], ``chain`` (n+1,) [1] (force-chain
id, -1 = none), ``major_stress`` [N/m], ``major_direction`` [rad], and one row per contact:
``contact_body_a``, ``contact_body_b`` [1] (indices; -1 inner ring, -2 outer ring, -3-k pin k),
``contact_point`` [m], ``contact_normal`` [1] (A to B), ``contact_force`` [N] (on B by A),
``contact_normal_force`` [N], ``contact_tangential_force`` [N], ``contact_overlap`` [m];
attrs ``time`` [s], ``step``, ``plate_angle`` [rad], ``chain_count``.  ``/snapshots`` attr
``count``.

``/checkpoint``  the :class:`~dem_cell.loop.State` (plate frame) and attrs ``step``,
``n_samples``, ``n_snapshots``, ``wall_time`` [s]: ``--resume`` truncates series and snapshots to
these counters and continues from the state, so no sample is lost or written twice.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from analysis.errors import InputError
from analysis.io import RunWriter, partial_path

from .loop import State
from .scene import Scene, SceneError, disk_mass, scene_from_table

#: Series columns and their units.
COLUMNS = {"time": "s", "force": "N", "plate_angle": "rad", "tracer_displacement": "m",
           "contact_force": "N", "max_overlap": "m", "kinetic_energy": "J"}
#: Scene keys that may differ when a run is resumed (its length only).
RESUMABLE = {("run", "revolutions"), ("run", "displacement_cm")}
SNAPSHOT_UNITS = {"position": "m", "velocity": "m/s", "angle": "rad", "angular_velocity": "rad/s",
                  "radius": "m", "chain": "1", "major_stress": "N/m", "major_direction": "rad",
                  "contact_body_a": "1", "contact_body_b": "1", "contact_point": "m",
                  "contact_normal": "1", "contact_force": "N", "contact_normal_force": "N",
                  "contact_tangential_force": "N", "contact_overlap": "m"}


@dataclass(frozen=True)
class Counters:
    """Progress stored with a checkpoint: steps, samples and snapshots written, wall time [s]."""

    step: int
    n_samples: int
    n_snapshots: int
    wall_time: float


class DemWriter:
    """Incremental writer of one DEM run file (module docstring).

    Parameters
    ----------
    path : path-like
        Final file name (data go to ``path.part`` until :meth:`close`).
    scene : Scene
        The run's scene.
    resume : bool
        Continue ``path.part``: check the scene matches, then truncate to the checkpoint.
    """

    def __init__(self, path, scene: Scene, *, resume: bool = False):
        self.scene = scene
        try:
            self.run = RunWriter(path, source="dem", parameters=run_parameters(scene),
                                 columns=COLUMNS, speed=scene.speed, resume=resume)
        except OSError as exc:  # e.g. locked by a run still writing it, or not HDF5
            raise InputError(f"{partial_path(path)}: cannot open ({exc}); is another run still "
                             "writing it?") from None
        self.h5 = self.run.h5
        self._pending: dict[str, list[float]] = {name: [] for name in COLUMNS}
        if resume:
            try:
                _check_same_scene(self.h5, scene, self.run.tmp)
                self._truncate_to_checkpoint()
            except BaseException:
                self.h5.close()
                raise
        else:
            self.h5.attrs["scene_toml"] = scene_toml(scene.table)
            self.h5.attrs["seed"] = scene.seed
            self.h5.create_group("snapshots").attrs["count"] = 0

    @property
    def n_snapshots(self) -> int:
        """Snapshots written so far."""
        return int(self.h5["snapshots"].attrs["count"])

    def write_cell(self, state: State) -> None:
        """Store the fixed geometry: radii, masses, rings and pins."""
        s = self.scene
        radius = np.append(state.radii, s.tracer_diameter / 2)
        mass = np.array([disk_mass(r, s) for r in state.radii] + [s.tracer_mass])
        from .drive import pin_centres

        pins = np.array([(x, y, s.pin_diameter / 2) for x, y in pin_centres(s)]).reshape(-1, 3)
        grp = self.h5.create_group("cell")
        for name, data, unit in (("radius", radius, "m"), ("mass", mass, "kg"),
                                 ("pins", pins, "m")):
            grp.create_dataset(name, data=data).attrs["units"] = unit
        grp.attrs.update(inner_radius=s.inner_radius, outer_radius=s.outer_radius,
                         count=s.count, units="m")

    def add_sample(self, **values: float) -> None:
        """Buffer one sample of every column (written at the next :meth:`write_checkpoint`)."""
        for name, value in values.items():
            self._pending[name].append(value)

    def write_snapshot(self, data: dict[str, np.ndarray], attrs: dict[str, Any]) -> None:
        """Write snapshot number :attr:`n_snapshots` and count it."""
        k = self.n_snapshots
        grp = self.h5["snapshots"].create_group(f"{k:05d}")
        for name, values in data.items():
            ds = grp.create_dataset(name, data=values, compression="gzip", compression_opts=4)
            ds.attrs["units"] = SNAPSHOT_UNITS[name]
        grp.attrs.update(attrs)
        self.h5["snapshots"].attrs["count"] = k + 1

    def write_checkpoint(self, state: State, wall_time: float) -> None:
        """Write the buffered samples and the state; flush the file."""
        if self._pending["time"]:
            self.run.append(**{k: np.array(v) for k, v in self._pending.items()})
            for v in self._pending.values():
                v.clear()
        if "checkpoint" in self.h5:
            del self.h5["checkpoint"]
        grp = self.h5.create_group("checkpoint")
        for name, unit in (("radii", "m"), ("position", "m"), ("velocity", "m/s"),
                           ("angle", "rad"), ("angular_velocity", "rad/s")):
            grp.create_dataset(name, data=getattr(state, name)).attrs["units"] = unit
        grp.attrs.update(step=state.step, n_samples=self.run.n_samples,
                         n_snapshots=self.n_snapshots, wall_time=wall_time)
        self.run.flush()

    def checkpoint(self) -> tuple[State, Counters]:
        """Return the stored state and counters."""
        grp = self.h5["checkpoint"]
        a = grp.attrs
        state = State(int(a["step"]), *(grp[k][()] for k in ("radii", "position", "velocity",
                                                              "angle", "angular_velocity")))
        return state, Counters(int(a["step"]), int(a["n_samples"]), int(a["n_snapshots"]),
                               float(a["wall_time"]))

    def samples(self, name: str) -> np.ndarray:
        """One series column as written so far (excluding buffered samples)."""
        return self.h5["series"][name][()]

    def close(self, complete: bool, metadata: dict[str, Any] | None = None) -> Path:
        """Store the run metadata and close (renamed to the final name when complete)."""
        if metadata is not None:
            self.h5.attrs["run_metadata"] = json.dumps(metadata, sort_keys=True, default=float)
        return self.run.close(complete=complete)

    def abort(self) -> None:
        """Delete the unfinished file (nothing worth resuming was written)."""
        self.run.abort()

    def _truncate_to_checkpoint(self) -> None:
        if "checkpoint" not in self.h5:
            raise SceneError(f"{self.run.tmp}: no checkpoint to resume from")
        _, c = self.checkpoint()
        self.run.truncate(c.n_samples)
        snaps = self.h5["snapshots"]
        for name in list(snaps):
            if int(name) >= c.n_snapshots:
                del snaps[name]
        snaps.attrs["count"] = c.n_snapshots


def run_parameters(scene: Scene) -> dict[str, Any]:
    """Return the JSON ``parameters`` of a run: the scene table plus derived numbers."""
    from .timescales import substrate_inertial_number

    return {"scene": scene.table, "scene_source": scene.source, "seed": scene.seed,
            "count": scene.count, "packing_fraction": scene.packing_fraction,
            "speed_m_s": scene.speed, "gauge_resonance_hz": scene.gauge_resonance,
            "tracer_mass_kg": scene.tracer_mass, "tracer_diameter_m": scene.tracer_diameter,
            "dt_s": scene.dt, "substrate_inertial_number": substrate_inertial_number(scene)}


def stored_scene(path) -> Scene:
    """Return the scene stored in a run file (complete or ``.part``)."""
    path = Path(path)
    target = path if path.exists() else partial_path(path)
    with h5py.File(target, "r") as h5:
        params = json.loads(h5.attrs["parameters"])
    return scene_from_table(params["scene"], str(params.get("scene_source", target)))


def scene_toml(table: dict[str, dict[str, Any]]) -> str:
    """Return the scene table as TOML text (flat sections of numbers and lists)."""
    lines = []
    for section, keys in table.items():
        lines.append(f"[{section}]")
        lines += [f"{key} = {_toml_value(value)}" for key, value in keys.items()]
        lines.append("")
    return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else "nan"
    return repr(value)


def _check_same_scene(h5: h5py.File, scene: Scene, path) -> None:
    stored = json.loads(h5.attrs["parameters"])["scene"]
    for section, keys in scene.table.items():
        for key, value in keys.items():
            if (section, key) in RESUMABLE:
                continue
            old = stored.get(section, {}).get(key)
            if old != value:
                raise SceneError(f"{path}: --resume with {section}.{key} = {value!r}, but the run "
                                 f"was started with {old!r}; only the run length may change")
