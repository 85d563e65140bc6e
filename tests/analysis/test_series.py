"""The start-up rule every command, sweep and report shares."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.pipeline import summarize
from analysis.series import DEM_TRANSIENT, ForceSeries, startup_cut

V = 0.008  # m/s: 3.5 cm of drive is 4.375 s, midway between two samples


def ramp_then_flat(source: str, speed: float | None = V) -> ForceSeries:
    """F rises linearly from 0 over the first 2 s, then sits at 1 N (+ a small sine)."""
    t = np.arange(1000) * 0.01  # 10 s, 8 cm at V
    force = np.minimum(t / 2.0, 1.0) + 0.01 * np.sin(2 * np.pi * t * 3.0)
    return ForceSeries(t, force, speed, source)


class TestStartupCut:
    def test_dem_runs_drop_the_default_start_up(self):
        cut = startup_cut(ramp_then_flat("dem"))
        # 3.5 cm at 0.8 cm/s is 4.375 s: the samples at 0 .. 4.37 s, 438 of them
        assert cut.default and cut.transient == DEM_TRANSIENT and cut.samples == 438
        assert cut.series.time[0] == pytest.approx(4.38)
        assert "first 3.5 cm of drive dropped (438 samples" in cut.note()
        assert "the default for dem series" in cut.note()

    @pytest.mark.parametrize("source", ["model", "gauge"])
    def test_other_sources_drop_nothing_by_default(self, source):
        cut = startup_cut(ramp_then_flat(source))
        assert cut.samples == 0 and cut.series.time.size == 1000

    def test_a_given_transient_needs_the_speed(self):
        with pytest.raises(InputError, match="needs the drive speed"):
            startup_cut(ramp_then_flat("gauge", speed=None), 0.01)

    def test_summarize_takes_the_rule_and_says_what_it_dropped(self):
        s = summarize(ramp_then_flat("dem"))
        # after the ramp <F> = 1 N: the sine has 3 Hz x 5.6 s = 16.9 periods, mean within
        # 0.01 / (pi 16.9) of zero; with the ramp in, <F> would be ~0.9 N
        assert s.mean == pytest.approx(1.0, abs=1e-3)
        assert (s.transient, s.transient_samples) == (DEM_TRANSIENT, 438)
        assert summarize(ramp_then_flat("dem"), transient=0.0).mean < 0.95
