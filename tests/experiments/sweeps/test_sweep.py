"""Sweep declaration (load_sweep) and execution (run_sweep) on a local Dask cluster."""

from __future__ import annotations

import json
import pickle

import dask
import h5py
import pytest

from analysis.readers import read_series
from analysis.runfile import partial_dir
from dem_cell.scene import SceneError
from experiments.sweeps.execution import run_sweep
from experiments.sweeps.file import load_sweep
from experiments.sweeps.grid import replica_seed
from experiments.sweeps.layout import SUMMARY_FIELDS, read_summary
from experiments.sweeps.points import dem_point
from experiments.sweeps.workers import Task, execute

#: The model stand-in over 5 cm of drive: ~1800 samples, cheap, enough events to analyse.
MODEL = 'point = "model"\n[set]\n"run.displacement_cm" = 5.0\n'
HELPERS = "sweep_points"


def model_sweep(make, axes: str, extra: str = "", point: str | None = None):
    head = MODEL if point is None else MODEL.replace('"model"', f'"{HELPERS}:{point}"')
    return make(extra + head + "[axes]\n" + axes)


class TestLoadSweep:
    def test_points_are_the_product_of_the_axes_times_replicas(self, sweep_file):
        sw = load_sweep(
            sweep_file(
                "replicas = 2\n[axes]\ngamma = [0.66, 0.7]\n"
                '"drive.frequency_hz" = [0.01, 0.02, 0.04]\n'
            )
        )
        assert len(sw.points) == 2 * 3 * 2
        assert sw.points[0].id == "gamma0.66_rate0.01_r0"
        assert sw.points[-1].id == "gamma0.7_rate0.04_r1"
        assert sw.points[0].params == {"disks.packing_fraction": 0.66, "drive.frequency_hz": 0.01}
        assert len({p.id for p in sw.points}) == len(sw.points)

    def test_ids_do_not_depend_on_the_other_values_of_an_axis(self, sweep_file):
        few = load_sweep(sweep_file("[axes]\na = [1.25]\n", "few.toml"))
        more = load_sweep(sweep_file("[axes]\na = [0.876, 1.25, 1.61]\n", "more.toml"))
        assert few.points[0].id == "a1.25_r0"
        assert few.points[0].id in {p.id for p in more.points}
        same = next(p for p in more.points if p.id == "a1.25_r0")
        assert same.fingerprint == few.points[0].fingerprint

    def test_dotted_keys_quoted_or_nested_are_the_same_axis(self, sweep_file):
        quoted = load_sweep(sweep_file('[axes]\n"disks.packing_fraction" = [0.7]\n', "q.toml"))
        nested = load_sweep(sweep_file("[axes]\ndisks.packing_fraction = [0.7]\n", "n.toml"))
        alias = load_sweep(sweep_file("[axes]\ngamma = [0.7]\n", "a.toml"))
        assert quoted.axes == nested.axes == alias.axes == (("disks.packing_fraction", (0.7,)),)

    def test_replica_seeds_are_deterministic_independent_and_shared_across_axes(self, sweep_file):
        sw = load_sweep(sweep_file("seed = 7\nreplicas = 3\n[axes]\nrate = [0.01, 0.02]\n"))
        seeds = {(p.params["drive.frequency_hz"], p.replica): p.seed for p in sw.points}
        assert seeds[(0.01, 0)] == seeds[(0.02, 0)] == replica_seed(7, 0)
        assert len({seeds[(0.01, k)] for k in range(3)}) == 3
        assert load_sweep(sw.source).points == sw.points
        assert all(0 <= s < 2**63 for s in seeds.values())

    def test_fixed_overrides_reach_every_scene(self, sweep_file):
        sw = load_sweep(sweep_file('[set]\n"tracer.diameter_cm" = 1.61\n[axes]\nrate = [0.01]\n'))
        assert sw.points[0].scene.table["tracer"]["diameter_cm"] == 1.61  # stored as given
        assert sw.points[0].scene.tracer.diameter == pytest.approx(0.0161, rel=1e-12)  # SI

    def test_zipped_keys_vary_together_as_one_axis(self, sweep_file):
        sw = load_sweep(
            sweep_file(
                "[axes]\nrate = [0.01, 0.02]\n[zip]\n"
                '"gauge.stiffness_N_per_m" = [1000.0, 4000.0, 8000.0]\n'
                '"gauge.moving_mass_g" = [4.0, 16.0, 32.0]\n'
            )
        )
        # 2 rates x 3 zipped pairs, not 2 x 3 x 3: the i-th values go together
        assert len(sw.points) == 6
        pairs = {
            (p.scene.table["gauge"]["stiffness_N_per_m"], p.scene.table["gauge"]["moving_mass_g"])
            for p in sw.points
        }
        assert pairs == {(1000.0, 4.0), (4000.0, 16.0), (8000.0, 32.0)}
        assert sw.points[0].id == "rate0.01_stiffness_N_per_m1000_moving_mass_g4_r0"
        assert sw.keys == ["drive.frequency_hz", "gauge.stiffness_N_per_m", "gauge.moving_mass_g"]
        assert sw.declaration()["zip"]["gauge.moving_mass_g"] == [4.0, 16.0, 32.0]

    @pytest.mark.parametrize(
        "body, match",
        [
            (
                '[zip]\n"gauge.stiffness_N_per_m" = [1000.0, 2000.0]\n'
                '"gauge.moving_mass_g" = [4.0]\n',
                r"\[zip\] lists have lengths \[1, 2\]",
            ),
            ("[axes]\nrate = [0.01]\n[zip]\nrate = [0.02]\n", "also an axis"),
            ("replica = 2\n", "unknown key 'replica'.*did you mean 'replicas'"),
            ('[axes]\n"disks.packing_frac" = [0.7]\n', "did you mean 'disks.packing_fraction'"),
            ("[axes]\ngama = [0.7]\n", "'gama' is not a scene key"),
            ("[axes]\ngamma = 0.7\n", "axes.gamma = 0.7 must be a non-empty list"),
            ("[axes]\ngamma = [0.7, 0.7]\n", "repeats a value"),
            ("[axes]\ngamma = [0.7, 0.95]\n", r"point gamma0.95_r0: .*packing_fraction"),
            ("replicas = 0\n", r"replicas = 0 must be an integer in \[1, 10000\]"),
            ('replicas = 2\n[axes]\n"run.seed" = [1, 2]\n', "not both"),
            ('point = "nosuchmodule:run"\n', "cannot be imported"),
            ('point = "os:system"\n', "does not take \\(scene, out\\)"),
            ("transient_cm = -1\n", "transient_cm = -1 must be a number >= 0"),
        ],
    )
    def test_bad_declarations_fail_in_one_line_naming_the_key(self, sweep_file, body, match):
        with pytest.raises(SceneError, match=match) as err:
            load_sweep(sweep_file(body))
        assert "\n" not in str(err.value)

    def test_missing_base_and_file(self, tmp_path):
        (tmp_path / "s.toml").write_text('base = "nope.toml"\n')
        with pytest.raises(SceneError, match="no such scene file"):
            load_sweep(tmp_path / "s.toml")
        with pytest.raises(SceneError, match="no such sweep file"):
            load_sweep(tmp_path / "missing.toml")


class TestSetOverrides:
    """``dragcell sweep --set``: a sweep file retargeted without editing it."""

    def test_overrides_replace_the_files_set_and_reach_every_point(self, sweep_file):
        path = model_sweep(sweep_file, "rate = [0.01, 0.02]\n")
        plain = load_sweep(path)
        moved = load_sweep(path, ["run.displacement_cm=2.0", "cell.outer_radius_cm=7.0"])
        for p in moved.points:
            assert p.scene.table["run"]["displacement_cm"] == 2.0  # the file's 5.0 replaced
            assert p.scene.table["cell"]["outer_radius_cm"] == 7.0
        assert "run.displacement_cm=5.0" not in moved.fixed
        # another scene, so another fingerprint: a rerun into the first output is refused
        assert {p.fingerprint for p in moved.points}.isdisjoint(p.fingerprint for p in plain.points)

    @pytest.mark.parametrize(
        "item, match",
        [
            ("rate=0.03", "drive.frequency_hz is an axis of the sweep"),
            ("cell.outer_radius=7", "did you mean 'cell.outer_radius_cm'"),
            ("run.displacement_cm", "expected SECTION.KEY=VALUE"),
        ],
    )
    def test_bad_overrides_are_refused(self, sweep_file, item, match):
        path = model_sweep(sweep_file, "rate = [0.01, 0.02]\n")
        with pytest.raises(SceneError, match=match):
            load_sweep(path, [item])


class TestRunSweep:
    def test_every_point_runs_and_the_summary_has_every_column(self, sweep_file, tmp_path):
        sw = load_sweep(model_sweep(sweep_file, "rate = [0.01, 0.02]\n", "replicas = 2\n"))
        result = run_sweep(sw, tmp_path / "out", workers=2)
        assert (result.total, result.ok, result.failed, result.skipped) == (4, 4, 0, 0)
        rows = read_summary(tmp_path / "out" / "summary.csv")
        assert [r["point"] for r in rows] == [p.id for p in sw.points]
        assert {r["status"] for r in rows} == {"ok"}
        for column in (
            "drive.frequency_hz",
            "wall_time_s",
            "seed",
            "scene.disks.packing_fraction",
            *SUMMARY_FIELDS,
        ):
            assert column in rows[0]
        assert all(r["mean"] > 0 and r["wall_time_s"] > 0 for r in rows)
        series = read_series(tmp_path / "out" / "points" / f"{sw.points[0].id}.h5")
        assert series.speed == pytest.approx(
            sw.points[0].scene.drive.frequency * 2 * 3.141592653589793 * 0.045
        )
        assert not list((tmp_path / "out" / "points").glob("*.part"))

    def test_zipped_keys_are_summary_columns_with_their_own_values(self, sweep_file, tmp_path):
        sw = load_sweep(
            model_sweep(
                sweep_file,
                "rate = [0.01]\n[zip]\n"
                '"gauge.stiffness_N_per_m" = [1000.0, 4000.0]\n'
                '"gauge.moving_mass_g" = [4.0, 16.0]\n',
            )
        )
        run_sweep(sw, tmp_path / "out", workers=1)
        rows = read_summary(tmp_path / "out" / "summary.csv")
        assert [(r["gauge.stiffness_N_per_m"], r["gauge.moving_mass_g"]) for r in rows] == [
            (1000.0, 4.0),
            (4000.0, 16.0),
        ]

    def test_rerun_skips_finished_points_and_runs_only_new_ones(self, sweep_file, tmp_path):
        out = tmp_path / "out"
        first = run_sweep(load_sweep(model_sweep(sweep_file, "rate = [0.01, 0.02]\n")), out)
        mtime = (out / "points" / "rate0.01_r0.h5").stat().st_mtime_ns
        again = run_sweep(load_sweep(model_sweep(sweep_file, "rate = [0.01, 0.02]\n")), out)
        assert (first.ok, again.skipped, again.ok) == (2, 2, 2)
        more = run_sweep(load_sweep(model_sweep(sweep_file, "rate = [0.01, 0.02, 0.03]\n")), out)
        assert (more.skipped, more.ok) == (2, 3)
        assert (out / "points" / "rate0.01_r0.h5").stat().st_mtime_ns == mtime
        assert len(read_summary(out / "summary.csv")) == 3

    def test_a_failing_point_is_recorded_and_does_not_stop_the_others(
        self, sweep_file, tmp_path, capsys
    ):
        sw = load_sweep(
            model_sweep(sweep_file, "rate = [0.01, 0.04, 0.02]\n", point="fail_fast_drive")
        )
        result = run_sweep(sw, tmp_path / "out", workers=2, progress=True)
        assert (result.ok, result.failed, result.failed_points) == (2, 1, ("rate0.04_r0",))
        # the progress is one bar whose last state has the counts
        final = capsys.readouterr().err.replace("\r", "\n").strip().splitlines()[-1]
        assert "3/3" in final and "ok 2, failed 1, running 0" in final
        rows = {r["point"]: r for r in read_summary(tmp_path / "out" / "summary.csv")}
        bad = rows["rate0.04_r0"]
        assert bad["status"] == "failed"
        assert bad["error"] == "RuntimeError: deliberate failure at f = 0.04 Hz"
        assert bad["mean"] is None
        assert not (tmp_path / "out" / "points" / "rate0.04_r0.h5").exists()
        record = json.loads((tmp_path / "out" / "points" / "rate0.04_r0.json").read_text())
        assert "Traceback" in record["traceback"]
        kept = run_sweep(sw, tmp_path / "out", retry_failed=False)
        assert (kept.skipped, kept.failed) == (3, 1)
        retried = run_sweep(sw, tmp_path / "out")
        assert (retried.skipped, retried.failed) == (2, 1)

    def test_a_worker_that_dies_has_its_point_rerun(self, sweep_file, tmp_path):
        sw = load_sweep(model_sweep(sweep_file, "rate = [0.01, 0.02, 0.04]\n", point="die_once"))
        result = run_sweep(sw, tmp_path / "out", workers=2)
        assert (result.ok, result.failed) == (3, 0)
        rows = read_summary(tmp_path / "out" / "summary.csv")
        assert all(r["attempts"] >= 2 for r in rows)  # each died once, then ran
        assert len(list(tmp_path.glob("died-*"))) == 3

    def test_a_point_that_always_kills_its_worker_fails_alone(self, sweep_file, tmp_path):
        sw = load_sweep(
            model_sweep(sweep_file, "rate = [0.01, 0.04, 0.02, 0.03]\n", point="die_fast_drive")
        )
        # the local cluster takes Dask's limit (default 3 failures, a 4th death fails the
        # point); 1 keeps this test short
        with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
            result = run_sweep(sw, tmp_path / "out", workers=2)
        assert (result.ok, result.failed_points) == (3, ("rate0.04_r0",))
        rows = {r["point"]: r for r in read_summary(tmp_path / "out" / "summary.csv")}
        assert "worker process died 2 times" in rows["rate0.04_r0"]["error"]

    def test_the_summary_is_current_while_points_run(self, sweep_file, tmp_path):
        sw = load_sweep(
            model_sweep(sweep_file, "rate = [0.01, 0.02, 0.03]\n", point="check_summary")
        )
        run_sweep(sw, tmp_path / "out", workers=1)
        seen = [line.split(",", 1) for line in (tmp_path / "seen.csv").read_text().splitlines()]
        assert [s[0] for s in seen] == ["rate0.01_r0", "rate0.02_r0", "rate0.03_r0"]
        assert seen[0][1] == "rate0.01_r0=running;rate0.02_r0=pending;rate0.03_r0=pending"
        assert seen[2][1] == "rate0.01_r0=ok;rate0.02_r0=ok;rate0.03_r0=running"

    def test_a_directory_of_another_sweep_is_refused(self, sweep_file, tmp_path):
        out = tmp_path / "out"
        run_sweep(load_sweep(model_sweep(sweep_file, "rate = [0.01]\n")), out)
        other = sweep_file(
            'name = "sweep"\n'
            + MODEL.replace("[set]\n", '[set]\n"tracer.diameter_cm" = 1.61\n')
            + "[axes]\nrate = [0.01]\n",
            "other.toml",
        )
        with pytest.raises(
            SceneError,
            match=r"rate0.01_r0 was run with tracer.diameter_cm = "
            r"1.25, this sweep has 1.61",
        ):
            run_sweep(load_sweep(other), out)
        renamed = sweep_file('name = "other"\n' + MODEL + "[axes]\nrate = [0.01]\n", "o2.toml")
        with pytest.raises(SceneError, match="holds the sweep 'sweep', this one is 'other'"):
            run_sweep(load_sweep(renamed), out)
        (tmp_path / "busy").mkdir()
        (tmp_path / "busy" / "notes.txt").write_text("mine")
        with pytest.raises(SceneError, match="holds no sweep"):
            run_sweep(load_sweep(other), tmp_path / "busy")


class TestDemPoints:
    def test_real_dem_points_run_in_worker_processes(self, sweep_file, tmp_path):
        sw = load_sweep(sweep_file("transient_cm = 0.1\n[axes]\ngamma = [0.66, 0.7]\n"))
        result = run_sweep(sw, tmp_path / "out", workers=2)
        assert (result.ok, result.failed) == (2, 0)
        rows = read_summary(tmp_path / "out" / "summary.csv")
        assert all(r["run.steps"] > 0 and r["mean"] > 0 for r in rows)
        with h5py.File(tmp_path / "out" / "points" / "gamma0.7_r0.h5") as h5:
            assert h5.attrs["complete"] and h5["snapshots"].attrs["count"] > 0
        # the analysis dropped 0.1 cm of the 0.6 cm drive
        assert rows[0]["n_samples"] == pytest.approx(212 * 5 / 6, abs=2)

    @pytest.mark.filterwarnings("ignore:.*quasi-static range")
    def test_dem_point_continues_a_part_and_replaces_a_damaged_one(self, sweep_file, tmp_path):
        from dem_cell.runner import run_scene
        from dem_cell.scene import load_scene

        scene = load_scene(sweep_file("").parent / "tiny.toml")
        out = tmp_path / "a.h5"
        run_scene(scene, out, stop_after=1)
        dem_point(scene, out)
        assert h5py.File(out).attrs["complete"]
        bad = tmp_path / "b.h5"
        (tmp_path / "b.h5.part").write_bytes(b"not hdf5")  # no checkpoint: simply replaced
        dem_point(scene, bad)
        assert h5py.File(bad).attrs["complete"]
        cut = tmp_path / "c.h5"
        run_scene(scene, cut, stop_after=1)
        seg = partial_dir(cut) / "seg-00000.h5"
        seg.write_bytes(seg.read_bytes()[:100])  # a committed piece damaged since
        with pytest.warns(UserWarning, match="cannot resume .*seg-00000.h5: damaged"):
            dem_point(scene, cut)
        assert h5py.File(cut).attrs["complete"]


class TestTaskCarriesTheScene:
    """A sweep task carries the point's validated scene; the worker does not load it again."""

    def _task(self, sweep_file, tmp_path, overrides=()):
        sw = load_sweep(model_sweep(sweep_file, "rate = [0.01]\n"), overrides)
        (p,) = sw.points
        return p, Task(p.id, p.scene, sw.point, sw.transient, str(tmp_path / "run.h5"), p.notes)

    def test_the_worker_runs_the_pickled_scene_without_the_base_file(self, sweep_file, tmp_path):
        p, task = self._task(sweep_file, tmp_path)
        (tmp_path / "tiny.toml").write_text("not = [a scene")  # a worker that read it would fail
        # pickled as the local cluster and Dask hand it over; the copy is the same scene
        task = pickle.loads(pickle.dumps(task))
        assert task.scene == p.scene and task.scene.table == p.scene.table
        outcome = execute(task)
        assert outcome["status"] == "ok", outcome["error"]
        # the run is the scene's: the model point drives at the scene's speed (v = 2 pi f r)
        assert read_series(tmp_path / "run.h5").speed == pytest.approx(p.scene.speed, rel=1e-12)

    def test_warnings_of_loading_the_scene_reach_the_outcome(self, sweep_file, tmp_path):
        # 10.5 steps of drive per sample (2.83 um a step in the tiny scene) rounds to 10: the
        # 4.8 % mismatch is above the 1 % that warns, once, as when the worker loaded the scene
        asked = 10.5 * 0.002827433388230814
        p, task = self._task(sweep_file, tmp_path, [f"output.sample_displacement_mm={asked!r}"])
        assert len(p.notes) == 1
        outcome = execute(task)
        assert outcome["status"] == "ok", outcome["error"]
        assert [w for w in outcome["warnings"] if "sampling every" in w] == [str(p.notes[0])]


#: Fingerprints of shipped sweep points computed by the code that wrote the sweep directories
#: now on disk (before sweep tasks carried their scene): a rerun into those directories must
#: find the same fingerprints or it refuses to resume.  A change to one of these scene files
#: or to a key's default changes them legitimately; then say so, and regenerate.
PINNED = {
    "scenes/sweeps/packing_onset.toml": {
        "gamma0.4_r0": "57514a314743f508",
        "gamma0.8_r4": "6860cb34dbb6d4e8",
    },
    "scenes/sweeps/packing.toml": {"gamma0.56_r0": "4da584eb5f291201"},
    "scenes/sweeps/rate.toml": {"a1.93_rate0.005_r1": "c429b5a8d08a65ec"},
    "scenes/sweeps/gauge.toml": {"stiffness_N_per_m1000_moving_mass_g4_r0": "f32cfe447f3380da"},
}


class TestPinnedFingerprints:
    @pytest.mark.parametrize("name", sorted(PINNED))
    def test_shipped_points_keep_the_fingerprints_their_directories_hold(self, name, tiny_scene):
        points = {p.id: p.fingerprint for p in load_sweep(tiny_scene.parents[1] / name).points}
        assert {pid: points[pid] for pid in PINNED[name]} == PINNED[name]

    def test_a_rate_study_point_keeps_its_fingerprint(self, tiny_scene):
        from experiments.studies import rate

        paper = tiny_scene.parent / "paper.toml"
        points = {p.id: p.fingerprint for p in rate.sweep(paper, seeds=3).points}
        assert points["f1mHz_seed1"] == "a09d9490da9f0a66"
        assert points["f1mHz_reference_gauge_seed3"] == "b7e97f28ba6acf96"
