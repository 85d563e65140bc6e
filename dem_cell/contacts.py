"""Bulk reads of the pymunk state: bodies and the full contact network, via ``pymunk.batch``.

Contact forces come from the arbiters' total impulses of the last step divided by the step:
pymunk's ``TOTAL_IMPULSE`` is the impulse on body A (normal + friction, warm start included) and
``NORMAL`` points from A to B.  Here every contact is stored as the force *on body B by body A*,
``f = -J/dt``, with its normal component ``f.n`` (>= 0, compressive) and tangential component
``f.t`` with ``t = (-n_y, n_x)``.

Body indices: ``0..n-1`` are the medium disks, ``n`` is the tracer, and the walls get negative
indices: ``INNER_RING = -1``, ``OUTER_RING = -2``, and pin ``k`` is ``-3 - k``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as pb

INNER_RING, OUTER_RING, FIRST_PIN = -1, -2, -3

_BF, _AF = pb.BodyFields, pb.ArbiterFields
BODY_FIELDS = _BF.BODY_ID | _BF.POSITION | _BF.ANGLE | _BF.VELOCITY | _BF.ANGULAR_VELOCITY
ARBITER_FIELDS = (
    _AF.BODY_A_ID
    | _AF.BODY_B_ID
    | _AF.TOTAL_IMPULSE
    | _AF.NORMAL
    | _AF.CONTACT_COUNT
    | _AF.POINT_A_1
    | _AF.POINT_B_1
    | _AF.DISTANCE_1
)
#: What the per-sample overlap monitor needs: no ids, no impulses, no sorting.
OVERLAP_FIELDS = _AF.CONTACT_COUNT | _AF.DISTANCE_1
#: What the per-body contact loads need: no normals, no overlaps.
LOAD_FIELDS = (
    _AF.BODY_A_ID
    | _AF.BODY_B_ID
    | _AF.TOTAL_IMPULSE
    | _AF.CONTACT_COUNT
    | _AF.POINT_A_1
    | _AF.POINT_B_1
)
_BODY_LAYOUT = pb.get_body_layout(BODY_FIELDS)
_ARB_LAYOUT = pb.get_arbiter_layout(ARBITER_FIELDS)
_OVERLAP_LAYOUT = pb.get_arbiter_layout(OVERLAP_FIELDS)
_LOAD_LAYOUT = pb.get_arbiter_layout(LOAD_FIELDS)


@dataclass(frozen=True)
class Bodies:
    """Dynamic-body state in index order (disks, then the tracer), in the frame it was read.

    Parameters
    ----------
    position, velocity : (n+1, 2) ndarray
        Centres [m] and velocities [m/s].
    angle, angular_velocity : (n+1,) ndarray
        Angles [rad] and angular velocities [rad/s].
    """

    position: np.ndarray
    velocity: np.ndarray
    angle: np.ndarray
    angular_velocity: np.ndarray


@dataclass(frozen=True)
class Contacts:
    """The contact network of one step.

    Parameters
    ----------
    body_a, body_b : (k,) ndarray of int
        Body indices (see the module docstring; walls are negative).
    point : (k, 2) ndarray
        Contact point, midway between the two surfaces [m].
    normal : (k, 2) ndarray
        Unit normal from A to B [1].
    force : (k, 2) ndarray
        Force on B by A [N].
    normal_force, tangential_force : (k,) ndarray
        ``force . normal`` (>= 0) and ``force . t`` with ``t = (-n_y, n_x)`` [N].
    overlap : (k,) ndarray
        Penetration depth, positive when the shapes overlap [m].
    """

    body_a: np.ndarray
    body_b: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray
    overlap: np.ndarray

    def rotated(self, angle: float) -> Contacts:
        """Return the network with every vector rotated by ``angle`` [rad] (plate -> lab)."""
        rot = rotation(angle)
        return Contacts(
            self.body_a,
            self.body_b,
            self.point @ rot.T,
            self.normal @ rot.T,
            self.force @ rot.T,
            self.normal_force,
            self.tangential_force,
            self.overlap,
        )


@dataclass(frozen=True)
class Loads:
    """Contact load of the last step on each disk and the tracer (from disks and tracer only).

    Parameters
    ----------
    force : (n+1, 2) ndarray
        Net contact force [N].
    torque : (n+1,) ndarray
        Net contact torque about the body's centre [N m].
    largest : (n+1,) ndarray
        Magnitude of the largest single contact force [N].
    """

    force: np.ndarray
    torque: np.ndarray
    largest: np.ndarray


def rotation(angle: float) -> np.ndarray:
    """2x2 rotation matrix by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


class Reader:
    """Reusable batch reader for one space; maps pymunk body ids to our indices.

    Parameters
    ----------
    space : pymunk.Space
        The simulation space.
    dynamic : list of pymunk.Body
        Disks then tracer, in index order.
    lab : pymunk.Body
        Kinematic lab body carrying the pins.
    pins : (p, 2) ndarray
        Lab-frame pin centres [m], to tell pins apart.
    ring_split : float
        Radius halfway between the rings [m], to tell the inner from the outer ring.
    dt : float
        Time step [s] (impulse -> force).
    """

    def __init__(
        self,
        space: pymunk.Space,
        dynamic: list[pymunk.Body],
        lab: pymunk.Body,
        pins: np.ndarray,
        ring_split: float,
        dt: float,
    ):
        self.space, self.lab, self.pins, self.split, self.dt = space, lab, pins, ring_split, dt
        self.n = len(dynamic)
        self._buf = pb.Buffer()
        ids = np.array([b.id for b in dynamic], dtype=np.uintp)
        self._sorted = np.argsort(ids)
        self._ids = ids[self._sorted]
        self._static, self._lab = space.static_body.id, lab.id
        self._order: np.ndarray | None = None

    def bodies(self) -> Bodies:
        """State of the disks and tracer (plate frame) in one batch read."""
        self._buf.clear()
        pb.get_space_bodies(self.space, BODY_FIELDS, self._buf)
        ints = np.frombuffer(self._buf.int_buf(), dtype=np.uintp)
        rec = np.frombuffer(self._buf.float_buf()).reshape(ints.size, _BODY_LAYOUT.float_stride)
        keep = self._index(ints)
        order = np.empty(self.n, dtype=np.intp)
        order[keep[keep >= 0]] = np.flatnonzero(keep >= 0)
        rec = rec[order]
        return Bodies(
            _col(rec, _BODY_LAYOUT, _BF.POSITION),
            _col(rec, _BODY_LAYOUT, _BF.VELOCITY),
            _col(rec, _BODY_LAYOUT, _BF.ANGLE)[:, 0],
            _col(rec, _BODY_LAYOUT, _BF.ANGULAR_VELOCITY)[:, 0],
        )

    def contacts(self) -> Contacts:
        """Every touching pair of the last step (plate frame), forces from impulses."""
        self._buf.clear()
        pb.get_space_arbiters(self.space, ARBITER_FIELDS, self._buf)
        ints = np.frombuffer(self._buf.int_buf(), dtype=np.uintp)
        ints = ints.reshape(-1, _ARB_LAYOUT.int_stride)
        rec = np.frombuffer(self._buf.float_buf()).reshape(-1, _ARB_LAYOUT.float_stride)
        lay = _ARB_LAYOUT
        ids_a = ints[:, lay[_AF.BODY_A_ID][0]]
        ids_b = ints[:, lay[_AF.BODY_B_ID][0]]
        has = ints[:, lay[_AF.CONTACT_COUNT][0]] > 0
        point = 0.5 * (_col(rec, lay, _AF.POINT_A_1) + _col(rec, lay, _AF.POINT_B_1))
        a, b = self._index(ids_a, point), self._index(ids_b, point)
        normal = _col(rec, lay, _AF.NORMAL)
        force = -_col(rec, lay, _AF.TOTAL_IMPULSE) / self.dt
        overlap = -_col(rec, lay, _AF.DISTANCE_1)[:, 0]
        return _canonical(a[has], b[has], point[has], normal[has], force[has], overlap[has])

    def max_overlap(self) -> float:
        """Largest penetration depth of the last step [m] (0 without contacts).

        The monitor reads this every sample; two fields instead of :meth:`contacts`' eight,
        and no mapping or sorting of the network.
        """
        self._buf.clear()
        pb.get_space_arbiters(self.space, OVERLAP_FIELDS, self._buf)
        ints = np.frombuffer(self._buf.int_buf(), dtype=np.uintp)
        rec = np.frombuffer(self._buf.float_buf())
        lay = _OVERLAP_LAYOUT
        has = ints.reshape(-1, lay.int_stride)[:, lay[_AF.CONTACT_COUNT][0]] > 0
        depth = -rec.reshape(-1, lay.float_stride)[:, lay[_AF.DISTANCE_1][0]][has]
        return float(depth.max()) if depth.size else 0.0

    def loads(self, position: np.ndarray) -> Loads:
        """Net contact force, torque and largest contact force on every body, one batch read.

        ``position`` (n+1, 2) [m] are the body centres of the same step (torque arms).  The
        sums run over the contacts in the order of their body pair, not in pymunk's
        pointer-hashed order, so they are the same bit for bit in every run.
        """
        self._buf.clear()
        pb.get_space_arbiters(self.space, LOAD_FIELDS, self._buf)
        lay = _LOAD_LAYOUT
        ints = np.frombuffer(self._buf.int_buf(), dtype=np.uintp).reshape(-1, lay.int_stride)
        rec = np.frombuffer(self._buf.float_buf()).reshape(-1, lay.float_stride)
        has = ints[:, lay[_AF.CONTACT_COUNT][0]] > 0
        cols = [lay[_AF.BODY_A_ID][0], lay[_AF.BODY_B_ID][0]]
        a, b = self._index(ints[has][:, cols].ravel()).reshape(-1, 2).T
        keep = (a >= 0) & (b >= 0)
        a, b = a[keep], b[keep]
        order = np.argsort(np.minimum(a, b) * self.n + np.maximum(a, b))  # one arbiter a pair
        a, b, rec = a[order], b[order], rec[has][keep][order]
        on_b = -_col(rec, lay, _AF.TOTAL_IMPULSE) / self.dt
        point = 0.5 * (_col(rec, lay, _AF.POINT_A_1) + _col(rec, lay, _AF.POINT_B_1))
        force = np.zeros((self.n, 2))
        torque = np.zeros(self.n)
        for idx, f in ((b, on_b), (a, -on_b)):
            arm = point - position[idx]
            for k in range(2):
                force[:, k] += np.bincount(idx, f[:, k], minlength=self.n)
            torque += np.bincount(idx, arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0], minlength=self.n)
        largest = np.zeros(self.n)
        size = np.hypot(on_b[:, 0], on_b[:, 1])
        np.maximum.at(largest, a, size)
        np.maximum.at(largest, b, size)
        return Loads(force, torque, largest)

    def _index(self, ids: np.ndarray, point: np.ndarray | None = None) -> np.ndarray:
        """Our index for each pymunk body id (walls resolved by the contact point)."""
        pos = np.searchsorted(self._ids, ids)
        pos = np.minimum(pos, self._ids.size - 1)
        out = np.where(self._ids[pos] == ids, self._sorted[pos], -999).astype(np.int64)
        if point is not None:
            radius = np.hypot(point[:, 0], point[:, 1])
            out[ids == self._static] = np.where(
                radius[ids == self._static] < self.split, INNER_RING, OUTER_RING
            )
            on_lab = ids == self._lab
            if on_lab.any() and self.pins.size:
                lab_pts = point[on_lab] @ rotation(-self.lab.angle).T
                d = np.linalg.norm(lab_pts[:, None, :] - self.pins[None], axis=2)
                out[on_lab] = FIRST_PIN - np.argmin(d, axis=1)
        return out


def _canonical(a, b, point, normal, force, overlap) -> Contacts:
    """Contacts oriented so that ``body_a < body_b`` and sorted by (a, b, point, ...).

    pymunk's batch read walks a pointer-hashed set, so its order (and which body is A) varies
    between otherwise identical runs; flipping a contact negates normal and force and keeps
    both scalar components.
    """
    flip = a > b
    a, b = np.where(flip, b, a), np.where(flip, a, b)
    sign = np.where(flip, -1.0, 1.0)[:, None]
    normal, force = normal * sign, force * sign
    keys = (force[:, 1], force[:, 0], normal[:, 1], normal[:, 0], point[:, 1], point[:, 0], b, a)
    order = np.lexsort(keys)  # ties (two ring segments meeting at a vertex) broken by value
    a, b, point, normal, force = a[order], b[order], point[order], normal[order], force[order]
    tangent = np.column_stack([-normal[:, 1], normal[:, 0]])
    return Contacts(
        a,
        b,
        point,
        normal,
        force,
        np.einsum("ij,ij->i", force, normal),
        np.einsum("ij,ij->i", force, tangent),
        overlap[order],
    )


def _col(rec: np.ndarray, layout: pb.Layout, fld) -> np.ndarray:
    offset, size = layout[fld]
    return rec[:, offset : offset + size]
