"""The calibration section on run files simulated from the failure model itself.

Every "DEM" run here is the spring model with known parameters (n = 10 springs, k0 = 2 N/m,
f0 = 2 mN, exponential threshold excess of mean 10 mN), written as a real run file and read
back through ``RunPoint``, so the section's per-run calibration must recover those parameters
within its own stated errors.  The verdict per condition is tested on stand-in verdicts with
known p-values (Holm's adjustment is analytic), its curves against the normalisation every
distribution obeys, and, in the slow tests, end to end on replicas of a known model.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

import experiments.results.calibration as rc
from analysis.gauge import Gauge
from analysis.runfile import write_series
from analysis.series import ForceSeries
from experiments.comparison.run_points import RunPoint
from spring_model import Exponential, SpringModel, simulate

N, K0, F0, MEAN, V = 10, 2.0, 0.002, 0.01, 2.83e-3  # [-], [N/m], [N], [N], [m/s]
TRUTH = SpringModel(n=N, k0=K0, v=V, f0=F0, thresholds=Exponential(MEAN, offset=F0))
CYCLE = TRUTH.mean_interval()  # mean loading time of one spring [s], 1.8 s
TRANSIENT = 0.005  # start-up drive dropped by RunPoint.series() [m]


def _point(root, sweep: str, value: float, replica: int) -> RunPoint:
    # 600 loading cycles per spring, 50 samples a cycle: ~10 % of the samples hold a failure,
    # so calibrate's "auto" takes the moment estimator, whose errors are batch means
    run = simulate(
        TRUTH, duration=600 * CYCLE, sample_dt=CYCLE / 50, seed=100 + replica + int(1000 * value)
    ).series
    key = {"packing": ("disks", "packing_fraction"), "tracer": ("tracer", "diameter_cm")}
    section, name = key[sweep]
    pid = f"{name}{value:g}_r{replica}"
    path = write_series(root / f"{sweep}_{pid}.h5", run)
    return RunPoint(
        sweep, pid, "ok", {"scene": {section: {name: value}}, "replica": replica}, path, TRANSIENT
    )


@pytest.fixture(scope="module")
def points(tmp_path_factory):
    root = tmp_path_factory.mktemp("model_runs")
    return [_point(root, "packing", g, r) for g in (0.68, 0.754) for r in (0, 1)] + [
        _point(root, "tracer", a, 0) for a in (1.25, 1.93)
    ]


@pytest.fixture(scope="module")
def calibrations(points):
    return rc.calibrate_points(points)


def within(est, err, truth):
    # the stated errors are batch means over 10 blocks, so (est - truth)/err follows Student's
    # t with 9 dof, not a normal law: its two-sided 0.1 % point is 4.78 (3 would be crossed in
    # 1.5 % of checks, and a test makes 18): a false alarm ~2 % for the whole test
    return abs(est - truth) <= 4.78 * err


class TestFamilies:
    def test_packing_family_keeps_its_sweeps_and_the_paper_range(self, points):
        # the page's packing family is packing_onset (+ top-up) inside gamma 0.56-0.76: a run
        # of it is calibrated under the family "packing" with its own sweep name kept, and a
        # run at 0.80 (the jamming regime, outside the paper's range) is left to its section
        onset = dataclasses.replace(points[0], sweep="packing_onset")
        jammed = dataclasses.replace(
            points[1], sweep="packing_onset", record={"scene": {"disks": {"packing_fraction": 0.8}}}
        )
        cals = rc.calibrate_points([onset, jammed])
        assert [(c.family, c.sweep, c.axis) for c in cals] == [("packing", "packing_onset", 0.68)]


class TestCalibratePoint:
    def test_recovers_the_model_within_its_stated_errors(self, calibrations):
        assert len(calibrations) == 6 and all(c.ok for c in calibrations)
        for c in calibrations:
            cal = c.calibration
            assert cal.method == "moments" and cal.law.startswith("exponential"), c.point
            # every build-up of the model rises at exactly n k0 v: k_eff to rounding
            assert cal.k_eff == pytest.approx(N * K0, rel=1e-9)
            assert within(cal.n, cal.n_err, N), (c.point, cal.n, cal.n_err)
            assert within(cal.f0, cal.f0_err, F0), (c.point, cal.f0, cal.f0_err)
            m, m_err = c.mean_excess
            assert within(m, m_err, MEAN), (c.point, m, m_err)

    def test_uses_the_analysed_series_with_the_transient_dropped(self, points, monkeypatch):
        seen = []

        def spy(series):
            seen.append(series[0])
            raise RuntimeError("stop here")

        monkeypatch.setattr(rc, "calibrate", spy)
        c = rc.calibrate_point(points[0])
        assert c.problem == "RuntimeError: stop here"
        # the first 5 mm of drive (1.77 s) are gone: the series starts one sample past them
        assert seen[0].time[0] == pytest.approx(TRANSIENT / V, abs=CYCLE / 50)

    def test_a_failing_run_is_listed_with_its_reason(self, tmp_path):
        # a staircase that only falls has no build-up, so k_eff (the build-up peak) is undefined
        force = np.repeat(np.linspace(1.0, 0.5, 20), 5)
        path = write_series(tmp_path / "down.h5", ForceSeries(np.arange(100) * 0.1, force, V))
        p = RunPoint(
            "packing",
            "gamma0.7_r0",
            "ok",
            {"scene": {"disks": {"packing_fraction": 0.7}}, "replica": 0},
            path,
            0.0,
        )
        c = rc.calibrate_point(p)
        assert not c.ok and c.calibration is None
        assert c.problem.startswith("InputError") and "buildup" in c.problem
        row = rc.calibration_table([c])[0]
        assert row["status"] == "failed" and math.isnan(row["n"]) and row["gamma"] == 0.7
        sec = rc.section([p], cache=tmp_path)
        assert "0 of 1 moment calibrations are finite" in sec.body and "gamma0.7_r0" in sec.body

    def test_a_non_finite_calibration_is_flagged(self, points, calibrations, monkeypatch):
        bad = dataclasses.replace(calibrations[0].calibration, n=math.nan)
        monkeypatch.setattr(rc, "calibrate", lambda series: bad)
        c = rc.calibrate_point(points[0])
        assert not c.ok and c.problem == "not finite: n"
        assert rc.calibration_table([c])[0]["status"] == "non-finite"

    def test_a_negative_reset_force_is_reported(self, points, calibrations, monkeypatch, tmp_path):
        cal = calibrations[0].calibration
        neg = dataclasses.replace(cal, f0=-3 * cal.f0_err)
        monkeypatch.setattr(rc, "calibrate", lambda series: neg)
        sec = rc.section(points[:1], cache=tmp_path)
        assert (
            "f0 < 0 in 1 of 1 finite moment calibrations (1 by more than two standard errors)"
            in sec.body
        )
        # a finite calibration with f0 < 0 defines no model: never called usable
        assert "0 of them have f0 ≥ 0 and so define a model" in sec.body
        assert "usable" not in sec.body


class TestSection:
    def test_per_run_tables_and_figures(self, points, calibrations, tmp_path):
        sec = rc.section(points, cache=tmp_path)
        assert [stem for stem, _ in sec.figures] == ["calibration_gamma", "calibration_a"]
        # the replica mean of n at gamma = 0.754, as the table prints it, against the truth
        line = next(x for x in sec.body.splitlines() if x.startswith("| 0.754 |"))
        cells = [x.strip() for x in line.split("|")[1:-1]]
        assert cells[1] == "2/2" and cells[2] == "2/2"
        n_mean = float(cells[3].split("±")[0])
        here = [c.calibration for c in calibrations if c.axis == 0.754 and c.sweep == "packing"]
        assert n_mean == pytest.approx(np.mean([c.n for c in here]), rel=1e-2)
        assert float(cells[4]) == pytest.approx(np.median([c.n for c in here]), rel=1e-2)
        assert float(cells[7].split("±")[0]) == pytest.approx(
            np.mean([c.f0 for c in here]) / rc.GF, rel=1e-2
        )
        # the truth f0 = 2 mN is ~7 errors above 0: no calibration may come out negative
        assert "Every finite moment calibration has f0 ≥ 0." in sec.body
        assert "6 of them have f0 ≥ 0 and so define a model" in sec.body
        # no onset-sweep condition loaded and no cache: the verdict is not measured
        assert [r.verdict for r in sec.rows] == ["not measured"]

    def test_nothing_finished_is_not_measured(self, tmp_path):
        pending = RunPoint("packing", "gamma0.7_r0", "pending", {"scene": {}}, None, 0.0)
        sec = rc.section([pending], cache=tmp_path)
        assert [r.verdict for r in sec.rows] == ["not measured"]
        assert "`packing`: 0 of 1 points finished" in sec.body


def _verdict(gamma: float, p: dict[str, float], f0: float = 0.0) -> rc.ConditionVerdict:
    """A stand-in verdict: every distance 0.1 between replicas, p-values as given."""
    distances = {
        k: {
            "replica_median": 0.1,
            "replica_max": 0.15,
            "model_median": 0.3 if p.get(k, 0.5) < 0.01 else 0.1,
            "rank": 1.0 if p.get(k, 0.5) < 0.01 else 0.5,
            "pvalue": p.get(k, 0.5),
        }
        for k in rc.DISTANCES
    }
    params = {
        "n": (12.0, 10.0, 15.0),
        "k_eff": (60.0, 50.0, 70.0),
        "mean_excess": (0.02, 0.015, 0.025),
        "f0": (f0, 0.0, 0.003),
    }
    setting = dict.fromkeys(rc.SETTING_KEYS, 1.0)
    z = {"q95 of F/<F>": -3.5, "mean [N]": 0.25}
    notes = {"f0": "the bound f0 >= 0 is active, its interval one-sided"}
    return rc.ConditionVerdict(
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
        adj = rc.holm_statistics([a, b])
        assert adj[(0.64, "KS of F/<F>")] == pytest.approx(0.014)
        assert adj[(0.76, "KS of release size/mean")] == pytest.approx(0.0585)
        assert adj[(0.64, "spectral distance [decades]")] == pytest.approx(1.0)
        # a condition's own p-value is Bonferroni over its 7 distances
        assert a.pvalue == pytest.approx(0.007) and b.pvalue == pytest.approx(0.0315)

    def test_table_reads_back(self):
        v = [_verdict(0.64, {"KS of F/<F>": 0.0005}), _verdict(0.76, {}, f0=1e-3)]
        text = rc.verdict_table(v)
        # units and parameters ride with the data
        assert text.startswith("# ") and "Units:" in text and "seed" in text
        back = rc.read_verdict_table(text)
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

    def test_curves_are_the_distributions_they_name(self):
        # three "replicas" and six "model" series of one model: every panel is a
        # distribution, so its analytic normalisation holds exactly
        runs = [
            simulate(TRUTH, duration=200 * CYCLE, sample_dt=CYCLE / 50, seed=s).series
            for s in range(9)
        ]
        rows = rc.verdict_curves(0.7, runs[:3], runs[3:])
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
        table, curve_text = rc.verdict_table(v), rc.curves_table(curves)
        (tmp_path / rc.VERDICT_TABLE).write_text(table)
        (tmp_path / rc.VERDICT_CURVES).write_text(curve_text)
        sec = rc.section([], cache=tmp_path)
        assert dict(sec.tables) == {rc.VERDICT_TABLE: table, rc.VERDICT_CURVES: curve_text}
        assert [stem for stem, _ in sec.figures] == ["model_verdict"]
        # 0.0005 x 14 = 0.007 <= 0.05: rejected at 0.64; nothing rejected at 0.76
        rows = {r.quantity: r for r in sec.rows}
        bad = rows["calibrated failure model against the DEM's replicas (γ = 0.64)"]
        good = rows["calibrated failure model against the DEM's replicas (γ = 0.76)"]
        assert bad.verdict == "disagree" and "rejected: KS of F/<F>" in bad.note
        assert bad.p_value == pytest.approx(7 * 0.0005) and bad.null == rc.VERDICT_NULL
        assert good.verdict == "agree" and "provisional" in good.note
        assert "γ = 0.64: **not reproduced**: KS of F/<F> 0.3 against replicas' 0.1" in sec.body
        assert "read from the committed" in sec.body and "Criterion" in sec.body
        # the parameters are printed with their 95 % intervals
        assert "| 0.64 | 2 | 12 [10, 15] | 60 [50, 70] |" in sec.body


class TestCalibrationTable:
    def test_rows_carry_the_calibration(self, calibrations):
        rows = rc.calibration_table(calibrations)
        assert len(rows) == 6 and {r["status"] for r in rows} == {"ok"}
        for row, c in zip(rows, calibrations, strict=True):
            assert row["n"] == c.calibration.n and row["k_eff"] == c.calibration.k_eff
        assert [r["a_cm"] for r in rows if r["sweep"] == "tracer"] == [1.25, 1.93]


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
            v, like = rc.judge_condition(0.7, list("abcd"), series, gauge=self.GAUGE)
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
            v, _ = rc.judge_condition(0.7, list("abcd"), series, gauge=self.GAUGE)
        assert v.pvalue <= 0.05, v.distances
