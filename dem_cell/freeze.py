"""Idle disks leave the solver: a disk at rest and unloaded is frozen until something comes near.

In the plate frame many of the paper cell's disks are exactly at rest at any instant (60 % after
2 cm of drive at 10 mHz), held by plate friction below its capacity, yet the solver iterates
their two plate constraints and their contacts every step.  With ``solver.freeze_idle = true``
such a disk is *frozen*: its body becomes KINEMATIC at zero velocity (it stays exactly where it
is in the plate frame) and its plate ``PivotJoint`` and ``SimpleMotor`` leave the space (kept,
to be re-added).  Chipmunk then solves no constraint of a frozen disk and no contact between two
frozen disks; a frozen disk still meets dynamic bodies, as an immovable one.  KINEMATIC and not
STATIC: a static body's arbiters are kept forever by chipmunk's cache, stale ones included.

Every ``freeze_check_steps`` steps (on the global step count, so a resumed run decides at the
same steps) one bulk read of bodies and contact impulses decides, in index order:

- a disk is *eligible* when it is farther than ``freeze_radius`` from the tracer and from every
  pin and more than :data:`RING_MARGIN` mean diameters from both ring faces;
- it is *at rest* when its centre and its rim move slower than :data:`REST_SPEED` times the
  drive speed relative to the plate;
- it is *unloaded* when each contact force on it, its net contact force and its net contact
  torque are below ``freeze_load`` of its plate-friction capacity (``mu_b m g`` and
  ``(2/3) mu_b m g R``).  For a disk at rest the net contact load is what its plate constraints
  carry (their impulses cancel the contacts' to within ``m`` times its speed), so this is the
  plate-constraint load read from the contacts, in one batch read;
- an eligible disk at rest and unloaded at every decision for ``freeze_dwell`` freezes;
- a frozen disk thaws (DYNAMIC with its mass and moment, zero velocity, constraints back) when
  it is no longer eligible or a contact loads it above ``freeze_load``.

Why this is the same physics where it acts.  A disk at rest whose plate friction holds its
contact load below capacity does not move: a converged solve gives it zero velocity, as for an
immovable body.  Only the neighbours' load on it is judged, and a load past ``freeze_load``
brings it back within one decision interval; until then it stands firm against a push that might
have made it slide: the neighbour stops short by at most its travel in that interval (at the
drive speed 11.3 mm/s and 10 steps of 1 ms, 0.11 mm = 1.4 % of a diameter).  Pins (kinematic) and
rings (static) do not collide with a kinematic body at all: disks near the rings never freeze,
and ``freeze_radius`` is checked to wake every disk a pin could reach before the next decision
(:func:`dem_cell.scene.load_scene`).

Contact network.  Contacts between two frozen disks vanish from chipmunk and from the
snapshots.  They are unloaded by construction in the run's own solve: each was below
``freeze_load`` of capacity when the second of its disks froze (every contact of a freezing disk
is), and neither disk has been loaded past it by a dynamic body since, or it would have thawed.
Two limits, both measured in ``tests/dem_cell/test_freeze.py``: a load arriving through a frozen
region wakes one disk per decision, so for that many decisions the contacts deeper in carry no
load where a full solve would already load them; and a frozen disk, rigid, takes the whole of
a push while it is frozen, which the warm-started solver keeps locked in deeper after the thaw
(another statically admissible force distribution than the full solve's).

Determinism.  The decision uses sums taken in body-pair order (:meth:`Reader.loads`) and
applies freezes and thaws in index order; the mask and each disk's time at rest are part of
:class:`~dem_cell.loop.State`, so a checkpoint rebuilds the same space.
"""

from __future__ import annotations

import numpy as np
import pymunk

from .contacts import Bodies, Loads, rotation
from .sections import Scene
from .timescales import mean_diameter

#: Distance from a ring face [mean diameters] within which a disk never freezes: the rings are
#: static and would pass through it.  1.5 keeps the touching layer and the next one dynamic.
RING_MARGIN = 1.5
#: Plate-frame speed below which a disk is at rest [drive speed at the tracer]: 1e-6 of it, so
#: a disk frozen "at rest" would have crept < 1e-4 of a diameter per 100 s.
REST_SPEED = 1e-6


class Freezer:
    """Freezes and thaws the disks of one simulation (module docstring).

    Parameters
    ----------
    scene : Scene
        The scene (its ``freeze_*`` settings).
    space : pymunk.Space
        The simulation space.
    disks : list of pymunk.Body
        The medium disks, in index order, DYNAMIC with their masses.
    plate : list of tuple of pymunk.Constraint
        Each disk's plate constraints, (PivotJoint, SimpleMotor) or (PivotJoint,); those of
        the disks frozen in ``frozen`` are not in the space.
    radii : (n,) ndarray
        Disk radii [m].
    frozen : (n,) ndarray of bool, optional
        Disks frozen at the start (default none).
    idle : (n,) ndarray of int, optional
        Steps each disk has been at rest and unloaded (default zero).
    """

    def __init__(
        self,
        scene: Scene,
        space: pymunk.Space,
        disks: list[pymunk.Body],
        plate: list[tuple[pymunk.Constraint, ...]],
        radii: np.ndarray,
        frozen: np.ndarray | None = None,
        idle: np.ndarray | None = None,
    ):
        n = len(disks)
        self.scene, self.space, self.disks, self.plate = scene, space, disks, plate
        self.radii = radii
        self.mass = np.array([b.mass for b in disks])
        self.moment = np.array([b.moment for b in disks])
        capacity = scene.friction.substrate * self.mass * scene.friction.gravity
        self.force_limit = scene.solver.freeze_load * capacity
        self.torque_limit = scene.solver.freeze_load * 2.0 / 3.0 * capacity * radii
        self.rest = REST_SPEED * scene.speed
        self.margin = RING_MARGIN * mean_diameter(scene)
        self.every = scene.solver.freeze_check_steps
        self.dwell = int(round(scene.solver.freeze_dwell / scene.solver.dt))
        self.frozen = np.zeros(n, bool) if frozen is None else np.array(frozen, bool)
        self.idle = np.zeros(n, np.int64) if idle is None else np.array(idle, np.int64)
        for i in np.flatnonzero(self.frozen):
            disks[i].body_type = pymunk.Body.KINEMATIC  # its constraints were never added

    def update(self, bodies: Bodies, loads: Loads, lab_angle: float, pins: np.ndarray) -> None:
        """Decide and apply one round of freezes and thaws.

        Parameters
        ----------
        bodies : Bodies
            Disk and tracer state after the step (plate frame).
        loads : Loads
            Contact loads of that step.
        lab_angle : float
            Angle of the lab body [rad] (carries the pins).
        pins : (p, 2) ndarray
            Lab-frame pin centres [m].
        """
        n, s = len(self.disks), self.scene
        pos = bodies.position[:n]
        near = np.zeros(n, bool)
        for centre in [bodies.position[n], *(pins @ rotation(lab_angle).T)]:
            near |= np.hypot(*(pos - centre).T) < s.solver.freeze_radius
        r = np.hypot(pos[:, 0], pos[:, 1])
        walls = (r - s.cell.inner_radius < self.margin) | (s.cell.outer_radius - r < self.margin)
        still = (np.hypot(*bodies.velocity[:n].T) < self.rest) & (
            np.abs(bodies.angular_velocity[:n]) * self.radii < self.rest
        )
        loaded = (
            (loads.largest[:n] > self.force_limit)
            | (np.hypot(*loads.force[:n].T) > self.force_limit)
            | (np.abs(loads.torque[:n]) > self.torque_limit)
        )
        thaw = self.frozen & (near | loaded)
        quiet = ~self.frozen & ~near & ~walls & still & ~loaded
        self.idle = np.where(quiet, self.idle + self.every, 0)
        freeze = quiet & (self.idle >= self.dwell)
        for i in np.flatnonzero(thaw):
            self._thaw(i)
        for i in np.flatnonzero(freeze):
            self._freeze(i)
        self.idle[freeze] = 0

    def _freeze(self, i: int) -> None:
        self.disks[i].body_type = pymunk.Body.KINEMATIC  # chipmunk zeroes v and w
        self.space.remove(*self.plate[i])
        self.frozen[i] = True

    def _thaw(self, i: int) -> None:
        body = self.disks[i]
        body.body_type = pymunk.Body.DYNAMIC  # chipmunk takes the mass from the (massless) shape
        body.mass, body.moment = float(self.mass[i]), float(self.moment[i])
        self.space.add(*self.plate[i])
        self.frozen[i] = False
