"""The drive rate in the DEM: sampling in displacement, the measured-limit warning, and rate
independence inside the measured quasi-static range (the last test slow: ~1 min on one core).

The packaged demo scene at its own rate f and at f/2, same seed, over the same half revolution
(21 cm) and the same samples per diameter: in displacement units the mean and standard
deviation of the gauge force must agree within 3 combined block-bootstrap standard errors, and
both runs must be inside the measured quasi-static range.  ``dragcell rate-study``
(``docs/rate.md``) is the full measurement, in the paper cell, on six seeds.
"""

import warnings

import numpy as np
import pytest

from analysis.readers import read_series
from dem_cell import timescales
from dem_cell.runner import run_scene
from dem_cell.scene import load_scene
from dem_cell.timescales import quasi_static_factor


def stats(path, scene, rng):
    s = read_series(path)
    x = s.extra["plate_angle"] * scene.tracer.orbit_radius
    force = s.force[x > 2 * scene.disks.diameters[1]]  # drop the start-up transient
    block = max(1, int(2 * scene.disks.diameters[1] / (x[1] - x[0])))  # blocks of two diameters
    nb = force.size // block
    blocks = force[: nb * block].reshape(nb, block)
    boot = blocks[rng.integers(0, nb, size=(400, nb))].reshape(400, -1)
    return (
        force.mean(),
        boot.mean(axis=1).std(),
        force.std(),
        boot.std(axis=1).std(),
        quasi_static_factor(scene),
    )


@pytest.mark.slow
def test_force_statistics_independent_of_rate(tmp_path):
    rng = np.random.default_rng(0)
    out = []
    f = load_scene(None).drive.frequency
    for rate in (f, f / 2):
        scene = load_scene(
            None,
            [f"drive.frequency_hz={rate!r}", "run.revolutions=0.5", "output.snapshot_interval_s=0"],
        )
        assert scene.output.sample_displacement > 0  # the same samples per diameter at both rates
        out.append(stats(run_scene(scene, tmp_path / f"f{rate}.h5"), scene, rng))
    (m1, dm1, s1, ds1, i1), (m2, dm2, s2, ds2, i2) = out
    assert i1 <= 1.0 and i2 <= 1.0
    assert abs(m1 - m2) < 3 * np.hypot(dm1, dm2)
    assert abs(s1 - s2) < 3 * np.hypot(ds1, ds2)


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
