"""The scene's data: :class:`Scene` and its sections, one frozen dataclass per TOML table.

Each field of a section is declared once, with :func:`~dem_cell.schema.key` -- default (in the
TOML unit), unit suffix, range, hint and meaning -- and holds SI; :class:`Scene` nests the
sections (``scene.tracer.diameter``) and adds what spans them (drive speed, duration, gauge
resonance).  :data:`SCHEMA` is the TOML schema the declarations give.  The defaults are the
paper's apparatus (Sec. II); ``docs/scene.md`` tabulates every key.  Scenes are made by
:func:`dem_cell.scene.load_scene`, which validates them.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field, fields

from .schema import POSITIVE, Key, documented, key, keys_of

#: Largest packing fraction :func:`dem_cell.build.prepare_packing` reaches for every seed tried
#: (0.805-0.81 works for some seeds only; jamming of this mixture is at ~0.84).
MAX_PACKING_FRACTION = 0.80


@documented
@dataclass(frozen=True)
class Cell:
    """The annulus between the two fixed, frictional rings (Sec. II)."""

    inner_radius: float = key(10.5, "cm", doc="inner ring radius", **POSITIVE)
    outer_radius: float = key(25.4, "cm", doc="outer ring radius", **POSITIVE)
    ring_segments: int = key(
        0,
        doc="segments per ring polygon",
        lo=0,
        hi=100000,
        hint="0 = automatic (chord sagitta < 1e-3 of a small diameter)",
    )

    @property
    def gap(self) -> float:
        """Width of the annulus [m]."""
        return self.outer_radius - self.inner_radius

    @property
    def annulus_area(self) -> float:
        """Area between the rings, pi (R2^2 - R1^2) [m^2]."""
        return math.pi * (self.outer_radius**2 - self.inner_radius**2)


@documented
@dataclass(frozen=True)
class Disks:
    """The bidisperse medium (Sec. II)."""

    diameters: tuple[float, float] = key(
        (0.744, 0.876), "cm", doc="small and large disk diameters", **POSITIVE
    )
    fraction_small: float = key(0.5, doc="number fraction of small disks", lo=0.0, hi=1.0)
    thickness: float = key(0.66, "cm", doc="disk thickness", **POSITIVE)
    density: float = key(
        1200.0, "kg_m3", doc="material density (an assumption: polymer disks)", **POSITIVE
    )
    packing_fraction: float = key(
        0.754,
        doc="requested disk area over annulus area, the paper's global gamma",
        lo=0.0,
        hi=MAX_PACKING_FRACTION,
        lo_open=True,
    )
    count: int = key(
        0, doc="number of disks", lo=0, hi=200000, hint="0 = derived from packing_fraction"
    )


@documented
@dataclass(frozen=True)
class Tracer:
    """The tracer disk held by the gauge."""

    diameter: float = key(1.25, "cm", doc="tracer diameter a", **POSITIVE)
    # where the tracer is, not how big: the field says so, the TOML key stays radius_cm
    orbit_radius: float = key(
        17.95, "cm", doc="radial position of its centre", toml="radius", **POSITIVE
    )
    angle: float = key(0.0, "deg", doc="polar angle in the lab frame", lo=-360, hi=360)
    # the paper's tracer is held by the gauge's rod; whether it may turn on it is an ingredient
    # the ingredient table switches (docs/ingredients.md); off reproduces every stored run
    free_spin: bool = key(
        False,
        doc="the tracer turns freely about its centre (its own disk's moment of inertia); "
        "false: held by the rod, no spin in the lab frame",
        late=True,
    )

    @property
    def disk_radius(self) -> float:
        """Radius of the tracer disk, a / 2 [m]."""
        return self.diameter / 2


@documented
@dataclass(frozen=True)
class Gauge:
    """The stiff spring that holds the tracer and reads the force."""

    stiffness: float = key(1000.0, "N_per_m", doc="gauge spring constant k", **POSITIVE)
    damping_ratio: float = key(0.5, doc="damping ratio of the gauge", lo=0.0, hi=10.0)
    # 4 g: resonance 71 Hz (omega dt = 0.45 at dt = 1 ms), clear of the spectral band up to
    # the measured quasi-static rate (docs/rate.md); 40 g (24.9 Hz) before that study
    moving_mass: float = key(4.0, "g", doc="moving mass added to the tracer", lo=0.0)


@documented
@dataclass(frozen=True)
class Pin:
    """The stirring pins on the top plate, on the far side of the cell."""

    count: int = key(1, doc="number of pins", lo=0, hi=16)
    diameter: float = key(1.25, "cm", doc="pin diameter", **POSITIVE)
    # the pins' position, as the tracer's: the TOML key stays radius_cm
    orbit_radius: float = key(
        17.95, "cm", doc="radial position of the pins", toml="radius", **POSITIVE
    )
    angle: float = key(180.0, "deg", doc="polar angle of the first pin", lo=-360, hi=360)
    spacing: float = key(10.0, "deg", doc="angular spacing between pins", lo=0.0, hi=180.0)

    @property
    def disk_radius(self) -> float:
        """Radius of each pin disk [m]."""
        return self.diameter / 2


@documented
@dataclass(frozen=True)
class Drive:
    """The rotating bottom plate."""

    # the fastest rate with no shift detected by the rate study (paper cell, docs/rate.md)
    frequency: float = key(
        1e-2,
        "hz",
        doc="plate rotation frequency f; the drive speed at the tracer is 2 pi f r_tracer",
        hi=10.0,
        **POSITIVE,
    )


@documented
@dataclass(frozen=True)
class Friction:
    """Friction coefficients, restitution and gravity (which sets only the plate friction)."""

    substrate: float = key(0.3, doc="friction with the plate, mu_b", lo=0.0, hi=2.0)
    disk_disk: float = key(0.5, doc="friction between disks and with the tracer", lo=0.0, hi=2.0)
    disk_wall: float = key(0.5, doc="friction with the rings and pins", lo=0.0, hi=2.0)
    restitution: float = key(0.0, doc="coefficient of restitution", lo=0.0, hi=1.0)
    gravity: float = key(9.81, "m_s2", doc="gravity", **POSITIVE)
    # an ingredient the ingredient table removes (docs/ingredients.md); on reproduces every
    # stored run
    substrate_spin: bool = key(
        True,
        doc="the plate's torque (2/3) mu_b m g R on a spinning disk; false: plate friction "
        "acts on sliding only",
        late=True,
    )


@documented
@dataclass(frozen=True)
class Solver:
    """pymunk's step and contact solver, and the optional freezing of idle disks."""

    # dt 1 ms with 20 iterations: the cheapest setting within the noise of one run on every
    # observable of the accuracy study (docs/accuracy.md)
    dt: float = key(1e-3, "s", doc="time step", hi=0.1, **POSITIVE)
    iterations: int = key(20, doc="solver iterations per step", lo=1, hi=10000)
    slop_fraction: float = key(
        1e-3,
        lo=0.0,
        hi=0.1,
        hint="allowed overlap before correction, in small diameters",
    )
    overlap_correction: float = key(
        0.2,
        lo=0.0,
        hi=1.0,
        lo_open=True,
        hint="fraction of an overlap removed per step",
    )
    max_overlap_fraction: float = key(
        0.05, doc="overlap, in small diameters, that stops the run", hi=1.0, **POSITIVE
    )
    # idle disks leave the solver (dem_cell/freeze.py); off until it pays and is accurate
    # (docs/dem_cell.md, Performance)
    freeze_idle: bool = key(
        False,
        doc="idle disks leave the solver (dem_cell/freeze.py)",
        late=True,
        hint="freeze disks at rest and unloaded far from tracer and pins",
    )
    freeze_radius: float = key(
        5.0,
        "cm",
        hi=1e3,
        late=True,
        hint="no disk this close to the tracer or a pin is frozen",
        **POSITIVE,
    )
    freeze_load: float = key(
        0.05,
        doc="contact load that keeps a disk in the solver or brings it back",
        lo=0.0,
        hi=1.0,
        lo_open=True,
        late=True,
        hint="contact load, in units of the disk's plate friction mu_b m g, "
        "that keeps a disk in the solver or brings it back",
    )
    freeze_dwell: float = key(
        0.1,
        "s",
        lo=0.0,
        hi=1e3,
        late=True,
        hint="time at rest and unloaded before a disk freezes",
    )
    freeze_check_steps: int = key(
        10,
        lo=1,
        hi=10000,
        late=True,
        hint="steps between freeze and thaw decisions",
    )


@documented
@dataclass(frozen=True)
class Run:
    """The preparation seed and the length of the run."""

    seed: int = key(1, doc="seed of the preparation", lo=0, hi=2**63 - 1)
    revolutions: float = key(1.0, doc="run length in plate revolutions", lo=0.0, hi=1e6)
    displacement: float = key(
        0.0,
        "cm",
        doc="run length as plate displacement at the tracer radius",
        lo=0.0,
        hi=1e9,
        hint="plate displacement at the tracer radius; > 0 overrides run.revolutions",
    )


@documented
@dataclass(frozen=True)
class Output:
    """What is written and how often, in simulated time (or drive, for the force samples)."""

    sample_interval: float = key(0.02, "s", doc="time between force samples", **POSITIVE)
    sample_displacement: float = key(
        0.0,
        "mm",
        doc="plate displacement at the tracer between force samples (0 = sample in time), "
        "so runs at different rates take the same samples per diameter",
        lo=0.0,
        hi=1e6,
        hint="plate displacement at the tracer radius between "
        "samples; > 0 replaces sample_interval_s (a --set of "
        "either one switches to it)",
    )
    snapshot_interval: float = key(
        5.0, "s", doc="time between contact-network snapshots", lo=0.0, hint="0 = no snapshots"
    )
    checkpoint_interval: float = key(20.0, "s", doc="time between checkpoints", **POSITIVE)


@dataclass(frozen=True)
class Scene:
    """A validated DEM scene: one frozen section per TOML table, all quantities SI.

    Parameters
    ----------
    cell, disks, tracer, gauge, pin, drive, friction, solver, run, output
        The sections (:class:`Cell`, :class:`Disks`, ...), each documenting its fields.
        ``disks.count`` is derived from ``disks.packing_fraction`` unless given (and then
        sets it); with ``output.sample_displacement`` set, ``output.sample_interval`` is the
        whole number of steps nearest to it at this drive.
    source : str
        File the scene came from.
    table : dict
        The TOML table after overrides and defaults, for the run metadata.
    """

    cell: Cell = field(default_factory=Cell)
    disks: Disks = field(default_factory=Disks)
    tracer: Tracer = field(default_factory=Tracer)
    gauge: Gauge = field(default_factory=Gauge)
    pin: Pin = field(default_factory=Pin)
    drive: Drive = field(default_factory=Drive)
    friction: Friction = field(default_factory=Friction)
    solver: Solver = field(default_factory=Solver)
    run: Run = field(default_factory=Run)
    output: Output = field(default_factory=Output)
    source: str = "<scene>"
    table: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def speed(self) -> float:
        """Drive speed at the tracer radius, v = 2 pi f r_tracer [m/s]."""
        return 2 * math.pi * self.drive.frequency * self.tracer.orbit_radius

    @property
    def tracer_mass(self) -> float:
        """Dynamic mass of the tracer: its disk plus the gauge's moving mass [kg]."""
        return disk_mass(self.tracer.disk_radius, self) + self.gauge.moving_mass

    @property
    def gauge_resonance(self) -> float:
        """Undamped gauge resonance sqrt(k/m)/(2 pi) [Hz]; spectral fits must stay below it."""
        return math.sqrt(self.gauge.stiffness / self.tracer_mass) / (2 * math.pi)

    @property
    def duration(self) -> float:
        """Simulated time of the whole run [s]."""
        if self.run.displacement > 0:
            return self.run.displacement / self.speed
        return self.run.revolutions / self.drive.frequency

    def steps(self, interval: float) -> int:
        """Return the number of time steps in ``interval`` seconds (at least one)."""
        return max(1, int(round(interval / self.solver.dt)))


#: Section name -> its dataclass, in the order of the :class:`Scene` fields.
SECTIONS: dict[str, type] = {
    f.name: typing.get_type_hints(Scene)[f.name]
    for f in fields(Scene)
    if f.name not in ("source", "table")
}
#: The TOML schema: section -> TOML key -> :class:`~dem_cell.schema.Key`.
SCHEMA: dict[str, dict[str, Key]] = {name: keys_of(cls) for name, cls in SECTIONS.items()}


def disk_mass(radius, scene: Scene):
    """Mass [kg] of a disk of radius ``radius`` [m] (a float or an array of them)."""
    return scene.disks.density * scene.disks.thickness * math.pi * radius**2
