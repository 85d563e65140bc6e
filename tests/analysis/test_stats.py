import numpy as np
import pytest
from scipy import stats as sps

from analysis.errors import InputError
from analysis.stats import (
    Distribution,
    density_histogram,
    force_distribution,
    half_sample_mode,
    ks_distance,
    moments,
)


class TestMoments:
    def test_against_definitions(self):
        # Naive reference: the paper's formulas written out with Python sums.
        f = [0.5, 2.0, 3.5, 1.0, 8.0]
        mean = sum(f) / len(f)
        m = moments(f)
        assert m.n == 5
        assert m.mean == pytest.approx(mean, rel=1e-15)
        assert m.std == pytest.approx((sum((x - mean) ** 2 for x in f) / 5) ** 0.5, rel=1e-14)
        assert m.mean_square == pytest.approx(sum(x * x for x in f) / 5, rel=1e-15)

    def test_mean_square_is_not_mean_removed(self):
        # <F^2> = std^2 + <F>^2 exactly (up to rounding) for any sample.
        f = np.random.default_rng(0).exponential(3.0, 1000) + 2.0
        m = moments(f)
        assert m.mean_square == pytest.approx(m.std**2 + m.mean**2, rel=1e-12)

    @pytest.mark.parametrize(
        "bad, match",
        [
            ([1.0, np.nan, 2.0], "force has 1 non-finite"),
            ([1.0], "force has 1 value"),
            (np.ones((2, 3)), "force must be 1-D"),
        ],
    )
    def test_bad_input(self, bad, match):
        with pytest.raises(InputError, match=match):
            moments(bad)


class TestDensityHistogram:
    def test_normalised_and_counts(self):
        v = np.random.default_rng(1).normal(size=5000)
        d = density_histogram(v, bins=30)
        assert isinstance(d, Distribution)
        assert np.sum(d.density * np.diff(d.edges)) == pytest.approx(1.0, rel=1e-12)
        counts, _ = np.histogram(v, d.edges)
        np.testing.assert_allclose(d.density, counts / (v.size * np.diff(d.edges)))
        np.testing.assert_allclose(d.centers, 0.5 * (d.edges[1:] + d.edges[:-1]))
        assert d.scale is None

    def test_auto_survives_zero_iqr(self):
        # More than half the sample identical: a bare "fd" rule would give a single bin.
        v = np.r_[np.full(600, 2.0), np.linspace(0, 10, 400)]
        assert density_histogram(v).centers.size > 5

    @pytest.mark.parametrize(
        "bins, match", [("fdx", "bins = 'fdx'"), (0, "bins = 0"), ([0, 2, 1], "increasing")]
    )
    def test_bad_bins(self, bins, match):
        with pytest.raises(InputError, match=match):
            density_histogram([1.0, 2.0, 3.0], bins=bins)


class TestForceDistribution:
    def test_exponential_density(self):
        # Truth: P(F) = exp(-F/m)/m.  The emptiest of the 40 bins holds ~1900 of the 10^6
        # samples, a relative Poisson error of 2.3 %; 12 % is 5 sigma there.
        m = 2.5
        f = np.random.default_rng(2).exponential(m, 1_000_000)
        d = force_distribution(f, bins=np.linspace(0, 4 * m, 41))
        width = d.edges[1] - d.edges[0]
        inside = 1 - np.exp(-4.0)  # the histogram is normalised over [0, 4m]
        truth = (np.exp(-d.edges[:-1] / m) - np.exp(-d.edges[1:] / m)) / width / inside
        np.testing.assert_allclose(d.density, truth, rtol=0.12)

    def test_scaled_is_collapse(self):
        # The collapse is P(F/<F>) = P(F) <F>: two exponentials of different means coincide.
        rng = np.random.default_rng(3)
        edges = np.linspace(0, 5, 26)
        a = force_distribution(rng.exponential(1.0, 1_000_000), bins=edges, scaled=True)
        b = force_distribution(rng.exponential(40.0, 1_000_000), bins=edges, scaled=True)
        # The last bin holds ~1500 counts (2.6 % Poisson error each, 3.7 % on the ratio of
        # the two); 20 % is > 5 sigma.
        np.testing.assert_allclose(a.density, b.density, rtol=0.2)
        assert b.scale == pytest.approx(40.0, rel=0.02)

    def test_scaled_equals_raw_times_mean(self):
        f = np.random.default_rng(4).gamma(3.0, 2.0, 10_000)
        raw = force_distribution(f, bins=20)
        sc = force_distribution(f, bins=raw.edges / f.mean(), scaled=True)
        np.testing.assert_allclose(sc.density, raw.density * f.mean(), rtol=1e-10)
        np.testing.assert_allclose(sc.centers, raw.centers / f.mean(), rtol=1e-12)

    def test_scaled_needs_positive_mean(self):
        with pytest.raises(InputError, match="positive mean of force"):
            force_distribution([-1.0, -2.0, -3.0], scaled=True)


class TestKsDistance:
    def test_same_shape_different_scale(self):
        # Same law up to scale: the statistic is the KS distance of two samples of one law,
        # ~ 1.36 sqrt(2/n) = 0.019 at the 95 % level for n = 10000.
        rng = np.random.default_rng(5)
        ks = ks_distance(rng.exponential(1.0, 10_000), rng.exponential(9.0, 10_000))
        assert ks.statistic < 0.03
        assert ks.pvalue > 0.001

    def test_different_shapes(self):
        # Exponential vs uniform, both of mean 1: the CDFs 1 - e^-x and x/2 differ by up to
        # max(1 - e^-x - x/2) = 0.153 at x = ln 2.
        rng = np.random.default_rng(6)
        ks = ks_distance(rng.exponential(1.0, 20_000), rng.uniform(0.0, 2.0, 20_000))
        assert ks.statistic == pytest.approx(1 - np.exp(-np.log(2)) - np.log(2) / 2, abs=0.02)

    def test_matches_scipy_on_scaled(self):
        a, b = np.array([1.0, 2.0, 3.0, 6.0]), np.array([2.0, 2.5, 4.0, 9.0])
        ref = sps.ks_2samp(a / a.mean(), b / b.mean())
        assert ks_distance(a, b).statistic == pytest.approx(ref.statistic)

    def test_bad_input(self):
        with pytest.raises(InputError, match="b must have a positive mean"):
            ks_distance([1.0, 2.0], [-1.0, -2.0])
        with pytest.raises(InputError, match="a has 1 non-finite"):
            ks_distance([1.0, np.inf], [1.0, 2.0])


class TestHalfSampleMode:
    @pytest.mark.parametrize("frac", [0.2, 0.4, 0.7])
    @pytest.mark.parametrize("seed", [0, 1])
    def test_exact_on_spike_plus_noise(self, frac, seed):
        # A spike of identical values wins every shortest-window step: the mode is returned
        # bit for bit, even when the spike holds only a fifth of a broad sample.
        rng = np.random.default_rng(seed)
        n = 5000
        spike = np.full(int(frac * n), 0.1 * 37)
        x = np.r_[spike, rng.uniform(0.0, 10.0, n - spike.size)]
        rng.shuffle(x)
        assert half_sample_mode(x) == 0.1 * 37

    def test_smooth_unimodal_law(self):
        # Gamma(k=5, theta=1) has mode (k - 1) theta = 4 and mean 5.  Over 20 seeds the
        # estimator scattered by 0.21 at n = 10^5, so the mean of 5 seeds has a spread of ~0.1;
        # 0.35 is ~3.5 sigma and still excludes the mean.
        est = [
            half_sample_mode(np.random.default_rng(s).gamma(5.0, 1.0, 100_000)) for s in range(5)
        ]
        assert np.mean(est) == pytest.approx(4.0, abs=0.35)

    def test_small_samples(self):
        assert half_sample_mode([3.0]) == 3.0
        assert half_sample_mode([1.0, 2.0]) == 1.5
        assert half_sample_mode([1.0, 2.0, 5.0]) == 1.5
        assert half_sample_mode([1.0, 3.0, 5.0]) == 3.0

    def test_bad_input(self):
        with pytest.raises(InputError, match="values has 0 value"):
            half_sample_mode([])
