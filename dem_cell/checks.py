"""Cross-field checks of a scene: what the per-key ranges of :mod:`dem_cell.schema` cannot see.

The tracer and pins must fit in the annulus and leave the medium room to pass, the run must be
neither empty nor absurdly long, the step must keep the gauge and the plate resolved, and the
freezing radius must cover what a pin reaches between two decisions.  Each check raises a
one-line :class:`~dem_cell.schema.SceneError` that names the key to change and a value that
works; :func:`dem_cell.scene.scene_from_table` calls them once, in this order.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

from .gauge import OMEGA_DT_MAX, gauge_step
from .geometry import pin_centres
from .schema import SceneError

if TYPE_CHECKING:
    from .sections import Scene

#: Largest step count of one run (weeks of CPU time at the speeds pymunk reaches here).
MAX_STEPS = 1e10
#: Largest sample count of one run (each column is held in memory when the run is merged).
MAX_SAMPLES = 1e8
_CM = 100.0
#: Packing fraction from which few solver iterations leave percent-level overlaps, and the
#: iterations that keep them near 1 % there [-]: in the paper cell at dt = 1 ms, gamma 0.78-0.80
#: reach 3-5 % of a small diameter in 1 cm with 1-2 iterations, 1.1-1.4 % with 5, 0.4-0.7 %
#: with 20 (docs/stability.md, map B), and the demo map found contacts too soft to carry the
#: jam below ~5 -- nothing else fires before the 5 % overlap monitor.
DENSE_PACKING, DENSE_ITERATIONS = 0.78, 5


def check_geometry(s: Scene) -> None:
    """Refuse rings in the wrong order, a gap narrower than 3 disks, a tracer or pins outside."""
    cell, tracer = s.cell, s.tracer
    if cell.inner_radius >= cell.outer_radius:
        raise SceneError(
            f"{s.source}: cell.inner_radius_cm = {cell.inner_radius * _CM:g} must be smaller "
            f"than cell.outer_radius_cm = {cell.outer_radius * _CM:g}"
        )
    if cell.gap < 3 * s.disks.diameters[1]:
        raise SceneError(
            f"{s.source}: the annulus gap ({cell.gap * _CM:.3g} cm) must hold at least 3 "
            f"large disks ({3 * s.disks.diameters[1] * _CM:.3g} cm)"
        )
    if tracer.diameter >= cell.gap:
        raise SceneError(
            f"{s.source}: tracer.diameter_cm = {tracer.diameter * _CM:g} is wider than "
            f"the annulus gap ({cell.gap * _CM:.3g} cm)"
        )
    half = tracer.disk_radius
    if not (cell.inner_radius + half < tracer.orbit_radius < cell.outer_radius - half):
        raise SceneError(
            f"{s.source}: tracer.radius_cm = {tracer.orbit_radius * _CM:g} puts the tracer "
            f"outside the annulus (allowed ({(cell.inner_radius + half) * _CM:.4g}, "
            f"{(cell.outer_radius - half) * _CM:.4g}) cm for this diameter)"
        )
    if s.pin.count:
        _check_pins(s)


def check_passage(s: Scene) -> None:
    """Refuse a tracer or pins leaving no room for a small disk to pass on either side.

    Checked where a packing is prepared, not in :func:`~dem_cell.scene.load_scene`: a sweep of
    model points may declare any tracer size, and only the DEM needs the medium to flow past it.
    """
    _check_passage(s, "tracer", s.tracer.orbit_radius, s.tracer.diameter)
    if s.pin.count:
        _check_passage(s, "pin", s.pin.orbit_radius, s.pin.diameter)


def check_numerics(s: Scene) -> None:
    """Refuse a step the gauge or the plate outruns, an empty run, unphysical friction."""
    src, dt = s.source, s.solver.dt
    step = gauge_step(s.gauge_resonance, dt)
    if not step.stable:
        raise SceneError(
            f"{src}: solver.dt_s = {dt:g} is too large for the gauge (resonance "
            f"{s.gauge_resonance:.3g} Hz, omega*dt = {step.omega_dt:.2f} > "
            f"{OMEGA_DT_MAX:g}); use solver.dt_s <= {step.safe_dt:.2g} or a "
            "softer/heavier gauge"
        )
    small = s.disks.diameters[0]
    edge = 2 * math.pi * s.drive.frequency * s.cell.outer_radius  # fastest plate speed
    if edge * dt > 0.01 * small:
        raise SceneError(
            f"{src}: the plate moves {edge * dt / small:.3f} small "
            f"diameters per step at the outer ring (> 0.01); lower solver.dt_s below "
            f"{0.01 * small / edge:.2g} or drive.frequency_hz"
        )
    if s.duration <= 0:
        raise SceneError(
            f"{src}: run.revolutions = 0 and run.displacement_cm = 0 give an empty "
            "run; set one of them > 0"
        )
    if s.friction.disk_disk == 0 and s.friction.disk_wall > 0:
        raise SceneError(
            f"{src}: friction.disk_wall = {s.friction.disk_wall:g} needs friction.disk_disk > 0 "
            "(pymunk multiplies per-shape friction values)"
        )
    if s.disks.packing_fraction >= DENSE_PACKING and s.solver.iterations < DENSE_ITERATIONS:
        warnings.warn(
            f"{src}: solver.iterations = {s.solver.iterations} at disks.packing_fraction = "
            f"{s.disks.packing_fraction:g}: a packing this dense reaches overlaps of 3-5 % of a "
            f"small diameter with fewer than {DENSE_ITERATIONS} iterations (docs/stability.md); "
            f"use solver.iterations >= {DENSE_ITERATIONS}",
            stacklevel=3,
        )
    _check_counts(s)
    if s.solver.freeze_idle:
        _check_freeze(s)
    out = s.output
    for name, value in (
        ("sample_interval", out.sample_interval),
        ("snapshot_interval", out.snapshot_interval),
        ("checkpoint_interval", out.checkpoint_interval),
    ):
        if value and value < dt:
            raise SceneError(
                f"{src}: output.{name}_s = {value:g} is shorter than solver.dt_s = {dt:g}"
            )
        if value and abs(value / dt - round(value / dt)) > 1e-6 * value / dt:
            warnings.warn(
                f"{src}: output.{name}_s = {value:g} is not a multiple of the step; "
                f"using {s.steps(value) * dt:g} s",
                stacklevel=3,
            )


def _check_passage(s: Scene, name: str, radius: float, diameter: float) -> None:
    inside = radius - diameter / 2 - s.cell.inner_radius
    outside = s.cell.outer_radius - radius - diameter / 2
    if max(inside, outside) < s.disks.diameters[0]:
        raise SceneError(
            f"{s.source}: {name}.diameter_cm = {diameter * _CM:g} at {name}."
            f"radius_cm = {radius * _CM:g} leaves free widths of {inside * _CM:.3g} "
            f"and {outside * _CM:.3g} cm beside it, less than a small disk "
            f"({s.disks.diameters[0] * _CM:.3g} cm): the medium cannot pass it"
        )


def _check_pins(s: Scene) -> None:
    cell, pin, tracer = s.cell, s.pin, s.tracer
    half = pin.disk_radius
    if pin.diameter >= cell.gap or not (
        cell.inner_radius + half < pin.orbit_radius < cell.outer_radius - half
    ):
        raise SceneError(
            f"{s.source}: pin.radius_cm = {pin.orbit_radius * _CM:g} with pin.diameter_cm = "
            f"{pin.diameter * _CM:g} does not fit in the annulus "
            f"({cell.inner_radius * _CM:g}-{cell.outer_radius * _CM:g} cm)"
        )
    centres = pin_centres(s)
    where = (
        tracer.orbit_radius * math.cos(tracer.angle),
        tracer.orbit_radius * math.sin(tracer.angle),
    )
    for k, (x, y) in enumerate(centres):
        if math.dist((x, y), where) < half + tracer.disk_radius + s.disks.diameters[1]:
            raise SceneError(
                f"{s.source}: pin {k} (pin.angle_deg = {math.degrees(pin.angle):g}) "
                "is within a disk diameter of the tracer; move it to the far side"
            )
        for x2, y2 in centres[:k]:
            if math.dist((x, y), (x2, y2)) < pin.diameter:
                raise SceneError(
                    f"{s.source}: pin.spacing_deg = {math.degrees(pin.spacing):g} "
                    "makes the pins overlap"
                )


def _check_counts(s: Scene) -> None:
    dt, interval = s.solver.dt, s.output.sample_interval
    steps, samples = s.duration / dt, s.duration / interval
    if steps > MAX_STEPS:
        raise SceneError(
            f"{s.source}: solver.dt_s = {dt:g} gives {steps:.3g} steps for this "
            f"{s.duration:.3g} s run (more than {MAX_STEPS:.0e}, weeks of CPU time); "
            "raise solver.dt_s or shorten the run"
        )
    if samples > MAX_SAMPLES:
        raise SceneError(
            f"{s.source}: output.sample_interval_s = {interval:g} gives "
            f"{samples:.3g} samples (more than {MAX_SAMPLES:.0e}); raise it"
        )
    if round(samples) < 16:  # the runner would otherwise stretch the run to 16 samples
        raise SceneError(
            f"{s.source}: output.sample_interval_s = {interval:g} gives "
            f"{samples:.3g} samples over the {s.duration:.3g} s run, fewer than the "
            f"16 a force series needs; use output.sample_interval_s <= "
            f"{s.duration / 16:.3g} or a longer run"
        )


def _check_freeze(s: Scene) -> None:
    """Pins and rings pass through a frozen disk: the tracer and pins must wake it in time."""
    pin, tracer, solver = s.pin, s.tracer, s.solver
    reach = max(tracer.diameter, pin.diameter if pin.count else 0.0) / 2 + s.disks.diameters[1]
    # the pins cross the plate at the drive speed of their radius between two decisions
    travel = (
        2 * math.pi * s.drive.frequency * max(tracer.orbit_radius, pin.orbit_radius) * solver.dt
    )
    least = reach + travel * solver.freeze_check_steps
    if solver.freeze_radius < least:
        raise SceneError(
            f"{s.source}: solver.freeze_radius_cm = {100 * solver.freeze_radius:g} "
            f"would let a pin reach a frozen disk (pins and rings pass through "
            f"frozen disks); use >= {100 * least:.3g}"
        )
