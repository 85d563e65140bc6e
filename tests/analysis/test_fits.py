"""Fits of a law to points: the log and power-law fits against closed-form errors."""

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.fits import log_fit, power_law_fit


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
