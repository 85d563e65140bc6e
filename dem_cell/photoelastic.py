"""Synthetic photoelastic images: a snapshot as a dark-field circular polariscope shows it.

Each disk is a thin elastic plate loaded by point forces on its rim -- its contact forces as the
snapshot stores them.  Its in-plane stress is the superposition of one Flamant (point-load)
field per force plus the uniform stress that leaves the rim traction-free, the forward model of
Puckett & Daniels, PRL 110, 058001 (2013), and of the force solver PeGS (Daniels, Kollmer &
Puckett, Rev. Sci. Instrum. 88, 051808 (2017)); the polariscope shows
``I = sin^2(pi t (sigma_1 - sigma_2) / f_sigma)`` at every pixel.  :func:`render` evaluates all
pixels of all disks as a few array operations, without a Python loop over pixels or disks.
The design, the default fringe constant and why this does not use the ``photoelastimetry``
package are in ``docs/photoelastic.md``; a stored snapshot as the lab sees it, shown and saved,
is :mod:`dem_cell.polariscope`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Stress-optic coefficient (material fringe value) f_sigma [N/m] of a PSM-4-class polyurethane
#: at :data:`REFERENCE_WAVELENGTH`: the value in PeGS's example parameters (``fsigma = 141``).
FRINGE_CONSTANT = 141.0
#: Wavelength [m] at which a fringe constant is quoted (green, the monochrome image).
REFERENCE_WAVELENGTH = 540e-9
#: Red, green and blue wavelengths [m] of the white-light image; f_sigma scales with lambda.
WHITE_LIGHT = (630e-9, 540e-9, 460e-9)
#: Load-point distance below which the stress saturates, as a fraction of the radius: there the
#: fringes are far finer than any pixel, and a pixel centre on a load point must stay finite.
CORE = 1e-3
#: Array elements per chunk of :func:`render` (disks x patch pixels x loads), to bound memory.
CHUNK = 2_000_000


@dataclass(frozen=True)
class RimLoads:
    """Contact forces as point loads on the rims of the disks that carry them.

    Parameters
    ----------
    body : (k,) ndarray of int
        Index of the loaded disk (0..n-1 medium disks, n the tracer).
    direction : (k, 2) ndarray
        Unit vector from that disk's centre to the load point [1].
    force : (k, 2) ndarray
        Force on that disk at the load point [N].
    """

    body: np.ndarray
    direction: np.ndarray
    force: np.ndarray

    def total(self, count: int) -> np.ndarray:
        """Sum of the forces on each of ``count`` disks, (count, 2) [N]."""
        return np.stack(
            [np.bincount(self.body, self.force[:, i], minlength=count) for i in (0, 1)], axis=1
        )


@dataclass(frozen=True)
class Stress:
    """In-plane stress tensor at a set of points (tension positive).

    Parameters
    ----------
    xx, yy, xy : ndarray
        Components sigma_xx, sigma_yy, sigma_xy [Pa].
    """

    xx: np.ndarray
    yy: np.ndarray
    xy: np.ndarray

    @property
    def difference(self) -> np.ndarray:
        """Principal stress difference sigma_1 - sigma_2 >= 0 [Pa]."""
        return np.hypot(self.xx - self.yy, 2 * self.xy)


@dataclass(frozen=True)
class Photoelastic:
    """A rendered polariscope image.

    Parameters
    ----------
    image : (N, N) or (N, N, 3) ndarray of float32
        Intensity in [0, 1]; row 0 is the top (largest y), as an image is stored.
    extent : tuple of float
        ``(x_min, x_max, y_min, y_max)`` of the image's outer pixel edges [m].
    owner : (N, N) ndarray of int
        Body index whose interior holds each pixel centre, -1 for none [1].
    fringe_constant : float
        f_sigma used, at :data:`REFERENCE_WAVELENGTH` [N/m].
    """

    image: np.ndarray
    extent: tuple[float, float, float, float]
    owner: np.ndarray
    fringe_constant: float


def rim_loads(
    body_a: np.ndarray, body_b: np.ndarray, normal: np.ndarray, force: np.ndarray
) -> RimLoads:
    """Each stored contact as one load on each disk it touches.

    Parameters
    ----------
    body_a, body_b : (k,) ndarray of int
        Contact bodies, ``a < b``; walls are negative (``docs/hdf5.md``).
    normal : (k, 2) ndarray
        Unit contact normal from a to b [1].
    force : (k, 2) ndarray
        Force on b by a [N].

    Returns
    -------
    RimLoads
        Body b carries ``force`` at ``-normal`` from its centre, body a (if a disk) ``-force``
        at ``+normal``; loads on walls and pins are dropped.

    Notes
    -----
    The load point is put on the rim along the normal rather than at the stored contact point,
    which lies midway into the overlap: the Flamant solution needs the load on the boundary.
    """
    on_a = body_a >= 0
    return RimLoads(
        np.concatenate([body_b, body_a[on_a]]).astype(np.intp),
        np.concatenate([-normal, normal[on_a]]),
        np.concatenate([force, -force[on_a]]),
    )


def disk_stress(
    points: np.ndarray, direction: np.ndarray, force: np.ndarray, radius: float, thickness: float
) -> Stress:
    """Stress in a disk loaded by point forces on its rim.

    Parameters
    ----------
    points : (..., 2) ndarray
        Where to evaluate, relative to the disk centre [m].
    direction : (k, 2) ndarray
        Unit vectors from the centre to the load points [1].
    force : (k, 2) ndarray
        Forces on the disk [N]; for a traction-free rim they must balance (sum and torque 0).
    radius, thickness : float
        Disk radius R and thickness t [m].

    Returns
    -------
    Stress
        Components at ``points`` [Pa].

    Notes
    -----
    One Flamant field per load, ``sigma = -(2 / (pi t)) (F . d) d d^T / |d|^4`` with ``d`` the
    vector from the load point to the field point, plus the isotropic tension
    ``sum_k N_k / (pi D t)`` (N_k the inward normal component of load k, D = 2R), which cancels
    the uniform rim pressure left by the Flamant fields of balanced loads (Frocht,
    *Photoelasticity* II, 1948; Puckett & Daniels 2013).  Only the Flamant part reaches
    ``sigma_1 - sigma_2``.  For two opposite loads P along a diameter the centre has
    ``sigma_1 - sigma_2 = 8 P / (pi D t)``.

    Examples
    --------
    >>> s = disk_stress(np.zeros(2), np.array([[0, 1], [0, -1]]),
    ...                 np.array([[0, -1.0], [0, 1.0]]), 0.5, 1.0)
    >>> bool(np.isclose(s.difference, 8 / np.pi))
    True
    """
    points, direction, force = (np.asarray(a, float) for a in (points, direction, force))
    return _stress(
        points[..., None, 0],
        points[..., None, 1],
        radius * direction[:, 0],
        radius * direction[:, 1],
        force[:, 0],
        force[:, 1],
        radius,
        thickness,
    )


def intensity(
    difference: np.ndarray,
    thickness: float,
    fringe_constant: float = FRINGE_CONSTANT,
    wavelengths: tuple[float, ...] | None = None,
) -> np.ndarray:
    """Dark-field circular-polariscope intensity ``sin^2(pi t (sigma_1 - sigma_2) / f_sigma)``.

    Parameters
    ----------
    difference : ndarray
        sigma_1 - sigma_2 [Pa].
    thickness : float
        Disk thickness t [m].
    fringe_constant : float
        f_sigma at :data:`REFERENCE_WAVELENGTH` [N/m].
    wavelengths : tuple of float, optional
        Wavelengths [m], one output channel each (last axis); f_sigma is proportional to the
        wavelength.  Default: one monochrome image at the reference wavelength.

    Returns
    -------
    ndarray
        Intensity in [0, 1] (incident intensity 1), ``difference``'s shape (plus channels).
    """
    order = thickness * np.asarray(difference) / fringe_constant  # fringe order N
    if wavelengths is None:
        return np.sin(np.pi * order) ** 2
    scale = REFERENCE_WAVELENGTH / np.asarray(wavelengths, float)
    return np.sin(np.pi * order[..., None] * scale) ** 2


def render(
    position: np.ndarray,
    radius: np.ndarray,
    loads: RimLoads,
    *,
    thickness: float,
    window: tuple[float, float, float, float],
    pixels: int,
    fringe_constant: float = FRINGE_CONSTANT,
    wavelengths: tuple[float, ...] | None = None,
) -> Photoelastic:
    """Polariscope image of disks loaded on their rims.

    Parameters
    ----------
    position : (n, 2) ndarray
        Disk centres [m].
    radius : (n,) ndarray
        Disk radii [m].
    loads : RimLoads
        Point loads on the rims (:func:`rim_loads`); disks without any stay dark.
    thickness : float
        Disk thickness [m].
    window : tuple of float
        ``(x_min, x_max, y_min, y_max)`` [m], a square.
    pixels : int
        Image side N [px].
    fringe_constant : float
        f_sigma [N/m] (see :func:`intensity`).
    wavelengths : tuple of float, optional
        Channels' wavelengths [m] (see :func:`intensity`).

    Returns
    -------
    Photoelastic
        The image and, per pixel, the disk that owns it.

    Notes
    -----
    Every disk in the window gets the same square patch of pixels around it, and the stress of
    all patches, all pixels and all loads (padded with zero loads to the most any disk carries)
    is one broadcast array expression, in chunks of at most :data:`CHUNK` elements.  A pixel
    belongs to a disk if its centre is inside it; where the DEM's slight overlaps put a pixel in
    two disks, one of them (unspecified) owns it.
    """
    x0, x1, y0, y1 = window
    h = (x1 - x0) / pixels
    shape = (pixels, pixels) if wavelengths is None else (pixels, pixels, len(wavelengths))
    image, owner = np.zeros(shape, np.float32), np.full((pixels, pixels), -1, dtype=np.intp)
    disks = np.flatnonzero(
        (position[:, 0] + radius > x0)
        & (position[:, 0] - radius < x1)
        & (position[:, 1] + radius > y0)
        & (position[:, 1] - radius < y1)
    )
    if disks.size:
        side = int(np.ceil(2 * radius[disks].max() / h)) + 2
        direction, force = _padded(loads, disks, position.shape[0])
        parts = max(1, -(-disks.size * side * side * direction.shape[1] // CHUNK))
        for part in np.array_split(np.arange(disks.size), parts):
            idx = disks[part]
            rows, cols, who, diff = _patches(
                position[idx],
                radius[idx],
                direction[part],
                force[part],
                thickness,
                (x0, y1, h),
                side,
                pixels,
            )
            image[rows, cols] = intensity(diff, thickness, fringe_constant, wavelengths)
            owner[rows, cols] = idx[who]
    return Photoelastic(image, tuple(window), owner, fringe_constant)


def _patches(centre, radius, direction, force, thickness, grid, side, pixels):
    """Pixel rows, columns, disk (0..m-1) and sigma_1 - sigma_2 [Pa] inside m disks' patches.

    ``grid`` is (x of the left edge, y of the top edge, pixel size) [m].
    """
    x0, y1, h = grid
    col = np.floor((centre[:, 0] - radius - x0) / h).astype(np.intp)[:, None] + np.arange(side)
    row = np.floor((y1 - centre[:, 1] - radius) / h).astype(np.intp)[:, None] + np.arange(side)
    px = (x0 + (col + 0.5) * h - centre[:, 0, None])[:, None, :, None]
    py = (y1 - (row + 0.5) * h - centre[:, 1, None])[:, :, None, None]
    r, d, f = radius[:, None, None, None], direction[:, None, None], force[:, None, None]
    s = _stress(px, py, r * d[..., 0], r * d[..., 1], f[..., 0], f[..., 1], r, thickness)
    rows, cols = np.broadcast_arrays(row[:, :, None], col[:, None, :])
    keep = (
        (px[..., 0] ** 2 + py[..., 0] ** 2 < r[..., 0] ** 2)
        & (rows >= 0)
        & (rows < pixels)
        & (cols >= 0)
        & (cols < pixels)
    )
    who = np.broadcast_to(np.arange(centre.shape[0])[:, None, None], keep.shape)
    return rows[keep], cols[keep], who[keep], s.difference[keep]


def _padded(loads: RimLoads, disks: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Pack the loads of ``disks`` into (m, kmax, 2) arrays, zero-padded (no stress added)."""
    slot = np.full(count, -1, dtype=np.intp)
    slot[disks] = np.arange(disks.size)
    mine = slot[loads.body] >= 0
    who = slot[loads.body[mine]]
    order = np.argsort(who, kind="stable")
    who = who[order]
    rank = np.arange(who.size) - np.searchsorted(who, who)
    kmax = max(1, int(rank.max()) + 1) if who.size else 1
    direction, force = np.zeros((disks.size, kmax, 2)), np.zeros((disks.size, kmax, 2))
    direction[who, rank] = loads.direction[mine][order]
    force[who, rank] = loads.force[mine][order]
    return direction, force


def _stress(px, py, lx, ly, fx, fy, radius, thickness) -> Stress:
    """Flamant superposition over the last axis (loads), broadcast over the rest."""
    dx, dy = px - lx, py - ly
    rho2 = np.maximum(dx * dx + dy * dy, (CORE * radius) ** 2)
    c = -2.0 / (np.pi * thickness) * (fx * dx + fy * dy) / (rho2 * rho2)
    inward = -(fx * lx + fy * ly) / radius  # N_k, as (lx, ly) = R * direction
    iso = (inward / (2 * np.pi * radius * thickness)).sum(axis=-1)
    return Stress((c * dx * dx).sum(-1) + iso, (c * dy * dy).sum(-1) + iso, (c * dx * dy).sum(-1))
