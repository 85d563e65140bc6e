"""Where the drag goes: the load split of a hand-built network and of a tiny DEM run."""

import h5py
import numpy as np
import pytest

from analysis.tails import gamma_sum_cv, tail_shape
from dem_cell.load_paths import (
    load_split,
    pushed_cluster,
    run_load_split,
    run_tracer_contacts,
    tracer_contacts,
)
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


def exponential_snapshots(counts, seed=0):
    """Snapshots with ``n`` contacts on the tracer (index 50) each, drag components exponential.

    Tracer at (R, 0): the drive is +y there, so a contact's drag component is its force's y
    component; each also carries a radial x component (which the drag must ignore), a
    disk-disk contact and a wall contact that do not touch the tracer.
    """
    rng = np.random.default_rng(seed)
    out = []
    for n in counts:
        f_y = rng.exponential(0.02, n)  # [N]
        f = np.column_stack([rng.normal(0, 0.05, n), f_y])
        a = np.concatenate([rng.choice([-2, -1, 0, 1, 2], n), [3, -1]])
        b = np.concatenate([np.full(n, 50), [4, 5]])
        force = np.vstack([f, [[1.0, 1.0], [2.0, 0.0]]])
        normal = np.concatenate([np.hypot(*f.T), [1.4, 2.0]])
        out.append((a, b, force, normal, X_T))
    return out


class TestTracerContacts:
    def test_exponential_single_contacts_give_excess_cv_one(self):
        # exponential drag components: memoryless, excess CV 1 above any threshold.  The
        # sample CV of k exponential excesses has variance ~1/k (delta method: Var s = 2/k,
        # Var mean = 1/k, Cov = 1/k), so 4 / sqrt(k) is a 4-sigma tolerance
        rng = np.random.default_rng(1)
        c = tracer_contacts(exponential_snapshots(rng.choice([1, 2, 3, 4], 3000)), 50)
        assert c.count.sum() == c.drag.size == c.normal.size
        assert c.drag.mean() == pytest.approx(1.0) and c.drag_mean == pytest.approx(0.02, rel=0.05)
        t = tail_shape(c.drag, threshold=1.0, n_boot=2)
        assert abs(t.cv - 1) < 4 / np.sqrt(t.count)

    def test_sums_of_exponentials_narrow_as_gamma_n_predicts(self):
        # the snapshot's total is a sum of n exponentials: excess CV gamma_sum_cv(n), ~0.90 at
        # n in {2, 3, 4}; with ~8000 totals above the mean, 4 / sqrt(k) = 0.045 < the 0.1 gap
        rng = np.random.default_rng(2)
        c = tracer_contacts(exponential_snapshots(rng.choice([2, 3, 4], 20_000), seed=5), 50)
        t = tail_shape(c.total, threshold=1.0, n_boot=2)
        predicted = gamma_sum_cv(c.count)
        assert predicted < 0.92
        assert abs(t.cv - predicted) < 4 / np.sqrt(t.count)

    def test_a_snapshot_without_tracer_contacts_counts_zero(self):
        snaps = exponential_snapshots([2, 0, 1])
        c = tracer_contacts(snaps, 50, time=[1.0, 2.0, 3.0])
        assert c.count.tolist() == [2, 0, 1] and c.total[1] == 0 and c.drag.size == 3
        assert c.time.tolist() == [1.0, 2.0, 3.0]
        # the total of a snapshot is the sum of its contacts' drag components
        raw = np.array([s[2][s[1] == 50, 1].sum() for s in snaps])
        np.testing.assert_allclose(c.total, raw / raw.mean())

    def test_time_must_match_the_snapshots(self):
        with pytest.raises(ValueError, match="time"):
            tracer_contacts(exponential_snapshots([1, 2]), 50, time=[1.0])

    def test_run_file_totals_are_the_sampled_contact_force(self, run):
        # Independent path, as for the load split: the series' contact_force is the arbiters'
        # impulse on the tracer along the drive, sampled at the snapshots' steps; the
        # snapshot's contacts on the tracer must sum to it (1 % and 1e-5 N: the gauge's
        # deflection angle, < 1e-3 rad, times the radial force)
        path, _ = run
        c = run_tracer_contacts(path)
        with h5py.File(path) as h5:
            t, cf = h5["series/time"][()], h5["series/contact_force"][()]
        idx = [int(np.argmin(abs(t - x))) for x in c.time]
        total = c.total * c.drag_mean * c.count.sum() / c.count.size  # back to N
        np.testing.assert_allclose(total, cf[idx], rtol=1e-2, atol=1e-5)
        later = run_tracer_contacts(path, start=float(c.time[2]))
        assert later.count.tolist() == c.count[2:].tolist()
