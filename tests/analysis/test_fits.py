import numpy as np
import pytest

from analysis.critical import gamma_c_fit, reduced_packing
from analysis.errors import InputError
from analysis.fits import log_fit, power_law_fit

GAMMA_C, BETA = 0.645, 1.53  # the paper's values (Sec. III.B.1)


def piecewise(g, gamma_c=GAMMA_C, beta=BETA, slope=0.5, intercept=-0.2, d=60.0):
    """Truth: the paper's law, linear below gamma_c, F_c + d (g - gamma_c)^beta above."""
    f_c = slope * gamma_c + intercept
    return np.where(
        g < gamma_c, slope * g + intercept, f_c + d * np.clip(g - gamma_c, 0, None) ** beta
    )


def line_errors(u, sigma):
    """Closed-form standard errors of intercept and slope of an unweighted straight line."""
    sxx = np.sum((u - u.mean()) ** 2)
    return sigma * np.sqrt(1 / u.size + u.mean() ** 2 / sxx), sigma / np.sqrt(sxx)


class TestLogFit:
    def test_recovers_parameters_with_sigma(self):
        # <F> = a + b ln(omega) as in the paper's Eq. 5 factor (22.802 + 2.588 log omega).
        omega = np.geomspace(6.3e-6, 8.7e-4, 12)
        sigma = 0.05
        y = 22.802 + 2.588 * np.log(omega) + np.random.default_rng(0).normal(0, sigma, 12)
        fit = log_fit(omega, y, sigma=sigma)
        # with absolute sigma the errors are the closed-form ones exactly
        a_err, b_err = line_errors(np.log(omega), sigma)
        assert (fit.a_err, fit.b_err) == pytest.approx((a_err, b_err), rel=1e-6)
        assert fit.a == pytest.approx(22.802, abs=3 * fit.a_err)
        assert fit.b == pytest.approx(2.588, abs=3 * fit.b_err)

    def test_errors_from_residuals(self):
        # Without sigma, errors come from the scatter: within the chi-square spread of the
        # residual variance at 18 dof (~17 % on the standard error): 50 %.
        x = np.geomspace(1e-3, 1.0, 20)
        y = 1.0 + 0.3 * np.log(x) + np.random.default_rng(1).normal(0, 0.02, 20)
        fit = log_fit(x, y)
        a_err, b_err = line_errors(np.log(x), 0.02)
        assert fit.b_err == pytest.approx(b_err, rel=0.5)
        assert fit.b == pytest.approx(0.3, abs=3 * fit.b_err)

    def test_two_points(self):
        fit = log_fit([1.0, np.e], [2.0, 3.0])
        assert (fit.a, fit.b) == pytest.approx((2.0, 1.0))
        assert np.isnan(fit.a_err) and np.isnan(fit.b_err)

    @pytest.mark.parametrize(
        "x, y, kw, match",
        [
            ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], {}, "x must be > 0"),
            ([1.0, 2.0], [1.0, 2.0, 3.0], {}, "equal lengths"),
            ([1.0, 2.0, np.nan], [1.0, 2.0, 3.0], {}, "x has 1 non-finite"),
            ([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], {"sigma": 0.0}, "sigma must be finite and > 0"),
            ([1.0], [1.0], {}, "x has 1 value"),
        ],
    )
    def test_bad_input(self, x, y, kw, match):
        with pytest.raises(InputError, match=match):
            log_fit(x, y, **kw)


class TestPowerLawFit:
    def test_recovers_parameters_above_crossover(self):
        # Truth: y = 3 r^1.53 above r = 0.02, flat below (a crossover).  3 % multiplicative
        # noise, i.e. sigma_ln = 0.03; absolute errors are then the closed-form ones.
        r = np.geomspace(1e-3, 0.5, 30)
        noise = np.exp(np.random.default_rng(2).normal(0, 0.03, r.size))
        y = np.where(r < 0.02, 3 * 0.02**1.53, 3 * r**1.53) * noise
        fit = power_law_fit(r, y, x_min=0.02, sigma=0.03 * y)
        u = np.log(r[r >= 0.02])
        ln_a_err, p_err = line_errors(u, 0.03)
        assert fit.exponent_err == pytest.approx(p_err, rel=0.05)  # sigma/y vs ln-noise
        assert fit.exponent == pytest.approx(1.53, abs=3 * fit.exponent_err)
        assert fit.prefactor == pytest.approx(3.0, abs=3 * fit.prefactor_err)
        assert fit.prefactor_err == pytest.approx(fit.prefactor * ln_a_err, rel=0.05)
        assert fit.x_min == r[r >= 0.02][0]
        # without the crossover the flat part drags the exponent far down
        assert power_law_fit(r, y).exponent < 1.3

    def test_exact(self):
        x = np.array([1.0, 2.0, 4.0, 8.0])
        fit = power_law_fit(x, 5.0 * x**-0.5)
        assert (fit.prefactor, fit.exponent) == pytest.approx((5.0, -0.5))

    @pytest.mark.parametrize(
        "x, y, kw, match",
        [
            ([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], {"x_min": 2.5}, "leaves 1 point"),
            ([1.0, 2.0, 3.0], [1.0, -2.0, 3.0], {}, "must be > 0"),
            ([-1.0, 2.0, 3.0], [1.0, 2.0, 3.0], {}, "must be > 0"),
        ],
    )
    def test_bad_input(self, x, y, kw, match):
        with pytest.raises(InputError, match=match):
            power_law_fit(x, y, **kw)


class TestReducedPacking:
    def test_values(self):
        assert reduced_packing(0.645 * 1.1, 0.645) == pytest.approx(0.1)
        np.testing.assert_allclose(reduced_packing([0.645, 1.29], 0.645), [0.0, 1.0])

    def test_bad_gamma_c(self):
        with pytest.raises(InputError, match="gamma_c = 0"):
            reduced_packing(0.7, 0)


class TestGammaCFit:
    gamma = np.linspace(0.55, 0.80, 26)

    def test_recovers_paper_values(self):
        # Noise 0.03 N on forces of 0.08 .. 3.6 N.  The bootstrap interval must cover the
        # truth (coverage is checked separately below); the point estimates lie inside it.
        f = piecewise(self.gamma) + np.random.default_rng(3).normal(0, 0.03, self.gamma.size)
        fit = gamma_c_fit(self.gamma, f, sigma=0.03, n_boot=200, seed=0)
        assert fit.gamma_c_ci[0] <= GAMMA_C <= fit.gamma_c_ci[1]
        assert fit.beta_ci[0] <= BETA <= fit.beta_ci[1]
        assert fit.gamma_c_ci[0] <= fit.gamma_c <= fit.gamma_c_ci[1]
        assert fit.gamma_c == pytest.approx(GAMMA_C, abs=0.01)  # CI half-width ~0.01
        assert fit.beta == pytest.approx(BETA, abs=0.2)  # CI half-width ~0.15
        assert fit.F_c == pytest.approx(fit.slope * fit.gamma_c + fit.intercept)
        # rms of 26 residuals of N(0, 0.03) with 5 fitted parameters: 0.03 sqrt(21/26) +- 15 %
        assert fit.residual_rms == pytest.approx(0.03 * np.sqrt(21 / 26), rel=0.3)
        assert fit.n_boot == 200

    def test_exact_data(self):
        fit = gamma_c_fit(self.gamma, piecewise(self.gamma), n_boot=0)
        assert fit.gamma_c == pytest.approx(GAMMA_C, abs=1e-6)
        assert fit.beta == pytest.approx(BETA, abs=1e-5)
        assert (fit.slope, fit.intercept, fit.d) == pytest.approx((0.5, -0.2, 60.0), rel=1e-5)
        assert fit.residual_rms < 1e-8
        assert np.isnan(fit.gamma_c_ci[0]) and fit.n_boot == 0

    def test_deterministic_and_order_free(self):
        f = piecewise(self.gamma) + np.random.default_rng(4).normal(0, 0.03, self.gamma.size)
        a = gamma_c_fit(self.gamma, f, n_boot=20, seed=7)
        assert gamma_c_fit(self.gamma, f, n_boot=20, seed=7) == a
        perm = np.random.default_rng(5).permutation(self.gamma.size)
        b = gamma_c_fit(self.gamma[perm], f[perm], n_boot=0)
        assert b.gamma_c == pytest.approx(a.gamma_c, abs=1e-7)

    def test_bootstrap_coverage(self):
        # Ten noisy data sets: a 95 % interval should miss the truth in ~0.5 of them; over
        # 40 sets this percentile bootstrap covered gamma_c 92 % and beta 90 % of the time.
        # P(>= 7 of 10 | p = 0.9) = 0.99.  Seeds are fixed, so this is deterministic.
        hits = np.zeros(2)
        for k in range(10):
            f = piecewise(self.gamma) + np.random.default_rng(100 + k).normal(0, 0.03, 26)
            fit = gamma_c_fit(self.gamma, f, n_boot=60, seed=k)
            hits += [
                fit.gamma_c_ci[0] <= GAMMA_C <= fit.gamma_c_ci[1],
                fit.beta_ci[0] <= BETA <= fit.beta_ci[1],
            ]
        assert np.all(hits >= 7)

    @pytest.mark.parametrize(
        "g, f, kw, match",
        [
            (np.linspace(0.5, 0.8, 5), np.ones(5), {}, "5 distinct values"),
            (np.linspace(0.5, 0.8, 8), np.ones(8), {"n_boot": -1}, "n_boot = -1"),
            (np.linspace(0.5, 0.8, 8), np.r_[np.ones(7), np.nan], {}, "force has 1 non-finite"),
            (np.linspace(0.5, 0.8, 8), np.ones(7), {}, "equal lengths"),
        ],
    )
    def test_bad_input(self, g, f, kw, match):
        with pytest.raises(InputError, match=match):
            gamma_c_fit(g, f, **kw)
