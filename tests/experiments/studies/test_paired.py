"""Paired seed families on the sweep engine: the generated sweep, resume, and the read-back.

One synthetic study (``study_points.synthetic``: a level per packing, an effect planted by
``solver.iterations = 7``, one point failing the first time) is run three times into one
directory: interrupted by the failure, resumed, and rerun when finished.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.readers import read_series
from dem_cell.scene import SceneError
from experiments.comparison.run_points import load_points
from experiments.studies import accuracy, paired
from experiments.sweeps.execution import run_sweep
from experiments.sweeps.file import load_sweep
from experiments.sweeps.layout import read_summary

TINY = Path(__file__).resolve().parents[3] / "scenes" / "tiny.toml"
SEEDS = range(1, 7)
TABLE = {
    "reference": [],
    "default": ["solver.slop_fraction=1e-3"],  # changes the noise, not the level: no effect
    "planted": ["solver.iterations=7"],  # doubles the force (study_points.PLANTED)
}


def calls(root: Path) -> list[str]:
    log = root / "calls.log"
    return log.read_text().splitlines() if log.exists() else []


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("study")
    shutil.copyfile(TINY, root / "tiny.toml")  # the point function logs beside its base scene
    sweep = paired.study_sweep(
        "synthetic",
        root / "tiny.toml",
        paired.settings(TABLE, SEEDS),
        description="synthetic study",
        point="study_points:synthetic",
    )
    out = root / "out"
    got = {"root": root, "out": out, "sweep": sweep}
    got["first"] = run_sweep(sweep, out, workers=1)
    got["calls_first"] = calls(root)
    got["families_first"] = paired.read_families(out, 0.0, accuracy.observe)
    got["rows_first"] = {r["label"] for r in accuracy.analyse(out, transient_cm=0.0)}
    got["md_first"] = (out / f"{accuracy.DEMO.name}.md").read_text()
    got["second"] = run_sweep(sweep, out, workers=1)
    got["calls_second"] = calls(root)
    got["rows"] = {r["label"]: r for r in accuracy.analyse(out, transient_cm=0.0)}
    got["third"] = run_sweep(sweep, out, workers=1)
    got["calls_third"] = calls(root)
    return got


class TestStudySweep:
    def test_points_are_every_setting_on_the_same_seeds(self, study):
        ids = [p.id for p in study["sweep"].points]
        assert ids == [f"{lab}_seed{k}" for lab in TABLE for k in SEEDS]
        for lab in TABLE:
            assert [p.seed for p in study["sweep"].points if p.id.startswith(lab)] == list(SEEDS)

    def test_fingerprints_are_those_of_the_same_points_in_a_sweep_file(self, study, tmp_path):
        # independent path: the sweep file parser and its grid, for the planted setting
        shutil.copyfile(TINY, tmp_path / "tiny.toml")
        (tmp_path / "s.toml").write_text(
            'base = "tiny.toml"\npoint = "study_points:synthetic"\n'
            '[set]\n"solver.iterations" = 7\n[axes]\n"run.seed" = [1, 2]\n'
        )
        files = [p.fingerprint for p in load_sweep(tmp_path / "s.toml").points]
        ours = {p.id: p.fingerprint for p in study["sweep"].points}
        assert files == [ours["planted_seed1"], ours["planted_seed2"]]

    @pytest.mark.parametrize(
        "labels, message", [(("a", "a"), "distinct labels"), (("a/b",), "only letters")]
    )
    def test_labels_that_repeat_or_cannot_name_a_file_are_refused(self, labels, message):
        design = [paired.Setting(lab, (), (1,)) for lab in labels]
        with pytest.raises(InputError, match=message):
            paired.study_sweep("x", TINY, design)

    def test_a_setting_the_scene_refuses_is_named_before_anything_runs(self):
        design = paired.settings({"ok": [], "bad": ["solver.iterations=0"]}, SEEDS)
        with pytest.raises(SceneError, match=r"^setting bad: .*solver.iterations = 0") as exc:
            paired.study_sweep("x", TINY, design)
        assert "\n" not in str(exc.value)

    def test_an_axis_is_one_setting_per_value(self):
        got = paired.axis("solver.slop_fraction", ["1e-3", "1e-2"], "slop")
        assert got == {
            "slop1e-3": ("solver.slop_fraction=1e-3",),
            "slop1e-2": ("solver.slop_fraction=1e-2",),
        }


class TestResume:
    def test_a_failed_point_leaves_its_setting_out_of_the_table_and_says_so(self, study):
        first = study["first"]
        assert (first.total, first.failed, first.failed_points) == (18, 1, ("planted_seed3",))
        fams = study["families_first"]
        assert list(fams.failed) == ["planted"] and "planted" not in fams.runs
        # the table judges the settings that ran, and names the one that did not
        assert study["rows_first"] == {"reference", "default"}
        assert "**Settings that did not run**" in study["md_first"]
        assert "`planted`: 1 of 6 runs stopped" in study["md_first"]

    def test_a_rerun_computes_only_the_point_that_did_not_finish(self, study):
        # truth: the point function's own log, one line per point it ran
        assert len(study["calls_first"]) == 17
        assert study["calls_second"][17:] == ["3 7"]
        second = study["second"]
        assert (second.ok, second.skipped, second.failed) == (18, 17, 0)

    def test_a_finished_study_recomputes_nothing(self, study):
        third = study["third"]
        assert (third.ok, third.skipped) == (18, 18)
        assert study["calls_third"] == study["calls_second"]

    def test_a_changed_setting_is_refused_in_the_same_directory(self, study):
        # the engine's fingerprints: a finished point made from another scene is not reused
        table = {**TABLE, "default": ["solver.slop_fraction=2e-3"]}
        changed = paired.study_sweep(
            "synthetic",
            study["root"] / "tiny.toml",
            paired.settings(table, SEEDS),
            point="study_points:synthetic",
        )
        with pytest.raises(SceneError, match="default_seed1 was run with solver.slop_fraction"):
            run_sweep(changed, study["out"], workers=1)


class TestVerdicts:
    def test_no_effect_stays_within_noise(self, study):
        row = study["rows"]["default"]
        # same level per packing, independent noise: the paired bias of <F> is 0 within
        # 4 standard errors, and below one run's noise on <F>, std(F) and the shape
        assert row["mean_bias"] == pytest.approx(0.0, abs=4 * row["mean_se"])
        assert row["mean_ok"] and row["std_ok"] and row["ks_ok"]

    def test_a_planted_effect_is_caught(self, study):
        row = study["rows"]["planted"]
        # truth: doubling the force adds each packing's level, whose mean is known exactly
        levels = [0.1 * (1 + 0.1 * np.random.default_rng(s).standard_normal()) for s in SEEDS]
        assert row["mean_bias"] == pytest.approx(np.mean(levels), abs=4 * row["mean_se"])
        assert not row["mean_ok"] and not row["within_noise"]

    def test_runs_without_snapshots_have_no_overlap_verdict(self, study):
        row = study["rows"]["default"]
        assert np.isnan(row["mean_overlap"]) and not row["mean_overlap_ok"]

    def test_the_tables_are_written(self, study):
        out = study["out"]
        assert all((out / f).exists() for f in ("accuracy.csv", "accuracy.md", "accuracy.png"))
        assert "planted" in (out / "accuracy.md").read_text()

    def test_the_runs_file_holds_the_pairs_the_table_averages(self, study):
        # the table's bias is the mean over seeds of setting minus reference on the same
        # packing: recomputed from the per-run rows it must be the same number (to the
        # CSV's float repr, exact)
        import csv

        with open(study["out"] / "accuracy_runs.csv") as fh:
            head = [next(fh), next(fh)]
            rows = list(csv.DictReader(fh))
        assert head[0].startswith("# Per-run") and "Units:" in head[1]
        by = {(r["label"], int(r["seed"])): float(r["mean"]) for r in rows}
        assert {lab for lab, _ in by} == {"reference", "default", "planted"}
        diff = [by[("planted", s)] - by[("reference", s)] for s in SEEDS]
        assert np.mean(diff) == pytest.approx(study["rows"]["planted"]["mean_bias"], rel=1e-12)


class TestOrdinarySweepDirectory:
    def test_summary_and_report_read_it(self, study):
        out = study["out"]
        assert {r["status"] for r in read_summary(out / "summary.csv")} == {"ok"}
        points = load_points([out])
        assert len(points) == 18 and {p.status for p in points} == {"ok"}
        assert read_series(points[0].path).force.size == 1500


class TestPower:
    def test_the_detectable_bias_is_found_half_the_time(self):
        # truth: paired differences N(b, rho^2) with b = detectable_bias: the estimate exceeds
        # 2 se in half the studies; 4000 studies give 0.5 +- 0.008, hence the 0.03
        from experiments.studies.paired import detectable_bias

        rng = np.random.default_rng(0)
        rho, seeds = 0.8, 6
        b = detectable_bias(rho, seeds)
        d = rng.normal(b, rho, size=(4000, seeds))
        assert np.mean(d.mean(axis=1) > 2 * rho / np.sqrt(seeds)) == pytest.approx(0.5, abs=0.03)

    def test_seeds_to_detect_inverts_it(self):
        from experiments.studies.paired import detectable_bias, seeds_to_detect

        for rho in (0.3, 0.8, 1.41, 1.8):
            r = seeds_to_detect(rho, 1.0)
            assert detectable_bias(rho, r) <= 1.0 and (r == 3 or detectable_bias(rho, r - 1) > 1)

    def test_spread_from_a_table_and_bad_input(self):
        from experiments.studies.paired import paired_spread, seeds_to_detect

        assert paired_spread(0.5, 8) == pytest.approx(0.5 * np.sqrt(8))
        with pytest.raises(InputError, match="seeds"):
            paired_spread(0.5, 1)
        with pytest.raises(InputError, match="bias"):
            seeds_to_detect(1.0, 0.0)
