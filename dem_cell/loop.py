"""The simulation: a pymunk space built from a scene, stepped at a constant dt.

:class:`Simulation` owns the space.  Its state (positions, angles, velocities and the step
counter) is plain arrays, :class:`State`: a checkpoint is that state, and a simulation built from
a state is what both an uninterrupted and a resumed run continue from, so the two agree exactly.

Contact parameters at metre scale (pymunk's defaults assume pixels): ``collision_slop`` is
``slop_fraction`` small diameters (default 1e-3, ~7 um) and ``collision_bias`` is
``(1 - c)^(1/dt)``, so that a fraction ``c = overlap_correction`` (default 0.2) of any overlap
beyond the slop is removed per step, independent of dt.  pymunk corrects overlaps with separate
bias velocities that never enter the momenta, so this adds no energy and no force.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pymunk

from . import build, drive, freeze, gauge, geometry
from .checks import check_passage
from .contacts import Bodies, Reader
from .scene import SceneError
from .sections import Scene, disk_mass


@dataclass(frozen=True)
class State:
    """Everything a run continues from (plate frame).

    Parameters
    ----------
    step : int
        Steps taken since the start of the run.
    radii : (n,) ndarray
        Medium disk radii [m].
    position, velocity : (n+1, 2) ndarray
        Centres [m] and velocities [m/s] of the disks and, last, the tracer.
    angle, angular_velocity : (n+1,) ndarray
        Angles [rad] and angular velocities [rad/s].
    frozen : (n,) ndarray of bool, optional
        Disks out of the solver (:mod:`dem_cell.freeze`); None = none (freezing off, or a
        checkpoint written before it existed).
    idle : (n,) ndarray of int, optional
        Steps each disk has been at rest and unloaded, freezing's dwell clock [steps].
    """

    step: int
    radii: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    angle: np.ndarray
    angular_velocity: np.ndarray
    frozen: np.ndarray | None = None
    idle: np.ndarray | None = None


class Observer(Protocol):
    """Called every ``period`` steps with the simulation; reads, never mutates."""

    period: int

    def __call__(self, sim: Simulation) -> None:
        """Read ``sim`` (after the step that fired the trigger)."""


def initial_state(scene: Scene) -> State:
    """Prepare the packing (seeded by ``scene.run.seed``) at rest on the plate, tracer unloaded."""
    check_passage(scene)
    rng = np.random.default_rng(scene.run.seed)
    radii = build.disk_radii(
        scene.disks.count, scene.disks.diameters, scene.disks.fraction_small, rng
    )
    sag = geometry.ring_sagitta(scene)
    obstacles = [build.Obstacle(*gauge.rest_position(scene), scene.tracer.disk_radius)]
    obstacles += [
        build.Obstacle(x, y, scene.pin.disk_radius) for x, y in geometry.pin_centres(scene)
    ]
    try:
        packing = build.prepare_packing(
            radii,
            scene.cell.inner_radius + sag,
            scene.cell.outer_radius - sag,
            tuple(obstacles),
            rng,
        )
    except SceneError as exc:
        raise SceneError(
            f"{scene.source}: disks.packing_fraction = {scene.disks.packing_fraction:.4g}: {exc}"
        ) from None
    n = scene.disks.count
    position = np.vstack([packing.positions, gauge.rest_position(scene)])
    spin = np.zeros(n + 1)
    spin[n] = -drive.omega(scene)
    return State(0, packing.radii, position, np.zeros((n + 1, 2)), np.zeros(n + 1), spin)


class Simulation:
    """A DEM run of one scene.

    Parameters
    ----------
    scene : Scene
        The validated scene.
    state : State, optional
        Where to start; default :func:`initial_state` (a fresh packing from ``scene.run.seed``).
    """

    def __init__(self, scene: Scene, state: State | None = None):
        self.scene = scene
        state = initial_state(scene) if state is None else state
        self.step = state.step
        #: Steps the plate has stood still (:meth:`hold`); the plate angle lags by them.
        self.held = 0
        self.radii = state.radii
        self.space = _space(scene)
        drive.add_rings(self.space, scene)
        self.lab = drive.add_lab_body(self.space, scene, -drive.plate_angle(scene, self.step))
        self.disks = _add_disks(self.space, scene, state)
        frozen = state.frozen if scene.solver.freeze_idle else None
        plate = drive.add_plate_friction(self.space, self.disks, self.radii, scene, skip=frozen)
        self.tracer = gauge.add_tracer(self.space, scene, self.lab)
        _set(self.tracer, state, scene.disks.count)
        self.pins = np.array(geometry.pin_centres(scene)).reshape(-1, 2)
        self.reader = Reader(
            self.space,
            [*self.disks, self.tracer],
            self.lab,
            self.pins,
            0.5 * (scene.cell.inner_radius + scene.cell.outer_radius),
            scene.solver.dt,
        )
        self.freezer = (
            freeze.Freezer(scene, self.space, self.disks, plate, self.radii, frozen, state.idle)
            if scene.solver.freeze_idle
            else None
        )

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.step * self.scene.solver.dt

    @property
    def plate_angle(self) -> float:
        """Angle the plate has turned [rad] (holds excluded)."""
        return drive.plate_angle(self.scene, self.step - self.held)

    def run(self, steps: int, observers: Sequence[Observer] = ()) -> None:
        """Advance ``steps`` time steps.

        Each step: (1) the drive sets the lab body (rings' frame, pins, gauge anchor) to the exact
        angle ``-Omega t`` of the current time (no accumulated round-off); (2) ``space.step(dt)``
        moves the bodies, finds contacts and solves contacts, plate friction and gauge;
        (3) the step counter advances; (4) with ``solver.freeze_idle``, when
        ``freeze_check_steps`` divides it, idle disks freeze and woken ones thaw
        (:mod:`dem_cell.freeze`); (5) every observer whose ``period`` divides the new step
        count is called, in the order given.
        """
        space, lab, dt = self.space, self.lab, self.scene.solver.dt
        periods = [(obs.period, obs) for obs in observers]
        every = self.scene.solver.freeze_check_steps if self.freezer is not None else 0
        for _ in range(steps):
            lab.angle = -drive.plate_angle(self.scene, self.step - self.held)
            self._step(space, dt, every, periods)

    def hold(self, steps: int, observers: Sequence[Observer] = ()) -> None:
        """Advance ``steps`` time steps with the plate standing still (slide-hold-slide).

        In the plate frame the lab-fixed parts then stop too: the lab body (pins, gauge
        anchor) keeps its angle with zero angular velocity, the rings' surface velocity and the
        tracer's spin are zero; each step is otherwise :meth:`run`'s.  Afterwards the drive is
        restored and :attr:`held` counts the steps, so the next :meth:`run` resumes the plate
        where it stopped.  A held simulation cannot be checkpointed (:meth:`state` refuses):
        the hold is not part of :class:`State`.
        """
        space, lab, dt = self.space, self.lab, self.scene.solver.dt
        periods = [(obs.period, obs) for obs in observers]
        every = self.scene.solver.freeze_check_steps if self.freezer is not None else 0
        rings = [(shape, shape.surface_velocity) for shape in space.static_body.shapes]
        spin = self.tracer.angular_velocity
        lab.angular_velocity, self.tracer.angular_velocity = 0.0, 0.0
        for shape, _ in rings:
            shape.surface_velocity = (0.0, 0.0)
        for _ in range(steps):
            self._step(space, dt, every, periods)
            self.held += 1
        lab.angular_velocity, self.tracer.angular_velocity = -drive.omega(self.scene), spin
        for shape, velocity in rings:
            shape.surface_velocity = velocity

    def _step(self, space, dt, every, periods) -> None:
        space.step(dt)
        self.step += 1
        if every and self.step % every == 0:
            self._freeze_idle()
        for period, obs in periods:
            if self.step % period == 0:
                obs(self)

    def _freeze_idle(self) -> None:
        b = self.reader.bodies()
        self.freezer.update(b, self.reader.loads(b.position), self.lab.angle, self.pins)

    @property
    def frozen(self) -> np.ndarray:
        """Mask (n,) of the disks out of the solver (all false without freezing)."""
        if self.freezer is None:
            return np.zeros(self.scene.disks.count, bool)
        return self.freezer.frozen.copy()

    def bodies(self) -> Bodies:
        """Disk and tracer state in the plate frame (one batch read)."""
        return self.reader.bodies()

    def state(self) -> State:
        """Return the current state, to checkpoint or to continue from."""
        if self.held:
            raise RuntimeError("a simulation that held its plate has no State to resume from")
        b = self.bodies()
        f = self.freezer
        return State(
            self.step,
            self.radii,
            b.position.copy(),
            b.velocity.copy(),
            b.angle.copy(),
            b.angular_velocity.copy(),
            None if f is None else f.frozen.copy(),
            None if f is None else f.idle.copy(),
        )

    def gauge_reading(self) -> tuple[float, float]:
        """Gauge force [N] and tangential tracer displacement [m]."""
        return gauge.reading(self.scene, self.tracer, self.lab)

    def tracer_contact_force(self) -> float:
        """Sum of the contact forces on the tracer along the drive direction [N]."""
        total = [pymunk.Vec2d(0, 0)]

        def add(arbiter: pymunk.Arbiter) -> None:
            total[0] += arbiter.total_impulse

        self.tracer.each_arbiter(add)
        drive_dir = self.lab.local_to_world(gauge.directions(self.scene)[0]) - self.lab.position
        return float(total[0].dot(drive_dir)) / self.scene.solver.dt


def _space(scene: Scene) -> pymunk.Space:
    space = pymunk.Space()
    space.iterations = scene.solver.iterations
    space.gravity = (0.0, 0.0)
    space.collision_slop = scene.solver.slop_fraction * scene.disks.diameters[0]
    space.collision_bias = (1.0 - scene.solver.overlap_correction) ** (1.0 / scene.solver.dt)
    # pymunk's default bounding-box tree: 40% faster than a spatial hash here (measured).
    return space


def _add_disks(space: pymunk.Space, scene: Scene, state: State) -> list[pymunk.Body]:
    mu, _ = drive.wall_friction(scene)
    e = math.sqrt(scene.friction.restitution)
    flt = pymunk.ShapeFilter(
        categories=drive.DISK_CATEGORY, mask=drive.DISK_CATEGORY | drive.WALL_CATEGORY
    )
    bodies, items = [], []
    for i, r in enumerate(state.radii):
        m = disk_mass(float(r), scene)
        body = pymunk.Body(m, 0.5 * m * float(r) ** 2)
        _set(body, state, i)
        shape = pymunk.Circle(body, float(r))
        shape.friction, shape.elasticity, shape.filter = mu, e, flt
        bodies.append(body)
        items += (body, shape)
    space.add(*items)
    return bodies


def _set(body: pymunk.Body, state: State, i: int) -> None:
    body.position = tuple(state.position[i])
    body.velocity = tuple(state.velocity[i])
    body.angle = float(state.angle[i])
    body.angular_velocity = float(state.angular_velocity[i])
