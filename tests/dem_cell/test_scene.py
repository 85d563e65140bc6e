import math
import re
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from dem_cell.scene import SceneError, load_scene
from dem_cell.sections import MAX_PACKING_FRACTION, SCHEMA

SCENES = Path(__file__).parents[2] / "scenes"


def write(tmp_path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


class TestLoadScene:
    def test_paper_scene_is_the_apparatus(self):
        s = load_scene(SCENES / "paper.toml")
        assert (s.cell.inner_radius, s.cell.outer_radius) == (0.105, 0.254)
        assert s.disks.diameters == (0.00744, 0.00876)
        # N = gamma * annulus area / mean disk area, pi(R2^2-R1^2)*0.754 / 0.5187 cm^2 = 2443
        assert s.disks.count == 2443
        # the fastest rate within the noise of one run (docs/rate.md), sampled in displacement
        assert s.speed == pytest.approx(2 * math.pi * 0.01 * 0.1795)
        assert s.output.sample_interval * s.speed == pytest.approx(8 * 1e-3 * s.speed)

    @pytest.mark.parametrize("name", ["paper.toml", "small.toml", "demo.toml"])
    def test_shipped_scenes_load(self, name):
        assert load_scene(SCENES / name).disks.count > 0

    def test_default_scene_is_packaged(self):
        assert load_scene().tracer.orbit_radius == pytest.approx(0.0675)

    def test_override_parses_toml_values(self):
        s = load_scene(None, ["tracer.diameter_cm=1.61", "disks.diameters_cm=[0.7, 0.9]"])
        assert s.tracer.diameter == pytest.approx(0.0161)
        assert s.disks.diameters == pytest.approx((0.007, 0.009))

    def test_unknown_key_suggests(self, tmp_path):
        path = write(tmp_path, "[disks]\npacking_frac = 0.7\n")
        text = f"{path}: unknown key 'disks.packing_frac' (did you mean 'disks.packing_fraction'?)"
        with pytest.raises(SceneError, match=re.escape(text)):
            load_scene(path)

    def test_unknown_section_suggests(self, tmp_path):
        with pytest.raises(SceneError, match=r"unknown section \[tracr\].*did you mean 'tracer'"):
            load_scene(write(tmp_path, "[tracr]\ndiameter_cm = 1\n"))

    def test_gamma_out_of_range_names_file_field_value_range(self, tmp_path):
        path = write(tmp_path, "[disks]\npacking_fraction = 0.9\n")
        with pytest.raises(
            SceneError,
            match=re.escape(
                f"{path}: disks.packing_fraction = 0.9 is out of range (allowed (0, "
                f"{MAX_PACKING_FRACTION:g}]"
            ),
        ):
            load_scene(path)

    def test_tracer_wider_than_gap(self, tmp_path):
        path = write(tmp_path, "[tracer]\ndiameter_cm = 16\n")
        with pytest.raises(
            SceneError,
            match=re.escape(
                f"{path}: tracer.diameter_cm = 16 is wider than the annulus gap (14.9 cm)"
            ),
        ):
            load_scene(path)

    @pytest.mark.parametrize(
        "text, field",
        [
            ("[gauge]\nstiffness_N_per_m = nan\n", "gauge.stiffness_N_per_m = nan must be finite"),
            ("[disks]\nthickness_cm = -1\n", "disks.thickness_cm = -1 is out of range"),
            ("[solver]\niterations = 2.5\n", "solver.iterations = 2.5 must be an integer"),
            ("[drive]\nfrequency_hz = 'fast'\n", "drive.frequency_hz = 'fast' must be a number"),
            ("[run]\nseed = true\n", "run.seed = True must be an integer"),
            ("[disks]\ndiameters_cm = [0.9, 0.7]\n", "must list the small diameter first"),
            ("[cell]\ninner_radius_cm = 30\n", "must be smaller than cell.outer_radius_cm"),
            ("[solver]\ndt_s = 0.05\n", "too large for the gauge"),
            ("[pin]\nangle_deg = 2\n", "within a disk diameter of the tracer"),
            ("disks = 3\n", "[disks] must be a table"),
            ("[disks\n", "not valid TOML"),
        ],
    )
    def test_bad_values_are_one_line_errors(self, tmp_path, text, field):
        with pytest.raises(SceneError) as info:
            load_scene(write(tmp_path, text))
        message = str(info.value)
        assert field in message and "\n" not in message and str(tmp_path) in message

    def test_missing_file(self, tmp_path):
        with pytest.raises(SceneError, match="no such scene file"):
            load_scene(tmp_path / "nope.toml")

    def test_bad_override_form(self):
        with pytest.raises(SceneError, match="section.key=value"):
            load_scene(None, ["frequency=3"])

    def test_fuzzed_scenes_fail_cleanly(self, tmp_path):
        """Random mutations (wrong types, NaN, negatives, huge, unknown keys) either load or raise
        a one-line SceneError -- never another exception (seeded stand-in for hypothesis)."""
        rng = np.random.default_rng(0)
        junk = [float("nan"), float("inf"), -1.0, 0.0, 1e9, "x", True, [1, 2], 3, 0.5, -7]
        keys = [(sec, key) for sec, keys in SCHEMA.items() for key in keys]
        for _ in range(300):
            lines, picked = {}, rng.choice(len(keys), size=rng.integers(1, 4), replace=False)
            for i in picked:
                sec, key = keys[i]
                value = junk[rng.integers(len(junk))]
                if rng.random() < 0.1:
                    key = key + "x"
                lines.setdefault(sec, {})[key] = value
            text = tomli_w.dumps(lines)
            path = write(tmp_path, text)
            try:
                load_scene(path)
            except SceneError as exc:
                assert "\n" not in str(exc) and str(path) in str(exc), text


class TestSizeAndPassageGuards:
    """Scenes that validation used to pass and that then ran for ever or failed elsewhere."""

    def test_absurd_step_count_is_refused_with_the_estimate(self, scene_factory):
        # 0.6 cm at 2 pi 0.01 Hz 4.5 cm = 2.83 mm/s is 2.12 s: 2.12e12 steps at 1e-12 s
        with pytest.raises(SceneError, match=r"solver.dt_s = 1e-12 gives 2.12e\+12 steps"):
            scene_factory("solver.dt_s=1e-12", "gauge.stiffness_N_per_m=100")

    def test_absurd_sample_count_is_refused(self, scene_factory):
        with pytest.raises(SceneError, match=r"gives 1e\+09 samples \(more than 1e\+08\)"):
            scene_factory(
                "run.displacement_cm=0",
                "run.revolutions=1e5",
                "output.sample_interval_s=0.01",
                "output.checkpoint_interval_s=1",
            )

    def test_a_sample_interval_longer_than_the_run_is_refused(self, scene_factory):
        with pytest.raises(
            SceneError,
            match=r"output.sample_interval_s = 100 gives 0.0212 "
            r"samples over the 2.12 s run.*<= 0.133",
        ):
            scene_factory("output.sample_interval_s=100")

    def test_a_tracer_that_blocks_the_gap_is_refused_before_preparing(self, scene_factory):
        from dem_cell.loop import initial_state

        with pytest.raises(
            SceneError,
            match=r"tracer.diameter_cm = 2.5 at tracer.radius_cm = "
            r"4.5 leaves free widths of 0.25 and 0.25 cm",
        ):
            initial_state(scene_factory("tracer.diameter_cm=2.5", "pin.count=0"))

    def test_a_pin_that_blocks_the_gap_is_refused_before_preparing(self, scene_factory):
        from dem_cell.loop import initial_state

        with pytest.raises(
            SceneError,
            match=r"pin.diameter_cm = 2.5 at pin.radius_cm = 4.5 "
            r"leaves free widths",
        ):
            initial_state(scene_factory("pin.diameter_cm=2.5"))
