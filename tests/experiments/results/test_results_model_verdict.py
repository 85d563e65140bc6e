"""The failure model's verdict per condition: stand-ins with known p-values, and known models.

The verdict per condition is tested on stand-in verdicts with known p-values (Holm's
adjustment is analytic), its curves against the normalisation every distribution obeys, and
end to end on replicas of a known model read through the paper cell's gauge (replicas of the
model class are reproduced, replicas outside it are rejected).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import experiments.results.calibration as rc
import experiments.results.model_verdict as mv
from analysis.gauge import Gauge
from analysis.series import ForceSeries
from spring_model import Exponential, SpringModel, simulate

#: A known model (10 springs, k0 2 N/m, f0 2 mN, excess of mean 10 mN) for the curves' test.
TRUTH = SpringModel(n=10, k0=2.0, v=2.83e-3, f0=0.002, thresholds=Exponential(0.01, offset=0.002))
CYCLE = TRUTH.mean_interval()  # mean loading time of one spring [s]


def _verdict(gamma: float, p: dict[str, float], f0: float = 0.0) -> mv.ConditionVerdict:
    """A stand-in verdict: every distance 0.1 between replicas, p-values as given."""
    distances = {
        k: {
            "replica_median": 0.1,
            "replica_max": 0.15,
            "model_median": 0.3 if p.get(k, 0.5) < 0.01 else 0.1,
            "rank": 1.0 if p.get(k, 0.5) < 0.01 else 0.5,
            "pvalue": p.get(k, 0.5),
        }
        for k in mv.DISTANCES
    }
    params = {
        "n": (12.0, 10.0, 15.0),
        "k_eff": (60.0, 50.0, 70.0),
        "mean_excess": (0.02, 0.015, 0.025),
        "f0": (f0, 0.0, 0.003),
    }
    setting = dict.fromkeys(mv.SETTING_KEYS, 1.0)
    z = {"q95 of F/<F>": -3.5, "mean [N]": 0.25}
    notes = {"f0": "the bound f0 >= 0 is active, its interval one-sided"}
    return mv.ConditionVerdict(
        gamma,
        ("packing_onset/a", "packing_onset/b"),
        "exponential",
        params,
        21.5,
        z,
        distances,
        setting,
        notes,
    )


class TestVerdict:
    def test_holm_over_every_statistic_and_condition(self):
        # 2 conditions x 7 distances = 14 tests: Holm multiplies the smallest p by 14 and the
        # next by 13 (analytically: 14 x 0.001 = 0.014 <= 0.05 rejects; 13 x 0.0045 = 0.0585
        # does not, though 0.0045 alone is below the 7-test Bonferroni level 0.0071)
        a = _verdict(0.64, {"KS of F/<F>": 0.001})
        b = _verdict(0.76, {"KS of release size/mean": 0.0045})
        adj = mv.holm_statistics([a, b])
        assert adj[(0.64, "KS of F/<F>")] == pytest.approx(0.014)
        assert adj[(0.76, "KS of release size/mean")] == pytest.approx(0.0585)
        assert adj[(0.64, "spectral distance [decades]")] == pytest.approx(1.0)
        # a condition's own p-value is Bonferroni over its 7 distances
        assert a.pvalue == pytest.approx(0.007) and b.pvalue == pytest.approx(0.0315)

    def test_table_reads_back(self):
        v = [_verdict(0.64, {"KS of F/<F>": 0.0005}), _verdict(0.76, {}, f0=1e-3)]
        text = mv.verdict_table(v)
        # units and parameters ride with the data
        assert text.startswith("# ") and "Units:" in text and "seed" in text
        back = mv.read_verdict_table(text)
        for x, y in zip(v, back, strict=True):
            assert (x.gamma, x.points, x.variant, x.notes) == (
                y.gamma,
                y.points,
                y.variant,
                y.notes,
            )
            for name in x.parameters:
                np.testing.assert_allclose(x.parameters[name], y.parameters[name], rtol=1e-5)
            for k in x.distances:
                assert x.distances[k] == pytest.approx(y.distances[k], rel=1e-5), k
            assert x.z_scores == pytest.approx(y.z_scores, rel=1e-4)

    def test_a_table_is_reused_only_for_the_runs_and_code_it_was_computed_from(
        self, tmp_path, monkeypatch
    ):
        # judging the onset sweeps costs ~20 CPU-min: a build whose inputs (series, names,
        # code) give the digest the committed tables carry reads them; any other recomputes
        verdicts = [_verdict(0.76, {"KS of F/<F>": 0.0005})]
        curves = [{"gamma": 0.76, "panel": "pdf", "x": 1.0, "dem_min": 0.5,
                   "dem_median": 1.0, "dem_max": 1.5, "model": 1.1}]  # fmt: skip
        calls = []

        def judge(conditions):
            calls.append(conditions)
            return verdicts, curves

        monkeypatch.setattr(mv, "judge_conditions", judge)
        t = np.arange(200) * 8e-3
        runs = [ForceSeries(t, 0.05 + 0.01 * np.sin(t * (1 + i)), 0.0113, "dem") for i in range(3)]
        conditions = {0.76: (["a", "b", "c"], runs)}
        _, _, digest, reused = mv.cached_or_judged(conditions, tmp_path)
        assert not reused and len(calls) == 1  # nothing cached yet
        (tmp_path / mv.VERDICT_TABLE).write_text(mv.verdict_table(verdicts, digest))
        (tmp_path / mv.VERDICT_CURVES).write_text(mv.curves_table(curves, digest))
        assert mv.table_digest((tmp_path / mv.VERDICT_TABLE).read_text()) == digest
        back, back_curves, again, reused = mv.cached_or_judged(conditions, tmp_path)
        assert reused and again == digest and len(calls) == 1
        for k, d in verdicts[0].distances.items():
            assert back[0].distances[k] == pytest.approx(d, rel=1e-5), k
        assert back_curves == curves
        # one sample of one run changed by 1e-12 N: a new digest, judged afresh
        moved = runs[2].force.copy()
        moved[100] += 1e-12
        other = {0.76: (["a", "b", "c"], [*runs[:2], ForceSeries(t, moved, 0.0113, "dem")])}
        _, _, third, reused = mv.cached_or_judged(other, tmp_path)
        assert not reused and third != digest and len(calls) == 2
        # the same series under another name is another input too
        renamed = {0.76: (["a", "b", "d"], runs)}
        assert mv.inputs_digest(renamed) != digest

    def test_curves_are_the_distributions_they_name(self):
        # three "replicas" and six "model" series of one model: every panel is a
        # distribution, so its analytic normalisation holds exactly
        runs = [
            simulate(TRUTH, duration=200 * CYCLE, sample_dt=CYCLE / 50, seed=s).series
            for s in range(9)
        ]
        rows = mv.verdict_curves(0.7, runs[:3], runs[3:])
        get = {
            panel: [r for r in rows if r["panel"] == panel]
            for panel in ("pdf", "psd", "size", "duration")
        }
        assert all(len(v) > 10 for v in get.values())
        # a density on 0.1-wide bins of F/<F> over [0, 4] integrates to 1 when no sample
        # lies outside (F/<F> of 10 springs stays well inside [0.2, 2.5])
        assert sum(r["model"] for r in get["pdf"]) * 0.1 == pytest.approx(1.0, abs=1e-9)
        # every release lasts at least one sample: P(D >= 1) = 1 on both sides
        first = get["duration"][0]
        assert first["x"] == 1 and first["model"] == 1.0 and first["dem_min"] == 1.0
        # survival functions never rise; the band holds its median
        for panel in ("size", "duration"):
            y = [r["model"] for r in get[panel]]
            assert all(b <= a for a, b in zip(y, y[1:], strict=False))
        for r in rows:
            if np.isfinite(r["dem_median"]):
                assert r["dem_min"] <= r["dem_median"] <= r["dem_max"]

    def test_section_rebuilt_from_the_cache(self, tmp_path):
        # no run file of the onset sweeps: the section reads the committed tables, and hands
        # them back unchanged for the page to write
        v = [_verdict(0.64, {"KS of F/<F>": 0.0005}), _verdict(0.76, {})]
        curves = [
            {
                "gamma": g,
                "panel": panel,
                "x": x,
                "dem_min": 0.5,
                "dem_median": 1.0,
                "dem_max": 1.5,
                "model": 1.1,
            }
            for g in (0.64, 0.76)
            for panel in ("pdf", "psd", "size", "duration")
            for x in (1.0, 2.0, 3.0)
        ]
        table, curve_text = mv.verdict_table(v), mv.curves_table(curves)
        (tmp_path / mv.VERDICT_TABLE).write_text(table)
        (tmp_path / mv.VERDICT_CURVES).write_text(curve_text)
        sec = rc.section([], cache=tmp_path)
        assert dict(sec.tables) == {mv.VERDICT_TABLE: table, mv.VERDICT_CURVES: curve_text}
        assert [stem for stem, _ in sec.figures] == ["model_verdict"]
        # 0.0005 x 14 = 0.007 <= 0.05: rejected at 0.64; nothing rejected at 0.76
        rows = {r.quantity: r for r in sec.rows}
        bad = rows["calibrated failure model against the DEM's replicas (γ = 0.64)"]
        good = rows["calibrated failure model against the DEM's replicas (γ = 0.76)"]
        assert bad.verdict == "disagree" and "rejected: KS of F/<F>" in bad.note
        assert bad.p_value == pytest.approx(7 * 0.0005) and bad.null == mv.VERDICT_NULL
        assert good.verdict == "agree" and "provisional" in good.note
        assert "γ = 0.64: **not reproduced**: KS of F/<F> 0.3 against replicas' 0.1" in sec.body
        assert "read from the committed" in sec.body and "Criterion" in sec.body
        # the parameters are printed with their 95 % intervals
        assert "| 0.64 | 2 | 12 [10, 15] | 60 [50, 70] |" in sec.body


class TestJudgeCondition:
    """End to end on replicas of known models through the paper cell's gauge and sampling."""

    GAUGE = Gauge(4.97e-3, 1000.0, 0.5)
    V = 11.3e-3
    DT = 0.09e-3 / 11.3e-3
    TRUTH = SpringModel(n=6, k0=4.0, v=V, f0=2e-3, thresholds=Exponential(0.01, offset=2e-3))

    def replicas(self, model, count=4, samples=3000):
        return [
            simulate(
                model,
                duration=(samples - 1) * self.DT,
                sample_dt=self.DT,
                seed=40 + i,
                gauge=self.GAUGE,
            ).series
            for i in range(count)
        ]

    @pytest.mark.slow  # one calibration by simulation and a verdict: ~60 s of CPU
    def test_replicas_of_the_model_class_are_reproduced(self):
        # the replicas are the model itself: each distance's permutation p is uniform, so
        # none falls below 5 %/7 except with probability <= 5 % (fixed seeds: deterministic)
        series = self.replicas(self.TRUTH)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # too short for 10 %: expected
            v, like = mv.judge_condition(0.7, list("abcd"), series, gauge=self.GAUGE)
        assert len(like) == 2 * len(series)
        assert all(d["pvalue"] >= 0.05 / 7 for d in v.distances.values()), v.distances
        # and the parameters are recovered inside their 95 % intervals
        truth = {"n": 6, "k_eff": 24.0, "mean_excess": 0.01, "f0": 2e-3}
        for name, value in truth.items():
            _, lo, hi = v.parameters[name]
            assert lo <= value <= hi, (name, v.parameters[name])
        assert v.setting["gauge_stiffness_N_m"] == 1000.0 and v.setting["samples"] == 3000

    @pytest.mark.slow  # one calibration by simulation and a verdict: ~60 s of CPU
    def test_replicas_outside_the_model_class_are_rejected(self):
        # chains absent twice as long as they load (a third of them present): std/<F> ~0.8
        # where the paper's model reaches 1/sqrt(n) at f0 = 0, so a fit of modification I
        # holds std(F)/<F> only with n ~ 1, which loses the shape of P(F/<F>), the spectrum
        # and dx_c: some distance must lie outside the replicas' scatter (smallest p
        # 1/C(12, 4) = 0.002, Bonferroni over 7 at most 0.014)
        other = dataclasses.replace(self.TRUTH, reform_length=2 * 0.01 / 4.0)
        series = self.replicas(other)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            v, _ = mv.judge_condition(0.7, list("abcd"), series, gauge=self.GAUGE)
        assert v.pvalue <= 0.05, v.distances
