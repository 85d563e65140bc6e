import numpy as np
import pytest

from analysis.avalanches import (
    MAX_DURATION_BINS,
    Avalanches,
    duration_distribution,
    find_avalanches,
    k_eff,
    rate_distribution,
    rate_peak,
    size_distribution,
    size_duration_histogram,
)
from analysis.errors import InputError

# Hand-built series (dyadic values, so every difference is exact in floating point):
#   index:      0    1    2    3     4    5     6     7    8    9   10
HAND = np.array([0.0, 3.0, 1.0, 0.5, 0.5, 2.0, -1.0, -1.5, 4.0, 4.0, 2.0])
# increments: +3  -2  -0.5  0  +1.5  -3  -0.5  +5.5  0  -2


def naive_runs(force, dt, sign, resolution=0.0):
    """Reference: walk the series once, opening and closing runs by hand."""
    out, start = [], None
    for i in range(len(force) - 1):
        step = sign * (force[i + 1] - force[i])
        if step > resolution:
            start = i if start is None else start
        elif start is not None:
            out.append((start, i))
            start = None
    if start is not None:
        out.append((start, len(force) - 1))
    return [(a, b, abs(force[b] - force[a]), (b - a) * dt) for a, b in out]


class TestFindAvalanches:
    def test_hand_built_releases(self):
        av = find_avalanches(HAND, 0.5)
        assert av.start.tolist() == [1, 5, 9]
        assert av.stop.tolist() == [3, 7, 10]
        assert av.size.tolist() == [2.5, 3.5, 2.0]
        assert av.duration.tolist() == [1.0, 1.0, 0.5]
        assert av.rate.tolist() == [2.5, 3.5, 4.0]
        assert av.force_start.tolist() == [3.0, 2.0, 4.0]
        assert av.force_end.tolist() == [0.5, -1.5, 2.0]
        assert (av.kind, av.dt, av.count) == ("release", 0.5, 3)
        assert av.mean_size == pytest.approx(8.0 / 3) and av.mean_duration == pytest.approx(2.5 / 3)

    def test_hand_built_buildups(self):
        av = find_avalanches(HAND, 0.5, kind="buildup")
        assert av.start.tolist() == [0, 4, 7]
        assert av.stop.tolist() == [1, 5, 8]
        assert av.size.tolist() == [3.0, 1.5, 5.5]
        assert av.duration.tolist() == [0.5, 0.5, 0.5]

    def test_buildups_are_releases_of_mirror(self):
        f = np.random.default_rng(0).normal(size=1000).cumsum()
        up, down = find_avalanches(f, 1.0, kind="buildup"), find_avalanches(-f, 1.0)
        for name in ("start", "stop", "size", "duration"):
            np.testing.assert_array_equal(getattr(up, name), getattr(down, name))

    @pytest.mark.parametrize("kind, sign", [("release", -1), ("buildup", 1)])
    @pytest.mark.parametrize("resolution", [0.0, 1.0])
    def test_matches_naive_loop(self, kind, sign, resolution):
        # Integer random walk with many zero and +-1 steps, so resolution = 1 matters.
        f = np.random.default_rng(1).integers(-3, 4, 5000).cumsum().astype(float)
        av = find_avalanches(f, 0.1, kind=kind, resolution=resolution)
        ref = naive_runs(f, 0.1, sign, resolution)
        assert av.count == len(ref)
        np.testing.assert_array_equal(av.start, [r[0] for r in ref])
        np.testing.assert_array_equal(av.stop, [r[1] for r in ref])
        np.testing.assert_allclose(av.size, [r[2] for r in ref])
        np.testing.assert_allclose(av.duration, [r[3] for r in ref])
        assert np.all(av.size > resolution) and np.all(av.duration > 0)

    def test_resolution_ends_runs(self):
        # A quantisation blip (+1/16) inside a fall, and a step of exactly one quantum (1/8).
        f = [4.0, 3.0, 3.0625, 2.0, 1.0, 0.875, 0.0]
        plain = find_avalanches(f, 1.0)
        assert plain.start.tolist() == [0, 2] and plain.stop.tolist() == [1, 6]
        coarse = find_avalanches(f, 1.0, resolution=0.125)
        # |dF| <= 0.125 counts as zero: the 4 -> 5 step (-0.125) now splits the second run
        assert coarse.start.tolist() == [0, 2, 5] and coarse.stop.tolist() == [1, 4, 6]
        assert coarse.size.tolist() == [1.0, 2.0625, 0.875]

    def test_runs_touching_the_ends_are_kept(self):
        av = find_avalanches([3.0, 2.0, 2.5, 1.0], 1.0)
        assert av.start.tolist() == [0, 2] and av.stop.tolist() == [1, 3]

    def test_monotonic_rise_has_no_release(self):
        av = find_avalanches(np.arange(10.0), 1.0)
        assert av.count == 0 and np.isnan(av.mean_size)

    @pytest.mark.parametrize(
        "kw, match",
        [
            ({"kind": "drop"}, "kind = 'drop'"),
            ({"resolution": -1.0}, "resolution = -1.0"),
            ({"dt": 0}, "dt = 0"),
        ],
    )
    def test_bad_parameters(self, kw, match):
        with pytest.raises(InputError, match=match):
            find_avalanches(HAND, **{"dt": 1.0, **kw})

    def test_bad_series(self):
        with pytest.raises(InputError, match="force has 1 non-finite"):
            find_avalanches([1.0, np.nan, 0.0], 1.0)


def exponential_drops(n_events=20_000, mean_size=2.0, seed=2):
    """Releases with exponential sizes: each a one-sample drop after a one-sample rise."""
    rng = np.random.default_rng(seed)
    sizes = rng.exponential(mean_size, n_events)
    f = np.zeros(2 * n_events + 1)
    f[1::2] = sizes  # rise from 0 to s ...
    return f, sizes  # ... then drop back to 0: one release of size s each


class TestSizeDistribution:
    def test_exponential_sizes(self):
        # Truth exp(-s/m)/m; each of the 20 bins on [0, 3m] holds >= ~300 events of 20000
        # (Poisson error <= 6 %): 25 % tolerance is 4 sigma.
        f, sizes = exponential_drops()
        av = find_avalanches(f, 1.0)
        np.testing.assert_allclose(np.sort(av.size), np.sort(sizes))
        edges = np.linspace(0, 6.0, 21)
        d = size_distribution(av, bins=edges)
        inside = 1 - np.exp(-3.0)
        truth = (np.exp(-edges[:-1] / 2) - np.exp(-edges[1:] / 2)) / 0.3 / inside
        np.testing.assert_allclose(d.density, truth, rtol=0.25)

    def test_scaled(self):
        f, _ = exponential_drops()
        d = size_distribution(find_avalanches(f, 1.0), scaled=True)
        assert d.scale == pytest.approx(2.0, rel=0.03)  # mean of 20000 exponentials: 0.7 %
        assert np.sum(d.density * np.diff(d.edges)) == pytest.approx(1.0)

    def test_too_few_events(self):
        with pytest.raises(InputError, match="avalanche sizes has 1 value"):
            size_distribution(find_avalanches([1.0, 0.0], 1.0))


class TestDurationDistribution:
    def test_integer_aligned_default_bins(self):
        av = find_avalanches(HAND, 0.5)  # durations 1.0, 1.0, 0.5 s = 2, 2, 1 samples
        d = duration_distribution(av)
        np.testing.assert_allclose(d.edges, [0.25, 0.75, 1.25])
        np.testing.assert_allclose(d.density, [2 / 3, 4 / 3])  # (1/3, 2/3) / 0.5 s

    def test_geometric_durations(self):
        # Independent steps that are negative with probability q: a release lasts k samples
        # with probability (1 - q) q^(k-1) (geometric).  Bins are one sample wide, so the
        # density at k dt is that probability / dt.  ~250000 runs: 10 % at k <= 6 (>= 500
        # runs per bin, Poisson <= 4.5 %).
        q, dt = 0.6, 0.01
        steps = np.where(np.random.default_rng(3).random(10**6) < q, -1.0, 1.0)
        d = duration_distribution(find_avalanches(np.r_[0.0, steps.cumsum()], dt))
        k = np.rint(d.centers[:6] / dt)
        np.testing.assert_allclose(d.density[:6] * dt, (1 - q) * q ** (k - 1), rtol=0.1)

    def test_many_durations_are_merged(self):
        # run lengths 1 .. 500 samples: bins become ceil(500/200) = 3 samples wide
        f = np.concatenate([np.r_[np.linspace(k, 0, k + 1), 0.5] for k in range(1, 501)])
        d = duration_distribution(find_avalanches(f, 1.0))
        assert d.centers.size <= MAX_DURATION_BINS
        np.testing.assert_allclose(np.diff(d.edges), 3.0)

    def test_scaled(self):
        av = find_avalanches(HAND, 0.5)
        d = duration_distribution(av, scaled=True)
        assert d.scale == pytest.approx(2.5 / 3)
        np.testing.assert_allclose(d.edges, np.array([0.25, 0.75, 1.25]) / (2.5 / 3))


class TestRateDistribution:
    def test_rates(self):
        av = find_avalanches(HAND, 0.5)
        d = rate_distribution(av, bins=[2.0, 3.0, 4.0])
        np.testing.assert_allclose(d.density, [1 / 3, 2 / 3])

    def test_scaled(self):
        d = rate_distribution(find_avalanches(HAND, 0.5), bins=4, scaled=True)
        assert d.scale == pytest.approx(10.0 / 3)


class TestSizeDurationHistogram:
    def test_counts_and_normalisation(self):
        av = find_avalanches(HAND, 0.5)
        h = size_duration_histogram(av, bins=([2.0, 3.0, 4.0], [0.25, 0.75, 1.25]))
        # events (size, duration): (2.5, 1.0), (3.5, 1.0), (2.0, 0.5); cell area 0.5 N s
        np.testing.assert_allclose(h.density, [[2 / 3, 2 / 3], [0.0, 2 / 3]])
        assert np.sum(h.density) * 0.5 == pytest.approx(1.0)

    def test_orientation_follows_rate(self):
        # Releases of one fixed rate r lie on the line size = r * duration: every occupied
        # cell of the histogram is crossed by that line (the paper's preferred orientation).
        rng = np.random.default_rng(4)
        blocks = [100.0 + 0.25 * np.arange(k, -1, -1) for k in rng.integers(1, 30, 3000)]
        av = find_avalanches(np.concatenate(blocks), 0.1)  # each block: k steps of -0.25
        np.testing.assert_allclose(av.rate, 2.5, rtol=1e-12)
        h = size_duration_histogram(av)
        assert h.density.shape == (h.size_edges.size - 1, h.duration_edges.size - 1)
        area = np.outer(np.diff(h.size_edges), np.diff(h.duration_edges))
        assert np.sum(h.density * area) == pytest.approx(1.0)
        i, j = np.nonzero(h.density)
        line_lo, line_hi = 2.5 * h.duration_edges[j], 2.5 * h.duration_edges[j + 1]
        assert np.all((line_hi >= h.size_edges[i]) & (line_lo <= h.size_edges[i + 1]))

    def test_scaled_default_bins(self):
        f, _ = exponential_drops(2000)
        h = size_duration_histogram(find_avalanches(f, 1.0), scaled=True)
        assert h.scaled and h.size_edges.size - 1 <= 64


class TestRatePeak:
    def test_loading_rate_spike_among_slower_buildups(self):
        # Spring-model-like signal: 70 % of the build-ups load at exactly S = n k0 v, the rest
        # (stand-ins for intervals holding a partial failure) more slowly.  The half-sample
        # mode returns S up to the rounding of the computed rates (~1e-13).
        s, dt = 10.0 * 2e-3, 0.01
        rng = np.random.default_rng(5)
        teeth = [
            (s if rng.random() < 0.7 else s * rng.uniform(0.2, 0.95))
            * dt
            * np.arange(rng.integers(5, 200))
            for _ in range(400)
        ]
        av = find_avalanches(np.concatenate(teeth), dt, kind="buildup")
        assert av.count == 400
        assert np.median(av.rate) < s * (1 + 1e-9)  # a plain median would not single it out
        assert rate_peak(av) == pytest.approx(s, rel=1e-9)

    def test_no_events(self):
        with pytest.raises(InputError, match="no release events"):
            rate_peak(find_avalanches(np.arange(5.0), 1.0))


class TestKEff:
    def test_recovers_slope(self):
        # Truth: peaks = k v + b + N(0, sigma).  The least-squares slope error is
        # sigma / sqrt(sum (v - <v>)^2); recovered within 3 of its own stated errors, and
        # the stated error matches that formula within the chi-square scatter (~30 % at 8 dof).
        k, b, sigma = 30.7, 1e-4, 2e-4
        v = np.linspace(1e-5, 1e-3, 10)
        r = k * v + b + np.random.default_rng(6).normal(0, sigma, v.size)
        fit = k_eff(v, r)
        assert fit.slope == pytest.approx(k, abs=3 * fit.stderr)
        assert fit.intercept == pytest.approx(b, abs=3 * fit.intercept_stderr)
        assert fit.stderr == pytest.approx(sigma / np.sqrt(np.sum((v - v.mean()) ** 2)), rel=0.5)

    def test_from_sawtooth_series(self):
        # End to end: build-up peaks at three speeds give k_eff = n k0 (paper Sec. IV).
        n_k0, dt = 10.0, 0.01
        t = np.arange(20_000) * dt
        speeds = np.array([1e-3, 2e-3, 5e-3])
        peaks = [
            rate_peak(find_avalanches(n_k0 * v * (t % 1.7), dt, kind="buildup")) for v in speeds
        ]
        assert k_eff(speeds, peaks).slope == pytest.approx(n_k0, rel=1e-9)

    def test_two_points_have_nan_errors(self):
        fit = k_eff([1.0, 2.0], [3.0, 5.0])
        assert fit.slope == pytest.approx(2.0) and fit.intercept == pytest.approx(1.0)
        assert np.isnan(fit.stderr) and np.isnan(fit.intercept_stderr)

    @pytest.mark.parametrize(
        "v, r, match",
        [
            ([1.0], [1.0], "speeds has 1 value"),
            ([1.0, 1.0], [1.0, 2.0], "2 distinct"),
            ([1.0, -1.0], [1.0, 2.0], "speeds must be > 0"),
            ([1.0, 2.0, 3.0], [1.0, 2.0], "equal lengths"),
            ([1.0, 2.0], [1.0, np.nan], "peak_rates has 1"),
        ],
    )
    def test_bad_input(self, v, r, match):
        with pytest.raises(InputError, match=match):
            k_eff(v, r)


def test_avalanches_is_frozen():
    av = find_avalanches(HAND, 1.0)
    assert isinstance(av, Avalanches)
    with pytest.raises(AttributeError):
        av.kind = "buildup"
