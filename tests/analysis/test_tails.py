"""analysis.tails.tail_shape against laws whose excess CV is known in closed form."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

import analysis.tails
from analysis.errors import InputError
from analysis.tails import tail_shape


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
