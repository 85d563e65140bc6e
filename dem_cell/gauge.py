"""The tracer and its force gauge.

The tracer is a dynamic disk of diameter a whose mass is its own plus the gauge's moving mass
(rod and sensing element, ``gauge.moving_mass_g``).  It is held on the rod, so it does not spin
in the lab frame (infinite moment of inertia, angular velocity -Omega in the plate frame) and
does not rub on the plate (assumption: the rod keeps it just clear of the plate).  With
``tracer.free_spin`` it turns freely on the rod instead: the moment of inertia of its own disk
(the rod's moving mass only translates), started without spin in the lab frame.

The gauge is two ``DampedSpring`` constraints of stiffness k from the lab body to the tracer
centre, one along the drive (tangential) direction and one radial.  Each is anchored a long
lever ``LEVER`` away at zero pre-tension, so each acts along its own axis only (cross terms are
of order ``delta^2 / LEVER``, ~1e-8 of the reading for sub-millimetre deflections): an isotropic
linear spring ``-k delta`` with damping ``c = 2 zeta sqrt(k m)`` on both axes, which never meets
the zero-length singularity of a single zero-rest-length spring.  The recorded drag is the
tangential spring's tension ``k (|T - A_t| - LEVER)``: positive when the medium pushes the tracer
along the drive, i.e. when the drag resists the motion of the medium past it.  The gauge's free
oscillation has frequency ``sqrt(k/m)/(2 pi)`` (``Scene.gauge_resonance``): spectra are only
meaningful well below it.

The gauge's time-step rule, shared by the scene check and the run's monitor: the spring of
resonance ``f`` integrated with step ``dt`` by semi-implicit Euler stays bounded up to
``omega*dt = 2``; :func:`dem_cell.scene.load_scene` admits ``omega*dt <= 0.5``
(:data:`OMEGA_DT_MAX`, a margin that keeps the spring's phase error small) and suggests a step
of ``omega*dt = 0.2`` (:data:`OMEGA_DT_SAFE`) when it refuses one; the monitor
(:func:`dem_cell.observers.check`) names the same numbers when a run that got past the check
blows up (:func:`gauge_step`, docs/stability.md).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import pymunk

from .drive import DISK_CATEGORY, WALL_CATEGORY, omega, wall_friction
from .sections import Scene, disk_mass

#: Distance from the tracer to each spring's anchor [m].
LEVER = 1.0
#: Largest omega*dt of the gauge a scene may have [-].
OMEGA_DT_MAX = 0.5
#: omega*dt of the step suggested instead of a refused one [-].
OMEGA_DT_SAFE = 0.2


class GaugeStep(NamedTuple):
    """``omega_dt`` = 2 pi f dt [-], ``stable`` (admitted) and the ``safe_dt`` to suggest [s]."""

    omega_dt: float
    stable: bool
    safe_dt: float


def gauge_step(resonance_hz: float, dt: float) -> GaugeStep:
    """Check the step ``dt`` [s] of a gauge of resonance ``resonance_hz`` [Hz].

    Examples
    --------
    >>> step = gauge_step(100.0, 1e-3)
    >>> round(step.omega_dt, 3), step.stable, round(step.safe_dt, 6)
    (0.628, False, 0.000318)
    """
    w = 2 * math.pi * resonance_hz  # not drive.omega, the plate's angular speed
    return GaugeStep(w * dt, w * dt <= OMEGA_DT_MAX, OMEGA_DT_SAFE / w)


def rest_position(scene: Scene) -> tuple[float, float]:
    """Lab-frame centre of the unloaded tracer [m]."""
    return (
        scene.tracer.orbit_radius * math.cos(scene.tracer.angle),
        scene.tracer.orbit_radius * math.sin(scene.tracer.angle),
    )


def directions(scene: Scene) -> tuple[tuple[float, float], tuple[float, float]]:
    """Lab-frame unit vectors (drive = +theta, radial) at the tracer's rest position."""
    c, s = math.cos(scene.tracer.angle), math.sin(scene.tracer.angle)
    return (-s, c), (c, s)


def add_tracer(space: pymunk.Space, scene: Scene, lab: pymunk.Body) -> pymunk.Body:
    """Add the tracer and its two gauge springs; return the tracer body.

    The caller sets the tracer's position and velocity (rest position at a fresh start).
    """
    moment = math.inf
    if scene.tracer.free_spin:
        own = disk_mass(scene.tracer.disk_radius, scene)
        moment = pymunk.moment_for_circle(own, 0.0, scene.tracer.disk_radius)
    tracer = pymunk.Body(scene.tracer_mass, moment)
    tracer.position = _lab_to_plate(rest_position(scene), lab.angle)
    tracer.angle = lab.angle
    tracer.angular_velocity = -omega(scene)
    shape = pymunk.Circle(tracer, scene.tracer.disk_radius)
    shape.friction, _ = wall_friction(scene)
    shape.elasticity = math.sqrt(scene.friction.restitution)
    shape.filter = pymunk.ShapeFilter(categories=DISK_CATEGORY, mask=DISK_CATEGORY | WALL_CATEGORY)
    damping = 2 * scene.gauge.damping_ratio * math.sqrt(scene.gauge.stiffness * tracer.mass)
    springs = [
        pymunk.DampedSpring(lab, tracer, anchor, (0, 0), LEVER, scene.gauge.stiffness, damping)
        for anchor in anchors(scene)
    ]
    space.add(tracer, shape, *springs)
    return tracer


def anchors(scene: Scene) -> tuple[tuple[float, float], tuple[float, float]]:
    """Lab-body (= lab-frame) anchors of the tangential and radial springs [m]."""
    (px, py), (tx, ty), (rx, ry) = rest_position(scene), *directions(scene)
    return (px - LEVER * tx, py - LEVER * ty), (px - LEVER * rx, py - LEVER * ry)


def reading(scene: Scene, tracer: pymunk.Body, lab: pymunk.Body) -> tuple[float, float]:
    """Gauge force [N] (tangential spring tension) and tangential tracer displacement [m]."""
    anchor_t = lab.local_to_world(anchors(scene)[0])
    stretch = (tracer.position - anchor_t).length - LEVER
    return scene.gauge.stiffness * stretch, stretch


def _lab_to_plate(point: tuple[float, float], lab_angle: float) -> tuple[float, float]:
    c, s = math.cos(lab_angle), math.sin(lab_angle)
    return (c * point[0] - s * point[1], s * point[0] + c * point[1])
