import warnings

import numpy as np
import pytest

from analysis.correlation import (
    DECAY_LEVEL,
    Correlation,
    autocorrelation,
    correlation_length,
    correlation_time,
    initial_decay,
    lag_to_displacement,
)
from analysis.errors import InputError


def naive_acf(x, max_lag):
    """Reference: the biased estimator written as explicit sums (freud's simple_msd style)."""
    x = np.asarray(x, float) - np.mean(x)
    n = x.size
    acov = np.array([np.dot(x[: n - k], x[k:]) / n for k in range(max_lag + 1)])
    return acov / acov[0], acov[0]


class TestAutocorrelation:
    def test_matches_naive_sum(self):
        x = np.random.default_rng(0).normal(size=777).cumsum() + 3.0  # odd length, non-zero mean
        corr = autocorrelation(x, 0.25, max_lag=776)
        ref, var = naive_acf(x, 776)
        np.testing.assert_allclose(corr.c, ref, atol=1e-12)
        assert corr.variance == pytest.approx(var, rel=1e-12)
        assert corr.variance == pytest.approx(np.var(x), rel=1e-12)
        np.testing.assert_allclose(corr.lag, 0.25 * np.arange(777))
        assert corr.n == 777 and corr.c[0] == 1.0

    def test_ou_is_exponential(self, ou):
        # Truth C(k) = exp(-k dt/tau).  For n/tau = 5e4 independent stretches the Bartlett
        # standard error of each C(k) is <~ sqrt(2 tau/T) = 0.006; 0.03 is 5 sigma.
        tau, dt = 20.0, 1.0
        corr = autocorrelation(ou(10**6, tau, dt, var=3.0, seed=1), dt, max_lag=100)
        np.testing.assert_allclose(corr.c, np.exp(-corr.lag / tau), atol=0.03)
        assert corr.variance == pytest.approx(3.0, rel=0.05)  # var of var: ~sqrt(2 tau/T)

    def test_default_max_lag(self, white):
        assert autocorrelation(white(1001), 1.0).lag.size == 501  # n // 2 + 1 lags

    @pytest.mark.parametrize(
        "kw, match",
        [
            ({"max_lag": 1}, "max_lag = 1"),
            ({"max_lag": 100}, "max_lag = 100"),
            ({"dt": -1.0}, "dt = -1.0"),
        ],
    )
    def test_bad_parameters(self, white, kw, match):
        with pytest.raises(InputError, match=match):
            autocorrelation(white(100), **{"dt": 1.0, **kw})

    def test_constant_series(self):
        with pytest.raises(InputError, match="force is constant"):
            autocorrelation(np.full(100, 2.0), 1.0)

    def test_nan(self):
        with pytest.raises(InputError, match="force has 1 non-finite"):
            autocorrelation(np.r_[np.ones(50), np.nan, np.zeros(49)], 1.0)


class TestBlockedSums:
    """Few lags (max_lag <= n/16) are summed block by block; the sums are the same."""

    @pytest.mark.parametrize("n, max_lag", [(16 * 40, 40), (50_003, 2), (200_001, 3000)])
    def test_matches_naive_sum(self, n, max_lag):
        # 200_001 samples with 3000 lags span 12 blocks of 2^14 and a ragged last one
        x = np.random.default_rng(n).normal(size=n).cumsum() * 1e-3 + 7.0
        corr = autocorrelation(x, 1.0, max_lag=max_lag)
        ref, var = naive_acf(x, max_lag)
        # the naive dot products themselves round at ~1e-15 of C(0)
        np.testing.assert_allclose(corr.c, ref, atol=1e-12)
        assert corr.variance == pytest.approx(var, rel=1e-12)


class TestInitialDecay:
    @pytest.mark.parametrize("tau", [3.0, 2000.0])  # one pass; and past the first 1024 lags
    def test_same_t_c_as_all_lags(self, ou, tau):
        x = ou(400_000, tau, 1.0, seed=7)
        full = correlation_time(autocorrelation(x, 1.0))
        fast = initial_decay(x, 1.0)
        assert fast.lag.size < x.size // 2 + 1  # it did stop early
        fit = correlation_time(fast)
        assert fit.t_c == pytest.approx(full.t_c, rel=1e-9)
        # the fit's covariance scales with its residuals, whose last bits round differently
        # in the two sums; 1e-6 is still 10^4 below any tolerance on stderr in these tests
        assert fit.stderr == pytest.approx(full.stderr, rel=1e-6)

    def test_grows_by_eight_until_below_one_over_e(self, ou):
        # tau = 20 samples: C(16) ~ exp(-0.8) > 1/e, C(128) < 1/e, so 2 -> 16 -> 128 lags
        corr = initial_decay(ou(100_000, 20.0, 1.0, seed=8), 1.0, first_lags=2)
        assert corr.lag.size == 129 and corr.c.min() < DECAY_LEVEL


class TestCorrelationTime:
    def test_ou_recovered_within_stated_error(self, ou):
        tau, dt = 0.2, 0.01
        corr = autocorrelation(ou(400_000, tau, dt, seed=2), dt, max_lag=500)
        fit = correlation_time(corr)
        # stderr ~ 2 tau sqrt(tau/T) = 0.0018 s (1 %); 3 stated errors.
        assert fit.t_c == pytest.approx(tau, abs=3 * fit.stderr)
        assert fit.stderr == pytest.approx(2 * tau * np.sqrt(tau / (400_000 * dt)), rel=0.2)
        assert fit.amplitude == pytest.approx(1.0, abs=0.02)
        # default window: up to the first lag below 1/e
        k = int(round(fit.window[1] / dt))
        assert corr.c[k] < DECAY_LEVEL <= corr.c[k - 1] and fit.window[0] == 0.0

    def test_stated_error_matches_replicate_scatter(self, ou):
        # Independent check of the error model: 40 OU series of 2e4 samples, tau = 20 dt.
        # The spread of 40 estimates is itself known to ~11 %; accept the stated stderr
        # within [0.65, 1.5] of it (+-3 sigma), far tighter than the ~15x underestimate of
        # the bare least-squares error.
        tau = 20.0
        fits = [
            correlation_time(autocorrelation(ou(20_000, tau, 1.0, seed=s), 1.0, max_lag=400))
            for s in range(40)
        ]
        t_c = np.array([f.t_c for f in fits])
        ratio = np.mean([f.stderr for f in fits]) / np.std(t_c, ddof=1)
        assert 0.65 < ratio < 1.5
        # and the mean is unbiased within its standard error (3 sigma)
        assert np.mean(t_c) == pytest.approx(tau, abs=3 * np.std(t_c) / np.sqrt(40))

    def test_exact_exponential(self):
        lag = np.arange(200) * 0.5
        fit = correlation_time(Correlation(lag, 0.9 * np.exp(-lag / 7.3), 1.0, 10**9))
        assert fit.t_c == pytest.approx(7.3, rel=1e-6)
        assert fit.amplitude == pytest.approx(0.9, rel=1e-6)

    def test_explicit_window(self):
        lag = np.arange(100) * 1.0
        c = np.where(lag < 10, np.exp(-lag / 4.0), 0.5 * np.exp(-lag / 4.0))  # kink at 10 s
        assert correlation_time(Correlation(lag, c, 1.0, 10**9), window=8.0).t_c == pytest.approx(
            4.0, rel=1e-6
        )
        fit = correlation_time(Correlation(lag, c, 1.0, 10**9), window=(12.0, 30.0))
        assert fit.t_c == pytest.approx(4.0, rel=1e-6) and fit.window == (12.0, 30.0)

    def test_short_correlation_uses_three_lags(self, white):
        # White noise: C drops below 1/e at the first lag; the fit still has 3 points and
        # returns a t_c well below one sample.
        fit = correlation_time(autocorrelation(white(100_000, seed=3), 1.0, max_lag=50))
        assert fit.window == (0.0, 2.0)
        assert fit.t_c < 0.5

    def test_never_decays_gives_nan_with_warning(self, random_walk):
        corr = autocorrelation(random_walk(10_000, seed=4), 1.0, max_lag=10)
        with pytest.warns(RuntimeWarning, match="stays above 1/e"):
            fit = correlation_time(corr)
        assert np.isnan(fit.t_c) and np.isnan(fit.stderr) and fit.window == (0.0, 10.0)

    def test_no_warning_when_decaying(self, ou):
        corr = autocorrelation(ou(10_000, 5.0, 1.0, seed=5), 1.0, max_lag=100)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            correlation_time(corr)

    def test_bad_window(self):
        corr = Correlation(np.arange(10.0), np.exp(-np.arange(10.0)), 1.0, 100)
        with pytest.raises(InputError, match="window = 1.5 s holds 2 lags"):
            correlation_time(corr, window=1.5)
        with pytest.raises(InputError, match=r"window = \(1.0, 2.0, 3.0\) must be"):
            correlation_time(corr, window=(1.0, 2.0, 3.0))


class TestCorrelationLength:
    def test_product(self):
        # paper: dx_c = v t_c, about one disk diameter
        assert correlation_length(12.0, 5.0e-4) == pytest.approx(6.0e-3)

    def test_nan_passes_through(self):
        assert np.isnan(correlation_length(np.nan, 1.0))

    @pytest.mark.parametrize(
        "t_c, speed, match",
        [(1.0, 0.0, "speed = 0.0"), (1.0, None, "speed = None"), (-1.0, 1.0, "t_c = -1.0")],
    )
    def test_bad_input(self, t_c, speed, match):
        with pytest.raises(InputError, match=match):
            correlation_length(t_c, speed)


class TestLagToDisplacement:
    def test_collapse_of_rate_invariant_signal(self, ou):
        # The same sample path read at two drive speeds: C against v t coincides (Fig. 7b).
        x = ou(5000, 10.0, 1.0, seed=6)
        a = autocorrelation(x, 2.0, max_lag=100)  # v = 1 mm/s, dt = 2 s
        b = autocorrelation(x, 0.5, max_lag=100)  # v = 4 mm/s, dt = 0.5 s
        np.testing.assert_allclose(lag_to_displacement(a, 1e-3), lag_to_displacement(b, 4e-3))
        np.testing.assert_allclose(a.c, b.c)

    def test_bad_speed(self):
        corr = Correlation(np.arange(3.0), np.ones(3), 1.0, 3)
        with pytest.raises(InputError, match="speed = -2"):
            lag_to_displacement(corr, -2)
