"""A statistic resting on too few correlation times or events says so, with how much longer."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from analysis.pipeline import summarize
from analysis.runlength import MIN_CORRELATION_TIMES, MIN_EVENTS, check_length, length_notes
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
