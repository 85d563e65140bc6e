import math

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.inference import cluster_bootstrap, holm, paired_slope, slope_over_groups


class TestClusterBootstrap:
    def test_median_of_a_heavy_tailed_sample(self):
        # Lognormal(mu = ln 0.35, sigma = 1): median exp(mu) = 0.35 exactly, mean
        # exp(mu + 1/2) = 0.577 -- the shape of the DEM's dx_c over runs (median 0.34 d,
        # mean 0.67 d).  54 runs on 6 seeds with a common log-offset per seed of sd 0.1.
        rng = np.random.default_rng(3)
        seeds = np.repeat(np.arange(6), 9)
        x = np.exp(np.log(0.35) + rng.normal(0, 0.1, 6)[seeds] + rng.normal(0, 1.0, 54))
        r = cluster_bootstrap(x, seeds)
        assert r.ci[0] <= 0.35 <= r.ci[1]
        # The interval excludes the mean of the law: the median is the robust centre the
        # verdict can be stated on.  The sample median of 54 lognormal values has
        # sd ~ 1.25 * 0.35 / sqrt(54) = 0.06, so the 95 % interval's upper end is ~0.47.
        assert r.ci[1] < np.exp(np.log(0.35) + 0.5)
        assert r.count == 54 and r.clusters == 6

    def test_shared_offsets_widen_the_interval(self):
        # When every run of a seed carries the same offset (sd 1) and the within-seed noise
        # is small (sd 0.01), the mean's uncertainty is that of 4 offsets: se = 1/sqrt(4) =
        # 0.5, so a 95 % interval is ~2 wide.  Treating the 40 runs as replicas would give
        # ~0.3 (sd 1 / sqrt(40) * 2 * 1.96 ~ 0.6 at most).
        rng = np.random.default_rng(0)
        seeds = np.repeat(np.arange(4), 10)
        x = rng.normal(0, 1, 4)[seeds] + rng.normal(0, 0.01, 40)
        r = cluster_bootstrap(x, seeds, np.mean)
        naive = 2 * 1.96 * x.std(ddof=1) / np.sqrt(40)
        assert r.ci[1] - r.ci[0] > 1.5 * naive

    def test_p_outside_matches_the_interval(self):
        # The percentile interval at 95 % misses [lo, hi] exactly when p < 0.05.
        rng = np.random.default_rng(1)
        seeds = np.repeat(np.arange(6), 9)
        x = rng.lognormal(np.log(0.34), 0.8, 54)
        r = cluster_bootstrap(x, seeds)
        assert r.p_outside(0.5, 2.0) < 0.05
        assert r.ci[1] < 0.5
        assert r.p_outside(0.1, 2.0) == 1.0

    def test_one_cluster_has_no_interval(self):
        r = cluster_bootstrap([1.0, 2.0, 3.0], [0, 0, 0])
        assert r.estimate == 2.0 and np.isnan(r.ci[0])

    def test_bad_input(self):
        with pytest.raises(InputError, match="clusters has shape"):
            cluster_bootstrap([1.0, 2.0], [0])
        with pytest.raises(InputError, match="n_boot"):
            cluster_bootstrap([1.0, 2.0], [0, 1], n_boot=10)


class TestHolm:
    def test_hand_computed(self):
        # p = 0.001, 0.02, 0.03, 0.2, 0.04 (m = 5).  Sorted: 0.001, 0.02, 0.03, 0.04, 0.2;
        # times 5, 4, 3, 2, 1: 0.005, 0.08, 0.09, 0.08, 0.2; running max: 0.005, 0.08,
        # 0.09, 0.09, 0.2.  At alpha = 0.05 only the first survives (0.02 > 0.05 / 4), where
        # an uncorrected 5 % rule would have rejected four.
        h = holm([0.001, 0.02, 0.03, 0.2, 0.04])
        np.testing.assert_allclose(h.adjusted, [0.005, 0.08, 0.09, 0.2, 0.09], rtol=1e-12)
        assert h.reject.tolist() == [True, False, False, False, False]

    def test_single_test_is_uncorrected(self):
        h = holm([0.03])
        assert h.adjusted.tolist() == [0.03] and h.reject.tolist() == [True]

    def test_adjusted_capped_at_one(self):
        assert holm([0.6, 0.7]).adjusted.tolist() == [1.0, 1.0]

    def test_bad_input(self):
        with pytest.raises(InputError, match="pvalues must lie"):
            holm([0.1, 1.5])


class TestPInside:
    def test_equivalence_matches_the_interval(self):
        # A tight sample around 1 (sd 0.02, 60 runs on 6 seeds): its 95 % interval lies
        # inside [0.88, 1.12], so the two one-sided tests reject "outside" at 5 %.
        rng = np.random.default_rng(2)
        r = cluster_bootstrap(1 + rng.normal(0, 0.02, 60), np.repeat(np.arange(6), 10), np.mean)
        assert 0.88 < r.ci[0] and r.ci[1] < 1.12
        assert r.p_inside(0.88, 1.12) < 0.05
        assert r.p_inside(1.1, 1.2) == 1.0


class TestPairedSlope:
    def test_equals_least_squares_with_one_dummy_per_group(self):
        # an independent route to the fixed-effects slope: lstsq on [x, one-hot(group)]
        rng = np.random.default_rng(3)
        x = np.tile(np.log([1e3, 2e3, 4e3, 8e3]), 3)
        g = np.repeat([0, 1, 2], 4)
        y = np.array([0.1, 0.2, 0.15])[g] + 0.01 * x + rng.normal(0, 0.004, x.size)
        design = np.column_stack([x, np.eye(3)[g]])
        coef, res, *_ = np.linalg.lstsq(design, y, rcond=None)
        dof = x.size - design.shape[1]
        cov = np.linalg.inv(design.T @ design) * res[0] / dof
        s = paired_slope(x, y, g)
        assert s.dof == dof == 8
        assert s.slope == pytest.approx(coef[0], rel=1e-10)
        assert s.err == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-10)

    def test_interval_covers_the_true_slope_at_its_nominal_rate(self):
        # 400 synthetic scans with true slope 0: the 95 % interval must contain 0 in
        # 95 +- 1.1 % (binomial sd at n = 400); 3 sd below nominal is asked
        rng = np.random.default_rng(8)
        x = np.tile(np.log([1e3, 2e3, 4e3, 8e3]), 2)
        g = np.repeat([0, 1], 4)
        hits = [
            paired_slope(x, rng.normal(0, 1, 2)[g] + rng.normal(0, 0.1, 8), g).within_noise
            for _ in range(400)
        ]
        assert np.mean(hits) >= 0.95 - 3 * 0.011


class TestSlopeOverGroups:
    def test_differing_packings_widen_the_interval(self):
        # three packings with exact slopes 0.0, 0.3 and 0.6 (no run noise): the mean is 0.3,
        # its standard error the slopes' sd / sqrt(3) = 0.3 / sqrt(3), t(2) = 4.303 makes the
        # half-width 0.745, so 0 lies inside; one common slope instead sees the differences
        # as residual noise on 9 - 3 - 1 = 5 dof and excludes 0 -- the case of the gauge scan
        x = np.tile([0.0, 1.0, 2.0], 3)
        b = np.repeat([0.0, 0.3, 0.6], 3)
        g = np.repeat([0, 1, 2], 3)
        s, per = slope_over_groups(x, b * x, g)
        assert per == pytest.approx((0.0, 0.3, 0.6), abs=1e-12)
        assert s.slope == pytest.approx(0.3) and s.dof == 2
        assert s.err == pytest.approx(0.3 / math.sqrt(3), rel=1e-12)
        assert s.half_width == pytest.approx(4.302653 * 0.3 / math.sqrt(3), rel=1e-6)
        assert s.within_noise
        common = paired_slope(x, b * x, g)
        assert common.slope == pytest.approx(0.3) and not common.within_noise

    def test_a_group_with_one_x_is_left_out_and_one_group_has_no_error(self):
        s, per = slope_over_groups([0.0, 1.0, 5.0], [0.0, 2.0, 9.0], ["a", "a", "b"])
        assert per == (2.0,) and s.slope == 2.0 and math.isnan(s.err) and s.dof == 0

    def test_no_group_with_two_x_is_refused(self):
        with pytest.raises(InputError, match="x to vary within at least one group"):
            slope_over_groups([0.0, 1.0], [0.0, 1.0], ["a", "b"])
