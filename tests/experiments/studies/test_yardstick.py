"""The paper-cell studies' rule: a noise pooled over the settings, Student t bounds on a bias.

Synthetic paired studies with a known common spread and known biases: each setting's value on
seed s is ``bias + packing_s + e``, the packing term shared by every setting (the studies run
every setting on the same packings), ``e`` independent; the spread of one run is 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2, t

from experiments.studies import accuracy, paper_cell
from experiments.studies.accuracy import FAMILY_2SE, POOLED_T, within, yardstick


def _study(rng, *, settings=12, seeds=6, packing=0.0, biases=None, spreads=None):
    """Values by setting: ``packing`` of the unit variance shared by every setting per seed."""
    biases = np.zeros(settings) if biases is None else np.asarray(biases)
    spreads = np.ones(settings) if spreads is None else np.asarray(spreads)
    shared = math.sqrt(packing) * rng.standard_normal(seeds)
    own = math.sqrt(1 - packing)
    return {
        f"s{i}": biases[i] + spreads[i] * (shared + own * rng.standard_normal(seeds))
        for i in range(settings)
    }


class TestPooledYardstick:
    def test_recovers_the_common_spread_whatever_the_biases(self):
        # 12 settings x 6 seeds, independent errors of unit spread, biases from 0 to 11 units:
        # the pooled within-setting spread is sigma sqrt(chi2_60 / 60), inside its 99.9 %
        # interval [0.71, 1.31] but for one seed in a thousand (this seed is fixed); the
        # spread over all 72 values, which the biases inflate to sqrt(143/12 + 1) = 3.6, is not
        rng = np.random.default_rng(7)
        values = _study(rng, biases=np.arange(12.0))
        y = yardstick(values, "s1", POOLED_T)
        lo, hi = np.sqrt(chi2.ppf([0.0005, 0.9995], 60) / 60)
        assert y.pooled and y.dof == 60 and y.settings == 12
        assert lo < y.sigma < hi
        assert np.std(np.concatenate(list(values.values())), ddof=1) > 2.5 * hi
        # its stated 95 % interval is the chi^2 one on those 60 dof
        a, b = y.interval()
        assert (a, b) == pytest.approx(y.sigma * np.sqrt(60 / chi2.ppf([0.975, 0.025], 60)))

    def test_its_interval_covers_the_spread_at_its_level(self):
        # 300 studies of independent errors: the 95 % chi^2 interval on the pooled dof covers
        # the true spread in 95 % of them, to 3 binomial sd (sqrt(.95 .05 / 300) = 0.0126)
        rng = np.random.default_rng(8)
        hits = [
            (lambda iv: iv[0] < 1 < iv[1])(yardstick(_study(rng), "s1", POOLED_T).interval())
            for _ in range(300)
        ]
        assert np.mean(hits) == pytest.approx(0.95, abs=3 * math.sqrt(0.95 * 0.05 / 300))

    def test_shared_packings_make_the_nominal_dof_an_overstatement(self):
        # the caveat the tables state: when the packing carries half the variance the settings'
        # spreads move together, the pooled spread has far fewer than 60 effective dof, and
        # the nominal 95 % interval covers less (measured 0.71 on 500 studies); 300 studies
        # put its coverage below 0.85 beyond doubt (0.95 is 8 binomial sd away)
        rng = np.random.default_rng(9)
        hits = [
            (lambda iv: iv[0] < 1 < iv[1])(
                yardstick(_study(rng, packing=0.5), "s1", POOLED_T).interval()
            )
            for _ in range(300)
        ]
        assert np.mean(hits) < 0.85

    def test_a_spread_that_is_not_common_is_flagged_and_the_own_spread_used(self):
        # two of eight settings scatter 4x more: Bartlett's test rejects a common spread (its
        # power at 6 seeds for a 16x variance ratio is ~1), and the noise falls back to the
        # noise family's own seeds, 5 dof
        rng = np.random.default_rng(10)
        values = _study(rng, settings=8, spreads=[1, 1, 1, 1, 1, 1, 4, 4])
        y = yardstick(values, "s1", POOLED_T)
        assert not y.pooled and y.p_common < 0.05 and y.dof == 5
        assert y.sigma == pytest.approx(np.std(values["s1"], ddof=1), rel=1e-12)

    def test_a_nan_seed_is_left_out_of_the_pool_and_the_family_rule_keeps_it(self):
        rng = np.random.default_rng(11)
        values = _study(rng, settings=4)
        values["s2"][0] = math.nan
        assert yardstick(values, "s1", POOLED_T).dof == 4 * 5 - 1
        assert math.isnan(yardstick({"s1": values["s2"]}, "s1", FAMILY_2SE).sigma)


class TestStudentBounds:
    def test_the_bound_is_the_student_quantile_on_the_paired_dof(self):
        # truth: the 97.5 % quantiles of t with 5 and 2 dof (6 and 3 paired seeds)
        assert POOLED_T.factor(5) == pytest.approx(2.5706, abs=1e-4)
        assert POOLED_T.factor(2) == pytest.approx(4.3027, abs=1e-4)
        assert FAMILY_2SE.factor(5) == 2.0

    def test_an_unbiased_setting_is_within_noise_at_the_nominal_rate(self):
        # 1500 synthetic studies in the studies' regime: 12 settings on 6 shared packings that
        # carry 82 % of the variance, so one seed's paired difference scatters 0.6 noise units
        # (rho; <F> 0.42, std 0.76 in docs/figures/rate.csv).  An unbiased setting's bias is
        # then undetected (|bias| < t se) at exactly the t test's 95 % (normal differences),
        # to 3 binomial sd (sqrt(.95 .05 / 1500) = 0.0056); the flat 2 se would give
        # P(|t_5| < 2) = 0.898.  Called within noise at least as often: the resolved clause
        # only adds, and an undetected estimate beyond one noise needs |z| > sqrt(6) / 0.6
        # = 4.1 (probability 5e-5)
        rng = np.random.default_rng(12)
        n, undetected, within_noise = 1500, 0, 0
        for _ in range(n):
            values = _study(rng, packing=0.82)
            d = values["s2"] - values["s0"]  # s0 the reference, s2 unbiased
            bias, se = d.mean(), d.std(ddof=1) / math.sqrt(d.size)
            tq = POOLED_T.factor(d.size - 1)
            sigma = yardstick(values, "s1", POOLED_T).sigma
            undetected += abs(bias) < tq * se
            within_noise += within(bias, se, sigma, tq)
        tol = 3 * math.sqrt(0.95 * 0.05 / n)
        assert undetected / n == pytest.approx(0.95, abs=tol)
        assert abs(0.95 - (t.cdf(2, 5) - t.cdf(-2, 5))) > 2 * tol  # the test tells them apart
        assert within_noise / n >= 0.95 - tol


def _rows(rng, paper, biased=0.0, wide=1.0):
    """Paired families of 6 seeds whose observables are drawn directly (no force series);
    ``wide`` scales the spread of <F> in two of the six settings."""
    keys = paper_cell.STATISTICAL
    shared = {k: rng.standard_normal(6) for k in keys}

    def family(shift):
        return {
            s: {
                "force": 1 + 0.1 * rng.standard_normal(64),
                "obs": {
                    **{k: shift + shared[k][s - 1] + 0.5 * rng.standard_normal() for k in keys},
                    "mean_overlap": 1e-6,
                },
                "cpu_s": 1.0,
                "cost_s_per_cm": 1.0,
            }
            for s in range(1, 7)
        }

    runs = {lab: family(0.0) for lab in ("reference", "default", "a")}
    for lab in ("b", "c"):
        runs[lab] = family(0.0)
        for r in runs[lab].values():
            r["obs"]["mean"] = wide * r["obs"]["mean"]
    runs["biased"] = family(biased)
    return accuracy.table(
        runs,
        paper.disks.diameters[0],
        statistical=keys,
        overrides={},
        rule=paper_cell.ACCURACY.rule,
    )


class TestTableColumns:
    def test_the_table_carries_the_pooled_noise_and_the_t_bound(self):
        from dem_cell.scene import load_scene

        paper = load_scene("paper")
        rows = {r["label"]: r for r in _rows(np.random.default_rng(13), paper, biased=5.0)}
        r = rows["biased"]
        # the noise is the same pooled spread in every row; 6 settings x 5 dof
        assert {x["mean_noise"] for x in rows.values()} == {r["mean_noise"]}
        assert r["mean_noise_pooled"] and r["mean_noise_dof"] == 30
        assert r["mean_t"] == pytest.approx(POOLED_T.factor(5))
        assert r["mean_ucb_over_noise"] == pytest.approx(
            (abs(r["mean_bias"]) + r["mean_t"] * r["mean_se"]) / r["mean_noise"]
        )
        # a planted 5-unit bias on a unit-order spread is caught on every observable
        assert not any(r[f"{k}_ok"] for k in paper_cell.STATISTICAL)
        assert all(rows["a"][f"{k}_ok"] for k in paper_cell.STATISTICAL)

    def test_a_spread_that_is_not_common_is_said_in_the_table(self):
        from dem_cell.scene import load_scene

        # <F> of two settings scattered 5x wider: Bartlett rejects (p ~ 1e-6 for a 25x
        # variance ratio at 6 seeds), the noise is the default's own, and the Markdown's
        # noise row flags it while the other observables stay pooled
        paper = load_scene("paper")
        rows = _rows(np.random.default_rng(14), paper, wide=5.0)
        r = rows[0]
        assert not r["mean_noise_pooled"] and r["mean_noise_p"] < 0.05 and r["mean_noise_dof"] == 5
        assert r["std_noise_pooled"]
        md = accuracy.markdown(rows, paper_cell.ACCURACY).splitlines()
        noise = next(line for line in md if line.startswith("| noise (one run) |"))
        assert noise.count("**own**") == 1 and "common spread rejected" in noise
