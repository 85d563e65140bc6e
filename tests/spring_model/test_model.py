"""Spring model against renewal theory, closed forms and limit cases."""

import numpy as np
import pytest
from scipy import stats

from analysis.errors import InputError
from spring_model import theory
from spring_model.model import SpringModel, failure_ages, simulate
from spring_model.thresholds import Exponential, LogDecay, ScipyLaw, Uniform


def block_error(x, blocks=50):
    """Standard error of the mean of a correlated series from block means.

    Blocks are much longer than a loading cycle here (>= 40 cycles each), so block means are
    close to independent and std/sqrt(blocks) is an honest error bar.
    """
    means = x[: x.size // blocks * blocks].reshape(blocks, -1).mean(axis=1)
    return means.std(ddof=1) / np.sqrt(blocks)


LAWS = {
    "uniform": Uniform(0.1, 0.9),
    "exponential": Exponential(0.5),
    "exponential+offset": Exponential(0.3, offset=0.2),
    "scipy-gamma": ScipyLaw(stats.gamma(2.0, scale=0.25), label="gamma"),
}


class TestRenewalMean:
    # The closed form E[g^2]/(2 E[g]) is written out here independently of spring_model.theory.
    @pytest.mark.parametrize(
        "law, expected",
        [
            (Uniform(0.1, 0.9), (0.01 + 0.09 + 0.81) / 3 / (2 * 0.5)),
            (Exponential(0.5), 2 * 0.25 / (2 * 0.5)),
            (Exponential(0.3, offset=0.2), (0.04 + 2 * 0.2 * 0.3 + 2 * 0.09) / (2 * 0.5)),
        ],
    )
    def test_theory_closed_form(self, law, expected):
        model = SpringModel(n=1, k0=1.0, v=1.0, thresholds=law)
        assert theory.mean_force(model) == pytest.approx(expected, rel=1e-12)

    @pytest.mark.parametrize("name", list(LAWS))
    @pytest.mark.parametrize("f0", [0.0, 0.05])
    def test_simulated_mean(self, name, f0):
        model = SpringModel(n=10, k0=2.0, v=0.5, f0=f0, thresholds=LAWS[name])
        run = simulate(model, duration=2e4, sample_dt=0.05, seed=11)
        err = block_error(run.series.force)
        # 4 standard errors: a false failure has probability ~6e-5 per case.
        assert abs(run.series.force.mean() - theory.mean_force(model)) < 4 * err

    def test_std_of_sum_of_independent_springs(self):
        # For exponential thresholds of mean m (f0 = 0) one spring has E[f^2] = E[g^3]/(3E[g])
        # = 2 m^2 and E[f] = m, so Var f = m^2; n independent springs: std = sqrt(n) m.
        m, n = 0.5, 10
        run = simulate(
            SpringModel(n=n, k0=1.0, v=1.0, thresholds=Exponential(m)),
            duration=4e4,
            sample_dt=0.05,
            seed=5,
        )
        x = run.series.force
        sq_err = block_error((x - x.mean()) ** 2)
        # 4 standard errors of the block estimate of the variance
        assert abs(x.var() - n * m * m) < 4 * sq_err


class TestStationaryDistribution:
    @pytest.mark.parametrize("law, spacing", [(Uniform(0.1, 0.9), 2.0), (Exponential(0.5), 3.0)])
    def test_one_spring_ks(self, law, spacing):
        # Samples spaced by >= 2 maximal cycles (uniform) or 6 mean cycles (exponential) are
        # practically independent, so the KS p-value is meaningful; reject only at p < 1e-3.
        model = SpringModel(n=1, k0=1.0, v=1.0, thresholds=law)
        run = simulate(model, duration=2e4, sample_dt=0.01, seed=3)
        step = int(round(spacing / 0.01))
        sample = run.series.force[::step]
        res = stats.kstest(sample, lambda f: theory.single_spring_cdf(model, f))
        assert res.pvalue > 1e-3, res

    def test_cdf_closed_form_uniform(self):
        # P(f <= x) = (1/E[g]) int_0^x P(g > y) dy for g ~ U[g0, g1], f0 = 0, by hand.
        g0, g1 = 0.1, 0.9
        model = SpringModel(n=1, thresholds=Uniform(g0, g1))
        x = np.linspace(0, 1, 101)
        inner = np.clip(x, g0, g1)
        integral = np.minimum(x, g0) + (g1 * (inner - g0) - (inner**2 - g0**2) / 2) / (g1 - g0)
        expected = integral / ((g0 + g1) / 2)
        np.testing.assert_allclose(theory.single_spring_cdf(model, x), expected, atol=1e-7)


class TestSawtooth:
    def test_narrow_band_period(self):
        # Thresholds in [0.49, 0.51] N, k0 v = 1 N/s: every spring fails after 0.49-0.51 s, and
        # started together they stay in phase for hundreds of cycles; the force's fundamental
        # is at 1/0.5 s = 2 Hz.  Frequency resolution 1/200 s = 0.005 Hz, so 1% is 4 bins.
        model = SpringModel(n=10, k0=1.0, v=1.0, thresholds=Uniform(0.49, 0.51))
        run = simulate(model, duration=200.0, sample_dt=1e-3, seed=2, burn_in=0.0)
        f = run.series.force - run.series.force.mean()
        power = np.abs(np.fft.rfft(f)) ** 2
        freq = np.fft.rfftfreq(f.size, 1e-3)
        peak = freq[1:][np.argmax(power[1:])]
        assert peak == pytest.approx(2.0, rel=0.01)
        # and it is a sawtooth, not noise: the fundamental dominates the spectrum
        assert power[1:].max() > 0.2 * power[1:].sum()


class TestDecay:
    @pytest.mark.parametrize("mode", ["multiplicative", "additive"])
    @pytest.mark.parametrize("f0", [0.0, 0.05])
    def test_lambert_w_root_solves_failure_condition(self, mode, f0):
        # Independent check of the closed form: the root makes the two sides equal.
        d = LogDecay(t0=1e3, tau1=0.01, mode=mode)
        model = SpringModel(n=1, k0=1.0, v=0.3, f0=f0, thresholds=Uniform(0.1, 0.9), decay=d)
        g = np.linspace(0.1, 0.9, 41)
        tau = failure_ages(model, g)
        b = d.amplitude * (g if mode == "multiplicative" else 0.5)
        lhs = f0 + 0.3 * tau
        rhs = g - b * np.log1p(tau / d.tau1)
        np.testing.assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-12)

    @pytest.mark.parametrize("mode", ["multiplicative", "additive"])
    def test_mean_matches_renewal_quadrature(self, mode):
        model = SpringModel(
            n=10, k0=1.0, v=1.0, thresholds=Exponential(0.5), decay=LogDecay(1e3, 0.01, mode)
        )
        run = simulate(model, duration=2e4, sample_dt=0.05, seed=4)
        assert abs(run.series.force.mean() - theory.mean_force(model)) < 4 * block_error(
            run.series.force
        )

    def test_mean_grows_linearly_in_log_v_over_two_decades(self):
        # Modification II: <F> = a + b ln v.  First-order expansion of the renewal mean gives
        # b = A <F>_0 (A = 1/ln(1 + t0/tau1)); the quadrature truth must be linear in ln v to
        # within 1% of its range, and the simulations must follow it.
        speeds = np.logspace(-1, 1, 5)
        decay = LogDecay(t0=1e4, tau1=1e-3)
        means, truth = [], []
        for k, v in enumerate(speeds):
            model = SpringModel(n=10, k0=1.0, v=float(v), thresholds=Exponential(0.5), decay=decay)
            mean_interval = 0.5 / v
            run = simulate(
                model, duration=4000 * mean_interval, sample_dt=mean_interval / 20, seed=k
            )
            means.append(run.series.force.mean())
            truth.append(theory.mean_force(model))
            assert abs(means[-1] - truth[-1]) < 4 * block_error(run.series.force)
        fit = stats.linregress(np.log(speeds), truth)
        resid = np.asarray(truth) - (fit.intercept + fit.slope * np.log(speeds))
        assert np.abs(resid).max() < 0.01 * np.ptp(truth)
        no_decay = 10 * 0.5
        assert fit.slope == pytest.approx(decay.amplitude * no_decay, rel=0.25)
        fit_sim = stats.linregress(np.log(speeds), means)
        assert fit_sim.rvalue > 0.99


class TestChainsRemovedAndAdded:
    """A failed chain stays absent for an exponential drive length of mean ell, then re-forms."""

    M, F0, K0 = 0.01, 0.002, 4.0  # mean threshold excess [N], reset force [N], k0 [N/m]

    def model(self, n, ell):
        law = Exponential(self.M, offset=self.F0)
        return SpringModel(n=n, k0=self.K0, v=1e-3, f0=self.F0, thresholds=law, reform_length=ell)

    @pytest.mark.parametrize("rho", [0.5, 2.0])
    def test_mean_is_the_alternating_renewal_mean(self, rho):
        # renewal-reward: a cycle is loading A = X/(k0 v) (X ~ Exp(m)) then absence D (mean
        # ell/v); a spring's mean force is (f0 E[A] + k0 v E[A^2]/2) / (E[A] + E[D]), so
        # <F> = n m (f0 + m) / (m + k0 ell).  ~1e4 cycles per spring; the batch-means error
        # over 20 blocks, 4.5 of them (Student t, 19 dof: false alarm < 0.1 %)
        ell = rho * self.M / self.K0
        f = simulate(self.model(6, ell), duration=2e4 * 2.5, sample_dt=2.5, seed=3).series.force
        truth = 6 * self.M * (self.F0 + self.M) / (self.M + self.K0 * ell)
        blocks = f[: f.size // 20 * 20].reshape(20, -1).mean(axis=1)
        assert abs(f.mean() - truth) <= 4.5 * blocks.std(ddof=1) / np.sqrt(20)

    def test_a_lone_chain_is_absent_the_expected_fraction_of_time(self):
        # one spring: F is exactly 0 while its chain is absent (f0 > 0 otherwise), a fraction
        # E[D] / (E[A] + E[D]) = k0 ell / (m + k0 ell) = 2/3 of the time at rho = 2; the
        # samples are a time average over ~2e4 cycles: binomial-like error < 0.01
        ell = 2.0 * self.M / self.K0
        f = simulate(self.model(1, ell), duration=1e5, sample_dt=1.0, seed=5).series.force
        assert np.mean(np.abs(f) < 1e-9) == pytest.approx(2 / 3, abs=0.02)
        assert f.min() > -1e-9  # the total age never goes negative beyond rounding

    def test_fluctuations_grow_with_absences(self):
        # the number of chains carrying force fluctuates, so std/<F> exceeds the paper
        # model's (at f0 = 0: exactly 1/sqrt(n) for exponential thresholds)
        paper = simulate(self.model(6, 0.0), duration=2e4, sample_dt=1.0, seed=1).series.force
        absent = simulate(self.model(6, 0.005), duration=2e4, sample_dt=1.0, seed=1).series.force
        assert absent.std() / absent.mean() > 1.3 * paper.std() / paper.mean()

    def test_negative_length_is_refused(self):
        with pytest.raises(InputError, match="reform-length = -1.0 must be >= 0 m"):
            self.model(3, -1.0)


class TestReproducibility:
    def test_same_seed_same_output(self):
        model = SpringModel(n=5, thresholds=Exponential(0.05))
        a = simulate(model, duration=1e4, sample_dt=1.0, seed=9)
        b = simulate(model, duration=1e4, sample_dt=1.0, seed=9)
        np.testing.assert_array_equal(a.series.force, b.series.force)
        c = simulate(model, duration=1e4, sample_dt=1.0, seed=10)
        assert not np.array_equal(a.series.force, c.series.force)

    def test_streams_are_per_spring(self):
        # Adding a spring must not change the failures of the existing ones.
        law = Exponential(0.05)
        a = simulate(
            SpringModel(n=3, thresholds=law), duration=1e4, sample_dt=1.0, seed=1, burn_in=100.0
        )
        b = simulate(
            SpringModel(n=4, thresholds=law), duration=1e4, sample_dt=1.0, seed=1, burn_in=100.0
        )
        for i in range(3):
            np.testing.assert_array_equal(
                a.failures.time[a.failures.spring == i], b.failures.time[b.failures.spring == i]
            )


class TestBadInput:
    @pytest.mark.parametrize(
        "kwargs, match",
        [
            ({"k0": -1.0}, "k0"),
            ({"v": 0.0}, "v"),
            ({"n": 0}, "n"),
            ({"f0": -0.1}, "f0"),
            ({"thresholds": Uniform(0.1, 0.2), "f0": 0.5}, "f0"),
        ],
    )
    def test_model_parameters(self, kwargs, match):
        with pytest.raises(InputError, match=match):
            SpringModel(**kwargs)

    def test_uniform_order(self):
        with pytest.raises(InputError, match="g1 >= g0"):
            Uniform(0.9, 0.1)

    def test_t0_not_above_sample(self):
        model = SpringModel(decay=LogDecay(t0=0.5, tau1=0.1))
        with pytest.raises(InputError, match="t0"):
            simulate(model, duration=100.0, sample_dt=1.0)


class TestKeffFromBuildups:
    def test_buildup_rate_peak_is_n_k0_v(self):
        # Between failures every spring loads at k0 v, so a build-up sampled without a failure
        # inside has rate exactly n k0 v; the rate-peak mode finds that spike, and the slope
        # over speeds is n k0 to rounding error.
        from analysis import avalanches

        n, k0 = 7, 2.5
        speeds = np.array([2e-4, 5e-4, 1e-3, 3e-3])
        peaks = []
        for k, v in enumerate(speeds):
            model = SpringModel(n=n, k0=k0, v=float(v), thresholds=Uniform(0.1, 0.9))
            cycle = model.mean_interval()
            run = simulate(model, duration=500 * cycle, sample_dt=cycle / 40, seed=k)
            av = avalanches.find_avalanches(run.series.force, run.series.dt, kind="buildup")
            peaks.append(avalanches.rate_peak(av))
        fit = avalanches.k_eff(speeds, np.array(peaks))
        assert fit.slope == pytest.approx(n * k0, rel=1e-9)
