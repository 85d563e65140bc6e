"""Where the drag goes: the tracer's load split, snapshot by snapshot, from the contact network.

The DEM's <F> grows as mu_b^0.95 (the friction section of the results page), which says the
tracer plows: the plate friction of the disks it pushes carries its load.  The alternative,
the paper's picture, is force chains from the tracer to the rings (or the pin).  Both can be
read off one snapshot of the contact network:

1. The *pushed cluster* C: every disk touching the tracer, and every disk linked to those by
   a chain of disk-disk contacts whose force is at least ``threshold`` (by default the mean
   disk-disk contact force of the snapshot: the strong network of Radjai et al., PRL 80, 61,
   1998).  Walls (rings, pins) end a path; they are not crossed.
2. Torque balance of C about the cell's centre, quasi-static (no inertia).  In an annulus the
   balance that carries the drag is the azimuthal one: a ring's normal force is radial and
   has no torque, only its friction does, and a force projected on one fixed direction would
   mix the rings' radial pushes into the split.  With every torque divided by the tracer's
   radius r_T (a force at the tracer, the gauge's unit): the contacts of C with the tracer
   (-D'), with the walls (W) and with disks outside C (O), and the plate's friction force and
   spin torque on C (P) sum to zero, so D' = W + O + P exactly.  The gauge reads the drag D at
   the tracer's centre, D = (x_T x F) / r_T; D - D' (``spin``) is the torque of the contact
   forces about the tracer's own centre, which its non-rotating mount takes.  So
   D = W + O + P + spin: what the walls take (chains ending on the inner ring, the outer ring
   or a pin), what passes to the rest of the medium, and what the plate friction of the pushed
   cluster carries (the residual; it includes the cluster's inertia, small at the inertial
   numbers of the quasi-static runs).
3. Percolation: ``spans`` says whether C touches a ring through a contact at least
   ``threshold`` strong, and ``bottleneck`` is the largest force f such that a path of
   contacts each >= f links the tracer to a ring (the maximin path, found by adding contacts
   strongest first until the tracer and a ring meet) -- a microscopic order parameter to set
   beside gamma_c.

:func:`load_split` works on the arrays of one snapshot (:func:`pushed_cluster` is its
cluster); :func:`run_load_split` applies it to every snapshot of a run file
(``docs/dem_cell.md``, snapshot layout).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from analysis.errors import require
from analysis.readers import open_run
from analysis.runfile import partial_path

from .contacts import FIRST_PIN, INNER_RING, OUTER_RING


@dataclass(frozen=True)
class LoadSplit:
    """The tracer's load in one snapshot and where it goes, as torques about the centre / r_T.

    Attributes
    ----------
    drag : float
        D, the contact force on the tracer along the drive (x_T x F / r_T) [N].
    inner_ring, outer_ring, pins : float
        W, the torque / r_T of the contacts of the pushed cluster with each kind of wall [N].
    outside : float
        O, the torque / r_T of the contacts with the disks outside the cluster [N].
    plate : float
        P = D - W - O - spin, the plate friction (and inertia) of the cluster [N].
    spin : float
        D - D', the contact torque about the tracer's own centre, over r_T [N].
    cluster : int
        Disks in the pushed cluster [-].
    threshold : float
        Contact force that links two disks into the cluster [N].
    spans : bool
        Whether the cluster touches a ring through a contact of at least ``threshold``.
    bottleneck : float
        Largest f such that contacts each >= f link the tracer to a ring [N] (0 if none).
    """

    drag: float
    inner_ring: float
    outer_ring: float
    pins: float
    outside: float
    plate: float
    spin: float
    cluster: int
    threshold: float
    spans: bool
    bottleneck: float

    @property
    def walls(self) -> float:
        """W.e, all walls together [N]."""
        return self.inner_ring + self.outer_ring + self.pins


def load_split(
    body_a: np.ndarray,
    body_b: np.ndarray,
    point: np.ndarray,
    force: np.ndarray,
    tracer_position,
    *,
    threshold: float | None = None,
) -> LoadSplit:
    """Split the tracer's load into walls, outside disks and plate friction (module docstring).

    Parameters
    ----------
    body_a, body_b : (k,) ndarray of int
        Contact partners (disks ``0..n-1``, the tracer ``n`` = the largest index, walls
        negative: -1 inner ring, -2 outer ring, -3-j pin j).
    point : (k, 2) ndarray
        Contact points, lab frame with the cell's centre at the origin [m].
    force : (k, 2) ndarray
        Force on B by A [N].
    tracer_position : (2,) array_like
        Centre of the tracer [m].
    threshold : float, optional
        Contact force [N] that links disks into the pushed cluster; default the mean
        magnitude of the disk-disk contact forces.

    Returns
    -------
    LoadSplit

    Examples
    --------
    One disk pushed onto the tracer (at r_T = 10 m on the x axis, drive +y) by the plate and
    held by the outer ring through a 2 N contact at r = 10.5 m, i.e. 2.1 N at r_T: the drag of
    3 N is 2.1 N of walls and 0.9 N of plate friction.

    >>> a, b = np.array([-2, 0]), np.array([0, 1])
    >>> p = np.array([[10.5, -1.0], [10.0, -0.5]])
    >>> f = np.array([[0.0, 2.0], [0.0, 3.0]])
    >>> s = load_split(a, b, p, f, (10.0, 0.0))
    >>> round(s.drag, 12), round(s.outer_ring, 12), round(s.plate, 12), s.spans
    (3.0, 2.1, 0.9, True)
    """
    a, b = np.asarray(body_a, int), np.asarray(body_b, int)
    f = np.asarray(force, float).reshape(-1, 2)
    p = np.asarray(point, float).reshape(-1, 2)
    x_t = np.asarray(tracer_position, float)
    require(a.shape == b.shape == f.shape[:1] == p.shape[:1], "contacts must have k rows")
    tracer = int(max(a.max(initial=0), b.max(initial=0)))
    r_t = float(np.hypot(*x_t))
    require(r_t > 0, "tracer_position must not be the cell's centre")
    mag = np.hypot(f[:, 0], f[:, 1])
    torque = (p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]) / r_t  # of the force on B, over r_T
    disk_pair = (a >= 0) & (b >= 0) & (a != tracer) & (b != tracer)
    if threshold is None:
        threshold = float(mag[disk_pair].mean()) if disk_pair.any() else 0.0
    member = pushed_cluster(a, b, f, tracer, threshold)
    on_t = b == tracer  # disks have lower indices, so the tracer is body B of their contacts
    f_t = f[on_t].sum(axis=0)
    drag = float(x_t[0] * f_t[1] - x_t[1] * f_t[0]) / r_t
    spin = drag - float(torque[on_t].sum())
    parts = {"inner": 0.0, "outer": 0.0, "pins": 0.0, "outside": 0.0}
    for mine, other, sign in ((b, a, 1.0), (a, b, -1.0)):
        ok = (mine >= 0) & (mine != tracer)
        ok[ok] &= member[mine[ok]]
        tq, o = sign * torque[ok], other[ok]
        parts["inner"] += float(tq[o == INNER_RING].sum())
        parts["outer"] += float(tq[o == OUTER_RING].sum())
        parts["pins"] += float(tq[o <= FIRST_PIN].sum())
        out = (o >= 0) & (o != tracer)
        out[out] &= ~member[o[out]]
        parts["outside"] += float(tq[out].sum())
    walls = parts["inner"] + parts["outer"] + parts["pins"]
    ring_contact = (b >= 0) & (b != tracer) & np.isin(a, (INNER_RING, OUTER_RING))
    ring_contact[ring_contact] &= member[b[ring_contact]]
    return LoadSplit(
        drag,
        parts["inner"],
        parts["outer"],
        parts["pins"],
        parts["outside"],
        drag - walls - parts["outside"] - spin,
        spin,
        int(member.sum()),
        float(threshold),
        bool(np.any(ring_contact & (mag >= threshold))),
        _bottleneck(a, b, mag, tracer),
    )


def pushed_cluster(
    body_a: np.ndarray, body_b: np.ndarray, force: np.ndarray, tracer: int, threshold: float
) -> np.ndarray:
    """Which disks form the pushed cluster: touching the tracer, or linked to it strongly.

    Parameters are as for :func:`load_split` (``threshold`` [N] required).

    Returns
    -------
    (tracer,) ndarray of bool
        Per disk ``0..tracer-1``: in the cluster.
    """
    a, b = np.asarray(body_a, int), np.asarray(body_b, int)
    f = np.asarray(force, float).reshape(-1, 2)
    touch = np.zeros(tracer, bool)
    touch[a[(b == tracer) & (a >= 0)]] = True
    link = (a >= 0) & (b >= 0) & (a != tracer) & (b != tracer)
    link &= np.hypot(f[:, 0], f[:, 1]) >= threshold
    graph = coo_matrix((np.ones(int(link.sum())), (a[link], b[link])), shape=(tracer, tracer))
    _, label = connected_components(graph, directed=False)
    return np.isin(label, np.unique(label[touch]))


def _bottleneck(a, b, mag, tracer) -> float:
    """Maximin contact force over paths from the tracer to a ring [N] (0 if none)."""
    ring = {INNER_RING: tracer + 1, OUTER_RING: tracer + 2}
    parent = list(range(tracer + 3))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    usable = ((a >= 0) | np.isin(a, list(ring))) & (b >= 0)
    for k in np.flatnonzero(usable)[np.argsort(-mag[usable], kind="stable")]:
        i, j = ring.get(int(a[k]), int(a[k])), int(b[k])
        parent[root(i)] = root(j)
        if root(tracer) in (root(tracer + 1), root(tracer + 2)):
            return float(mag[k])
    return 0.0


@dataclass(frozen=True)
class LoadSplitSeries:
    """:class:`LoadSplit` of every snapshot of a run, as arrays.

    Attributes
    ----------
    time : (m,) ndarray
        Snapshot times [s].
    drag, inner_ring, outer_ring, pins, outside, plate, spin : (m,) ndarray
        The fields of :class:`LoadSplit` per snapshot [N].
    cluster : (m,) ndarray of int
        Pushed-cluster sizes [-].
    threshold, bottleneck : (m,) ndarray
        Link threshold and maximin tracer-ring force [N].
    spans : (m,) ndarray of bool
        Whether the strong cluster reaches a ring.
    """

    time: np.ndarray
    drag: np.ndarray
    inner_ring: np.ndarray
    outer_ring: np.ndarray
    pins: np.ndarray
    outside: np.ndarray
    plate: np.ndarray
    spin: np.ndarray
    cluster: np.ndarray
    threshold: np.ndarray
    bottleneck: np.ndarray
    spans: np.ndarray

    @property
    def plate_fraction(self) -> float:
        """Share of the summed drag the plate friction of the pushed clusters carries [-]."""
        return float(self.plate.sum() / self.drag.sum()) if self.drag.sum() else float("nan")


def run_load_split(path, *, threshold_factor: float = 1.0) -> LoadSplitSeries:
    """Apply :func:`load_split` to every snapshot of a DEM run file.

    Parameters
    ----------
    path : path-like
        A run file (finished, or its ``.part`` view of the last checkpoint).
    threshold_factor : float
        Link threshold as a multiple of each snapshot's mean disk-disk contact force, > 0.

    Returns
    -------
    LoadSplitSeries
        One entry per snapshot, in time order.
    """
    require(threshold_factor > 0, f"threshold_factor = {threshold_factor} must be > 0")
    rows, times = [], []
    for tracer, g in _snapshots(path):
        a, b, f, p = (
            g[n][()] for n in ("contact_body_a", "contact_body_b", "contact_force", "contact_point")
        )
        pair = (a >= 0) & (b >= 0) & (a != tracer) & (b != tracer)
        mean = float(np.hypot(*f[pair].T).mean()) if pair.any() else 0.0
        x_t = g["position"][tracer]
        rows.append(load_split(a, b, p, f, x_t, threshold=threshold_factor * mean))
        times.append(float(g.attrs["time"]))
    require(rows, f"{path}: has no snapshots")
    cols = {n: np.array([getattr(r, n) for r in rows]) for n in LoadSplit.__dataclass_fields__}
    return LoadSplitSeries(np.array(times), **cols)


@dataclass(frozen=True)
class TracerContacts:
    """The tracer's individual contact forces over a run's snapshots, each scaled by its run mean.

    Attributes
    ----------
    drag : (c,) ndarray
        Every contact's force on the tracer along the drive (its torque about the cell's
        centre over r_T, the gauge's component), pooled over the snapshots, over its run mean
        [-].  The drag D of a snapshot is their sum, so these are the terms the gauge adds up.
    normal : (c,) ndarray
        The same contacts' normal force magnitudes over their run mean [-] (the quantity of
        the exponential law of Radjai et al. 1996 and Mueth et al. 1998).
    count : (m,) ndarray of int
        Contacts on the tracer, n, in each snapshot [-].
    total : (m,) ndarray
        The snapshot's drag D = the sum of its contacts' drag components, over its run mean
        [-] (the instantaneous sum, before the gauge's spring).
    drag_mean, normal_mean : float
        The run means that scale ``drag`` and ``normal`` [N].
    time : (m,) ndarray
        Snapshot times [s] (NaN when not given).
    """

    drag: np.ndarray
    normal: np.ndarray
    count: np.ndarray
    total: np.ndarray
    drag_mean: float
    normal_mean: float
    time: np.ndarray


def tracer_contacts(
    snapshots: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    tracer: int,
    time=None,
) -> TracerContacts:
    """Pool the tracer's contact forces over snapshots, each kind scaled by its mean.

    Parameters
    ----------
    snapshots : list of (body_a, body_b, force, normal_force, tracer_position)
        Per snapshot, as for :func:`load_split`: contact partners (k,), force on B by A
        (k, 2) [N], normal force magnitude (k,) [N] and the tracer's centre (2,) [m].
    tracer : int
        The tracer's body index (the number of disks; given, since a snapshot with no
        contact on the tracer cannot tell it).
    time : (m,) array_like, optional
        The snapshots' times [s], kept as ``time``.

    Returns
    -------
    TracerContacts
        NaN-free but for ``time`` when not given; ``drag`` and ``normal`` are empty (and
        their means NaN) when no snapshot has a contact on the tracer.

    Examples
    --------
    Tracer at (10, 0) m, drive along +y: two contacts, 1 N and 3 N along y, then one of 2 N.

    >>> s1 = (np.array([0, 1]), np.array([2, 2]), np.array([[0.0, 1.0], [0.5, 3.0]]),
    ...       np.array([1.0, 3.0]), (10.0, 0.0))
    >>> s2 = (np.array([-2]), np.array([2]), np.array([[0.0, 2.0]]), np.array([2.0]),
    ...       (10.0, 0.0))
    >>> c = tracer_contacts([s1, s2], tracer=2)
    >>> c.drag.tolist(), c.count.tolist(), c.total.tolist()
    ([0.5, 1.5, 1.0], [2, 1], [1.3333333333333333, 0.6666666666666666])
    """
    require(
        time is None or np.size(time) == len(snapshots), "time must have one entry per snapshot"
    )
    drags, normals, counts, totals = [], [], [], []
    for a, b, f, fn, x_t in snapshots:
        a, b = np.asarray(a, int), np.asarray(b, int)
        f = np.asarray(f, float).reshape(-1, 2)
        fn = np.asarray(fn, float).reshape(-1)
        x_t = np.asarray(x_t, float)
        require(a.shape == b.shape == f.shape[:1] == fn.shape, "contacts must have k rows")
        r_t = float(np.hypot(*x_t))
        require(r_t > 0, "tracer_position must not be the cell's centre")
        on_t = b == tracer  # bodies are ordered a < b and the tracer has the largest index
        d = (x_t[0] * f[on_t, 1] - x_t[1] * f[on_t, 0]) / r_t
        drags.append(d)
        normals.append(fn[on_t])
        counts.append(int(on_t.sum()))
        totals.append(float(d.sum()))
    drag = np.concatenate(drags) if drags else np.empty(0)
    normal = np.concatenate(normals) if normals else np.empty(0)
    d_mean = float(drag.mean()) if drag.size else float("nan")
    n_mean = float(normal.mean()) if normal.size else float("nan")
    total = np.array(totals, float)
    t_mean = float(total.mean()) if total.size else float("nan")
    return TracerContacts(
        drag / d_mean if drag.size else drag,
        normal / n_mean if normal.size else normal,
        np.array(counts, int),
        total / t_mean if total.size and t_mean else total,
        d_mean,
        n_mean,
        np.full(total.size, np.nan) if time is None else np.asarray(time, float).reshape(-1),
    )


def run_tracer_contacts(path, *, start: float = 0.0) -> TracerContacts:
    """Apply :func:`tracer_contacts` to the snapshots of a DEM run file from ``start`` on.

    Parameters
    ----------
    path : path-like
        A run file (finished, or its ``.part`` view of the last checkpoint).
    start : float
        Earliest snapshot time kept [s] (the end of the start-up).

    Returns
    -------
    TracerContacts
    """
    snaps, times, tracer = [], [], -1
    fields = ("contact_body_a", "contact_body_b", "contact_force", "contact_normal_force")
    for tracer, g in _snapshots(path):
        if float(g.attrs["time"]) < start:
            continue
        snaps.append((*(g[n][()] for n in fields), g["position"][tracer]))
        times.append(float(g.attrs["time"]))
    require(snaps, f"{path}: has no snapshots after t = {start:g} s")
    return tracer_contacts(snaps, tracer, times)


def _snapshots(path):
    """Yield (tracer index, snapshot group) of a run file's snapshots, in time order.

    A finished run file or its ``.part`` view of the last checkpoint; the tracer is the last
    body of ``/cell/radius``.
    """
    path = Path(path)
    target = path if path.exists() else partial_path(path)
    require(target.exists(), f"{path}: no such run file")
    with open_run(target) as h5:
        require("snapshots" in h5 and "cell" in h5, f"{target}: not a DEM run (no /snapshots)")
        tracer = int(h5["cell/radius"].shape[0]) - 1
        for k in range(int(h5["snapshots"].attrs.get("count", 0))):
            yield tracer, h5["snapshots"][f"{k:05d}"]
