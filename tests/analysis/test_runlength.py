"""A statistic resting on too few correlation times or events says so, with how much longer."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.pipeline import summarize
from analysis.runlength import (
    MIN_CORRELATION_TIMES,
    MIN_EVENTS,
    check_length,
    length_notes,
    levelling,
)
from analysis.series import ForceSeries


def ou_series(ou, n_tc: float, tau: float = 10.0) -> ForceSeries:
    """An OU force about 1 N with t_c = tau samples of 1 ms, spanning n_tc correlation times."""
    x = 1.0 + 0.1 * ou(int(n_tc * tau), tau, 1.0, seed=int(n_tc))
    return ForceSeries(np.arange(x.size) * 1e-3, x, 1e-3, "gauge")


class TestLengthNotes:
    def test_thresholds_and_advice(self):
        # 25 t_c: the relative error of t_c is 2/sqrt(25) = 40 %, 4x longer reaches 100
        r = length_notes(25.0, 1.0, 1000, 1000, speed=0.01)
        assert r.longer == pytest.approx(MIN_CORRELATION_TIMES / 25)
        (note,) = r.notes
        assert "25 correlation times" in note and "t_c to +-40 %" in note
        assert "run 4x longer: >= 100 cm of drive (100 s)" in note
        # 20 events: 5x more for MIN_EVENTS; the larger shortfall sets the factor
        r = length_notes(1000.0, 1.0, 20, 40)
        assert r.longer == pytest.approx(MIN_EVENTS / 20) and "20 events" in r.notes[0]

    def test_enough_of_both_says_nothing(self):
        r = length_notes(100.0, 1.0, 100, 100)
        assert r.notes == () and r.longer == 1.0

    def test_an_undetermined_t_c_is_said(self):
        (note,) = length_notes(10.0, float("nan"), 500, 500).notes
        assert "undetermined" in note


class TestCheckLength:
    def test_a_short_series_warns_and_a_long_one_does_not(self, ou):
        # over 20 t_c the removed mean shortens the estimated t_c (T / t_c reads ~2x high),
        # still half of 100; 5000 t_c are far above it (t_c to 3 %)
        short = check_length(ou_series(ou, 20))
        assert short.correlation_times < MIN_CORRELATION_TIMES and short.notes
        long = check_length(ou_series(ou, 5000))
        assert long.correlation_times > 1000 and long.events > 10 * MIN_EVENTS
        assert long.notes == ()


class TestSummarizeNotes:
    def test_short_run_warns_and_records_it(self, ou):
        with pytest.warns(RuntimeWarning, match="run: t_c, dx_c and <F> rest on"):
            s = summarize(ou_series(ou, 20), label="run")
        assert s.notes and "longer" in s.notes[0] and s.to_dict()["notes"] == list(s.notes)

    def test_long_run_is_silent(self, ou):
        with warnings.catch_warnings():
            warnings.filterwarnings("error", message=".*correlation times|.*events")
            s = summarize(ou_series(ou, 5000), label="run")
        assert s.notes == ()


def _runs(seed: int, drift, runs: int = 3, noise: float = 0.05, n: int = 2400):
    """``runs`` series over 1.2 m of drive: c_run (1 + drift(x)) + white noise of sd ``noise``.

    Each run has its own level c_run (the packings differ); 2400 samples over 1.2 m put 200
    samples in a 10 cm window, so a window mean has sd noise / sqrt(200) ~ 0.0035.
    """
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 1.2, n, endpoint=False)
    return [x] * runs, [
        rng.uniform(0.8, 1.2) * (1 + drift(x)) + noise * rng.normal(size=n) for _ in range(runs)
    ]


class TestLevelling:
    def test_stationary_runs_are_level_from_the_start_at_the_nominal_rate(self):
        # No drift: the first candidate's 95 % interval holds 0 in 95 % of runs; over 100
        # seeds the binomial sd is 2.2 %, and 3 sd below nominal is asked.
        starts = [
            levelling(*_runs(s, lambda x: 0 * x), window=0.1, min_span=0.4).level_from
            for s in range(100)
        ]
        assert np.mean(np.isclose(starts, 0.0)) >= 0.95 - 3 * 0.022

    def test_a_relaxing_drift_levels_off_where_it_falls_below_the_noise(self):
        # drift -0.3 exp(-x / 0.1): beyond x the remaining change over the windows is
        # ~0.3 exp(-x / 0.1), against a window-mean sd of 0.0035 / c ~ 0.004.  The level cannot
        # start where the remaining drift is > 10 sd (x < 0.1 ln(0.3 / 0.04) = 0.20 m) and must
        # start by where it is < 1 sd (x = 0.1 ln(0.3 / 0.004) = 0.43 m, one window of slack).
        for seed in range(10):
            lv = levelling(
                *_runs(seed, lambda x: -0.3 * np.exp(-x / 0.1)),
                window=0.1,
                min_span=0.4,
                compare=(0.0, 0.4),
            )
            assert 0.2 <= lv.level_from <= 0.43 + 0.1, lv.level_from
            # analytic ratio: mean of 1 - 0.3 e^(-x/0.1) over [0, 0.4] over the plateau (~1)
            truth = 1 - 0.3 * 0.1 * (1 - np.exp(-4)) / 0.4
            ratio, lo, hi = lv.compared
            assert ratio == pytest.approx(truth, abs=0.01)  # window sd 0.004, 4 windows

    def test_a_steady_drift_never_levels(self):
        # +10 % per 10 cm forever: over any 40 cm span the slope is ~1 /m against a
        # half-width ~0.03 /m, so no candidate holds 0
        lv = levelling(*_runs(1, lambda x: 1.0 * x), window=0.1, min_span=0.4, compare=(0, 0.4))
        assert np.isnan(lv.level_from) and np.isnan(lv.compared[0])
        assert lv.slope == pytest.approx(0.5, rel=0.5)  # d ln(1 + x)/dx over [0.8, 1.2] ~ 0.5

    def test_relative_is_one_on_average_over_the_level(self):
        lv = levelling(*_runs(2, lambda x: 0 * x), window=0.1, min_span=0.4)
        assert lv.relative[:, lv.first_level_window :].mean() == pytest.approx(1.0, abs=1e-12)

    @pytest.mark.parametrize(
        "kwargs, message",
        [
            ({"window": 0.1, "min_span": 2.0}, "less than min_span 200 cm"),
            ({"window": 0.5, "min_span": 0.1}, "min_span must be >= window > 0"),
        ],
    )
    def test_bad_input(self, kwargs, message):
        with pytest.raises(InputError, match=message):
            levelling(*_runs(0, lambda x: 0 * x), **kwargs)

    def test_one_run_is_refused(self):
        x, f = _runs(0, lambda x: 0 * x, runs=1)
        with pytest.raises(InputError, match="levelling needs >= 2 runs"):
            levelling(x, f, window=0.1, min_span=0.4)
