"""The gauge as an instrument: exact reading against analytic responses and a fine RK solve."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from analysis.errors import InputError
from analysis.gauge import Gauge, gauge_reading, ramp_response, step_response, transition

#: The paper cell's gauge (5 g moving, 1000 N/m, 71 Hz) at three damping regimes.
REGIMES = [0.0, 0.5, 1.0, 2.5]
DT = 0.09e-3 / 11.3e-3  # the DEM's sampling: 0.09 mm of drive at 11.3 mm/s [s]


def gauge(zeta: float) -> Gauge:
    return Gauge(mass=4.97e-3, stiffness=1000.0, damping_ratio=zeta)


def unit_step(g: Gauge, t: np.ndarray) -> np.ndarray:
    """Hand-written reading after a unit force step at t = 0, from rest (textbook forms)."""
    z, w = g.damping_ratio, g.omega
    t = np.maximum(t, 0.0)
    if z < 1:
        wd, phase = w * math.sqrt(1 - z * z), math.acos(z)
        return 1 - np.exp(-z * w * t) * np.sin(wd * t + phase) / math.sqrt(1 - z * z)
    if z == 1:
        return 1 - np.exp(-w * t) * (1 + w * t)
    r1, r2 = -w * (z - math.sqrt(z * z - 1)), -w * (z + math.sqrt(z * z - 1))
    return 1 + (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r1 - r2)


class TestGaugeReading:
    @pytest.mark.parametrize("zeta", REGIMES)
    def test_step_between_samples(self, zeta):
        # a 3 N step at a time inside an interval, read from rest: the textbook step response.
        # Exact up to rounding: 1e-12 N with damping; undamped, the rounding of each of the
        # 400 steps is never forgotten and adds up (~400 * 1e-16 * 6 N * growth), so 1e-10 N.
        g, n, t_jump = gauge(zeta), 400, 37.3 * DT
        t = np.arange(n) * DT
        force = np.where(t >= t_jump, 3.0, 0.0)
        r = gauge_reading(force, DT, g, jump_times=[t_jump], jump_sizes=[3.0])
        tol = 1e-12 if zeta > 0 else 1e-10
        np.testing.assert_allclose(r.force, 3.0 * unit_step(g, t - t_jump), rtol=0, atol=tol)

    @pytest.mark.parametrize("zeta", [0.3, 0.5, 0.9])
    def test_ramp_from_rest(self, zeta):
        # unit ramp switched on at a sample, from rest: y = t - 2 zeta/w + e^(-zeta w t)
        # (2 zeta/w cos wd t + (2 zeta^2 - 1)/wd sin wd t) [N per N/s]; exact to rounding.
        g, n = gauge(zeta), 300
        z, w = zeta, g.omega
        wd = w * math.sqrt(1 - z * z)
        t = np.arange(n) * DT
        s = np.maximum(t - 5 * DT, 0.0)
        want = (
            s
            - 2 * z / w
            + np.exp(-z * w * s)
            * (2 * z / w * np.cos(wd * s) + (2 * z * z - 1) / wd * np.sin(wd * s))
        )
        r = gauge_reading(s, DT, g)
        np.testing.assert_allclose(r.force, want, rtol=0, atol=1e-14)

    @pytest.mark.parametrize("zeta", REGIMES)
    def test_against_runge_kutta(self, zeta):
        # piecewise-linear force with random jumps (a chain force: loading, failures): a
        # DOP853 solve segment by segment at rtol 1e-12 is the reference; both agree to 1e-9 of
        # the force scale (the RK tolerance, accumulated over ~200 segments).
        rng = np.random.default_rng(4)
        g, n = gauge(zeta), 120
        t = np.arange(n) * DT
        jt = np.sort(rng.uniform(0.5 * DT, t[-1], 60))
        js = -rng.exponential(0.2, jt.size)

        def force_at(x):
            return 1.0 + 30.0 * x + np.sum(js[jt <= x])

        f = np.array([force_at(x) for x in t])
        r = gauge_reading(f, DT, g, jump_times=jt, jump_sizes=js)
        c = g.damping
        z = np.array([(f[0] - c * 30.0 / g.stiffness) / g.stiffness, 30.0 / g.stiffness])
        knots = np.unique(np.r_[t, jt])
        out = {0.0: z[0]}
        for a, b in zip(knots[:-1], knots[1:], strict=True):
            base = force_at(a)  # right limit at a: jumps at a already applied

            def rhs(x, y, base=base, a=a):
                force = base + 30.0 * (x - a)
                return [y[1], (force - g.stiffness * y[0] - c * y[1]) / g.mass]

            z = solve_ivp(rhs, (a, b), z, method="DOP853", rtol=1e-12, atol=1e-16).y[:, -1]
            out[b] = z[0]
        ref = g.stiffness * np.array([out[x] for x in t])
        np.testing.assert_allclose(r.force, ref, rtol=0, atol=1e-9)

    @pytest.mark.parametrize("zeta", REGIMES[1:])
    def test_kinks_against_runge_kutta(self, zeta):
        # chains that form and fail change the loading rate inside a sampling interval: a
        # force with random jumps and slope changes, solved by DOP853 between every knot at
        # rtol 1e-12, is the reference; both agree to 1e-9 of the force scale, as above
        rng = np.random.default_rng(7)
        g, n = gauge(zeta), 120
        t = np.arange(n) * DT
        jt = np.sort(rng.uniform(0.5 * DT, t[-1], 40))
        js = rng.normal(0.0, 0.2, jt.size)
        kt = np.sort(rng.uniform(0.5 * DT, t[-1], 40))
        ks = rng.normal(0.0, 20.0, kt.size)

        def slope_at(x):
            return 30.0 + np.sum(ks[kt <= x])

        def force_at(x):
            return 1.0 + 30.0 * x + np.sum(js[jt <= x]) + np.sum(ks[kt <= x] * (x - kt[kt <= x]))

        f = np.array([force_at(x) for x in t])
        r = gauge_reading(f, DT, g, jump_times=jt, jump_sizes=js, kink_times=kt, kink_sizes=ks)
        c = g.damping
        z = np.array([(f[0] - c * 30.0 / g.stiffness) / g.stiffness, 30.0 / g.stiffness])
        knots = np.unique(np.r_[t, jt, kt])
        out = {0.0: z[0]}
        for a, b in zip(knots[:-1], knots[1:], strict=True):
            base, slope = force_at(a), slope_at(a)

            def rhs(x, y, base=base, a=a, slope=slope):
                force = base + slope * (x - a)
                return [y[1], (force - g.stiffness * y[0] - c * y[1]) / g.mass]

            z = solve_ivp(rhs, (a, b), z, method="DOP853", rtol=1e-12, atol=1e-16).y[:, -1]
            out[b] = z[0]
        ref = g.stiffness * np.array([out[x] for x in t])
        np.testing.assert_allclose(r.force, ref, rtol=0, atol=1e-9)
        # the kinks matter: read without them, the same samples are off by far more
        plain = gauge_reading(f, DT, g, jump_times=jt, jump_sizes=js)
        assert np.max(np.abs(plain.force - ref)) > 1e-5

    def test_ramp_response_is_the_integral_of_the_step(self):
        # r(s) = int_0^s step(u) du: adaptive quadrature of the closed-form step is the
        # independent truth (QUADPACK at epsrel 1e-13; the closed form cancels at small s
        # only to ~1e-11 relative, hence 1e-10)
        for zeta in (0.2, 1.0, 2.5):
            g = gauge(zeta)
            for s in (0.3 * DT, 2 * DT, 40 * DT):
                want = quad(
                    lambda u, g=g: float(step_response(g, u)[0]), 0, s, epsrel=1e-13, limit=400
                )[0]
                x, v = ramp_response(g, s)
                assert float(x) == pytest.approx(want, rel=1e-10)
                assert float(v) == pytest.approx(float(step_response(g, s)[0]), rel=1e-14)

    def test_closed_form_step_is_the_matrix_exponential(self):
        # the per-jump closed form and the Van Loan exponential are two derivations of the
        # same integral; they agree to rounding (1e-13 relative) near critical damping too
        for zeta in (0.2, 1 - 1e-7, 1.0, 1 + 1e-7, 5.0):
            g = gauge(zeta)
            _, g0, _ = transition(g, DT)
            np.testing.assert_allclose(np.r_[step_response(g, DT)], g0, rtol=1e-12)

    def test_static_limit(self):
        # a gauge much faster than the input reads the input itself (to its lag c/k * slope)
        g = Gauge(1e-6, 1e4, 0.7)
        t = np.arange(200) * 1e-3
        f = np.sin(2 * np.pi * t)
        r = gauge_reading(f, 1e-3, g)
        # lag c/k = 2 zeta/omega = 1.4e-5 s against a period of 1 s: error <= 2 pi * 1.4e-5
        assert np.max(np.abs(r.force[20:] - f[20:])) < 1e-4

    def test_bad_jumps(self):
        with pytest.raises(InputError, match="jump_times"):
            gauge_reading(np.zeros(10), 1.0, gauge(0.5), jump_times=[20.0], jump_sizes=[1.0])
        with pytest.raises(InputError, match="one entry each"):
            gauge_reading(np.zeros(10), 1.0, gauge(0.5), jump_times=[2.0], jump_sizes=[])
        with pytest.raises(InputError, match="kink_times must lie in"):
            gauge_reading(np.zeros(10), 1.0, gauge(0.5), kink_times=[0.0], kink_sizes=[1.0])


class TestGauge:
    def test_bad_values(self):
        with pytest.raises(InputError, match="gauge damping ratio"):
            Gauge(1e-3, 1.0, -0.1)
        with pytest.raises(InputError, match="gauge mass"):
            Gauge(0.0, 1.0, 0.5)

    def test_from_parameters(self):
        # the DEM's stored gauge: tracer mass 4.972 g, 1000 N/m -> 71.38 Hz as the run says
        params = {
            "tracer_mass_kg": 0.004971930227204342,
            "gauge_resonance_hz": 71.37688963488431,
            "scene": {"gauge": {"stiffness_N_per_m": 1000.0, "damping_ratio": 0.5}},
        }
        g = Gauge.from_parameters(params)
        assert g.resonance == pytest.approx(params["gauge_resonance_hz"], rel=1e-12)
        with pytest.raises(InputError, match="no gauge stored"):
            Gauge.from_parameters({"n": 3}, "model.h5")

    def test_settling_time(self):
        g = gauge(0.5)
        assert g.settling_time == pytest.approx(-math.log(1e-12) / (0.5 * g.omega))
        assert math.isinf(gauge(0.0).settling_time)
