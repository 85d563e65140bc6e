"""Where the drag goes: the load split of a hand-built network and of a tiny DEM run."""

import h5py
import numpy as np
import pytest

from dem_cell.load_paths import load_split, pushed_cluster, run_load_split
from dem_cell.runner import run_scene
from dem_cell.scene import load_scene

R = 10.0  # tracer radius [m]: tracer at (R, 0), so the drive direction there is +y
X_T = (R, 0.0)


def balanced_network():
    """Tracer (index 4) and four disks on the line x = R below it, with known plate torques.

    Disk 0 touches the tracer (3 N along the drive at (R, -0.5)) and the inner ring (0.7 N,
    radial: no torque); disk 1 is pushed by 0 (2 N) and held by the outer ring through a 1.6 N
    contact at r = R + 0.5 (1.68 N at r_T); disk 2 touches disk 1 weakly (0.1 N) and a pin;
    disk 3 rubs the tracer's side (1 N along the drive at x = R - 0.625, so 0.0625 N of it is
    the torque about the tracer's own centre).  The plate torque on each disk is whatever
    balances its contacts (:func:`plate_torques`, computed disk by disk).
    """
    inner = 0.7 * np.array([R - 0.5, -1.0]) / np.hypot(R - 0.5, -1.0)
    rows = [  # (a, b, point, force on b by a)
        (0, 4, (R, -0.5), (0.0, 3.0)),
        (-1, 0, (R - 0.5, -1.0), inner),
        (0, 1, (R, -1.5), (0.0, -2.0)),
        (-2, 1, (R + 0.5, -2.0), (0.0, 1.6)),
        (1, 2, (R, -2.5), (0.0, 0.1)),
        (-3, 2, (R + 0.3, -3.0), (0.0, 0.2)),
        (3, 4, (R - 0.625, 0.0), (0.0, 1.0)),
    ]
    a, b = (np.array([r[i] for r in rows]) for i in (0, 1))
    p, f = (np.array([r[i] for r in rows], float) for i in (2, 3))
    return a, b, p, f


def plate_torques(a, b, p, f, n=4):
    """Torque / R about the origin the plate must put on each disk for it to balance."""
    tq = (p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]) / R
    out = np.zeros(n)
    np.add.at(out, b[(b >= 0) & (b < n)], tq[(b >= 0) & (b < n)])
    np.subtract.at(out, a[(a >= 0) & (a < n)], tq[(a >= 0) & (a < n)])
    return -out


class TestLoadSplit:
    def test_known_split(self):
        a, b, p, f = balanced_network()
        plate = plate_torques(a, b, p, f)
        s = load_split(a, b, p, f, X_T, threshold=0.5)
        # the gauge's drag: 3 + 1 N along +y at the tracer
        assert s.drag == pytest.approx(4.0, abs=1e-12)
        assert s.outer_ring == pytest.approx(1.6 * (R + 0.5) / R, abs=1e-12)
        assert s.inner_ring == pytest.approx(0.0, abs=1e-12)  # radial: no torque
        assert s.pins == 0.0  # the pin touches disk 2, outside the cluster
        assert s.outside == pytest.approx(-0.1, abs=1e-12)
        assert s.spin == pytest.approx(0.0625, abs=1e-12)
        # cluster {0, 1, 3}: its plate friction is the sum of its disks' own balances
        assert s.cluster == 3
        assert s.plate == pytest.approx(plate[[0, 1, 3]].sum(), abs=1e-12)
        assert s.drag == pytest.approx(s.walls + s.outside + s.plate + s.spin, abs=1e-12)
        assert s.spans and s.bottleneck == pytest.approx(1.6, abs=1e-12)

    def test_a_low_threshold_takes_the_whole_network(self):
        # threshold 0.05: disk 2 joins, with its pin contact and its plate torque
        a, b, p, f = balanced_network()
        s = load_split(a, b, p, f, X_T, threshold=0.05)
        assert s.cluster == 4 and s.outside == 0.0
        assert s.pins == pytest.approx(0.2 * (R + 0.3) / R, abs=1e-12)
        assert s.plate == pytest.approx(plate_torques(a, b, p, f).sum(), abs=1e-12)

    def test_a_high_threshold_breaks_the_span(self):
        # At 2.5 N no disk-disk contact links: the cluster is the two disks on the tracer,
        # which touch a ring only through the 0.7 N inner-ring contact.
        a, b, p, f = balanced_network()
        s = load_split(a, b, p, f, X_T, threshold=2.5)
        assert s.cluster == 2 and not s.spans
        assert s.outside == pytest.approx(2.0)  # disk 1 pushes disk 0 from outside

    @pytest.mark.parametrize("angle", [0.3, 2.0, -1.1])
    def test_rotation_invariant(self, angle):
        # Rotating the whole network about the cell's centre changes nothing.
        a, b, p, f = balanced_network()
        c, s_ = np.cos(angle), np.sin(angle)
        rot = np.array([[c, -s_], [s_, c]])
        base = load_split(a, b, p, f, X_T, threshold=0.5)
        turned = load_split(a, b, p @ rot.T, f @ rot.T, rot @ X_T, threshold=0.5)
        for name in ("drag", "outer_ring", "inner_ring", "outside", "plate", "spin", "bottleneck"):
            assert getattr(turned, name) == pytest.approx(getattr(base, name), abs=1e-12)

    def test_bad_input(self):
        a, b, p, f = balanced_network()
        with pytest.raises(ValueError, match="centre"):
            load_split(a, b, p, f, (0.0, 0.0))


@pytest.fixture(scope="module")
def run(tmp_path_factory, tiny_scene):
    """A tiny-scene run with a snapshot every 0.3 s (7 snapshots), and its scene."""
    scene = load_scene(tiny_scene, ["output.snapshot_interval_s=0.3"])
    return run_scene(scene, tmp_path_factory.mktemp("split") / "tiny.h5"), scene


class TestRunLoadSplit:
    def test_drag_is_the_sampled_contact_force(self, run):
        # Independent path: the series' contact_force is the pymunk arbiters' impulse on the
        # tracer along the drive (dem_cell.loop), sampled at the same steps as the snapshots
        # (both at multiples of 0.01 s); the snapshot's stored contacts must give the same.
        path, _ = run
        split = run_load_split(path)
        with h5py.File(path) as h5:
            t, cf = h5["series/time"][()], h5["series/contact_force"][()]
        idx = [int(np.argmin(abs(t - x))) for x in split.time]
        assert np.allclose(t[idx], split.time, atol=1e-9)
        # x_T x F / r_T at the tracer's current centre against F along the drive at its rest
        # position: they differ by the gauge's deflection angle (< 1e-3 rad here) times the
        # radial force, so 1 % of the drag (and 1e-5 N near zero) bounds the difference
        np.testing.assert_allclose(split.drag, cf[idx], rtol=1e-2, atol=1e-5)

    def test_plate_share_within_the_coulomb_bound(self, run):
        # Each disk's plate friction is at most mu_b m g, and its spin torque at most
        # (2/3) mu_b m g R (Coulomb, dem_cell.drive), so the torque / r_T the estimator
        # ascribes to the plate cannot exceed sum_i mu_b m_i g (|x_i| + 2 R_i / 3) / r_T over the
        # cluster, up to the cluster's inertia (tiny scene at 2.8 mm/s; 10 % margin).
        path, scene = run
        split = run_load_split(path)
        mu_g = scene.friction.substrate * scene.friction.gravity
        with h5py.File(path) as h5:
            mass = h5["cell/mass"][()]
            tracer = mass.size - 1
            for k, plate in enumerate(split.plate):
                g = h5["snapshots"][f"{k:05d}"]
                a, b, f = (g[n][()] for n in ("contact_body_a", "contact_body_b", "contact_force"))
                x, radius = g["position"][()], g["radius"][()]
                member = pushed_cluster(a, b, f, tracer, split.threshold[k])
                lever = (np.hypot(*x[:tracer].T) + 2 * radius[:tracer] / 3) / np.hypot(*x[tracer])
                bound = mu_g * (mass[:tracer] * lever)[member].sum()
                assert abs(plate) <= 1.1 * bound + 1e-9, (k, plate, bound)
        assert split.drag.size >= 3 and np.all(split.cluster >= 1)
