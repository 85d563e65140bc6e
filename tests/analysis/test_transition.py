import numpy as np
import pytest

from analysis.errors import InputError
from analysis.transition import DECISIVE_DELTA, below_floor, compare_transition

# 13 packing fractions from the paper's lowest to the densest the DEM prepares, as in
# scenes/sweeps/packing.toml; forces in N (0.1 N ~ 10 gf, the paper's scale at gamma ~ 0.75).
GAMMA = np.linspace(0.56, 0.80, 13)
SIGMA = 1e-3  # standard error of each replica mean [N] (0.1 gf)
SEEDS = 16
#: Recovered in at least this many of SEEDS.  A truth nested in a richer candidate loses to it
#: when the extra parameter's chi2 gain beats its AICc penalty (> 2 + the small-n term), a
#: chi2(1) event of probability < 16 %, so >= 84 % recovery is expected; 13/16 = 81 % allows
#: one unlucky seed below that.  (Observed: 15 or 16 of 16 for every model.)
MIN_RECOVERED = 13

TRUTHS = {
    "line": lambda g: 0.01 + 0.3 * (g - 0.56),
    "exponential": lambda g: 0.002 + 0.01 * np.exp(15 * (g - 0.68)),
    "jump": lambda g: np.where(g < 0.67, 0.005 + 0.02 * (g - 0.67), 0.03 + 0.5 * (g - 0.67)),
    "power_law": lambda g: np.where(
        g < 0.645, 0.01 + 0.1 * (g - 0.645), 0.01 + 3.0 * np.clip(g - 0.645, 0, None) ** 1.53
    ),
    "offset_power_law": lambda g: 0.003 + 3.0 * np.clip(g - 0.645, 0, None) ** 1.53,
}


def draw(name, seed, sigma=SIGMA):
    return TRUTHS[name](GAMMA) + np.random.default_rng(seed).normal(0, sigma, GAMMA.size)


@pytest.fixture(scope="module")
def outcomes():
    """Every truth x seed compared once (no bootstrap), shared by the tests below."""
    return {
        name: [compare_transition(GAMMA, draw(name, s), SIGMA, n_boot=0) for s in range(SEEDS)]
        for name in TRUTHS
    }


class TestCompareTransition:
    @pytest.mark.parametrize("name", list(TRUTHS))
    def test_recovers_the_true_model(self, outcomes, name):
        hits = sum(r.preferred == name for r in outcomes[name])
        assert hits >= MIN_RECOVERED, [r.preferred for r in outcomes[name]]

    @pytest.mark.parametrize("name", ["jump", "power_law", "offset_power_law"])
    def test_transition_truths_are_called_transitions(self, outcomes, name):
        # the signal is 25-100 sigma above a smooth curve: a transition in every seed
        assert all(r.transition == "transition" for r in outcomes[name])

    def test_a_line_is_never_a_decisive_transition(self, outcomes):
        for r in outcomes["line"]:
            assert r.transition != "transition"
            assert not (r.decisive and r.preferred not in ("line", "exponential"))

    def test_noisy_line_not_a_transition_either(self):
        # 10x the noise of a weak line (slope/sigma small): still no decisive transition
        g2 = np.repeat(GAMMA, 3)  # replicas passed one by one
        for seed in range(4):
            f = 0.02 + 0.05 * g2 + np.random.default_rng(100 + seed).normal(0, 1e-2, g2.size)
            assert compare_transition(g2, f, 1e-2, n_boot=0).transition != "transition"

    def test_weights_and_deltas_consistent(self, outcomes):
        r = outcomes["power_law"][0]
        w = np.array([m.weight for m in r.models])
        assert w.sum() == pytest.approx(1.0, abs=1e-12)
        assert r.models[0].delta_aicc == 0 and r.preferred == r.models[0].name
        assert r.delta == pytest.approx(r.models[1].aicc - r.models[0].aicc)
        assert r.decisive == (r.delta > DECISIVE_DELTA)
        # AICc by hand for the preferred model: chi2 + 2k + 2k(k+1)/(n-k-1)
        m, n = r.models[0], GAMMA.size
        assert m.aicc == pytest.approx(m.chi2 + 2 * m.k + 2 * m.k * (m.k + 1) / (n - m.k - 1))
        resid = (m.predict(GAMMA) - draw("power_law", 0)) / SIGMA
        assert m.chi2 == pytest.approx(np.sum(resid**2), rel=1e-9)

    def test_parameters_within_bootstrap_interval(self):
        # paper law, truth gamma_c = 0.645, beta = 1.53: each 95 % interval holds the truth
        f = draw("power_law", 3)
        r = compare_transition(GAMMA, f, SIGMA, n_boot=40, seed=1)
        lo, hi = r.paper.gamma_c_ci
        assert lo <= 0.645 <= hi
        assert r.paper.beta_ci[0] <= 1.53 <= r.paper.beta_ci[1]
        # the offset fit has a flat lower branch, biased by the truth's slope: loose check
        assert 0.60 < r.model("offset_power_law").params["gamma_c"] < 0.70

    def test_exact_truth_fits_to_zero_chi2(self):
        r = compare_transition(GAMMA, TRUTHS["offset_power_law"](GAMMA), SIGMA, n_boot=0)
        m = r.model("offset_power_law")
        assert m.chi2 < 1e-6
        assert m.params["gamma_c"] == pytest.approx(0.645, abs=1e-4)
        assert m.params["beta"] == pytest.approx(1.53, abs=1e-3)

    def test_requires_sigma_and_enough_points(self):
        with pytest.raises(InputError, match="sigma"):
            compare_transition(GAMMA, TRUTHS["line"](GAMMA), None)
        with pytest.raises(InputError, match="distinct"):
            compare_transition(np.repeat(GAMMA[:5], 2), np.ones(10), 0.1)


class TestBelowFloor:
    LOW = np.array([0.56, 0.58, 0.60, 0.62, 0.64])
    GAMMA = np.concatenate([LOW, [0.66, 0.70, 0.75]])

    def force(self, below):
        return np.concatenate([np.full(5, below), [0.02, 0.05, 0.1]])

    def test_fires_close_to_zero(self):
        # mean 1e-4 N, SE 1e-4 / sqrt(5): upper bound 1.9e-4 N < floor 1e-3 N
        t = below_floor(self.GAMMA, self.force(1e-4), 0.645, 1e-3, sigma=1e-4)
        assert t.count == 5 and t.mean == pytest.approx(1e-4)
        assert t.stderr == pytest.approx(1e-4 / np.sqrt(5))
        assert t.close_to_zero is True and t.verdict.startswith("close to zero")

    def test_fires_not_close_to_zero(self):
        # mean 5e-3 N, lower bound 4.9e-3 N > floor 1e-3 N
        t = below_floor(self.GAMMA, self.force(5e-3), 0.645, 1e-3, sigma=1e-4)
        assert t.close_to_zero is False and t.verdict.startswith("not close to zero")

    def test_inconclusive_when_interval_holds_floor(self):
        t = below_floor(self.GAMMA, self.force(1e-3), 0.645, 1e-3, sigma=1e-3)
        assert t.close_to_zero is None and t.verdict.startswith("inconclusive")

    def test_stderr_from_scatter_without_sigma(self):
        f = self.force(0.0)
        f[:5] = [1e-4, 2e-4, 3e-4, 4e-4, 5e-4]
        t = below_floor(self.GAMMA, f, 0.645, 1e-3)
        assert t.stderr == pytest.approx(np.std(f[:5], ddof=1) / np.sqrt(5))
        assert t.close_to_zero is True

    def test_needs_points_below(self):
        with pytest.raises(InputError, match="below gamma_c"):
            below_floor(self.GAMMA, self.force(0.0), 0.5, 1e-3)
