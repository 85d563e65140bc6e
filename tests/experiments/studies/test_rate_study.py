"""The rate study: observables, verdicts, trends and range, its design as a sweep, its command."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from analysis.errors import InputError
from experiments.studies import rate


class TestObservables:
    dx, d = 9e-5, 8.1e-3

    def test_correlation_length_of_an_ou_series(self):
        # OU in displacement with correlation length L = 2 mm (the DEM's dx_c): ~4500 lengths
        # of series give dx_c to ~3 %; 15 % is 5 standard errors
        rng = np.random.default_rng(1)
        n, length = 100_000, 2e-3
        phi = math.exp(-self.dx / length)
        f = signal.lfilter([1.0], [1.0, -phi], rng.normal(0.0, math.sqrt(1 - phi**2), n))
        obs = rate.observables(0.1 + 0.01 * f, self.dx, self.d)
        assert obs["dx_c"] == pytest.approx(length, rel=0.15)
        # a Lorentzian with its corner at 1/(2 pi L) = 0.64 cycles/d has local slopes -1.42
        # (1 cycle/d) .. -1.97 (4 cycles/d) on the band; the log-binned fit sits between
        assert -2.0 < obs["psd_exponent"] < -1.4

    def test_tail_and_avalanches_of_independent_exponential_forces(self):
        # F/<F> ~ Exp(1): mean excess over 1 is 1 and its CV is 1 (memoryless); an iid
        # sequence has a descent with probability 1/2 and a peak with probability 1/3, so a
        # release lasts 1.5 steps on average.  n = 2e5: standard errors ~0.3 %, 0.5 %, 0.4 %;
        # tolerances are 5 of them
        f = np.random.default_rng(2).exponential(0.05, 200_000)
        obs = rate.observables(f, self.dx, self.d)
        assert obs["tail_decay"] == pytest.approx(1.0, rel=0.02)
        assert obs["tail_cv"] == pytest.approx(1.0, rel=0.03)
        assert obs["avalanche_length"] == pytest.approx(1.5 * self.dx, rel=0.02)
        # white noise: flat spectrum
        assert abs(obs["psd_exponent"]) < 0.2


class TestVerdict:
    @staticmethod
    def row(mhz, ok=True, clear=True, check=False):
        return {
            "label": rate.label(mhz * 1e-3) + (rate.CHECK if check else ""),
            "frequency_hz": mhz * 1e-3,
            "within_noise": ok,
            "gauge_clear": clear,
        }

    def test_fastest_rate_needs_every_slower_one_within(self):
        rows = [
            self.row(1),
            self.row(2.5),
            self.row(5, ok=False),
            self.row(10),
            self.row(1, ok=False, check=True),
        ]
        assert rate.fastest_within(rows)["label"] == "f2.5mHz"

    def test_a_band_past_the_gauge_ends_the_range(self):
        rows = [self.row(1), self.row(2.5), self.row(5, clear=False)]
        assert rate.fastest_within(rows)["label"] == "f2.5mHz"

    def test_families_share_one_gauge_but_the_check(self):
        fams = rate.families((4e-2, 1e-3), ("gauge.moving_mass_g=4",))
        assert list(fams) == ["f1mHz", "f40mHz", "f1mHz_reference_gauge"]
        assert fams["f1mHz_reference_gauge"] == [
            "drive.frequency_hz=0.001",
            "gauge.moving_mass_g=40",
        ]

    def test_the_check_can_stay_at_a_finished_study_s_rate(self):
        fams = rate.families((5e-4, 2.5e-3, 1e-2), ("gauge.moving_mass_g=4",), check=2.5e-3)
        assert rate.check_label(fams) == "f2.5mHz_reference_gauge"
        assert fams["f2.5mHz_reference_gauge"][0] == "drive.frequency_hz=0.0025"
        with pytest.raises(InputError, match="--check-rate 0.005: must be one of --rates"):
            rate.families((5e-4, 2.5e-3), check=5e-3)


def test_a_slower_rate_added_to_a_finished_study_reuses_its_points():
    # the finished study's every point (ids and fingerprints: what a rerun skips on) is in
    # the extended one, whose only new points are the slower rate's own runs
    before = rate.sweep("scenes/tiny.toml", rates=(0.02, 0.01), seeds=3, displacement_cm=0.6)
    after = rate.sweep(
        "scenes/tiny.toml", rates=(0.005, 0.02, 0.01), seeds=3, displacement_cm=0.6, check=0.01
    )
    old = {p.id: p.fingerprint for p in before.points}
    new = {p.id: p.fingerprint for p in after.points}
    assert all(new.get(k) == v for k, v in old.items())
    assert sorted(set(new) - set(old)) == [f"f5mHz_seed{k}" for k in (1, 2, 3)]


def test_cli_bad_arguments_are_one_line(tmp_path, capsys):
    from dragcell.cli import main

    for args in (["--seeds", "2"], ["--rates", "0.001"], ["--transient-cm", "20"]):
        assert main(["rate-study", "scenes/paper.toml", "--out", str(tmp_path / "o"), *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith("dragcell: error: --") and err.count("\n") == 1, err
        assert not (tmp_path / "o").exists()


class TestTrends:
    @staticmethod
    def runs(slope, noise, seeds=6, seed=0):
        # obs(f, s) = 1 + slope f + seed offset + independent noise: what the DEM gives when
        # runs of one packing decorrelate after a few cm
        rng = np.random.default_rng(seed)
        rates = {rate.label(f): f for f in rate.RATES}
        offset = rng.normal(0.0, noise, seeds)
        out = {
            lab: {
                s + 1: {
                    "obs": {
                        k: 1.0 + slope * f + offset[s] + rng.normal(0.0, noise)
                        for k in rate.STATISTICAL
                    }
                }
                for s in range(seeds)
            }
            for lab, f in rates.items()
        }
        return out, rates

    def test_a_known_slope_is_recovered_within_its_error(self):
        hits = 0
        for seed in range(40):
            runs, rates = self.runs(slope=20.0, noise=0.1, seed=seed)
            t = rate.trends(runs, rates, "f1mHz")["mean"]
            hits += abs(t["slope"] - 20.0) < 2 * t["slope_se"]
        # a 2-se interval covers the truth ~95 % of the time (the seed bootstrap of 6 seeds
        # runs a little narrow): at least 30 of 40 leaves room for that and for chance
        assert hits >= 30

    def test_the_limit_is_where_the_bound_meets_the_noise(self):
        runs, rates = self.runs(slope=20.0, noise=0.1)
        t = rate.trends(runs, rates, "f1mHz")["std"]
        bound = abs(t["slope"]) + 2 * t["slope_se"]
        assert (t["limit_hz"] - 1e-3) * bound == pytest.approx(t["noise"], rel=1e-12)
        # one run's noise is the seed offset and the run's own scatter, sqrt(2) 0.1 = 0.14: the
        # limit is below 1 mHz + 0.14 / 20 Hz = 8 mHz, by the 2-se margin of the slope
        assert 2e-3 < t["limit_hz"] < 8.1e-3

    def test_the_range_ends_before_an_effect_that_sets_in_late(self):
        # flat up to 20 mHz, then a jump of 5 noise units at 40 mHz: one trend over all rates
        # would condemn 10 and 20 mHz too; the range fitted up to each f* does not.  Under
        # no effect the Bonferroni-corrected rule breaks the range in ~5 of 40 seeds (the
        # docstring's 5 % per rate, over four rates): 32 of 40 leaves room for chance
        unbroken = 0
        for seed in range(40):
            runs, rates = self.runs(slope=0.0, noise=0.1, seeds=6, seed=seed)
            jump = 5 * math.sqrt(2) * 0.1
            for rec in runs["f40mHz"].values():
                rec["obs"] = {k: v + jump for k, v in rec["obs"].items()}
            rows = rate.quasi_static_range(runs, rates, "f1mHz")
            within = {round(1e3 * r["frequency_hz"], 1): r["within"] for r in rows}
            assert within[40.0] is False
            unbroken += all(within[f] for f in (2.5, 5.0, 10.0, 20.0))
        assert unbroken >= 32


@pytest.fixture(scope="module")
def sweep():
    """The rate study's sweep in the tiny cell at two rates (nothing is run)."""
    return rate.sweep("scenes/tiny.toml", rates=(0.02, 0.01), seeds=3, displacement_cm=0.6)


class TestSweep:
    """The study's design as the sweep engine runs it."""

    def test_every_family_on_the_same_seeds_slowest_first_and_the_check_last(self, sweep):
        labels = ["f10mHz", "f20mHz", "f10mHz_reference_gauge"]
        ids = [f"{lab}_seed{k}" for lab in labels for k in (1, 2, 3)]
        assert [p.id for p in sweep.points] == ids
        assert dict(sweep.axes)["setting"] == ("f10mHz", "f20mHz", "f10mHz_reference_gauge")

    def test_each_point_is_its_rate_and_gauge_on_its_seed(self, sweep):
        scenes = {p.id: p.scene for p in sweep.points}
        fast = scenes["f20mHz_seed2"]
        assert (fast.drive.frequency, fast.run.seed) == (0.02, 2)
        # the study's gauge (4 g moving mass) at every rate; the check has the reference 40 g
        assert fast.table["gauge"]["moving_mass_g"] == 4
        assert scenes["f10mHz_reference_gauge_seed1"].table["gauge"]["moving_mass_g"] == 40
        for s in scenes.values():
            # a snapshot per cm of drive, to the nearest whole step
            step = s.solver.dt * s.speed
            assert abs(s.output.snapshot_interval * s.speed - 0.01) <= step
            assert s.table["output"]["sample_displacement_mm"] == rate.SAMPLE_MM
