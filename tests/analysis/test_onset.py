"""The blocked onset analysis against synthetic sweeps with a known law, seed effect and scatter.

The scatter is the DEM's, measured on the committed packing sweeps (docs/results/packing*-
summary.csv, both plate frictions, gamma <= 0.78, seeds as blocks): 0.11 in ln <F> per packing
about the law, 0.15 between seeds.  The law is the offset power law those sweeps prefer,
F ~ rho + (gamma - gamma_c)^beta with gamma_c = 0.567, beta = 1.47, rho = e^-4.36 -- and the
design is a sweep like scenes/sweeps/packing_onset.toml, thinned so each analysis is quick.
"""

import numpy as np
import pytest

from analysis.blocks import BlockedRuns, blocked_runs
from analysis.design import Scatter, design_power, measured_scatter, synthetic_runs
from analysis.errors import InputError
from analysis.laws import PARAMS, fit_law, law_log_force, profile
from analysis.onset import onset_analysis, rank_laws, tied_onset

TRUTH = {"gamma_c": 0.567, "beta": 1.47, "log_rho": -4.36}
PACKING_SD, SEED_SD = 0.11, 0.15
GRID = np.round(np.concatenate([[0.44, 0.48], np.arange(0.52, 0.62, 0.01), [0.64, 0.7, 0.78]]), 3)


def sweep(rng, law="offset_power_law", theta=TRUTH, grid=GRID, seeds=5, sd=PACKING_SD):
    """gamma x seeds packings: ln F = law + seed effect + packing scatter (one run each)."""
    t = [theta[k] for k in theta]
    g = np.repeat(grid, seeds)
    s = np.tile(np.arange(seeds), grid.size)
    span = (grid.min(), 0.5 * (grid.min() + grid.max()))
    y = law_log_force(law, t, g, span) - 3.0 + SEED_SD * rng.standard_normal(seeds)[s]
    return g, np.exp(y + sd * rng.standard_normal(g.size)), s


class TestBlockedRuns:
    def test_factor_effect_from_shared_packings(self):
        # two frictions on the same 12 packings: ln F(0.39) - ln F(0.34) = 0.118 exactly
        rng = np.random.default_rng(0)
        g, F, s = sweep(rng, seeds=3, grid=np.linspace(0.5, 0.75, 4))
        b = blocked_runs(
            np.r_[g, g], np.r_[F, F * np.exp(0.118)], np.r_[s, s], factor=[0.34] * 12 + [0.39] * 12
        )
        assert b.n == 12 and set(b.runs) == {2}
        assert b.factor_effect["0.39"] == pytest.approx(0.118, abs=1e-12)
        # the contrasts are exact, so the run scatter is zero to rounding
        assert b.run_sd < 1e-12
        order = np.lexsort((s, g))  # packings come in order of gamma, then seed
        assert np.allclose(b.log_force, np.log(F[order]))

    def test_one_level_run_scatter_from_repeated_runs(self):
        # packing (0.6, a) ran twice at ln F = +-0.1 about its mean, the others once: the
        # residuals are +-0.1 on 4 runs - 3 packings = 1 degree of freedom, so sd = sqrt(0.02)
        g, y = [0.6, 0.6, 0.7, 0.8], [0.1, -0.1, 1.0, 2.0]
        b = blocked_runs(g, np.exp(y), ["a"] * 4)
        assert b.run_sd == pytest.approx(np.sqrt(0.02), rel=1e-12)
        # no packing ran twice: the run scatter is not measured, never reported as a number
        assert np.isnan(blocked_runs(g[1:], np.exp(y[1:]), ["a"] * 3).run_sd)

    def test_factor_never_shared_is_refused(self):
        with pytest.raises(InputError, match="never share a packing"):
            blocked_runs([0.5, 0.6], [1.0, 2.0], ["a", "b"], factor=[0.3, 0.4])

    def test_nonpositive_force_is_refused(self):
        with pytest.raises(InputError, match="force must be finite and > 0"):
            blocked_runs([0.5, 0.6], [1.0, 0.0], ["a", "a"])


class TestFitLaw:
    @pytest.mark.parametrize(
        "law, theta",
        [
            ("offset_power_law", TRUTH),
            ("power_law", {"gamma_c": 0.6, "beta": 1.53, "log_rho": -3.0, "kappa": 0.4}),
            # the DEM's own shape: ln <F> rising 5 per unit gamma below the onset
            ("exp_power_law", {"gamma_c": 0.57, "beta": 1.66, "log_rho": -4.5, "slope": 5.0}),
            ("exponential", {"b": 12.0, "log_rho": -2.0}),
            ("line", {"log_rho": np.log(0.05)}),
            # the smooth curve as free as the kink laws: the DEM's own coefficients
            ("quartic", {"c1": 9.3, "c2": 29.0, "c3": -49.0, "c4": -513.0}),
        ],
    )
    def test_noise_free_law_is_recovered(self, law, theta):
        # no scatter, seed effects only: the blocked fit must return the truth to solver
        # precision (1e-4 relative covers the MINPACK tolerances on a 60-point problem)
        g, F, s = sweep(np.random.default_rng(1), law, theta, sd=0.0)
        fit = fit_law(blocked_runs(g, F, s), law)
        for k, v in theta.items():
            assert fit.theta[k] == pytest.approx(v, rel=1e-4, abs=1e-5), k
        assert fit.rss < 1e-12

    def test_fixed_parameter_is_held(self):
        g, F, s = sweep(np.random.default_rng(2))
        fit = fit_law(blocked_runs(g, F, s), "offset_power_law", fixed={"gamma_c": 0.6})
        assert fit.theta["gamma_c"] == 0.6


def test_the_exponential_branch_is_continuous_and_nests_the_offset_power_law():
    # at gamma_c both branches give ln rho; with slope 0 the law is the offset power law
    theta = [0.57, 1.66, -4.5, 5.0]
    eps = 1e-9
    below, above = law_log_force("exp_power_law", theta, [0.57 - eps, 0.57 + eps], (0.4, 0.6))
    assert below == pytest.approx(-4.5, abs=1e-8) and above == pytest.approx(-4.5, abs=1e-8)
    g = np.linspace(0.4, 0.78, 20)
    flat = law_log_force("exp_power_law", [0.57, 1.66, -4.5, 0.0], g, (0.4, 0.6))
    offset = law_log_force("offset_power_law", [0.57, 1.66, -4.5], g, (0.4, 0.6))
    np.testing.assert_allclose(flat, offset, rtol=1e-12)


class TestProfile:
    def test_onset_below_the_grid_is_a_bound_not_a_point(self):
        # the truth's onset at 0.45, every gamma simulated above it: the data cannot see the
        # flat part, so gamma_c has no point estimate, only an upper bound above 0.45
        theta = {"gamma_c": 0.45, "beta": 1.47, "log_rho": -4.36}
        grid = np.round(np.arange(0.56, 0.785, 0.02), 3)
        g, F, s = sweep(np.random.default_rng(3), theta=theta, grid=grid)
        a = onset_analysis(blocked_runs(g, F, s), n_boot=0)
        assert a.gamma_c.open_lo and np.isnan(a.gamma_c.estimate)
        assert a.gamma_c.text().startswith("<= ")
        assert a.gamma_c.bound > 0.45
        assert a.verdict in ("onset below the data", "inconclusive")
        assert a.verdict != "transition"

    def test_interval_covers_and_closes_on_the_dem_design(self):
        g, F, s = sweep(np.random.default_rng(4))
        iv = profile(blocked_runs(g, F, s), "offset_power_law", "gamma_c")
        assert not (iv.open_lo or iv.open_hi)
        assert iv.lo < TRUTH["gamma_c"] < iv.hi
        # the power study (test below, slow) puts the half-width at ~0.01 for 5 seeds
        assert iv.half_width < 0.03


def test_tied_transition_laws_report_the_union_of_their_onsets():
    # power_law and exp_power_law each nest the offset power law (kappa, slope -> 0), so on
    # its data they fit as well at one parameter more: ΔAICc = the penalty, 2.67 here.  Tied
    # within 3, the statement is the union of the three gamma_c sets, which must hold each
    # set and (each covering at 95 %) the truth
    g, F, s = sweep(np.random.default_rng(4))
    b = blocked_runs(g, F, s)
    a = onset_analysis(b, n_boot=0)
    laws, union = tied_onset(b, a, within=3.0)
    assert laws[0] == a.law == "offset_power_law"
    assert set(laws) == {"offset_power_law", "power_law", "exp_power_law"}
    sets = [profile(b, law, "gamma_c", fit=a.fit(law)) for law in laws]
    assert union.lo == min(x.lo for x in sets) and union.hi == max(x.hi for x in sets)
    assert union.lo < TRUTH["gamma_c"] < union.hi
    # at the default 2 (Burnham & Anderson) the penalty alone unties them: the best law's set
    alone, same = tied_onset(b, a)
    assert alone == (a.law,) and (same.lo, same.hi) == (a.gamma_c.lo, a.gamma_c.hi)


class TestVerdicts:
    def test_an_optimum_below_the_data_is_an_open_set(self):
        # an exponential truth that the offset power law mimics with gamma_c far below the
        # data (seed 200's draw 0 .. 199 of the slow test found one): the gamma_c set must be
        # open below, never a closed interval, and the verdict never "transition"
        theta = {"b": 10.45, "log_rho": -6.0}
        g, F, s = sweep(np.random.default_rng(31), "exponential", theta)
        b = blocked_runs(g, F, s)
        fit = fit_law(b, "offset_power_law", fixed={"gamma_c": 0.2})
        iv = profile(b, "offset_power_law", "gamma_c", fit=fit)
        assert iv.open_lo and np.isnan(iv.estimate) and np.isfinite(iv.hi)

    def test_an_optimum_at_the_edge_is_an_open_set(self):
        # the fit's gamma_c bound is the lowest gamma, so an onset below the data pins the
        # optimum a rounding step above that edge (the page's power_law once read
        # "0.400 [0.400, 0.414]"): within the interval's own resolution of the edge, the set
        # reaches it and gamma_c is a bound, never a point at the grid's edge
        theta = {"b": 10.45, "log_rho": -6.0}
        g, F, s = sweep(np.random.default_rng(31), "exponential", theta)
        b = blocked_runs(g, F, s)
        fit = fit_law(b, "power_law", fixed={"gamma_c": float(g.min()) + 1e-9})
        iv = profile(b, "power_law", "gamma_c", fit=fit)
        assert iv.open_lo and np.isnan(iv.estimate)
        assert iv.text().startswith("<= ")

    def test_paper_law_with_dem_scatter_is_a_transition(self):
        # 6 sweeps here; the slow test holds the rate >= 90 % over 200
        verdicts = [
            onset_analysis(blocked_runs(*sweep(np.random.default_rng(10 + k))), n_boot=0).verdict
            for k in range(6)
        ]
        assert verdicts.count("transition") >= 5

    def test_smooth_law_is_never_a_transition(self):
        theta = {"b": 10.45, "log_rho": -6.0}  # the exponential the pilot's runs reject
        for k in range(6):
            g, F, s = sweep(np.random.default_rng(20 + k), "exponential", theta)
            assert onset_analysis(blocked_runs(g, F, s), n_boot=0).verdict != "transition"

    def test_bootstrap_needs_five_seeds(self):
        g, F, s = sweep(np.random.default_rng(5), seeds=4)
        a = onset_analysis(blocked_runs(g, F, s), n_boot=40)
        assert np.isnan(a.boot_gamma_c[0])
        with pytest.raises(InputError, match="n_boot"):
            onset_analysis(blocked_runs(g, F, s), n_boot=5)


def unblocked(b: BlockedRuns) -> BlockedRuns:
    """The same packings with every seed merged into one block (the replicas-as-independent
    analysis the design rules out)."""
    return BlockedRuns(b.gamma, b.log_force, np.zeros(b.n, dtype=int), ("all",), b.runs)


@pytest.mark.slow
class TestCoverage:
    def test_coverage_over_200_sweeps_blocked_and_unblocked(self):
        # 95 % intervals: coverage >= 90 % of 200 (a binomial at 0.95 falls below 180 with
        # probability 3e-4); the blocked ones narrower, since the seed effect (0.15) is
        # larger than the packing scatter (0.11) that remains
        rng = np.random.default_rng(100)
        cov_b, cov_u, w_b, w_u, trans = [], [], [], [], []
        for _ in range(200):
            b = blocked_runs(*sweep(rng))
            for runs, cov, width in ((b, cov_b, w_b), (unblocked(b), cov_u, w_u)):
                iv = profile(runs, "offset_power_law", "gamma_c")
                cov.append(iv.lo <= TRUTH["gamma_c"] <= iv.hi)
                width.append(iv.hi - iv.lo)
            trans.append(onset_analysis(b, n_boot=0).verdict == "transition")
        assert np.mean(cov_b) >= 0.90 and np.mean(cov_u) >= 0.90
        assert np.median(w_b) < 0.8 * np.median(w_u)
        assert np.mean(trans) >= 0.90

    def test_smooth_law_over_200_sweeps(self):
        # A smooth (exponential) truth must rarely be called a transition.  The rule (best
        # transition law beats the best smooth one by ΔAICc > 4) is a model selection with a
        # nonzero error: with two 4-parameter transition laws against the smooth quartic it
        # calls 4 of these 200 sweeps a transition (2 %, margins ΔAICc 4.2-6.4; measured
        # 2026-12-21).  Asked: <= 5 %, the error rate the page's verdicts are held to; a rule
        # making false transitions at 5 % or more (10+ of 200) fails here.
        rng = np.random.default_rng(200)
        theta = {"b": 10.45, "log_rho": -6.0}
        called = [
            onset_analysis(blocked_runs(*sweep(rng, "exponential", theta)), n_boot=0).verdict
            == "transition"
            for _ in range(200)
        ]
        assert np.mean(called) <= 0.05

    @pytest.mark.parametrize(
        "law, theta, pilot_grid",
        [
            # a pilot like the first committed one (3 seeds, 0.56 .. 0.78 by 0.02)
            ("offset_power_law", TRUTH, np.round(np.arange(0.56, 0.785, 0.02), 3)),
            # the plan's transition truth on today's 219 packings (ln <F> rising 5.4 per unit
            # gamma below the onset), the pilot reaching below it as the onset sweeps do
            (
                "exp_power_law",
                {"gamma_c": 0.57, "beta": 1.66, "log_rho": -4.5, "slope": 5.4},
                np.round(np.arange(0.44, 0.785, 0.02), 3),
            ),
        ],
    )
    def test_plan_predicts_the_width_from_a_pilot(self, law, theta, pilot_grid):
        # a pilot drawn from the truth; the plan fits it and predicts the design's median
        # half-width, which must match the width observed on sweeps drawn from the truth
        # itself within 25 % (issue 20's tolerance; the Monte Carlo error of a median of 60
        # is ~5 %)
        rng = np.random.default_rng(300)
        pilot = blocked_runs(*sweep(rng, law, theta, grid=pilot_grid, seeds=3))
        fit = fit_law(pilot, law)
        predicted = design_power(fit, measured_scatter(pilot, fit, 40.0), GRID, 5, 40.0, n_sim=60)
        truth_fit = fit_law(blocked_runs(*sweep(rng, law, theta, sd=0.0)), law)
        truth = Scatter(PACKING_SD, 0.0, SEED_SD, 40.0)
        observed = design_power(truth_fit, truth, GRID, 5, 40.0, n_sim=60, seed=1)
        assert predicted.gamma_c_half_width == pytest.approx(observed.gamma_c_half_width, rel=0.25)


def test_a_top_up_keeps_the_existing_packings_and_their_run_count():
    # existing packings of 4 runs each with no packing scatter: their residual sd about the
    # law is the run sd / sqrt(4) = 0.1 (run noise averages over runs); the 3 new seeds follow
    # them with the design's single-run scatter 0.2; 20 x 15 existing packings give the sd
    # to +-10 % at 3 sigma (chi-square with ~280 degrees of freedom)
    fit = fit_law(blocked_runs(*sweep(np.random.default_rng(6), sd=0.0)), "offset_power_law")
    rng = np.random.default_rng(8)
    g = np.repeat(GRID, 20)
    old = BlockedRuns(
        g,
        np.zeros(g.size),
        np.tile(np.arange(20), GRID.size),
        tuple(f"s{i}" for i in range(20)),
        np.full(g.size, 4),
    )
    runs = synthetic_runs(fit, Scatter(0.0, 0.2, 0.0, 40.0), GRID, 3, 40.0, rng, existing=old)
    assert runs.n == old.n + 3 * GRID.size
    assert runs.blocks[:20] == old.blocks and len(runs.blocks) == 23
    np.testing.assert_array_equal(runs.runs[: old.n], 4)
    law = law_log_force(fit.law, [fit.theta[k] for k in PARAMS[fit.law]], runs.gamma, fit.span)
    resid = runs.log_force - law - fit.block_effect.mean()
    assert np.std(resid[: old.n]) == pytest.approx(0.1, rel=0.1)
    assert np.std(resid[old.n :]) == pytest.approx(0.2, rel=0.35)  # 45 draws: +-35 % at 3 sigma


def test_synthetic_runs_have_the_asked_scatter():
    # 20 seeds x 15 gamma: the packings' residual sd about the law recovers 0.11 within the
    # chi-square spread of ~280 degrees of freedom (+-10 % at 3 sigma)
    fit = fit_law(blocked_runs(*sweep(np.random.default_rng(6), sd=0.0)), "offset_power_law")
    runs = synthetic_runs(
        fit, Scatter(0.11, 0.0, 0.15, 40.0), GRID, 20, 40.0, np.random.default_rng(7)
    )
    assert fit_law(runs, "offset_power_law").sigma == pytest.approx(0.11, rel=0.1)


#: A wide, coarse grid (13 gamma, 4 seeds) on which a planted law is recognised in ~10 sweeps:
#: the truths of the two tests below differ by |ΔAICc| 40-65 on their pilots.
WIDE = np.round(np.arange(0.40, 0.785, 0.03), 3)


def planted_truths(law, theta, seed=1):
    """A pilot drawn from a planted law (scatter 0.03, seeds 0.15) and the plan's two truths
    fitted to it, each with the scatter measured about itself: (pilot, transition, smooth)."""
    g, F, s = sweep(np.random.default_rng(seed), law, theta, grid=WIDE, seeds=4, sd=0.03)
    pilot = blocked_runs(g, F, s)
    r = rank_laws(pilot)
    return pilot, r.fit(r.transition), r.fit(r.smooth)


class TestDesignVerdicts:
    # The plan counts the results page's verdict (every law, ΔAICc beyond 4, the same in the
    # refits) over synthetic sweeps of a design drawn from each truth.  Drawn from the
    # pilot's best transition law, a planted kink must be called a transition; drawn from the
    # best smooth law, a planted smooth curve smooth.  Here without the refits (6 fits per
    # sweep, the default suite's budget; the slow test below has them); 10 sweeps each: 10 of
    # 10 were measured, >= 8 asked (a true rate of 0.97 gives fewer than 8 with probability
    # 3e-3), and never the other side.

    @staticmethod
    def verdicts(pilot, truth):
        """10 synthetic sweeps of the wide grid, 4 seeds, 40 cm, from ``truth``: no refits."""
        scatter = measured_scatter(pilot, truth, 40.0)
        return design_power(truth, scatter, WIDE, 4, 40.0, n_sim=10, lowest=(), intervals=False)

    def test_a_planted_kink_is_called_a_transition(self):
        pilot, kink, _ = planted_truths("offset_power_law", TRUTH | {"gamma_c": 0.60})
        power = self.verdicts(pilot, kink)
        assert power.transition >= 0.8 and power.smooth == 0.0
        assert power.transition + power.smooth + power.inconclusive == pytest.approx(1.0)

    def test_a_planted_smooth_law_is_called_smooth(self):
        # the quartic in ln <F> with the DEM's coefficients (docs/results/onset.md)
        quartic = {"c1": 9.3, "c2": 29.0, "c3": -49.0, "c4": -513.0}
        pilot, _, smooth = planted_truths("quartic", quartic)
        assert smooth.law == "quartic"
        power = self.verdicts(pilot, smooth)
        assert power.smooth >= 0.8 and power.transition == 0.0
        assert np.isnan(power.gamma_c_half_width) and np.isnan(power.target)


@pytest.mark.slow
def test_design_verdicts_with_the_refits_never_take_the_wrong_side():
    # The heavy version of TestDesignVerdicts: the page's refits from 0.46, 0.50 and 0.56, 50
    # sweeps per truth, and each pilot's other truth too.  A kink is recognised (>= 80 %) and
    # a smooth curve on the full range (>= 80 %); the refits may leave a verdict inconclusive
    # (from 0.56 this grid keeps 7 gamma, and a kink law with its onset at the cut is itself a
    # smooth curve: 64 % of the planted quartic's sweeps, measured 2026-12-21), but a smooth
    # law drawn from either pilot is never called a transition, nor a kink smooth: <= 10 %
    # each, twice the 5 % error rate the page's verdicts are held to (a true rate of 5 %
    # exceeds 10 % of 50 with probability 0.03)
    rates = {}
    for name, law, theta in (
        ("kink", "offset_power_law", TRUTH | {"gamma_c": 0.60}),
        ("smooth", "quartic", {"c1": 9.3, "c2": 29.0, "c3": -49.0, "c4": -513.0}),
    ):
        pilot, kink, smooth = planted_truths(law, theta)
        for truth, fit in (("T", kink), ("S", smooth)):
            rates[name, truth] = design_power(
                fit,
                measured_scatter(pilot, fit, 40.0),
                WIDE,
                4,
                40.0,
                n_sim=50,
                intervals=False,
            )
    assert rates["kink", "T"].transition >= 0.8
    full_range = rates["smooth", "S"].ranges[0]
    assert full_range[0] == WIDE[0] and full_range[2] >= 0.8
    for name in ("kink", "smooth"):
        assert rates[name, "T"].smooth <= 0.1 and rates[name, "S"].transition <= 0.1, name
