import numpy as np
import pytest
from scipy import stats

from analysis.errors import InputError
from spring_model.thresholds import Exponential, ScipyLaw, Uniform, parse_law


class TestParseLaw:
    def test_forms(self):
        assert parse_law("uniform:0.1,0.9") == Uniform(0.1, 0.9)
        assert parse_law("exponential:0.5") == Exponential(0.5)
        assert parse_law("exponential:0.5,0.1") == Exponential(0.5, 0.1)
        law = parse_law("scipy:gamma:a=2,scale=0.1")
        assert law.mean() == pytest.approx(0.2)

    @pytest.mark.parametrize(
        "text, match",
        [
            ("weibull:1", "unknown threshold law 'weibull'"),
            ("uniform:0.1", "expected uniform"),
            ("uniform:0.9,0.1", "g1 >= g0"),
            ("exponential:-1", "MEAN > 0"),
            ("scipy:nosuch:a=1", "no distribution"),
        ],
    )
    def test_bad(self, text, match):
        with pytest.raises(InputError, match=match):
            parse_law(text)


class TestTruncatedSampling:
    @pytest.mark.parametrize(
        "law", [Uniform(0.1, 0.9), Exponential(0.3, 0.05), ScipyLaw(stats.lognorm(0.5, scale=0.3))]
    )
    def test_draws_follow_conditioned_law(self, law):
        # Draws conditioned on g > floor must follow sf(g)/sf(floor): KS at p > 1e-3 on 2e4 iid
        # draws (a false alarm 1 time in 1000).
        floor = 0.2
        g = law.sample(np.random.default_rng(0), 20000, floor)
        assert g.min() >= floor
        assert stats.kstest(g, lambda x: 1 - law.sf(x, floor)).pvalue > 1e-3
        # and the conditioned mean matches the sample mean (5 standard errors)
        assert abs(g.mean() - law.mean(floor)) < 5 * g.std() / np.sqrt(g.size)
