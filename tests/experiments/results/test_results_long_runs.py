"""The run-length section on synthetic 120 cm runs whose drift is built in."""

from __future__ import annotations

import re

import numpy as np
import pytest

from analysis.runfile import write_series
from analysis.series import ForceSeries
from experiments.comparison.run_points import RunPoint
from experiments.results import long_runs

SPEED, DT, METRES = 0.01, 0.05, 1.2  # m/s, s, m: 2400 samples, 200 per 10 cm window
TRANSIENT = 0.035  # [m], the programme's start-up


def long_points(root, drift, runs=3, noise=0.05):
    """Finished long-run points: c_run (1 + drift(x)) N + white noise, one packing each."""
    rng = np.random.default_rng(7)
    t = np.arange(0, METRES / SPEED, DT)
    points = []
    for r in range(runs):
        f = rng.uniform(0.8, 1.2) * (1 + drift(SPEED * t)) + noise * rng.normal(size=t.size)
        path = write_series(root / f"r{r}.h5", ForceSeries(t, f, speed=SPEED, source="t"))
        record = {"scene": {"disks": {"packing_fraction": 0.754}}, "replica": r}
        points.append(
            RunPoint("long_runs", f"displacement_cm120_r{r}", "ok", record, path, TRANSIENT)
        )
    return points


def test_a_relaxing_drag_levels_and_the_programme_window_reads_below_the_level(tmp_path):
    # -0.3 exp(-x / 10 cm): window-mean sd ~0.004 (0.05 / sqrt(200) / ~1), so the level starts
    # between 20 cm (remaining drift 10 sd) and 53 cm (< 1 sd plus one window), as
    # tests/analysis/test_runlength.py derives.  The programme's window 3.5-43.5 cm reads
    # 1 - 0.3 (0.1 / 0.4) (e^-0.35 - e^-4.35) = 0.948 of the level (analytic), to 0.01.
    sec = long_runs.section(long_points(tmp_path, lambda x: -0.3 * np.exp(-x / 0.1)))
    start = float(re.search(r"\*\*<F> is level from ([\d.]+) cm", sec.body).group(1))
    assert 20 <= start <= 53
    ratio = float(re.search(r"reads <F> = ([\d.]+) × the level", sec.body).group(1))
    assert ratio == pytest.approx(0.948, abs=0.01)
    assert "**off the level**" in sec.body and not sec.rows
    assert [stem for stem, _ in sec.figures] == ["run_length"]


def test_a_flat_drag_keeps_the_programme_window(tmp_path):
    sec = long_runs.section(long_points(tmp_path, lambda x: 0 * x))
    assert "within noise of the level: the programme's window stands" in sec.body


def test_two_noisy_runs_cannot_tell(tmp_path):
    # two packings, 20 % white noise per sample and a 30 % packing-to-packing level: the
    # ratio's interval (t on 1 dof, 12.7) is far wider than the 10 % the check must resolve
    sec = long_runs.section(long_points(tmp_path, lambda x: 0 * x, runs=2, noise=0.2))
    assert "**too few runs to tell**" in sec.body


def test_a_steady_drift_is_still_drifting(tmp_path):
    # +1 per metre: ~+7 % per 10 cm at the end against a half-width ~0.3 %: never level
    sec = long_runs.section(long_points(tmp_path, lambda x: 1.0 * x))
    assert "**Still drifting**" in sec.body


def test_fewer_than_two_runs_is_not_measured(tmp_path):
    pts = long_points(tmp_path, lambda x: 0 * x, runs=1)
    sec = long_runs.section(pts)
    assert sec.body.startswith("Not measured yet (1 of 1 points finished)")
    assert long_runs.section([]).body.startswith("Not measured yet (sweep long_runs not run yet)")


def test_the_window_table_holds_each_runs_window_means(tmp_path):
    # the committed CSV must let a reader re-derive the levelling: each row's <F> is the mean
    # of that run's samples in its window, in gf (checked against the series directly)
    points = long_points(tmp_path, lambda x: 0 * x, runs=2)
    ((name, text),) = long_runs.section(points).tables
    assert name == "long_runs-windows.csv" and "force in gf" in text
    rows = [line.split(",") for line in text.splitlines() if not line.startswith("#")][1:]
    s = points[1].series()
    x = s.speed * s.time
    mine = [r for r in rows if r[0] == points[1].id]
    assert len(mine) == int((x[-1] - x[0]) // 0.1)  # whole 10 cm windows from the start-up on
    for j, (_, _, start, end, mean) in enumerate(mine):
        # window edges fall on samples here, so the window is rebuilt as the section builds it
        lo = x[0] + 0.1 * j
        assert float(start) == pytest.approx(100 * lo) and float(end) == pytest.approx(
            100 * lo + 10
        )
        sel = (x >= lo) & (x < lo + 0.1)
        assert float(mean) == pytest.approx(s.force[sel].mean() / 9.80665e-3, rel=1e-5)
