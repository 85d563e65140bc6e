"""The paper's law of <F>(gamma) fitted: gamma_c and beta recovered with their intervals."""

import numpy as np
import pytest

from analysis.critical import gamma_c_fit, reduced_packing
from analysis.errors import InputError

GAMMA_C, BETA = 0.645, 1.53  # the paper's values (Sec. III.B.1)


def piecewise(g, gamma_c=GAMMA_C, beta=BETA, slope=0.5, intercept=-0.2, d=60.0):
    """Truth: the paper's law, linear below gamma_c, F_c + d (g - gamma_c)^beta above."""
    f_c = slope * gamma_c + intercept
    return np.where(
        g < gamma_c, slope * g + intercept, f_c + d * np.clip(g - gamma_c, 0, None) ** beta
    )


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
