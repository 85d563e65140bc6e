"""Force chains from the contact network, after Peters et al. (2005).

J. F. Peters, M. Muthuswamy, J. Wibowo and A. Tordesillas, "Characterization of force chains in
granular material", Phys. Rev. E 72, 041307 (2005).  Their criterion, applied per snapshot:

1. Particle stress.  ``sigma_i = -(1/A_i) sum_c sym(r_ic (x) f_ic)`` over the contacts ``c`` of
   particle ``i`` (``r_ic`` from the centre to the contact point, ``f_ic`` the force on ``i``,
   ``A_i`` its area); compression is positive.  In 2D the unit is N/m.
2. Candidates.  Particles whose major (most compressive) principal stress ``sigma_1`` exceeds the
   mean ``sigma_1`` over all particles.
3. Links.  Two touching candidates are linked when their branch vector lies within ``ANGLE``
   (45 deg) of the major principal direction of *both* particles.
4. Chains.  Connected components of the link graph with at least ``MIN_LENGTH`` (3) particles.

Peters et al. trace each chain as a path; taking connected components (step 4) also keeps
branched chains whole, a simplification that leaves straight chains unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

#: Largest angle between branch vector and major principal directions of a link [rad].
ANGLE = np.pi / 4
#: Fewest particles in a chain.
MIN_LENGTH = 3


@dataclass(frozen=True)
class ForceChains:
    """Chain membership and particle stresses of one snapshot.

    Parameters
    ----------
    chain : (n,) ndarray of int
        Chain id of each particle, ``-1`` for none; ids count from 0, largest chain first.
    major_stress : (n,) ndarray
        Major principal stress sigma_1 [N/m].
    major_direction : (n,) ndarray
        Angle of the major principal direction [rad], in [0, pi).
    count : int
        Number of chains.
    """

    chain: np.ndarray
    major_stress: np.ndarray
    major_direction: np.ndarray
    count: int


def particle_stress(
    positions: np.ndarray,
    radii: np.ndarray,
    body_a: np.ndarray,
    body_b: np.ndarray,
    point: np.ndarray,
    force: np.ndarray,
) -> np.ndarray:
    """Per-particle 2D stress tensors [N/m], compression positive.

    Parameters
    ----------
    positions : (n, 2) ndarray
        Particle centres [m].
    radii : (n,) ndarray
        Particle radii [m].
    body_a, body_b : (k,) ndarray of int
        Contact partners; negative indices (walls) get no tensor.
    point : (k, 2) ndarray
        Contact points [m].
    force : (k, 2) ndarray
        Force on B by A [N].

    Returns
    -------
    (n, 2, 2) ndarray
        ``-(1/A_i) sum_c sym(r_ic (x) f_ic)``.
    """
    n = positions.shape[0]
    sigma = np.zeros((n, 2, 2))
    for idx, sign in ((body_b, 1.0), (body_a, -1.0)):
        ok = idx >= 0
        r = point[ok] - positions[idx[ok]]
        outer = -sign * r[:, :, None] * force[ok][:, None, :]
        np.add.at(sigma, idx[ok], outer)
    sigma = 0.5 * (sigma + sigma.transpose(0, 2, 1))
    return sigma / (np.pi * radii**2)[:, None, None]


def force_chains(
    positions: np.ndarray,
    radii: np.ndarray,
    body_a: np.ndarray,
    body_b: np.ndarray,
    point: np.ndarray,
    force: np.ndarray,
) -> ForceChains:
    """Identify force chains by the Peters et al. (2005) criterion (module docstring).

    Parameters are as for :func:`particle_stress`.

    Examples
    --------
    Five disks in a straight column loaded between two walls form one chain; an unloaded
    sixth disk is in none:

    >>> import numpy as np
    >>> x = np.array([[0.0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [2, 3]])
    >>> a, b = np.array([-1, 0, 1, 2, 3, 4]), np.array([0, 1, 2, 3, 4, -2])
    >>> pts = np.column_stack([np.arange(6) - 0.5, np.zeros(6)])
    >>> f = np.tile([1.0, 0.0], (6, 1))
    >>> force_chains(x, np.full(6, 0.5), a, b, pts, f).chain
    array([ 0,  0,  0,  0,  0, -1])
    """
    sigma = particle_stress(positions, radii, body_a, body_b, point, force)
    values, vectors = np.linalg.eigh(sigma)
    major = values[:, 1]
    direction = vectors[:, :, 1]
    candidate = major > major.mean() if major.size else major.astype(bool)
    return _link(positions, body_a, body_b, candidate, major, direction)


def _link(positions, body_a, body_b, candidate, major, direction) -> ForceChains:
    n = positions.shape[0]
    ok = (body_a >= 0) & (body_b >= 0)
    a, b = body_a[ok], body_b[ok]
    keep = candidate[a] & candidate[b]
    a, b = a[keep], b[keep]
    branch = positions[b] - positions[a]
    branch /= np.maximum(np.linalg.norm(branch, axis=1), 1e-300)[:, None]
    cos_min = np.cos(ANGLE) - 1e-12
    aligned = (np.abs(np.einsum("ij,ij->i", branch, direction[a])) >= cos_min) & (
        np.abs(np.einsum("ij,ij->i", branch, direction[b])) >= cos_min
    )
    a, b = a[aligned], b[aligned]
    graph = coo_matrix((np.ones(a.size), (a, b)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    size = np.bincount(label, minlength=n)
    in_chain = (size[label] >= MIN_LENGTH) & candidate
    roots = np.unique(label[in_chain])
    roots = roots[np.argsort(-size[roots], kind="stable")]
    new_id = np.full(n, -1)
    new_id[roots] = np.arange(roots.size)
    chain = np.where(in_chain, new_id[label], -1)
    angle = np.mod(np.arctan2(direction[:, 1], direction[:, 0]), np.pi)
    return ForceChains(chain, major, angle, int(roots.size))
