"""The calibration section on run files simulated from the failure model itself.

Every "DEM" run here is the spring model with known parameters (n = 10 springs, k0 = 2 N/m,
f0 = 2 mN, exponential threshold excess of mean 10 mN), written as a real run file and read
back through ``RunPoint``, so the section's per-run calibration must recover those parameters
within its own stated errors.  The verdict per condition is tested in
``test_results_model_verdict.py``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import experiments.results.calibration as rc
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


class TestCalibrationTable:
    def test_rows_carry_the_calibration(self, calibrations):
        rows = rc.calibration_table(calibrations)
        assert len(rows) == 6 and {r["status"] for r in rows} == {"ok"}
        for row, c in zip(rows, calibrations, strict=True):
            assert row["n"] == c.calibration.n and row["k_eff"] == c.calibration.k_eff
        assert [r["a_cm"] for r in rows if r["sweep"] == "tracer"] == [1.25, 1.93]
