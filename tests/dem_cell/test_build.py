"""Preparation: requested gamma, no overlaps, homogeneous and isotropic, seeded."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from analysis.errors import InputError
from dem_cell.build import Obstacle, disk_radii, prepare_packing

R1, R2, D = 0.105, 0.254, (0.00744, 0.00876)
AREA = np.pi * (R2**2 - R1**2)
OBSTACLES = (Obstacle(0.1795, 0.0, 0.00625), Obstacle(-0.1795, 0.0, 0.00625))


def packing(gamma, seed=1, inner=R1, outer=R2, obstacles=OBSTACLES):
    area = np.pi * (outer**2 - inner**2)
    mean_area = np.pi / 4 * (D[0] ** 2 + D[1] ** 2) / 2
    rng = np.random.default_rng(seed)
    radii = disk_radii(int(round(gamma * area / mean_area)), D, 0.5, rng)
    return prepare_packing(radii, inner, outer, obstacles, rng)


def overlaps(p, inner=R1, outer=R2):
    """Independent brute-force check (KD-tree pairs): the largest overlap anywhere [m]."""
    pairs = cKDTree(p.positions).query_pairs(2 * p.radii.max(), output_type="ndarray")
    d = np.linalg.norm(p.positions[pairs[:, 0]] - p.positions[pairs[:, 1]], axis=1)
    worst = np.max(p.radii[pairs[:, 0]] + p.radii[pairs[:, 1]] - d, initial=-1)
    r = np.linalg.norm(p.positions, axis=1)
    worst = max(worst, np.max(inner + p.radii - r), np.max(r + p.radii - outer))
    for ob in OBSTACLES:
        dist = np.linalg.norm(p.positions - (ob.x, ob.y), axis=1)
        worst = max(worst, np.max(ob.radius + p.radii - dist))
    return worst


@pytest.fixture(scope="module")
def paper_packing():
    """The paper's packing fraction in its cell, prepared once for the read-only checks."""
    return packing(0.754)


class TestPreparePacking:
    @pytest.mark.parametrize("gamma", [0.56, 0.66, 0.76])
    def test_requested_gamma_without_overlaps(self, gamma):
        p = packing(gamma)
        # gamma differs from the request only by the rounding of the disk count
        assert abs(p.packing_fraction - gamma) <= 0.5 * np.pi * (D[1] / 2) ** 2 / AREA
        assert p.packing_fraction == pytest.approx(np.sum(np.pi * p.radii**2) / AREA)
        assert p.min_gap > 0 and overlaps(p) < 0

    def test_largest_reachable_gamma(self):
        """0.80 is the validated maximum (MAX_PACKING_FRACTION) in the paper's cell."""
        assert overlaps(packing(0.80)) < 0

    def test_too_dense_fails_with_a_hint(self):
        with pytest.raises(InputError, match="could not be prepared without overlaps"):
            packing(0.79, inner=0.03, outer=0.06, obstacles=())

    def test_homogeneous_radial_and_angular_profiles(self, paper_packing):
        """Truth: a homogeneous packing has the same number density in every radial ring and
        angular sector (away from the wall layers); tolerance 3 Poisson sigmas (packings are
        sub-Poissonian, so this is conservative)."""
        p = paper_packing
        r = np.linalg.norm(p.positions, axis=1)
        inside = (r > R1 + 2 * D[1]) & (r < R2 - 2 * D[1])
        edges = np.linspace(R1 + 2 * D[1], R2 - 2 * D[1], 6)
        counts, _ = np.histogram(r[inside], edges)
        expected = inside.sum() * np.diff(edges**2) / (edges[-1] ** 2 - edges[0] ** 2)
        assert np.all(np.abs(counts - expected) < 3 * np.sqrt(expected))
        phi = np.arctan2(p.positions[:, 1], p.positions[:, 0])
        sectors, _ = np.histogram(phi, np.linspace(-np.pi, np.pi, 9))
        assert np.all(np.abs(sectors - sectors.mean()) < 3 * np.sqrt(sectors.mean()))

    def test_isotropic_fabric(self, paper_packing):
        """Near-neighbour bond directions, in the local radial/tangential basis and away from
        the walls, have an isotropic fabric: |F_rr - F_tt| < 0.05 (sampling error ~0.02)."""
        p = paper_packing
        pairs = cKDTree(p.positions).query_pairs(2 * p.radii.max() * 1.05, output_type="ndarray")
        i, j = pairs.T
        d = p.positions[j] - p.positions[i]
        gap = np.linalg.norm(d, axis=1) - p.radii[i] - p.radii[j]
        mid = 0.5 * (p.positions[i] + p.positions[j])
        rm = np.linalg.norm(mid, axis=1)
        keep = (gap < 0.05 * D[0]) & (rm > R1 + 3 * D[1]) & (rm < R2 - 3 * D[1])
        n = d[keep] / np.linalg.norm(d[keep], axis=1)[:, None]
        radial = mid[keep] / rm[keep][:, None]
        f_rr = np.mean(np.einsum("ij,ij->i", n, radial) ** 2)
        assert keep.sum() > 2000 and abs(2 * f_rr - 1) < 0.05

    def test_same_seed_same_packing(self):
        a, b = packing(0.7, seed=3), packing(0.7, seed=3)
        np.testing.assert_array_equal(a.positions, b.positions)
        assert not np.array_equal(a.positions, packing(0.7, seed=4).positions)
