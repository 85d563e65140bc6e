import numpy as np
import pytest

from analysis.errors import InputError
from analysis.exponents import power_law_interval

# The paper's five tracer diameters [cm] (Fig. 18), three replicas each.
A = np.repeat([0.744, 0.876, 1.25, 1.61, 1.93], 3)
P = 1.5  # truth exponent


def draw(seed, rel=0.05):
    """<F> = 0.05 a^1.5 N with 5 % lognormal scatter: Gaussian residuals in ln y, as fitted."""
    return 0.05 * A**P * np.exp(np.random.default_rng(seed).normal(0, rel, A.size))


class TestPowerLawInterval:
    def test_t_interval_coverage(self):
        # 200 seeds: a 95 % interval covers the truth in 190 +- 3.1 (binomial sd); accept
        # [181, 199], i.e. +-3 sd (a z = 1.96 interval at 13 dof would give ~93 %, a
        # wrongly-sized one far less or all 200)
        hits = sum(
            lo <= P <= hi
            for lo, hi in (power_law_interval(A, draw(s), n_boot=0).exponent_ci for s in range(200))
        )
        assert 181 <= hits <= 199

    def test_sigma_given_matches_scatter_interval_size(self):
        # with the true relative error as sigma the interval half-width is t * sigma_p, where
        # sigma_p = rel / sqrt(sum (ln a - mean)^2) in closed form; chi2/dof ~ 1
        rel = 0.05
        y = draw(7, rel)
        r = power_law_interval(A, y, sigma=rel * y, n_boot=0)
        u = np.log(A)
        sp = rel / np.sqrt(np.sum((u - u.mean()) ** 2))
        half = 0.5 * (r.exponent_ci[1] - r.exponent_ci[0])
        from scipy.stats import t

        assert half == pytest.approx(
            t.ppf(0.975, A.size - 2) * sp * np.sqrt(max(1, r.chi2_dof)), rel=1e-6
        )
        assert 0.3 < r.chi2_dof < 2.2  # chi2(13)/13 within its 99 % range

    def test_understated_sigma_inflates(self):
        y = draw(3, 0.05)
        small = power_law_interval(A, y, sigma=0.005 * y, n_boot=0)  # 10x too small
        scatter = power_law_interval(A, y, n_boot=0)
        assert small.chi2_dof > 20
        w_small = np.diff(small.exponent_ci)[0]
        # Birge-inflated it is the scatter interval (same weights up to a constant)
        assert w_small == pytest.approx(np.diff(scatter.exponent_ci)[0], rel=1e-6)

    def test_bootstrap_interval(self):
        # 20 seeds x 200 resamples: the percentile interval covers the truth in >= 16
        # (expected ~ 19 of 20 at 95 %, a bit fewer since the case bootstrap of 15 points
        # is narrow by ~sqrt(13/15); 16 is 3 binomial sd below 19)
        hits = 0
        for s in range(20):
            r = power_law_interval(A, draw(s), n_boot=200, seed=s)
            assert r.n_boot == 200
            hits += r.exponent_boot_ci[0] <= P <= r.exponent_boot_ci[1]
        assert hits >= 16

    def test_noiseless_is_exact(self):
        r = power_law_interval(A, 0.05 * A**P, n_boot=20)
        assert r.fit.exponent == pytest.approx(P, abs=1e-9)
        assert r.exponent_boot_ci == pytest.approx((P, P), abs=1e-9)

    def test_errors(self):
        with pytest.raises(InputError, match="distinct"):
            power_law_interval([1.0, 1.0, 2.0, 2.0], [1.0, 1.0, 2.0, 2.0])
        with pytest.raises(InputError, match="level"):
            power_law_interval(A, draw(0), level=1.5)


class TestLocalSlopes:
    def test_block_offsets_cancel_and_a_kink_is_found(self):
        # F ~ a between 0.75 and 1.25 cm, ~ a^2 above, times a packing factor (x0.6 .. x1.4)
        # that is common to every a: each packing's own differences give the slopes exactly
        from analysis.exponents import local_slopes

        a = np.repeat([0.75, 1.0, 1.25, 1.6, 2.0], 4)
        law = np.where(a <= 1.25, a, 1.25 * (a / 1.25) ** 2)
        F = law * np.tile([0.6, 0.9, 1.1, 1.4], 5)
        got = local_slopes(a, F, np.tile(["p0", "p1", "p2", "p3"], 5))
        np.testing.assert_allclose([s.slope for s in got], [1, 1, 2, 2], rtol=1e-12)
        assert all(s.n == 4 and s.hi - s.lo < 1e-9 for s in got)

    def test_noise_gives_intervals_that_hold_the_truth(self):
        # 5 % run noise, 6 packings: the 95 % t interval (5 dof) must hold the true slope 1.5
        from analysis.exponents import local_slopes

        rng = np.random.default_rng(3)
        a = np.repeat([1.0, 1.5, 2.0], 6)
        F = a**1.5 * np.exp(0.05 * rng.standard_normal(a.size)) * np.tile(np.linspace(1, 2, 6), 3)
        for s in local_slopes(a, F, np.tile(np.arange(6), 3)):
            assert s.lo < 1.5 < s.hi
