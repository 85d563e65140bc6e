"""The onset of spanning against a logistic of known gamma_p (analysis.percolation)."""

import numpy as np
import pytest
from scipy import special, stats

from analysis.errors import InputError
from analysis.percolation import span_onset

GAMMA = np.round(np.arange(0.50, 0.701, 0.02), 3)


def draw(rng, gamma_p=0.60, width=0.02, seeds=5, snapshots=7):
    g = np.repeat(GAMMA, seeds)
    s = np.tile(np.arange(seeds), GAMMA.size)
    n = np.full(g.size, snapshots)
    k = rng.binomial(n, special.expit((g - gamma_p) / width))
    return g, s, k, n


def test_known_onset_is_covered_at_its_stated_rate():
    # 40 independent synthetic sweeps of a true logistic: a 95 % interval misses on average 2;
    # 34 of 40 or more hits fails by chance with probability 1.6 % (binomial(40, 0.95)),
    # which a fixed generator seed makes a fixed outcome, not a flaky one.
    assert stats.binom.cdf(33, 40, 0.95) < 0.02
    rng = np.random.default_rng(7)
    hits, est = 0, []
    for _ in range(40):
        o = span_onset(*draw(rng))
        iv = o.gamma_p
        assert not (iv.open_lo or iv.open_hi)
        hits += iv.lo <= 0.60 <= iv.hi
        est.append(iv.estimate)
    assert hits >= 34
    # the estimator is unbiased to well within its spread (sd of 40 estimates / sqrt 40)
    assert abs(np.mean(est) - 0.60) < 3 * np.std(est) / np.sqrt(40)


def test_onset_beyond_the_data_is_a_bound_not_a_point():
    # a true onset at 0.80, beyond the highest gamma 0.70: the data see only the foot
    rng = np.random.default_rng(3)
    o = span_onset(*draw(rng, gamma_p=0.80, width=0.03))
    assert o.gamma_p.open_hi and not np.isfinite(o.gamma_p.estimate)
    assert 0.60 < o.gamma_p.bound <= 0.70
    assert o.gamma_p.text().startswith(">= ")


def test_no_spanning_anywhere_says_so():
    g, s, k, n = draw(np.random.default_rng(0))
    o = span_onset(g, s, np.zeros_like(k), n)
    assert o.gamma_p.open_hi and o.gamma_p.text().startswith(">= ")


def test_seed_bootstrap_brackets_the_truth():
    rng = np.random.default_rng(11)
    o = span_onset(*draw(rng), n_boot=40)
    lo, hi = o.boot_interval()
    # the bootstrap and the profile are two estimates of one 95 % set: they must overlap
    assert lo < o.gamma_p.hi and hi > o.gamma_p.lo and o.boot.size >= 38


@pytest.mark.parametrize(
    "bad",
    [
        dict(spanning=[3, 1, 0, 9], snapshots=[2, 2, 2, 2]),
        dict(gamma=[0.5, 0.5, 0.6, 0.6]),
    ],
)
def test_bad_counts_are_refused(bad):
    args = dict(
        gamma=[0.5, 0.55, 0.6, 0.65],
        seed=[0, 0, 0, 0],
        spanning=[0, 1, 2, 2],
        snapshots=[2, 2, 2, 2],
    )
    args.update(bad)
    with pytest.raises(InputError):
        span_onset(**args)
