"""The rate study's parts: sampling in displacement, its observables, the measured-limit warning."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import signal

from analysis.readers import read_series
from dem_cell import timescales
from dem_cell.runner import run_scene
from dem_cell.scene import load_scene
from experiments.studies import rate


@pytest.fixture
def in_displacement(scene_factory):
    """The tiny scene sampled in displacement (0.09 mm, as the packaged default scene), so a
    displacement can be set."""
    return lambda *overrides: scene_factory("output.sample_displacement_mm=0.09", *overrides)


class TestDisplacementSampling:
    def test_samples_per_diameter_equal_at_two_rates(self, in_displacement):
        # 8 steps of plate travel at 0.01 Hz is 4 steps at 0.02 Hz: the same samples per
        # diameter at both rates, exactly (the factors differ by powers of two only)
        slow = in_displacement("drive.frequency_hz=0.01")
        step = slow.speed * slow.solver.dt
        mm = 8 * step * 1e3
        a = in_displacement("drive.frequency_hz=0.01", f"output.sample_displacement_mm={mm!r}")
        b = in_displacement("drive.frequency_hz=0.02", f"output.sample_displacement_mm={mm!r}")
        assert (a.steps(a.output.sample_interval), b.steps(b.output.sample_interval)) == (8, 4)
        d = a.disks.diameters[0]
        assert d / (a.output.sample_interval * a.speed) == d / (b.output.sample_interval * b.speed)

    def test_displacement_axis_of_the_series(self, in_displacement, tmp_path):
        # the k-th sample sits k whole sample periods into the drive: k n v dt, to 1e-12 m
        for f, n in ((0.01, 8), (0.02, 4)):
            mm = 8 * in_displacement("drive.frequency_hz=0.01").speed * 1e-3 * 1e3
            scene = in_displacement(
                f"drive.frequency_hz={f}",
                f"output.sample_displacement_mm={mm!r}",
                "run.displacement_cm=0.2",
                "output.snapshot_interval_s=0",
            )
            s = read_series(run_scene(scene, tmp_path / f"f{f}.h5"))
            x = s.extra["plate_angle"] * scene.tracer.orbit_radius
            k = np.arange(1, x.size + 1)
            assert np.max(np.abs(x - k * n * scene.solver.dt * scene.speed)) < 1e-12
            assert x[-1] >= scene.run.displacement - n * scene.solver.dt * scene.speed

    def test_unreachable_displacement_warns_with_what_is_used(self, in_displacement):
        scene = in_displacement("drive.frequency_hz=0.01")
        step_mm = scene.speed * scene.solver.dt * 1e3
        key = "output.sample_displacement_mm"
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # 2.004 steps: within 1 %, silent
            in_displacement("drive.frequency_hz=0.01", f"{key}={2.004 * step_mm}")
        with pytest.warns(UserWarning, match="sampling every"):  # 2.5 steps -> 2 (20 % off)
            in_displacement("drive.frequency_hz=0.01", f"{key}={2.5 * step_mm}")

    def test_bad_value_is_one_line(self, in_displacement):
        with pytest.raises(Exception, match=r"output.sample_displacement_mm = -1 .*allowed"):
            in_displacement("output.sample_displacement_mm=-1")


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


class TestMeasuredLimit:
    def at(self, factor, *extra):
        # the study's own scene: the paper cell at the plate friction it was measured with
        return load_scene(
            "scenes/paper.toml",
            [
                f"drive.frequency_hz={factor * timescales.MEASURED_FREQUENCY!r}",
                "friction.substrate=0.3",
                *extra,
            ],
        )

    def test_silent_just_inside_warns_just_outside(self):
        assert timescales.quasi_static_warning(self.at(1 - 1e-9)) is None
        text = timescales.quasi_static_warning(self.at(1.5))
        assert "lower it by about 1.5x" in text and "\n" not in text

    def test_a_smaller_tracer_is_held_to_the_measured_substrate_number(self):
        # I_b ~ v / a: at the measured rate a 0.744 cm tracer is 1.25 / 0.744 = 1.68x beyond
        scene = self.at(1.0, "tracer.diameter_cm=0.744")
        assert timescales.quasi_static_factor(scene) == pytest.approx(1.25 / 0.744, rel=1e-9)

    def test_a_run_beyond_the_range_warns_before_it_starts(self, scene_factory, tmp_path):
        # the tiny cell at 0.2 Hz drives 56 mm/s at its tracer, beyond the measured limit
        scene = scene_factory(
            "drive.frequency_hz=0.2",
            "solver.dt_s=2.5e-4",
            "output.sample_interval_s=0.002",
            "output.snapshot_interval_s=0",
            "run.displacement_cm=0.3",
        )
        with pytest.warns(UserWarning, match="beyond the measured quasi-static range"):
            run_scene(scene, tmp_path / "fast.h5")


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


def test_time_and_displacement_sampling_together_is_one_line(tmp_path):
    path = tmp_path / "both.toml"
    path.write_text("[output]\nsample_interval_s = 0.02\nsample_displacement_mm = 0.09\n")
    with pytest.raises(Exception, match="both set; keep one"):
        load_scene(path)


def test_the_last_sampling_override_decides(tmp_path):
    path = tmp_path / "drive.toml"
    path.write_text("[output]\nsample_displacement_mm = 0.09\n")
    timed = load_scene(path, ["output.sample_interval_s=0.01"])
    assert (timed.output.sample_displacement, timed.output.sample_interval) == (0.0, 0.01)
    back = load_scene(path, ["output.sample_interval_s=0.01", "output.sample_displacement_mm=0.09"])
    assert back.output.sample_displacement == pytest.approx(9e-5)
