"""Force-chain criterion (Peters et al. 2005) on hand-built contact networks."""

import numpy as np
import pytest

from dem_cell.chains import force_chains, particle_stress


def column(k, y=0.0, start=0, force=1.0):
    """k unit-spaced disks along x at height y, loaded end to end between two walls."""
    x = np.column_stack([np.arange(k, dtype=float), np.full(k, y)])
    a = np.array([-1, *range(start, start + k)])
    b = np.array([*range(start, start + k), -2])
    pts = np.column_stack([np.arange(k + 1) - 0.5, np.full(k + 1, y)])
    return x, a, b, pts, np.tile([force, 0.0], (k + 1, 1))


class TestParticleStress:
    def test_diametral_compression(self):
        """Truth: two opposite forces F on a disk of radius R give sigma_xx = 2 R F / (pi R^2)."""
        x = np.zeros((1, 2))
        a, b = np.array([-1, 0]), np.array([0, -2])
        pts = np.array([[-0.5, 0.0], [0.5, 0.0]])
        f = np.array([[2.0, 0.0], [2.0, 0.0]])  # wall pushes +x on the disk; disk pushes wall +x
        sigma = particle_stress(x, np.array([0.5]), a, b, pts, f)[0]
        np.testing.assert_allclose(sigma, [[2 * 0.5 * 2.0 / (np.pi * 0.25), 0], [0, 0]])


class TestForceChains:
    def test_straight_loaded_column_is_one_chain(self):
        x, a, b, pts, f = column(7)
        rattler = np.array([[3.0, 5.0]])
        out = force_chains(np.vstack([x, rattler]), np.full(8, 0.5), a, b, pts, f)
        assert out.count == 1
        np.testing.assert_array_equal(out.chain, [0] * 7 + [-1])
        np.testing.assert_allclose(out.major_direction[:7], 0.0, atol=1e-12)

    def test_two_columns_are_two_chains_largest_first(self):
        x1, a1, b1, p1, f1 = column(3, y=0.0, force=2.0)
        x2, a2, b2, p2, f2 = column(5, y=4.0, start=3, force=2.0)
        x = np.vstack([x1, x2, [[10.0, 10.0]]])
        out = force_chains(
            x,
            np.full(9, 0.5),
            np.concatenate([a1, a2]),
            np.concatenate([b1, b2]),
            np.vstack([p1, p2]),
            np.vstack([f1, f2]),
        )
        assert out.count == 2
        np.testing.assert_array_equal(out.chain, [1, 1, 1, 0, 0, 0, 0, 0, -1])

    def test_two_particles_are_not_a_chain(self):
        x, a, b, pts, f = column(2)
        out = force_chains(np.vstack([x, [[0.0, 5.0]]]), np.full(3, 0.5), a, b, pts, f)
        assert out.count == 0 and np.all(out.chain == -1)

    def test_side_contact_across_stress_direction_is_not_linked(self):
        """A disk pressed sideways (stress along y) against a column (stress along x) is a
        candidate but its branch vector is 90 deg from the column's stress: no link."""
        x, a, b, pts, f = column(5)
        side = np.array([[2.0, 1.0]])
        a = np.append(a, 2)
        b = np.append(b, 5)
        pts = np.vstack([pts, [[2.0, 0.5]]])
        f = np.vstack([f, [[0.0, 1.0]]])
        a, b = np.append(a, 5), np.append(b, -3)  # wall above holds it
        pts, f = np.vstack([pts, [[2.0, 1.5]]]), np.vstack([f, [[0.0, 1.0]]])
        out = force_chains(
            np.vstack([x, side, [[9.0, 9.0]], [[9.0, -9.0]]]), np.full(8, 0.5), a, b, pts, f
        )
        assert out.chain[5] == -1 and out.count == 1

    @pytest.mark.parametrize("angle", [0.3, 1.2, 2.5])
    def test_rotation_invariant(self, angle):
        x, a, b, pts, f = column(6)
        c, s = np.cos(angle), np.sin(angle)
        rot = np.array([[c, -s], [s, c]])
        x = np.vstack([x, [[2.0, 4.0]]])
        out = force_chains(x @ rot.T, np.full(7, 0.5), a, b, pts @ rot.T, f @ rot.T)
        np.testing.assert_array_equal(out.chain, [0] * 6 + [-1])
