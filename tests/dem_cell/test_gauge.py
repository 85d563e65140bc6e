"""Gauge spring: static deflection F/k and free oscillation at sqrt(k/m)/(2 pi)."""

import math

import numpy as np
import pytest

from dem_cell import drive, gauge
from dem_cell.loop import Simulation, State


def far_disk_state(scene, offset=0.0):
    """One disk opposite the tracer; tracer displaced ``offset`` along the drive."""
    (px, py), (tx, ty) = gauge.rest_position(scene), gauge.directions(scene)[0]
    pos = np.array([[-scene.tracer.orbit_radius, 0.0], [px + offset * tx, py + offset * ty]])
    spin = np.array([0.0, -drive.omega(scene)])
    return State(0, np.array([0.00372]), pos, np.zeros((2, 2)), np.zeros(2), spin)


SLOW = ("disks.count=1", "pin.count=0", "drive.frequency_hz=1e-6")


class TestGauge:
    @pytest.mark.parametrize("load", [0.01, 0.1])
    def test_static_deflection_is_force_over_k(self, scene_factory, load):
        """Truth: Hooke, delta = F/k; the reading is k delta = F (to O((delta/LEVER)^2))."""
        scene = scene_factory(*SLOW)
        sim = Simulation(scene, far_disk_state(scene))
        for _ in range(3000):  # ~75 periods at zeta = 0.5: settled
            drive_dir = sim.lab.local_to_world(gauge.directions(scene)[0]) - sim.lab.position
            sim.tracer.force = tuple(load * drive_dir)
            sim.run(1)
        force, stretch = sim.gauge_reading()
        assert force == pytest.approx(load, rel=1e-6)
        assert stretch == pytest.approx(load / scene.gauge.stiffness, rel=1e-6)

    def test_free_oscillation_frequency(self, scene_factory):
        """Truth: f0 = sqrt(k/m)/(2 pi), as symplectic Euler resolves it at the step dt.

        Its exact dispersion relation for a harmonic oscillator is omega' dt = 2 asin(omega dt/2):
        +0.85 % at the shipped gauge's omega dt = 0.45 ((omega dt)^2 / 24 to leading order).
        """
        scene = scene_factory(*SLOW, "gauge.damping_ratio=0.0")
        sim = Simulation(scene, far_disk_state(scene, offset=1e-4))
        readings = []
        for _ in range(2000):
            sim.run(1)
            readings.append(sim.gauge_reading()[1])
        x = np.array(readings)
        up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
        frac = -x[up] / (x[up + 1] - x[up])  # linear interpolation of the crossings
        times = (up + frac) * scene.solver.dt
        period = np.mean(np.diff(times))
        f0 = math.sqrt(scene.gauge.stiffness / scene.tracer_mass) / (2 * math.pi)
        resolved = math.asin(math.pi * f0 * scene.solver.dt) / (math.pi * scene.solver.dt)
        # 1e-3: the linear interpolation of ~140 zero crossings, not the integrator
        assert 1 / period == pytest.approx(resolved, rel=1e-3)
        assert scene.gauge_resonance == pytest.approx(f0)
        # undamped: the integrator's invariant ellipse keeps the amplitude; started at rest at
        # 1e-4 m its widest point is 1e-4 / sqrt(1 - (omega dt / 2)^2) (2e-3: ~140 periods of
        # incommensurate samples come that close to the maximum)
        widest = 1e-4 / math.sqrt(1 - (math.pi * f0 * scene.solver.dt) ** 2)
        assert np.max(np.abs(x)) == pytest.approx(widest, rel=2e-3)


class TestTracerSpin:
    @pytest.mark.parametrize("free", [False, True])
    def test_a_rim_impulse_spins_only_a_free_tracer(self, scene_factory, free):
        """Truth: angular momentum J R = I omega with I = m_disk R^2 / 2 of the tracer's own
        disk (the rod's mass only translates); a tracer held by the rod (I infinite) keeps its
        spin, -Omega in the plate frame, exactly."""
        scene = scene_factory(*SLOW, f"tracer.free_spin={str(free).lower()}")
        sim = Simulation(scene, far_disk_state(scene))
        r, j = scene.tracer.disk_radius, 1e-6
        before = sim.tracer.angular_velocity
        (tx, ty), centre = gauge.directions(scene)[0], sim.tracer.position
        rim = (centre.x + r * ty, centre.y - r * tx)  # the point whose lever turns +z
        sim.tracer.apply_impulse_at_world_point((j * tx, j * ty), rim)
        own = scene.disks.density * scene.disks.thickness * math.pi * r**2
        expected = j * r / (0.5 * own * r**2) if free else 0.0
        # 1e-9: one impulse, no integration error; the only error is round-off
        assert sim.tracer.angular_velocity - before == pytest.approx(expected, rel=1e-9, abs=1e-12)
