"""Plate friction: exact co-rotation, Coulomb sticking/sliding, spin-up times."""

import math

import numpy as np
import pymunk
import pytest

from dem_cell import drive, geometry
from dem_cell.loop import Simulation, State
from dem_cell.observers import snapshot
from dem_cell.sections import disk_mass


def one_disk(scene, radius=0.004, velocity=(0.0, 0.0), spin=0.0):
    """A bare space: static plate + one disk tied to it by the scene's plate friction."""
    space = pymunk.Space()
    m = disk_mass(radius, scene)
    body = pymunk.Body(m, 0.5 * m * radius**2)
    body.velocity, body.angular_velocity = velocity, spin
    space.add(body, pymunk.Circle(body, radius))
    drive.add_plate_friction(space, [body], np.array([radius]), scene)
    return space, body


def lone_disk_state(scene, r, phi):
    """State of one disk at polar (r, phi), tracer at rest, nothing moving relative to the plate."""
    pos = np.array([[r * math.cos(phi), r * math.sin(phi)], [scene.tracer.orbit_radius, 0.0]])
    spin = np.array([0.0, -drive.omega(scene)])
    return State(0, np.array([0.00372]), pos, np.zeros((2, 2)), np.zeros(2), spin)


class TestPlateFriction:
    def test_lone_disk_corotates_exactly(self, scene_factory):
        """Five revolutions: the lab position is the plate rotation of the start, to round-off,
        and the lab velocity is Omega x r (truth: rigid rotation)."""
        scene = scene_factory("disks.count=1", "pin.count=0", "drive.frequency_hz=0.1")
        r0, phi0 = 0.035, 2.0
        sim = Simulation(scene, lone_disk_state(scene, r0, phi0))
        steps = int(round(5 / scene.drive.frequency / scene.solver.dt))
        sim.run(steps)
        data, attrs = snapshot(sim)
        phi = phi0 + attrs["plate_angle"]
        expected = r0 * np.array([math.cos(phi), math.sin(phi)])
        assert np.linalg.norm(data["position"][0] - expected) < 1e-12  # 1e-10 of a diameter
        w = drive.omega(scene)
        np.testing.assert_allclose(
            data["velocity"][0], w * np.array([-expected[1], expected[0]]), atol=1e-14
        )
        assert data["angular_velocity"][0] == pytest.approx(w, abs=1e-15)

    @pytest.mark.parametrize("ratio", [0.2, 0.9, 0.999])
    def test_force_below_threshold_sticks(self, scene_factory, ratio):
        scene = scene_factory()
        space, body = one_disk(scene)
        push = ratio * scene.friction.substrate * body.mass * scene.friction.gravity
        for _ in range(2000):
            body.force = (push, 0.0)
            space.step(scene.solver.dt)
        assert tuple(body.position) == (0.0, 0.0) and tuple(body.velocity) == (0.0, 0.0)

    @pytest.mark.parametrize("ratio", [1.5, 4.0])
    def test_force_above_threshold_slides_at_coulomb_rate(self, scene_factory, ratio):
        """Truth: a = (F - mu_b m g)/m; symplectic Euler gives v exactly, x to O(dt)."""
        scene = scene_factory()
        space, body = one_disk(scene)
        friction = scene.friction.substrate * body.mass * scene.friction.gravity
        steps = 500
        for _ in range(steps):
            body.force = (0.0, ratio * friction)
            space.step(scene.solver.dt)
        t = steps * scene.solver.dt
        a = (ratio - 1) * friction / body.mass
        assert body.velocity.y == pytest.approx(a * t, rel=1e-9)
        assert body.position.y == pytest.approx(0.5 * a * t**2, rel=2 / steps)
        assert abs(body.velocity.x) < 1e-15

    def test_spin_up_time_is_v_over_mu_g(self, scene_factory):
        """A disk dropped at rest in the lab moves at -Omega x r relative to the plate and
        reaches the plate speed after t = v/(mu_b g) (truth: constant Coulomb deceleration)."""
        scene = scene_factory()
        v0 = 0.02
        space, body = one_disk(scene, velocity=(v0, 0.0))
        t_star = v0 / (scene.friction.substrate * scene.friction.gravity)
        n_star = t_star / scene.solver.dt
        speeds = []
        for _ in range(int(n_star) + 5):
            space.step(scene.solver.dt)
            speeds.append(body.velocity.length)
        k = int(n_star / 2)
        assert speeds[k - 1] == pytest.approx(
            v0 - scene.friction.substrate * scene.friction.gravity * k * scene.solver.dt, rel=1e-9
        )
        assert speeds[int(n_star)] == 0.0 or speeds[int(n_star)] < v0 / n_star
        assert speeds[-1] == 0.0

    def test_spin_decays_at_sliding_torque(self, scene_factory):
        """Truth: torque (2/3) mu_b m g R on I = m R^2/2 gives alpha = (4/3) mu_b g / R."""
        scene = scene_factory()
        radius, w0 = 0.004, 50.0
        space, body = one_disk(scene, radius=radius, spin=w0)
        alpha = 4 / 3 * scene.friction.substrate * scene.friction.gravity / radius
        steps = 20
        for _ in range(steps):
            space.step(scene.solver.dt)
        assert body.angular_velocity == pytest.approx(
            w0 - alpha * steps * scene.solver.dt, rel=1e-9
        )
        assert tuple(body.velocity) == (0.0, 0.0)

    def test_without_substrate_spin_the_spin_is_conserved(self, scene_factory):
        """Truth: no torque, so the angular momentum of a lone disk is conserved exactly; the
        sliding part of the plate friction still stops a slide at mu_b g (as above)."""
        scene = scene_factory("friction.substrate_spin=false")
        v0, w0 = 0.02, 50.0
        space, body = one_disk(scene, velocity=(v0, 0.0), spin=w0)
        assert not any(isinstance(c, pymunk.SimpleMotor) for c in space.constraints)
        steps = 5  # the slide stops after v0 / (mu_b g dt) ~ 7 steps
        for _ in range(steps):
            space.step(scene.solver.dt)
        assert body.angular_velocity == w0
        mu_g = scene.friction.substrate * scene.friction.gravity
        assert body.velocity.x == pytest.approx(v0 - mu_g * steps * scene.solver.dt, rel=1e-9)


class TestRings:
    def test_ring_surface_moves_like_the_lab_ring(self, scene_factory):
        """Surface velocity of each ring segment is -Omega z x r at its midpoint."""
        scene = scene_factory()
        space = pymunk.Space()
        drive.add_rings(space, scene)
        w = drive.omega(scene)
        for seg in list(space.shapes)[:5]:
            mid = 0.5 * (seg.a + seg.b)
            assert tuple(seg.surface_velocity) == pytest.approx((w * mid.y, -w * mid.x))

    def test_ring_faces_stay_within_a_sagitta_of_the_annulus(self, scene_factory):
        scene = scene_factory()
        space = pymunk.Space()
        drive.add_rings(space, scene)
        sag = geometry.ring_sagitta(scene)
        assert sag < 1e-3 * scene.disks.diameters[0]
        for seg in space.shapes:
            for p in (seg.a, seg.b, 0.5 * (seg.a + seg.b)):
                r = p.length
                face = r + seg.radius if r < scene.cell.inner_radius else r - seg.radius
                near = (
                    scene.cell.inner_radius
                    if r < scene.cell.inner_radius
                    else scene.cell.outer_radius
                )
                assert abs(face - near) <= sag * 1.0001
