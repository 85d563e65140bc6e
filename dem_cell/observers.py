"""Observers: read the simulation at their trigger period and hand the data to the writer.

None of them mutates the simulation.  :class:`Sampler` also runs the failure monitors (overlap,
escape, gauge and energy), raising :class:`~dem_cell.scene.InstabilityError` with a setting that
would work; the run keeps everything written up to its last checkpoint.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .chains import force_chains
from .contacts import rotation
from .drive import omega
from .gauge import OMEGA_DT_MAX, gauge_step
from .loop import Simulation
from .scene import InstabilityError
from .sections import disk_mass
from .writers import DemWriter


class Sampler:
    """Gauge force, tracer contact force and monitors every ``period`` steps.

    Parameters
    ----------
    period : int
        Steps between samples.
    writer : DemWriter
        Receives each sample.
    progress : callable, optional
        Called with the simulation after each sample (progress bar).
    """

    def __init__(self, period: int, writer: DemWriter, progress=None):
        self.period, self.writer, self.progress = period, writer, progress

    def __call__(self, sim: Simulation) -> None:
        """Take one sample (and check for failure)."""
        force, stretch, overlap, ke = monitored(sim)
        self.writer.add_sample(
            time=sim.time,
            force=force,
            plate_angle=sim.plate_angle,
            tracer_displacement=stretch,
            contact_force=sim.tracer_contact_force(),
            max_overlap=overlap,
            kinetic_energy=ke,
        )
        if self.progress is not None:
            self.progress(sim, force)


def monitored(sim: Simulation) -> tuple[float, float, float, float]:
    """Read the gauge and the failure-monitor quantities, then run the monitors.

    Returns gauge force [N], gauge stretch [m], largest contact overlap [m] and the disks'
    kinetic energy [J]; raises :class:`InstabilityError` through :func:`check`.
    """
    force, stretch = sim.gauge_reading()
    bodies = sim.bodies()
    overlap = sim.reader.max_overlap()
    n = sim.scene.disks.count
    mass = disk_mass(sim.radii, sim.scene)
    ke = 0.5 * float(mass @ np.einsum("ij,ij->i", bodies.velocity[:n], bodies.velocity[:n]))
    check(sim, bodies.position, overlap, stretch, ke)
    return force, stretch, overlap, ke


class Snapshotter:
    """Positions, velocities, the full contact network and force chains every ``period`` steps.

    Parameters
    ----------
    period : int
        Steps between snapshots.
    writer : DemWriter
        Receives each snapshot.
    """

    def __init__(self, period: int, writer: DemWriter):
        self.period, self.writer = period, writer

    def __call__(self, sim: Simulation) -> None:
        """Write one snapshot."""
        data, attrs = snapshot(sim)
        self.writer.write_snapshot(data, attrs)


def snapshot(sim: Simulation) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """One snapshot in the lab frame: (datasets, attributes) as stored by the writer."""
    theta = sim.plate_angle
    rot = rotation(theta)
    b = sim.bodies()
    c = sim.reader.contacts().rotated(theta)
    pos = b.position @ rot.T
    swirl = omega(sim.scene) * np.column_stack([-b.position[:, 1], b.position[:, 0]])
    vel = (b.velocity + swirl) @ rot.T
    radius = np.append(sim.radii, sim.scene.tracer.disk_radius)
    chains = force_chains(pos, radius, c.body_a, c.body_b, c.point, c.force)
    data = {
        "position": pos,
        "velocity": vel,
        "angle": b.angle + theta,
        "angular_velocity": b.angular_velocity + omega(sim.scene),
        "radius": radius,
        "chain": chains.chain.astype(np.int32),
        "major_stress": chains.major_stress,
        "major_direction": chains.major_direction,
        "contact_body_a": c.body_a.astype(np.int32),
        "contact_body_b": c.body_b.astype(np.int32),
        "contact_point": c.point,
        "contact_normal": c.normal,
        "contact_force": c.force,
        "contact_normal_force": c.normal_force,
        "contact_tangential_force": c.tangential_force,
        "contact_overlap": c.overlap,
    }
    attrs = {"time": sim.time, "step": sim.step, "plate_angle": theta, "chain_count": chains.count}
    return data, attrs


def check(
    sim: Simulation, position: np.ndarray, overlap: float, stretch: float, kinetic_energy: float
) -> None:
    """Stop the run when the integration has failed, naming the cause and a working setting."""
    s = sim.scene
    where = f"{s.source}: at t = {sim.time:.4g} s"
    dt_hint = f"solver.dt_s = {s.solver.dt / 2:.3g}"
    if not np.all(np.isfinite(position)) or not math.isfinite(stretch):
        raise InstabilityError(f"{where} positions are no longer finite (blow-up); try {dt_hint}")
    step = gauge_step(s.gauge_resonance, s.solver.dt)
    if (
        abs(stretch) > 0.5 * s.disks.diameters[0] and not step.stable
    ):  # only reachable past load_scene
        raise InstabilityError(
            f"{where} gauge deflection {stretch:.3g} m exceeds half a disk "
            f"diameter: the gauge spring is integrated unstably (omega*dt = "
            f"{step.omega_dt:.2f} > {OMEGA_DT_MAX:g}); use solver.dt_s <= "
            f"{step.safe_dt:.2g}"
        )
    r = np.hypot(position[:, 0], position[:, 1])
    tol = 0.5 * s.disks.diameters[0]
    if r.min() < s.cell.inner_radius - tol or r.max() > s.cell.outer_radius + tol:
        raise InstabilityError(
            f"{where} a disk left the annulus (r = {r.min():.4g}..{r.max():.4g}"
            f" m); the solver let it tunnel through a ring: try {dt_hint} or "
            f"solver.iterations = {2 * s.solver.iterations}"
        )
    if overlap > s.solver.max_overlap_fraction * s.disks.diameters[0]:
        raise InstabilityError(
            f"{where} overlap {overlap:.3g} m = {overlap / s.disks.diameters[0]:.3g} "
            f"small diameters > solver.max_overlap_fraction = "
            f"{s.solver.max_overlap_fraction:g}; try {dt_hint} or solver.iterations "
            f"= {2 * s.solver.iterations}"
        )
    if abs(stretch) > 0.5 * s.disks.diameters[0]:
        raise InstabilityError(
            f"{where} gauge deflection {stretch:.3g} m exceeds half a disk "
            f"diameter: raise gauge.stiffness_N_per_m above "
            f"{s.gauge.stiffness:g} or try {dt_hint}"
        )
    mass = float(np.sum(disk_mass(sim.radii, s)))
    # energy scale: the medium at the fastest plate speed plus the most the gauge may store
    scale = (
        0.5 * mass * (2 * np.pi * s.drive.frequency * s.cell.outer_radius) ** 2
        + 0.5 * s.gauge.stiffness * (0.5 * s.disks.diameters[0]) ** 2
    )
    if kinetic_energy > 10 * scale:
        raise InstabilityError(
            f"{where} kinetic energy relative to the plate ({kinetic_energy:.3g}"
            f" J) exceeds 10x the drive and gauge energy ({scale:.3g} J): the "
            f"contact solver is unstable; try {dt_hint} or solver.iterations "
            f"= {2 * s.solver.iterations}"
        )
