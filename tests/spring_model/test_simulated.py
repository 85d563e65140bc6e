"""The model read through the DEM's gauge, and the calibration by simulation on known truth."""

from __future__ import annotations

import dataclasses
import re
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from analysis.errors import InputError
from analysis.gauge import Gauge
from dragcell.cli import main
from spring_model.calibrate import calibrate
from spring_model.model import SpringModel, simulate
from spring_model.simulated import Variant, calibrate_by_simulation
from spring_model.thresholds import Exponential

#: The paper cell's gauge and sampling: 4.97 g moving, 1000 N/m, zeta 0.5 (71 Hz); the DEM
#: samples every 0.09 mm of drive at 11.3 mm/s.
GAUGE = Gauge(4.97e-3, 1000.0, 0.5)
V = 11.3e-3
DT = 0.09e-3 / V
TRUTH = SpringModel(n=6, k0=4.0, v=V, f0=2e-3, thresholds=Exponential(0.01, offset=2e-3))


def series(model, samples, seed, gauge=GAUGE):
    return simulate(model, duration=(samples - 1) * DT, sample_dt=DT, seed=seed, gauge=gauge)


class TestModelThroughGauge:
    def test_chain_force_is_the_bare_model(self):
        # the gauge only reads: the chain force underneath is the bare run, sample for sample
        read, bare = series(TRUTH, 500, 3), series(TRUTH, 500, 3, gauge=None)
        np.testing.assert_array_equal(read.chain_force, bare.series.force)
        assert read.series.parameters["gauge"]["resonance_hz"] == pytest.approx(71.4, abs=0.1)

    def test_reading_against_runge_kutta_on_the_failures(self):
        # independent truth: the gauge ODE solved by DOP853 segment by segment between the
        # run's own failures (loading k_eff v, drops of k0 v age); both are exact up to the
        # solver's tolerance (rtol 1e-11), so 1e-9 of <F> ~ 0.07 N over ~100 segments
        run = series(TRUTH, 120, 5)
        t, f = run.series.time, run.chain_force
        times, drops = run.failures.time, TRUTH.k0 * V * run.failures.age
        g, slope = GAUGE, TRUTH.k_eff * V
        z = [(f[0] - g.damping * slope / g.stiffness) / g.stiffness, slope / g.stiffness]
        # the recorded samples start one settling time after the gauge: its start is gone,
        # so starting the reference at t = 0 on the steady ramp differs by < 1e-12 of a jump
        # only if no failure fell within a few gauge periods before t = 0; pick such a seed
        knots = np.unique(np.r_[t, times[(times > 0) & (times <= t[-1])]])
        reading = {0.0: z[0]}
        for a, b in zip(knots[:-1], knots[1:], strict=True):
            base = f[0] + slope * a - drops[(times > 0) & (times <= a)].sum()

            def rhs(x, y, base=base, a=a):
                force = base + slope * (x - a)
                return [y[1], (force - g.stiffness * y[0] - g.damping * y[1]) / g.mass]

            z = solve_ivp(rhs, (a, b), z, method="DOP853", rtol=1e-11, atol=1e-15).y[:, -1]
            reading[b] = z[0]
        ref = g.stiffness * np.array([reading[x] for x in t])
        # the first ~10 samples still carry the transient of failures before t = 0
        np.testing.assert_allclose(run.series.force[10:], ref[10:], rtol=0, atol=1e-9)

    def test_undamped_gauge_is_refused(self):
        with pytest.raises(InputError, match="damping ratio"):
            series(TRUTH, 100, 0, gauge=Gauge(5e-3, 1000.0, 0.0))


class TestResetForce:
    def test_negative_f0_is_refused_not_clipped(self):
        cal = calibrate([series(TRUTH, 3000, 1, gauge=None).series])
        neg = dataclasses.replace(cal, f0=-1e-3)
        with pytest.raises(InputError, match=r"f0 = -0.001 N .* < 0"):
            neg.model()
        assert dataclasses.replace(cal, f0=1e-3).model().f0 == 1e-3  # used as estimated


@pytest.fixture(scope="module")
def short_fit():
    """One quick fit of a too-short series (300 samples, 12 evaluations per n), its warnings."""
    obs = [series(TRUTH, 300, 2).series]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        fit = calibrate_by_simulation(obs, gauge=GAUGE, reps=1, max_evaluations=12)
    return fit, [str(w.message) for w in caught]


class TestCalibrationBySimulation:
    @pytest.mark.slow  # ~10 s of CPU: a whole fit
    def test_known_truth_recovered(self):
        # one series of 2000 samples (a 5th of a DEM run), model truth through the gauge:
        # n, k_eff and m within 3 stated standard errors (a false alarm < 0.3 % each; the
        # 95 % coverage over 50 seeds is the slow test below)
        obs = [series(TRUTH, 2000, 11).series]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # too short for 10 %: expected
            fit = calibrate_by_simulation(obs, gauge=GAUGE, reps=1, max_evaluations=40)
        p = fit.parameters
        for name, truth in (("n", 6), ("k_eff", TRUTH.k_eff), ("mean_excess", 0.01)):
            assert abs(p[name].value - truth) <= 3 * p[name].stderr, (name, p[name])
        assert p["f0"].value >= 0
        assert fit.model(V).n == p["n"].value

    @pytest.mark.slow  # ~50 whole fits: ~20 s of CPU each
    def test_interval_coverage_on_known_truth(self):
        # issue 22's validation: one series of 3000 samples per seed (a third of a DEM run),
        # model truth through the gauge; each true parameter inside its stated 95 % interval
        # in >= 45 of 50 seeds (90 %).  An exact 95 % interval misses that in 3.8 % of runs
        # of this test, per parameter (binomial); the joined intervals cover more often than
        # 95 % (35 or 36 of the first 36 seeds, docs/spring_model.md; at 97 % the risk is
        # 0.4 %), while the sandwich intervals at the chosen n alone covered k_eff in 26 of
        # the first 36 and would fail.
        truth = {"n": 6, "k_eff": TRUTH.k_eff, "mean_excess": 0.01, "f0": 2e-3}
        hits = dict.fromkeys(truth, 0)
        for seed in range(50):
            obs = [series(TRUTH, 3000, 1000 + seed).series]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # too short for 10 %
                fit = calibrate_by_simulation(obs, gauge=GAUGE, reps=2, seed=seed)
            for name, value in truth.items():
                lo, hi = fit.parameters[name].interval
                hits[name] += lo <= value <= hi
        assert min(hits.values()) >= 45, hits

    def test_too_short_says_how_much_longer(self, short_fit):
        fit, caught = short_fit
        assert any(re.search(r"more drive .* would bring n, k_eff and m", m) for m in caught)
        assert "too short" in fit.notes["length"]

    def test_intervals_join_the_fits_along_n(self, short_fit):
        # the intervals of k_eff, m and f0 are the union over n's 95 % interval of the
        # intervals at fixed n: every n of it has its fit, and each fit lies inside
        fit, _ = short_fit
        p = fit.parameters
        lo, hi = p["n"].interval
        assert sorted(fit.along_n) == list(range(int(lo), int(hi) + 1))
        for j, name in enumerate(("k_eff", "mean_excess", "f0")):
            a, b = p[name].interval
            assert all(a <= v[j] <= b for v in fit.along_n.values()), (name, fit.along_n)
        # the stated standard error is the one the interval's width implies (ln for k_eff)
        width = np.log(p["k_eff"].interval[1] / p["k_eff"].interval[0])
        assert p["k_eff"].stderr == pytest.approx(p["k_eff"].value * width / (2 * 1.96))
        assert set(fit.to_dict()["simulation"]["along_n"]) == {str(n) for n in fit.along_n}

    def test_an_excluded_summary_must_be_one(self):
        a = series(TRUTH, 300, 0).series
        with pytest.raises(InputError, match="exclude: 'durations' is not a summary") as err:
            calibrate_by_simulation([a], exclude=("durations",))
        assert "\n" not in str(err.value)

    def test_mixed_sampling_is_refused(self):
        a = series(TRUTH, 300, 0).series
        b = simulate(TRUTH, duration=300 * DT, sample_dt=2 * DT, seed=1).series
        with pytest.raises(InputError, match="one sampling interval"):
            calibrate_by_simulation([a, b])


class TestVariant:
    @pytest.mark.parametrize(
        "variant", [Variant(), Variant("uniform"), Variant("gamma", 0.5), Variant("gamma", 2.0)]
    )
    def test_every_law_has_mean_excess_m_above_f0(self, variant):
        # the fit's m is the mean threshold excess in every family, so the families compare
        # at one parametrisation: E[g | g > f0] - f0 = m analytically (uniform on
        # [f0, f0 + 2m]: midpoint; gamma of shape k, scale m/k: mean k * m/k); the gamma's
        # mean is scipy's quadrature, good to ~1e-10
        m, f0 = 0.01, 2e-3
        law = variant.thresholds(m, f0)
        assert law.mean(f0) - f0 == pytest.approx(m, rel=1e-8)
        # no threshold below the reset force: a chain that forms at f0 cannot fail below it
        assert float(np.min(law.ppf(np.linspace(0, 0.999, 50), f0))) >= f0

    def test_gamma_of_shape_one_is_the_exponential(self):
        # gamma(1, scale m) is Exp(mean m): the two families nest, quantile by quantile
        u = np.linspace(0.0, 0.99, 12)
        g = Variant("gamma", 1.0).thresholds(0.01, 2e-3).ppf(u, 2e-3)
        e = Exponential(0.01, offset=2e-3).ppf(u, 2e-3)
        np.testing.assert_allclose(g, e, rtol=1e-12)
        # the variance of the excess is m^2 / k: shape 0.5 doubles it, shape 2 halves it
        for k in (0.5, 2.0):
            law = Variant("gamma", k).thresholds(0.01, 0.0)
            var = law.moment2(0.0) - law.mean(0.0) ** 2
            assert var == pytest.approx(1e-4 / k, rel=1e-6)

    def test_decay_is_modification_two_in_sampling_intervals(self):
        model = Variant("exponential", 1.0, 1e5).model(6, 24.0, 0.01, 2e-3, V, DT)
        assert model.decay.t0 == pytest.approx(1e5 * DT) and model.decay.tau1 == DT
        assert model.k0 == pytest.approx(4.0) and model.decay.mode == "multiplicative"
        assert Variant().model(6, 24.0, 0.01, 2e-3, V, DT).decay is None

    def test_absence_is_in_mean_loading_times(self):
        # absence 2: a chain is absent twice as long as it loads on average, i.e. a drive
        # length 2 m / k0 (the loading length is m / k0): 2 * 0.01 / 4 = 5 mm
        model = Variant("exponential", 1.0, None, 2.0).model(6, 24.0, 0.01, 2e-3, V, DT)
        assert model.reform_length == pytest.approx(5e-3)
        assert Variant().model(6, 24.0, 0.01, 2e-3, V, DT).reform_length == 0.0

    @pytest.mark.parametrize(
        ("kwargs", "match"),
        [
            ({"law": "weibull"}, "variant law = 'weibull' must be one of"),
            ({"law": "uniform", "shape": 2.0}, "applies to the gamma law only"),
            ({"law": "gamma", "shape": 0.0}, "variant shape = 0.0 must be > 0"),
            ({"t0_samples": 1.0}, "t0_samples = 1.0 must be > 1"),
            ({"absence": -0.5}, "variant absence = -0.5 must be >= 0"),
        ],
    )
    def test_bad_variant_is_refused_in_one_line(self, kwargs, match):
        with pytest.raises(InputError, match=match) as err:
            Variant(**kwargs)
        assert "\n" not in str(err.value)


class TestCommands:
    def test_model_through_explicit_gauge(self, tmp_path, capsys):
        out = tmp_path / "m.h5"
        argv = ["model", "--n", "4", "--duration", "2", "--v", str(V), "--sample-dt", str(DT)]
        gauge = ["--gauge-mass-g", "4.97", "--gauge-stiffness", "1000"]
        assert main([*argv, *gauge, "--gauge-damping-ratio", "0.5", "--out", str(out)]) == 0
        assert "71.4 Hz gauge" in capsys.readouterr().out
        assert main([*argv, *gauge, "--out", str(tmp_path / "x.h5")]) == 2
        assert "go together" in capsys.readouterr().err
        assert not (tmp_path / "x.h5").exists()

    def test_calibrate_refuses_a_negative_f0_before_writing(self, tmp_path, capsys, monkeypatch):
        import spring_model.calibrate as sc

        run = tmp_path / "run.h5"
        argv = ["model", "--n", "4", "--duration", "400", "--sample-dt", "0.5"]
        assert main([*argv, "--out", str(run)]) == 0
        real = sc.calibrate
        monkeypatch.setattr(
            sc, "calibrate", lambda s, **kw: dataclasses.replace(real(s, **kw), f0=-1e-3)
        )
        out, sim = tmp_path / "c.json", tmp_path / "sim.h5"
        assert main(["calibrate", str(run), "--out", str(out), "--simulate", str(sim)]) == 2
        # a 400 s run is also too short to trust, which warns first (analysis.runlength)
        err = [ln for ln in capsys.readouterr().err.splitlines() if "warning:" not in ln]
        assert len(err) == 1 and "f0 = -0.001 N" in err[0] and "--by-simulation" in err[0]
        assert not out.exists() and not sim.exists()
        assert main(["calibrate", str(run), "--out", str(out), "--verdict"]) == 2
        assert "--verdict needs --by-simulation and >= 3 runs" in capsys.readouterr().err
