"""The gauge-stiffness section on synthetic gauge sweeps whose k_eff law is built in.

The run files written below (real HDF5 run files, read back through ``RunPoint``) hold force
series made of up-and-down ramps: every sample of a build-up rises by K v dt (1 + 0.2 e), e
standard normal, and the release after it falls back to the same force over as many samples,
so the series is stationary and every event's rate is K v times a noise factor whose law does
not depend on K.  The peak rate over v is then K times the same factor at every stiffness, so
the true exponent of k_eff against k is that of the built-in K(k): 1 for K = 0.1 k and 0 for
K = 80 N/m.  Each run also draws a 10 % lognormal scatter of K (seeded by replica and
stiffness, so replicas are independent), which is what gives the fit of q a finite interval.
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

import experiments.results.gauge as rg
from analysis.runfile import write_series
from analysis.series import ForceSeries
from dem_cell.scene import load_scene
from experiments.comparison.run_points import RunPoint
from experiments.sweeps.grid import override

#: The four stiffnesses of the real scan [N/m] with the masses in step [g] (resonance fixed).
GAUGES = ((1000.0, 4.0), (2000.0, 8.0), (4000.0, 16.0), (8000.0, 32.0))
#: The same stiffnesses at one moving mass: what separates stiffness from mass.
FIXED_MASS = tuple((k, 4.0) for k, _ in GAUGES)
#: Event lengths drawn uniformly from [lo, hi) samples: resolved (mean 7) or not (mean 3).
RESOLVED, SHORT = (5, 10), (1, 6)
SAMPLES, DT, SPEED = 4000, 0.01, 2.83e-3  # [-], [s], [m/s] (a small cell at 10 mHz)


def _table(keys: dict) -> dict:
    """A stored scene table as a gauge-sweep record holds it: the paper scene with ``keys``."""
    return load_scene("paper", [override(k, v) for k, v in keys.items()]).table


def _ramps(seed: int, stiffness: float, k_true: float, lengths=RESOLVED) -> ForceSeries:
    rng = np.random.default_rng([seed, int(stiffness)])
    k_run = k_true * math.exp(0.1 * rng.normal())
    step = k_run * SPEED * DT
    inc = []
    while len(inc) < SAMPLES:
        length = int(rng.integers(*lengths))
        up = step * np.clip(1 + 0.2 * rng.normal(size=length), 0.2, None)
        down = np.clip(1 + 0.2 * rng.normal(size=length), 0.2, None)
        inc += [*up, *(-down * up.sum() / down.sum())]  # back to the base every cycle
    force = 0.05 + np.concatenate([[0.0], np.cumsum(inc[: SAMPLES - 1])])
    return ForceSeries(np.arange(SAMPLES) * DT, force, SPEED, "synthetic", {"k_run": k_run})


def gauge_points(
    root, k_of, gauges=FIXED_MASS, replicas=2, lengths=RESOLVED, sweep="gauge"
) -> list[RunPoint]:
    """Finished gauge-sweep points with run files on disk, as load_points returns them.

    ``k_of(k)`` is the built-in K [N/m] at gauge stiffness k [N/m]; replica r is seed r.
    By default the stiffness is scanned at one moving mass and the events are resolved.
    """
    points = []
    for k, mass in gauges:
        for r in range(replicas):
            pid = f"stiffness_N_per_m{k:g}_moving_mass_g{mass:g}_r{r}"
            path = write_series(root / f"{pid}.h5", _ramps(r, k, k_of(k), lengths))
            scene = _table(
                {
                    "gauge.stiffness_N_per_m": k,
                    "gauge.moving_mass_g": mass,
                    "gauge.damping_ratio": 0.5,
                    "disks.packing_fraction": 0.754,
                    "tracer.diameter_cm": 1.25,
                    "friction.substrate": 0.39,
                    "drive.frequency_hz": 0.01,
                    "run.seed": r,
                    # 0.1 ms: what the stiff gauges at 4 g need (8000 N/m: 202 Hz, dt <= 0.16 ms)
                    "solver.dt_s": 1e-4,
                }
            )
            points.append(RunPoint(sweep, pid, "ok", {"scene": scene, "replica": r}, path, 0.0))
    return points


@pytest.fixture(scope="module")
def following_points(tmp_path_factory):
    """K = 0.1 k: k_eff follows the gauge; <F> grows with k (the ramps are taller)."""
    # 3 packings: the verdict's interval is on packings - 1 dof (t = 4.30 with 3; 12.7 with 2)
    return gauge_points(tmp_path_factory.mktemp("following"), lambda k: 0.1 * k, replicas=3)


@pytest.fixture(scope="module")
def fixed_points(tmp_path_factory):
    """K = 80 N/m at every k: k_eff independent of the gauge, and <F> too."""
    return gauge_points(tmp_path_factory.mktemp("fixed"), lambda k: 80.0, replicas=3)


class TestKEffOf:
    def test_each_run_gives_its_built_in_stiffness(self, following_points):
        # the rate noise (1 + 0.2 e, averaged over 1..5 samples) has its ln-mode within a few
        # per cent of 1 and the half-sample mode of ~650 events scatters by ~3 %: 10 % is > 3
        # of those combined
        for p in following_points:
            run = rg.measure(p)
            truth = p.series().parameters["k_run"]
            for kind in rg.KINDS:
                assert run.k_eff[kind] == pytest.approx(truth, rel=0.10), (p.id, kind)

    def test_release_duration_in_samples(self, following_points):
        # every release lasts as many samples as the build-up before it, 5..9 uniformly: the
        # median is 7 (P(sample median != 7) over ~285 events is ~1e-4 per run); 0.3 allows
        # the half-sample of an even count
        for p in following_points:
            assert rg.measure(p).release_samples == pytest.approx(7.0, abs=0.3)

    def test_no_event_gives_nan(self):
        assert math.isnan(rg.k_eff_of(np.linspace(1.0, 0.0, 20), 0.1, 1.0, "buildup"))


class TestSection:
    def test_k_eff_proportional_to_k_gives_q_near_1_and_disagree(self, following_points):
        sec = rg.section(following_points)
        for row, kind in zip(sec.rows, rg.KINDS, strict=True):
            # truth q = 1 exactly; the interval is a 95 % one (fixed seed: deterministic)
            assert "follows the gauge stiffness" in row.dem, kind
            assert row.verdict == "disagree"
        runs = [rg.measure(p) for p in following_points]
        levels = sorted({r.stiffness for r in runs})
        means = [np.mean([r.k_eff["release"] for r in runs if r.stiffness == k]) for k in levels]
        fit = rg.stiffness_exponent(levels, means)
        lo, hi = fit.exponent_ci
        assert lo <= 1 <= hi and lo > 0
        # <F> grows with the ramp height ~ K ~ k: the section must not call that noise
        assert "<F>: d/d ln k" in sec.body and "**beyond noise**" in sec.body.split("<F>:")[1]
        assert [stem for stem, _ in sec.figures] == ["keff_gauge"]

    def test_k_eff_independent_of_k_gives_q_near_0_and_agree(self, fixed_points):
        sec = rg.section(fixed_points)
        for row in sec.rows:
            assert "independent of the gauge stiffness" in row.dem
            assert row.verdict == "agree"
        # <F> does not depend on k by construction: its slope must be within noise
        assert sec.body.split("<F>:")[1].split("\n")[0].count("within noise") == 1

    def test_release_durations_set_by_the_medium_read_so(self, fixed_points):
        # the ramps' lengths are drawn from one law at every k (5-10 samples): the duration's
        # exponent in k is 0 by construction, far from the gauge period's -0.5
        body = rg.section(fixed_points).body
        assert "median release duration ∝ k^" in body and "the medium sets them" in body

    def test_k_eff_partly_following_k_disagrees_with_the_papers_q_0(self, tmp_path):
        # K = 3 k^0.5: the truth q = 0.5 excludes both 0 (the paper's reading) and 1; with
        # 3 packings x 4 stiffnesses and the 10 % run scatter each packing's slope scatters by
        # ~0.1 / sqrt(sum (ln k - mean)^2 = 2.4) = 0.065, their mean by 0.037, and t(2) = 4.30
        # makes the interval ~+-0.16 wide, so
        # the verdict must be disagree (null q = 0 rejected) with "in part", and the series
        # prediction q = k_eff/k (~0.03-0.1 here) must be excluded
        pts = gauge_points(tmp_path, lambda k: 3.0 * k**0.5, replicas=3)
        row = rg.section(pts).rows[0]
        assert row.verdict == "disagree" and "in part" in row.dem, row.dem
        assert row.null == "q = 0" and row.p_value < 0.05
        assert "which the interval excludes" in row.note

    def test_mass_in_step_and_short_releases_are_not_judged(self, tmp_path):
        # The shipped scan's design: moving mass in step with k and releases of 1..5 samples.
        # K = 80 N/m at every k, so the truth is "independent"; the row must still refuse a
        # verdict, since such a scan could not have told stiffness from mass or sampling.
        sec = rg.section(gauge_points(tmp_path, lambda k: 80.0, gauges=GAUGES, lengths=SHORT))
        for row in sec.rows:
            assert row.verdict == "inconclusive", row
            assert row.dem.startswith("confounded: ")
            assert "the moving mass changed with the stiffness (4–32 g)" in row.note
            assert "samples (< 5)" in row.note and "gauge_stiffness.toml" in row.note
        assert "**Not judged**" in sec.body

    def test_blocked_exponent_removes_the_packing_offsets(self):
        # Two packings offset by a factor e in k_eff, both exactly k^0.5: each packing's
        # slope is 0.5, so their mean is 0.5 with zero scatter, whatever the offsets.
        runs = [
            rg.GaugeRun("p", r, k, {"release": c * k**0.5, "buildup": c * k**0.5}, 1, 1, 1, 7)
            for r, c in ((0, 1.0), (1, math.e))
            for k in (1e3, 2e3, 4e3)
        ]
        s = rg.blocked_exponent(runs, "release")
        assert s.slope == pytest.approx(0.5, rel=1e-12) and s.err == pytest.approx(0, abs=1e-9)

    def test_ratio_column_is_k_eff_over_k(self, following_points):
        # K = 0.1 k: the k_eff/k column must read 0.1 within the 10 % run scatter
        sec = rg.section(following_points)
        table = [line for line in sec.body.splitlines() if line.startswith("| 1000 |")]
        ratio = float(table[0].split("|")[5].split("±")[0])
        assert ratio == pytest.approx(0.1, rel=0.15)

    def test_one_stiffness_is_not_measured(self, tmp_path):
        points = gauge_points(tmp_path, lambda k: 80.0, gauges=((2000.0, 8.0),))
        points.append(RunPoint("gauge", "k4000_r0", "pending", {"scene": {}}, tmp_path, 0.0))
        sec = rg.section(points)
        assert sec.figures == ()
        assert [r.verdict for r in sec.rows] == ["not measured", "not measured"]
        state = "(gauge: 2 of 3 points finished; gauge_stiffness: not run)"
        assert f"finished: 2000 N/m {state}" in sec.rows[0].note

    def test_no_gauge_point_is_not_measured(self):
        other = RunPoint("packing", "x_r0", "ok", {"scene": {}}, None, 0.0)
        pending = RunPoint("gauge", "k1000_r0", "pending", {"scene": {}}, None, 0.0)
        for pts in ([], [other], [pending]):
            sec = rg.section(pts)
            assert {r.verdict for r in sec.rows} == {"not measured"}
        assert "0 of 1 points finished" in rg.section([pending]).body


class TestSampling:
    def test_resolved_ramps_give_the_same_k_eff_at_4x_coarser_sampling(self, tmp_path):
        # Limit case: ramps 20-40 samples long are straight lines at any sampling, so a
        # release's size / duration is its slope whatever the sampling; only the corners move,
        # by at most one coarse interval in L/m >= 5 of them, and the half-sample mode over
        # ~100 releases per run takes the bulk, not the corners: 10 % is that corner bound
        # halved, and the interval (3 packings, each at 4 stiffnesses) must hold 1.
        runs = [
            rg.measure(p)
            for p in gauge_points(tmp_path, lambda k: 80.0, replicas=3, lengths=(20, 40))
        ]
        s = rg.sampling_ratio(runs, 4)
        assert (s.runs, s.packings) == (12, 3) and s.ratio == pytest.approx(1.0, abs=0.1)
        assert np.isfinite(s.interval[0]) and not s.moves, s

    def test_unresolved_releases_lose_rate_when_read_coarser(self, tmp_path):
        # Planted effect: up and down ramps of 1-2 samples; read every 4th sample a release
        # spans >= one 4-sample interval but falls at most one cycle's excursion, <= 2 K v dt
        # (1 + 0.2 e), so its rate is <= ~K v / 2: the ratio must be well below 1 and the
        # interval must exclude it.
        runs = [rg.measure(p) for p in gauge_points(tmp_path, lambda k: 80.0, lengths=(1, 3))]
        s = rg.sampling_ratio(runs, 4)
        assert s.ratio < 0.75 and s.moves, s
        assert (
            "**the sampling sets part of it**"
            in rg.section(gauge_points(tmp_path / "s", lambda k: 80.0, lengths=(1, 3))).body
        )

    def test_the_separated_scan_is_judged_and_the_shipped_one_is_superseded(self, tmp_path):
        # The shipped scan (mass in step, short releases) beside a separated one whose K is
        # independent of k: the rows must be the separated scan's (agree), not "not judged".
        old = gauge_points(tmp_path / "old", lambda k: 80.0, gauges=GAUGES, lengths=SHORT)
        new = gauge_points(tmp_path / "new", lambda k: 80.0, sweep="gauge_stiffness")
        sec = rg.section(old + new)
        assert {r.verdict for r in sec.rows} == {"agree"}, [r.dem for r in sec.rows]
        assert "`scenes/sweeps/gauge_stiffness.toml`" in sec.body
        assert "superseded by this one and not judged: confounded" in sec.body


class TestFollows:
    @pytest.mark.parametrize(
        "ci, kind",
        [
            ((0.9, 1.2), "gauge"),
            ((-0.1, 0.2), "medium"),
            ((-0.5, 1.5), "open"),
            ((0.3, 0.6), "open"),
            ((1.1, 1.5), "open"),
        ],
    )
    def test_classes(self, ci, kind):
        assert rg.follows(ci) == kind


def test_docstring_examples():
    result = doctest.testmod(rg, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
