"""Preparation of the initial packing: seeded, isotropic, homogeneous and free of overlaps.

The protocol is a quench from random positions, as in O'Hern et al., PRE 68, 011306 (2003):
disk centres are drawn uniformly (by area) in the annulus, then the radii are grown in a few
stages from a dilute packing to the target and, at each stage, overlaps are removed by a
position-based relaxation (every overlapping pair is pushed apart along its centre line, each
disk by half the overlap; disks are projected back inside the rings and out of the tracer and
pins).  Below jamming (phi_J ~ 0.84 for 50/50 bidisperse disks) the relaxation reaches zero
overlap; it is run with the radii inflated by ``GAP`` so that the final packing has a positive gap
at every near contact.  Random initial positions make the packing homogeneous and isotropic;
relaxing at the target density leaves it unstressed (pymunk starts with no contacts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits

from .scene import SceneError

#: Relative radius inflation during relaxation: final surface gaps are >= ~GAP * r.
GAP = 1e-3
#: Packing fractions of the growth stages before the target.
_STAGES = (0.40, 0.55, 0.62, 0.66, 0.69, 0.72, 0.74, 0.76, 0.78)
#: Jacobi clean-up sweeps allowed per stage, and at the final (target) stage.
_SWEEPS, _FINAL_SWEEPS = 200, 2000
#: Fresh random starts (drawn from the same generator) before giving up.
ATTEMPTS = 4


@dataclass(frozen=True)
class Obstacle:
    """A fixed circular obstacle the packing must avoid (tracer, pin).

    Parameters
    ----------
    x, y : float
        Centre [m].
    radius : float
        Radius [m].
    """

    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class Packing:
    """An overlap-free packing of disks in an annulus.

    Parameters
    ----------
    positions : (n, 2) ndarray
        Disk centres [m], origin at the cell centre.
    radii : (n,) ndarray
        Disk radii [m].
    packing_fraction : float
        Sum of disk areas over the annulus area [1].
    min_gap : float
        Smallest surface-to-surface gap to another disk, a ring or an obstacle [m] (> 0).
    """

    positions: np.ndarray
    radii: np.ndarray
    packing_fraction: float
    min_gap: float


def disk_radii(
    count: int, diameters: tuple[float, float], fraction_small: float, rng: np.random.Generator
) -> np.ndarray:
    """Radii [m] of a bidisperse mix: round(count*fraction_small) small disks, in random order."""
    n_small = int(round(count * fraction_small))
    radii = np.where(np.arange(count) < n_small, diameters[0] / 2, diameters[1] / 2)
    return rng.permutation(radii)


def prepare_packing(
    radii: np.ndarray,
    inner: float,
    outer: float,
    obstacles: tuple[Obstacle, ...],
    rng: np.random.Generator,
) -> Packing:
    """Place disks of the given radii in the annulus ``inner < r < outer`` without overlaps.

    Parameters
    ----------
    radii : (n,) ndarray
        Disk radii [m].
    inner, outer : float
        Ring radii [m].
    obstacles : tuple of Obstacle
        Fixed circles to keep clear of.
    rng : numpy.random.Generator
        Source of the random initial positions (the packing is a pure function of its state).

    Raises
    ------
    SceneError
        If the relaxation cannot remove every overlap (the requested density is too close to
        jamming); the message gives the largest overlap left.
    """
    area = np.pi * (outer**2 - inner**2)
    target = float(np.sum(np.pi * radii**2) / area)
    for _ in range(ATTEMPTS):
        pos = _random_positions(radii.size, inner, outer, rng)
        left = _grow(pos, radii, target, inner, outer, obstacles)
        if left == 0:
            gap = _min_gap(pos, radii, inner, outer, obstacles)
            return Packing(pos, radii.copy(), target, gap)
    raise SceneError(
        f"packing fraction {target:.4f} could not be prepared without overlaps in "
        f"{ATTEMPTS} attempts (largest overlap left {left:.2e} m); lower it or "
        "widen the annulus (narrow cells jam earlier; the paper's cell reaches 0.80)"
    )


def _grow(pos, radii, target, inner, outer, obstacles) -> float:
    """Grow radii stage by stage to the target, relaxing each time; return the overlap left."""
    for stage in [s for s in _STAGES if s < target] + [target]:
        final = stage == target
        left = _relax(
            pos,
            radii * np.sqrt(stage / target) * (1 + GAP),
            inner,
            outer,
            obstacles,
            _FINAL_SWEEPS if final else _SWEEPS,
        )
    return left


def _random_positions(n: int, inner: float, outer: float, rng: np.random.Generator) -> np.ndarray:
    r = np.sqrt(rng.uniform(inner**2, outer**2, n))
    phi = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)])


def _relax(
    pos: np.ndarray,
    rad: np.ndarray,
    inner: float,
    outer: float,
    obstacles: tuple[Obstacle, ...],
    sweeps: int,
) -> float:
    """Remove overlaps in place; return the largest overlap left (0 if none).

    An L-BFGS minimisation of the harmonic overlap energy does the bulk of the work; Jacobi
    projection sweeps then clear what is left to a tolerance at which the inflated radii still
    leave a real gap.
    """
    skin = 0.5 * float(rad.max())
    tol = 0.25 * GAP * float(rad.min())  # an inflated overlap below this is still a real gap
    _minimise(pos, rad, inner, outer, obstacles, skin)
    ref = pos.copy()
    pairs = _pairs(pos, rad, skin)
    for _ in range(sweeps):
        if np.max(np.abs(pos - ref)) > skin / 2:
            ref[:] = pos
            pairs = _pairs(pos, rad, skin)
        worst = _sweep(pos, rad, pairs, inner, outer, obstacles)
        if worst <= tol:
            return 0.0
    return worst


def _minimise(pos, rad, inner, outer, obstacles, skin, rounds: int = 6) -> None:
    """L-BFGS on E = sum(overlap^2)/2 over pairs, rings and obstacles (neighbour list + skin)."""
    # L-BFGS-B's small BLAS calls are ~25x slower with OpenBLAS threads competing for a busy
    # CPU (measured on this 2-core machine: 4.1 s instead of 0.15 s for one preparation).
    with threadpool_limits(limits=1, user_api="blas"):
        for _ in range(rounds):
            pairs = _pairs(pos, rad, skin)
            x0 = pos.ravel().copy()
            res = minimize(
                _energy,
                x0,
                jac=True,
                method="L-BFGS-B",
                args=(rad, pairs, inner, outer, obstacles),
                options={"maxiter": 2000, "gtol": 1e-14, "ftol": 1e-30},
            )
            moved = np.max(np.abs(res.x - x0))
            pos[:] = res.x.reshape(pos.shape)
            if moved < skin / 2:
                return


def _energy(x, rad, pairs, inner, outer, obstacles) -> tuple[float, np.ndarray]:
    """E = sum(overlap^2)/2 [m^2] and its gradient at positions ``x`` (flat)."""
    pos = x.reshape(-1, 2)
    grad = np.zeros_like(pos)
    i, j = pairs[:, 0], pairs[:, 1]
    d = pos[j] - pos[i]
    dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)
    over = np.maximum(rad[i] + rad[j] - dist, 0.0)
    g = (over / dist)[:, None] * d
    np.add.at(grad, i, g)
    np.add.at(grad, j, -g)
    energy = 0.5 * float(np.sum(over * over))
    r = np.maximum(np.hypot(pos[:, 0], pos[:, 1]), 1e-300)
    wall = np.maximum(inner + rad - r, 0.0) - np.maximum(r - outer + rad, 0.0)
    energy += 0.5 * float(np.sum(wall * wall))
    grad -= (wall / r)[:, None] * pos
    for ob in obstacles:
        d = pos - (ob.x, ob.y)
        dist = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)
        over = np.maximum(ob.radius + rad - dist, 0.0)
        energy += 0.5 * float(np.sum(over * over))
        grad -= (over / dist)[:, None] * d
    return energy, grad.ravel()


def _pairs(pos: np.ndarray, rad: np.ndarray, skin: float) -> np.ndarray:
    tree = cKDTree(pos)
    return tree.query_pairs(2 * float(rad.max()) + skin, output_type="ndarray")


def _sweep(pos, rad, pairs, inner, outer, obstacles) -> float:
    """One Jacobi sweep of overlap removal; returns the largest overlap found before it."""
    i, j = pairs[:, 0], pairs[:, 1]
    d = pos[j] - pos[i]
    dist = np.hypot(d[:, 0], d[:, 1])
    over = rad[i] + rad[j] - dist
    hit = over > 0
    worst = float(over[hit].max()) if hit.any() else 0.0
    if hit.any():
        push = (0.5 * over[hit] / np.maximum(dist[hit], 1e-300))[:, None] * d[hit]
        move = np.zeros_like(pos)
        np.add.at(move, i[hit], -push)
        np.add.at(move, j[hit], push)
        pos += 0.6 * move
    worst = max(worst, _confine(pos, rad, inner, outer, obstacles))
    return worst


def _confine(pos, rad, inner, outer, obstacles) -> float:
    """Project disks inside the rings and out of obstacles; return the largest violation."""
    r = np.hypot(pos[:, 0], pos[:, 1])
    lo, hi = inner + rad, outer - rad
    worst = float(max(np.max(lo - r), np.max(r - hi), 0.0))
    target = np.clip(r, lo, hi)
    pos *= (target / r)[:, None]
    for ob in obstacles:
        d = pos - (ob.x, ob.y)
        dist = np.hypot(d[:, 0], d[:, 1])
        over = ob.radius + rad - dist
        hit = over > 0
        if hit.any():
            worst = max(worst, float(over[hit].max()))
            pos[hit] += (over[hit] / dist[hit])[:, None] * d[hit]
    return worst


def _min_gap(pos, rad, inner, outer, obstacles) -> float:
    pairs = _pairs(pos, rad, 0.0)
    d = pos[pairs[:, 1]] - pos[pairs[:, 0]]
    gaps = [np.hypot(d[:, 0], d[:, 1]) - rad[pairs[:, 0]] - rad[pairs[:, 1]]]
    r = np.hypot(pos[:, 0], pos[:, 1])
    gaps += [r - rad - inner, outer - rad - r]
    for ob in obstacles:
        gaps.append(np.hypot(pos[:, 0] - ob.x, pos[:, 1] - ob.y) - rad - ob.radius)
    return float(min(np.min(g) for g in gaps if g.size))
