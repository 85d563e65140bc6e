"""Contact forces from pymunk.batch impulses against known loads."""

import math

import numpy as np
import pytest

from dem_cell import drive, gauge, geometry
from dem_cell.contacts import OUTER_RING
from dem_cell.loop import Simulation, State
from dem_cell.sections import disk_mass

R = 0.00372  # small-disk radius [m]


def state_with(scene, disks):
    """Disks at polar positions [(r, phi)], at rest on the plate; tracer at rest."""
    pos = [[r * math.cos(p), r * math.sin(p)] for r, p in disks] + [gauge.rest_position(scene)]
    n = len(disks)
    spin = np.zeros(n + 1)
    spin[n] = -drive.omega(scene)
    return State(0, np.full(n, R), np.array(pos), np.zeros((n + 1, 2)), np.zeros(n + 1), spin)


def upstream_line(scene, k, gap=1e-5):
    """k disks in a row just upstream (clockwise, in the plate frame) of the tracer."""
    r, out = scene.tracer.orbit_radius, []
    s = scene.tracer.disk_radius + R + gap
    for _ in range(k):
        out.append((r, -s / r))
        s += 2 * R + gap
    return out


class TestContactForces:
    def test_disk_pressed_on_ring_reports_the_load(self, scene_factory):
        """Truth: static balance, normal contact force = applied radial load F (no plate
        friction, so the wall alone holds the disk)."""
        scene = scene_factory(
            "disks.count=1", "pin.count=0", "friction.substrate=0", "drive.frequency_hz=1e-6"
        )  # rings (nearly) at rest
        r = scene.cell.outer_radius + geometry.ring_sagitta(scene) - R - 1e-6
        n = geometry.ring_segments(scene)
        vertex = 2 * math.pi * round(2.0 * n / (2 * math.pi)) / n  # a polygon vertex: the
        sim = Simulation(scene, state_with(scene, [(r, vertex)]))  # ring's outermost point
        load = 0.05
        for _ in range(1000):
            p = sim.disks[0].position
            sim.disks[0].force = tuple(load * p / p.length)
            sim.run(1)
        c = sim.reader.contacts()
        hit = (c.body_a == OUTER_RING) | (c.body_b == OUTER_RING)
        assert hit.any() and set(c.body_a[hit]) | set(c.body_b[hit]) == {0, OUTER_RING}
        # force on the disk, summed over the (one or two) ring segments it touches
        on_disk = np.where((c.body_b[hit] == 0)[:, None], c.force[hit], -c.force[hit]).sum(axis=0)
        p = sim.disks[0].position
        np.testing.assert_allclose(on_disk, -load * np.array(p / p.length), rtol=0, atol=1e-8)
        assert np.all(c.normal_force[hit] >= 0)

    @pytest.mark.parametrize("k", [1, 3])
    def test_plate_pushes_k_disks_onto_the_tracer(self, scene_factory, k):
        """Truth: k disks slid by the tracer over the plate resist with k mu_b m g (kinetic
        friction); the gauge and the tracer's contact forces both read it.  Tolerance 3 %: the
        tracer moves on a circle of radius 4.5 cm, so the line is pushed slightly off-axis."""
        scene = scene_factory(f"disks.count={k}", "pin.count=0")
        sim = Simulation(scene, state_with(scene, upstream_line(scene, k)))
        sim.run(400)  # contact made and transient gone (tracer travels 1.1 mm)
        forces, contact = [], []
        for _ in range(40):
            sim.run(10)
            forces.append(sim.gauge_reading()[0])
            contact.append(sim.tracer_contact_force())
        expected = k * scene.friction.substrate * disk_mass(R, scene) * scene.friction.gravity
        assert np.mean(forces) == pytest.approx(expected, rel=0.03)
        assert np.mean(contact) == pytest.approx(expected, rel=0.03)

    def test_gauge_equals_contact_forces_on_average(self, scene_factory):
        """Truth: momentum balance of the tracer, <k delta> = <sum of contact forces> (the
        tracer's inertia averages out); tolerance 2 % over 1.5 s of dense drag."""
        scene = scene_factory()
        sim = Simulation(scene)
        sim.run(500)
        gauge_f, contact_f = [], []
        for _ in range(150):
            sim.run(10)
            gauge_f.append(sim.gauge_reading()[0])
            contact_f.append(sim.tracer_contact_force())
        assert np.mean(gauge_f) > 0
        assert np.mean(contact_f) == pytest.approx(np.mean(gauge_f), rel=0.02)


def test_overlaps_match_the_geometry(scene_factory):
    """Truth: for two disks the penetration depth is r_i + r_j - |x_i - x_j| (to round-off),
    and the monitor's two-field read finds the same largest depth as the full network."""
    scene = scene_factory()
    sim = Simulation(scene)
    sim.run(800)
    c, b = sim.reader.contacts(), sim.bodies()
    pair = (c.body_a >= 0) & (c.body_b >= 0) & (c.body_b < scene.disks.count)
    i, j = c.body_a[pair], c.body_b[pair]
    depth = sim.radii[i] + sim.radii[j] - np.linalg.norm(b.position[i] - b.position[j], axis=1)
    assert pair.sum() > 50
    np.testing.assert_allclose(c.overlap[pair], depth, rtol=0, atol=1e-12)
    assert sim.reader.max_overlap() == c.overlap.max()
