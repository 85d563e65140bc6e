"""The rows over one value per run, judged with the shared packings as blocks."""

from pathlib import Path

import numpy as np
import pytest

from analysis.series import ForceSeries
from experiments.comparison import blocked
from experiments.comparison.claims import CAUSES
from experiments.comparison.run_points import RunPoint
from experiments.sweeps.layout import Status

DIAMETERS = [0.744, 0.876]  # mean 0.81 cm, the paper's


def point(i: int, seed: int, summary: dict, force=None) -> RunPoint:
    scene = {"run": {"seed": seed}, "disks": {"diameters_cm": DIAMETERS, "fraction_small": 0.5}}
    p = RunPoint(
        "packing",
        f"gamma{0.56 + 0.02 * i:.2f}_r{seed}",
        Status.OK,
        {"scene": scene, "summary": summary},
        Path("/nonexistent"),
        0.0,
    )
    if force is not None:
        p._cache["series"] = ForceSeries(np.arange(force.size) * 0.01, force, 0.01)
    return p


def grid(summary_of, force_of=None, seeds=3, conditions=13):
    rng = np.random.default_rng(0)
    return [
        point(i, s, summary_of(rng, i, s), None if force_of is None else force_of(rng))
        for i in range(conditions)
        for s in range(seeds)
    ]


class TestDxC:
    def test_median_not_mean_of_a_heavy_tail(self):
        # Lognormal dx_c / d with median 1 (sigma 1.2): the mean is exp(0.72) = 2.05 d, just
        # outside the factor-2 band, while the median is one diameter: the row must agree.
        pts = grid(lambda rng, i, s: {"correlation_length": 0.0081 * rng.lognormal(0, 1.2)})
        row = blocked.dx_c_row(pts, CAUSES)
        assert row.verdict == "agree", row
        assert "median" in row.dem and "39 runs" in row.dem and "3 packings" in row.dem

    def test_a_third_of_a_diameter_disagrees(self):
        # The DEM's case: median 0.34 d, spread over runs sigma 0.5; the interval of the
        # median of 39 runs is ~ +-0.06 d wide, far below the band's 0.5 d.
        pts = grid(lambda rng, i, s: {"correlation_length": 0.0081 * 0.34 * rng.lognormal(0, 0.5)})
        row = blocked.dx_c_row(pts, CAUSES)
        assert row.verdict == "disagree" and row.p_value < 0.05
        assert "not tested here" in row.note


def sawtooth(drop: int, rise: int = 10, cycles: int = 300) -> np.ndarray:
    """A force rising over ``rise`` samples, then falling over ``drop``: each release lasts
    exactly ``drop`` sampling intervals (analysis.avalanches: duration (b - a) dt)."""
    tooth = np.r_[np.linspace(1.0, 2.0, rise, endpoint=False), np.linspace(2.0, 1.0, drop + 1)]
    return np.tile(tooth[:-1], cycles)


class TestDurations:
    def test_short_releases_are_not_measurable(self):
        # 2-sample releases (the DEM's median at 0.09 mm): below the 5-sample resolution
        pts = grid(lambda rng, i, s: {}, lambda rng: sawtooth(2))
        row = blocked.event_tail_row(pts, "duration", CAUSES)
        assert row.verdict == "not measured"
        assert row.dem.startswith("not measurable at this sampling: releases last 2 samples")
        assert "0 of 39 runs ≥ 5" in row.dem

    def test_a_few_long_releases_do_not_make_the_rest_resolved(self):
        # two 60-sample releases among 20 lift the mean to 7.8 samples, above the rule; the
        # median (2) is what a typical release spans, and it decides
        short, long_ = sawtooth(2, cycles=18), sawtooth(60, cycles=2)
        pts = grid(lambda rng, i, s: {}, lambda rng: np.r_[short, long_])
        assert blocked.release_samples(pts[0]) == pytest.approx(2.0)
        row = blocked.event_tail_row(pts, "duration", CAUSES)
        assert row.verdict == "not measured"

    def test_resolved_releases_are_judged(self):
        # 8-sample releases pass the rule and the tail is measured
        pts = grid(lambda rng, i, s: {}, lambda rng: sawtooth(8))
        row = blocked.event_tail_row(pts, "duration", CAUSES)
        assert row.verdict != "not measured"

    def test_runs_without_releases_are_not_called_resolved(self):
        # a monotonic series has no release: nothing to judge, never a verdict
        pts = grid(lambda rng, i, s: {}, lambda rng: np.linspace(1.0, 2.0, 500))
        row = blocked.event_tail_row(pts, "duration", CAUSES)
        assert row.verdict == "not measured"


class TestForceTail:
    @pytest.mark.parametrize(
        "draw, verdict",
        [
            # Exponential F: excess CV exactly 1; 39 runs of 4000 independent samples give
            # a centre within ~0.01 of 1, well inside 1 +- 0.12.
            (lambda rng: rng.exponential(1.0, 4000), "agree"),
            # Gaussian F (mean 1, sd 0.3): excess CV sqrt(pi/2 - 1) = 0.756, outside the band.
            (lambda rng: 1 + 0.3 * rng.normal(size=4000), "disagree"),
        ],
    )
    def test_known_tails(self, draw, verdict):
        pts = grid(lambda rng, i, s: {}, draw)
        row = blocked.force_tail_row(pts, CAUSES)
        assert row.verdict == verdict, row
        assert np.isfinite(row.p_value) and row.p_value < 0.05


class TestSpectrum:
    def test_shared_packing_offsets_are_not_replicas(self):
        # Each packing carries an offset (-0.4, 0, +0.4) to the slope, the runs of one packing
        # scatter 0.01 about it: with 3 packings the interval spans the packings' means, so
        # it cannot lie inside -2 +- 0.3.  Counting the 39 runs as replicas would give
        # +-2 * 0.33 / sqrt(39) = +-0.1 and "agree".
        offset = {0: -0.4, 1: 0.4, 2: 0.0}
        pts = grid(lambda rng, i, s: {"psd_exponent": -2 + offset[s] + 0.01 * rng.normal()})
        row = blocked.spectrum_row(pts)
        assert row.verdict == "inconclusive", row
