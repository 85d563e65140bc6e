"""The drive: plate friction on every disk, the fixed rings and the stirring pins.

Frame.  The simulation runs in the frame co-rotating with the bottom plate.  There the plate is
pymunk's static body, and the lab-fixed parts move: the rings become static segment polygons
whose *surface velocity* is the lab rings' velocity seen from the plate, ``-Omega z x r`` (their
geometry is rotation invariant), and the pins and the gauge anchor sit on one kinematic "lab"
body turning at ``-Omega`` about the cell centre.  Outputs are rotated back to the lab frame.
The fictitious forces of the rotating frame are left out, as the paper neglects centrifugal
effects in the lab (``docs/dem_cell.md``): centrifugal ``Omega^2 r`` and Coriolis ``2 Omega v``
are < 1e-4 of ``mu_b g`` at quasi-static rates (f <= 2.5e-3 Hz) and < 4 % at the fastest rate
the time-step check admits.

Plate friction.  Each disk is tied to the static plate by a velocity-only ``PivotJoint`` at its
centre (``max_bias = 0``: no positional correction, so a disk that slid is not pulled back) with
``max_force = mu_b m g``: the solver clamps the accumulated impulse to a disk of radius
``mu_b m g dt``, which is isotropic Coulomb friction -- exact sticking below the threshold,
kinetic friction ``mu_b m g`` opposite to the slip above it.  A ``SimpleMotor`` at rate 0 with
``max_force = (2/3) mu_b m g R`` (the sliding torque of a uniform disk on a plane) does the same
for spin.  Force and torque limits are applied independently (a box limit surface instead of the
coupled Contensou limit surface; exact for pure sliding and for pure spin).  In the plate frame
the velocity target of both constraints is zero everywhere, so anchor drift cannot bias it and a
disk left alone keeps exactly zero velocity: it co-rotates with the plate with no creep.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from .geometry import pin_centres, ring_segments
from .sections import Scene

#: Category bits: disks collide with everything; lab-frame parts never with each other.
DISK_CATEGORY, WALL_CATEGORY = 0b01, 0b10


def omega(scene: Scene) -> float:
    """Plate angular velocity 2 pi f [rad/s]."""
    return 2 * math.pi * scene.drive.frequency


def plate_angle(scene: Scene, step: int) -> float:
    """Angle the plate has turned after ``step`` steps [rad]."""
    return omega(scene) * step * scene.solver.dt


def wall_friction(scene: Scene) -> tuple[float, float]:
    """Pymunk shape friction of (disks, walls): pymunk multiplies the two shapes' values."""
    disk = math.sqrt(scene.friction.disk_disk)
    return disk, (scene.friction.disk_wall / disk if disk else 0.0)


def add_rings(space: pymunk.Space, scene: Scene) -> None:
    """Add both rings as static segment polygons.

    Their faces lie within one sagitta inside the annulus, and their surface velocity is that of
    the lab-fixed rings seen from the plate.
    """
    n = ring_segments(scene)
    thick = scene.disks.diameters[0] / 2
    half = math.pi / n
    inner_vertex = (scene.cell.inner_radius - thick) / math.cos(half)
    outer_vertex = scene.cell.outer_radius + thick
    _, mu = wall_friction(scene)
    e = math.sqrt(scene.friction.restitution)
    w = omega(scene)
    for rho in (inner_vertex, outer_vertex):
        phi = 2 * half * np.arange(n + 1)
        pts = rho * np.column_stack([np.cos(phi), np.sin(phi)])
        for k in range(n):
            seg = pymunk.Segment(space.static_body, tuple(pts[k]), tuple(pts[k + 1]), thick)
            mid = 0.5 * (pts[k] + pts[k + 1])
            seg.surface_velocity = (w * mid[1], -w * mid[0])  # -Omega z x r
            seg.friction, seg.elasticity = mu, e
            seg.filter = pymunk.ShapeFilter(categories=WALL_CATEGORY, mask=DISK_CATEGORY)
            space.add(seg)


def add_lab_body(space: pymunk.Space, scene: Scene, angle: float) -> pymunk.Body:
    """Add the kinematic lab body (pins, gauge anchor) turning at -Omega about the centre."""
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    body.angle = angle
    body.angular_velocity = -omega(scene)
    _, mu = wall_friction(scene)
    shapes = []
    for x, y in pin_centres(scene):
        pin = pymunk.Circle(body, scene.pin.disk_radius, (x, y))
        pin.friction, pin.elasticity = mu, math.sqrt(scene.friction.restitution)
        pin.filter = pymunk.ShapeFilter(categories=WALL_CATEGORY, mask=DISK_CATEGORY)
        shapes.append(pin)
    space.add(body, *shapes)
    return body


def add_plate_friction(
    space: pymunk.Space,
    bodies: list[pymunk.Body],
    radii: np.ndarray,
    scene: Scene,
    skip: np.ndarray | None = None,
) -> list[tuple[pymunk.Constraint, ...]]:
    """Tie each disk to the plate: Coulomb force mu_b m g and torque (2/3) mu_b m g R.

    Returns each disk's constraints, (slide, spin), or (slide,) when
    ``friction.substrate_spin`` is off (the spin is then free of the plate); those of the
    disks where ``skip`` (n,) is true are made but not added (frozen disks,
    :mod:`dem_cell.freeze`).
    """
    plate = space.static_body
    pairs, constraints = [], []
    for i, (body, r) in enumerate(zip(bodies, radii, strict=True)):
        f = scene.friction.substrate * body.mass * scene.friction.gravity
        slide = pymunk.PivotJoint(plate, body, tuple(body.position), (0, 0))
        slide.max_bias, slide.max_force = 0.0, f
        pair: tuple[pymunk.Constraint, ...] = (slide,)
        if scene.friction.substrate_spin:
            spin = pymunk.SimpleMotor(plate, body, 0.0)
            spin.max_force = 2.0 / 3.0 * f * float(r)
            pair = (slide, spin)
        pairs.append(pair)
        if skip is None or not skip[i]:
            constraints += pair
    space.add(*constraints)
    return pairs
