"""analysis.tails.tail_shape against laws whose excess CV is known in closed form."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

import analysis.tails
from analysis.errors import InputError
from analysis.tails import gamma_sum_cv, tail_shape


class TestTailShape:
    @pytest.mark.parametrize(
        "draw, cv",
        [
            (lambda rng, n: rng.exponential(3.0, n), 1.0),  # memoryless
            (lambda rng, n: rng.normal(0.0, 1.0, n), np.sqrt(np.pi / 2 - 1)),  # half-normal
            (lambda rng, n: rng.uniform(0.0, 2.0, n), 1 / np.sqrt(3)),  # U(0, 1) excess
            (lambda rng, n: 1 + rng.pareto(5.0, n), np.sqrt(5 / 3)),  # Lomax, alpha = 5
        ],
    )
    def test_excess_cv_matches_theory(self, draw, cv):
        x = draw(np.random.default_rng(3), 200_000)
        t = tail_shape(x, threshold=float(np.median(x)) if cv > 1.1 else None, n_boot=20)
        assert t.cv == pytest.approx(cv, abs=max(4 * t.cv_err, 0.01))

    def test_block_bootstrap_widens_the_error_of_correlated_samples(self):
        rng = np.random.default_rng(0)
        x = np.repeat(rng.exponential(1.0, 2000), 50)  # 50 identical samples per draw
        naive, blocked = tail_shape(x, n_boot=50), tail_shape(x, block=50, n_boot=50)
        assert blocked.cv_err > 3 * naive.cv_err

    def test_too_few_values_give_nan_and_bad_input_raises(self):
        assert np.isnan(tail_shape([1.0, 2.0, 3.0]).cv)
        with pytest.raises(InputError, match="block"):
            tail_shape(np.ones(100), block=0)

    def test_docstring_examples(self):
        result = doctest.testmod(analysis.tails)
        assert result.attempted > 0 and result.failed == 0


class TestGammaSumCV:
    """The exact excess CV of a sum of n independent exponentials scaled by its mean."""

    def test_one_exponential_is_memoryless(self):
        # n = 1: S is exponential, so its excess over any threshold has CV exactly 1
        assert gamma_sum_cv([1, 1]) == pytest.approx(1.0, abs=1e-12)

    def test_two_exponentials_by_hand(self):
        # S ~ Gamma(2), density s e^-s, threshold m = 2: integrating by hand,
        # P(S > 2) = 3 e^-2, E[S - 2; S > 2] = 4 e^-2, E[(S - 2)^2; S > 2] = 10 e^-2, so
        # CV^2 = (10 * 3 - 4^2) / 4^2 and CV = sqrt(14) / 4 = 0.9354
        assert gamma_sum_cv([2]) == pytest.approx(np.sqrt(14) / 4, rel=1e-12)

    def test_a_mixture_of_counts_against_monte_carlo(self):
        # n drawn from {0, 1, 2, 3, 4} (zeros included: S = 0 lowers <S>); 400 000 sums give
        # ~1.3e5 values above the mean, so the estimate's bootstrap error is ~0.003: 4 of it
        counts = np.array([0, 1, 2, 2, 3, 3, 3, 4])
        rng = np.random.default_rng(3)
        n = rng.choice(counts, 400_000)
        s = rng.gamma(np.maximum(n, 1), 1.0) * (n > 0)
        mc = tail_shape(s / s.mean(), threshold=1.0, n_boot=30)
        assert abs(gamma_sum_cv(counts) - mc.cv) < 4 * mc.cv_err
        # and the sum is lighter-tailed than one exponential, by more than the error
        assert gamma_sum_cv(counts) < 1 - 10 * mc.cv_err

    def test_narrows_towards_the_gaussian(self):
        cv = [gamma_sum_cv([n]) for n in (1, 2, 3, 10, 100, 10_000)]
        assert all(a > b for a, b in zip(cv, cv[1:], strict=False))
        # n = 10 000: skewness 2 / sqrt(n) = 0.02 left, so within 0.01 of sqrt(pi/2 - 1)
        assert cv[-1] == pytest.approx(np.sqrt(np.pi / 2 - 1), abs=0.01)

    @pytest.mark.parametrize("bad", [[], [-1, 2], [1.5], [np.nan]])
    def test_refuses_counts_that_are_not_whole_numbers(self, bad):
        with pytest.raises(InputError, match="counts"):
            gamma_sum_cv(bad)

    def test_no_contact_at_all_has_no_tail(self):
        assert np.isnan(gamma_sum_cv([0, 0]))
