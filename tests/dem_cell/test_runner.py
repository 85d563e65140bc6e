"""Run files: HDF5 round trip, resume without gap or duplicate, determinism, failure handling."""

import json

import h5py
import numpy as np
import pytest

from analysis.atomic import replacing, replacing_dir
from analysis.readers import read_series
from analysis.runfile import partial_dir, partial_path, write_series
from dem_cell.runfile import COLUMNS, SNAPSHOT_UNITS, stored_scene
from dem_cell.runner import run_scene
from dem_cell.scene import InstabilityError, SceneError


def contents(path):
    """Every dataset of a run file except the wall-clock bits, as {name: array}."""
    out = {}
    with h5py.File(path, "r") as h5:

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]

        h5.visititems(visit)
    return out


@pytest.fixture(scope="module")
def finished(tmp_path_factory, tiny_scene):
    """One complete tiny run (shared by the read-only tests)."""
    from dem_cell.scene import load_scene

    scene = load_scene(tiny_scene)
    path = tmp_path_factory.mktemp("run") / "run.h5"
    return scene, run_scene(scene, path)


@pytest.fixture(scope="module")
def short(tmp_path_factory, tiny_scene):
    """One complete run of 0.2 cm (the truth of the read-only determinism and resume tests)."""
    from dem_cell.scene import load_scene

    scene = load_scene(tiny_scene, ["run.displacement_cm=0.2"])
    return contents(run_scene(scene, tmp_path_factory.mktemp("short") / "run.h5"))


class TestRunFile:
    def test_series_readable_by_analysis(self, finished):
        scene, path = finished
        s = read_series(path)
        assert s.source == "dem" and s.speed == pytest.approx(scene.speed)
        assert set(s.extra) == set(COLUMNS) - {"time", "force"}
        np.testing.assert_allclose(np.diff(s.time), scene.output.sample_interval, rtol=1e-9)
        assert s.time.size == round(scene.duration / scene.output.sample_interval)
        theta = s.extra["plate_angle"]
        np.testing.assert_allclose(theta, 2 * np.pi * scene.drive.frequency * s.time, rtol=1e-12)

    def test_every_dataset_has_units(self, finished):
        _, path = finished
        with h5py.File(path, "r") as h5:
            missing = []
            h5.visititems(
                lambda n, o: (
                    missing.append(n)
                    if isinstance(o, h5py.Dataset) and "units" not in o.attrs
                    else None
                )
            )
            assert missing == []
            snap = h5["snapshots/00000"]
            assert set(snap) == set(SNAPSHOT_UNITS)
            assert h5["snapshots"].attrs["count"] == len(h5["snapshots"])

    def test_metadata_and_scene_round_trip(self, finished):
        scene, path = finished
        with h5py.File(path, "r") as h5:
            meta = json.loads(h5.attrs["run_metadata"])
            assert h5.attrs["complete"] and h5.attrs["seed"] == scene.run.seed
            assert "[disks]" in h5.attrs["scene_toml"]
            versions = json.loads(h5.attrs["versions"])
            assert versions["pymunk"].startswith("7.")
            # the BLAS kernel is provenance: packings repeat only under the same one
            assert "openblas" in versions["blas"]
        for key in (
            "wall_time_s",
            "steps",
            "steps_per_second",
            "inertial_number",
            "substrate_inertial_number",
            "max_overlap_m",
            "gauge_resonance_hz",
        ):
            assert key in meta
        samples = read_series(path).time.size  # the run length is rounded to whole samples
        assert meta["steps"] == samples * scene.steps(scene.output.sample_interval)
        assert abs(meta["steps"] * scene.solver.dt - scene.duration) <= scene.output.sample_interval
        assert stored_scene(path) == scene

    def test_disks_stay_in_annulus_and_overlaps_small(self, finished):
        """Truth: the rings confine the disks; overlaps stay below 1 % of a small diameter."""
        scene, path = finished
        s = read_series(path)
        assert s.extra["max_overlap"].max() < 0.01 * scene.disks.diameters[0]
        with h5py.File(path, "r") as h5:
            for name in h5["snapshots"]:
                g = h5["snapshots"][name]
                r = np.linalg.norm(g["position"][()], axis=1)
                rad = g["radius"][()]
                slack = 0.01 * scene.disks.diameters[0]
                assert np.all(r - rad > scene.cell.inner_radius - slack)
                assert np.all(r + rad < scene.cell.outer_radius + slack)

    def test_snapshot_contacts_balance_on_the_tracer(self, finished):
        """The snapshot network includes the tracer's contacts, and their tangential sum is
        close to the gauge reading of that instant (the tracer's inertia aside)."""
        scene, path = finished
        s = read_series(path)
        with h5py.File(path, "r") as h5:
            g = h5["snapshots/00000"]
            n = scene.disks.count
            a, b, f = g["contact_body_a"][()], g["contact_body_b"][()], g["contact_force"][()]
            on_tracer = np.where((b == n)[:, None], f, 0) - np.where((a == n)[:, None], f, 0)
            t = g.attrs["time"]
        drive_dir = np.array([0.0, 1.0])  # tracer at angle 0: drive along +y in the lab
        k = int(np.argmin(np.abs(s.time - t)))
        assert on_tracer.sum(axis=0) @ drive_dir == pytest.approx(
            s.extra["contact_force"][k], rel=1e-9
        )


class TestResume:
    def test_resume_reproduces_uninterrupted_run(self, finished, tmp_path):
        scene, whole = finished  # the uninterrupted run
        part = run_scene(scene, tmp_path / "cut.h5", stop_after=2)
        assert part == partial_path(tmp_path / "cut.h5") and part.exists()
        with h5py.File(part, "r") as h5:
            step = int(h5["checkpoint"].attrs["step"])
        # what a kill inside the next piece leaves behind: a torn, uncommitted segment
        (partial_dir(tmp_path / "cut.h5") / "seg-00002.h5.tmp").write_bytes(b"\x89HDF\r\n torn")
        resumed = run_scene(scene, tmp_path / "cut.h5", resume=True)
        a, b = contents(whole), contents(resumed)
        assert a.keys() == b.keys()
        for name in a:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
        with h5py.File(resumed, "r") as h5:
            assert h5["checkpoint"].attrs["step"] > step  # the frame counter went on

    def test_resume_refuses_a_different_scene(self, scene_factory, tmp_path):
        run_scene(scene_factory(), tmp_path / "r.h5", stop_after=1)
        with pytest.raises(SceneError, match="friction.substrate = 0.2, but the run was started"):
            run_scene(scene_factory("friction.substrate=0.2"), tmp_path / "r.h5", resume=True)
        assert partial_path(tmp_path / "r.h5").exists()

    def test_resume_may_extend_the_run(self, scene_factory, tmp_path):
        short = run_scene(scene_factory("run.displacement_cm=0.3"), tmp_path / "r.h5", stop_after=1)
        scene = scene_factory()
        longer = run_scene(scene, tmp_path / "r.h5", resume=True)
        assert short.name == "r.h5.part"
        assert read_series(longer).time.size == round(scene.duration / scene.output.sample_interval)

    def test_resume_with_nothing_committed_starts_afresh(self, short, scene_factory, tmp_path):
        """What a kill before the first checkpoint leaves (nothing, or a bare lock directory)
        is accepted by --resume, which then does exactly what a fresh run does."""
        scene = scene_factory("run.displacement_cm=0.2")
        fresh = short
        partial_dir(tmp_path / "lock.h5").mkdir()  # a kill just after the mkdir
        with pytest.warns(UserWarning, match="nothing of .*none.h5 was committed; starting it"):
            none = contents(run_scene(scene, tmp_path / "none.h5", resume=True))
        for name, got in (
            ("none.h5", none),
            ("lock.h5", contents(run_scene(scene, tmp_path / "lock.h5", resume=True))),
        ):
            for key in fresh:
                np.testing.assert_array_equal(got[key], fresh[key], err_msg=f"{name}: {key}")

    def test_resume_of_a_finished_run_with_another_scene_is_refused(self, scene_factory, tmp_path):
        out = run_scene(scene_factory("run.displacement_cm=0.2"), tmp_path / "r.h5")
        before = contents(out)
        for other in ("friction.substrate=0.2", "run.displacement_cm=0.3"):
            with pytest.raises(SceneError, match="but the run was finished with"):
                run_scene(scene_factory("run.displacement_cm=0.2", other), out, resume=True)
        same = run_scene(scene_factory("run.displacement_cm=0.2"), out, resume=True)
        for key in before:
            np.testing.assert_array_equal(contents(same)[key], before[key], err_msg=key)


class TestDeterminism:
    def test_same_scene_and_seed_same_output(self, short, scene_factory, tmp_path):
        scene = scene_factory("run.displacement_cm=0.2")
        a = short  # run earlier in this process, from its own load of the scene
        b = contents(run_scene(scene, tmp_path / "b.h5"))
        for name in a:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
        c = contents(
            run_scene(scene_factory("run.displacement_cm=0.2", "run.seed=2"), tmp_path / "c.h5")
        )
        assert not np.array_equal(a["series/force"], c["series/force"])


class TestFailures:
    def test_instability_stops_with_a_hint_and_keeps_the_file(self, scene_factory, tmp_path):
        scene = scene_factory("solver.max_overlap_fraction=1e-9")
        with pytest.raises(
            InstabilityError,
            match=r"overlap .* small diameters > solver"
            r".max_overlap_fraction = 1e-09; try solver",
        ):
            run_scene(scene, tmp_path / "bad.h5")
        kept = partial_path(tmp_path / "bad.h5")
        with h5py.File(kept, "r") as h5:
            assert "checkpoint" in h5 and not h5.attrs["complete"]
            assert h5["series/time"].shape[0] == 0  # it failed before the first segment
        # nothing past step 0 was kept: the corrected rerun needs no --force
        corrected = run_scene(scene_factory("run.displacement_cm=0.2"), tmp_path / "bad.h5")
        assert corrected == tmp_path / "bad.h5" and not kept.exists()

    def test_unpreparable_packing_leaves_no_file(self, scene_factory, tmp_path):
        scene = scene_factory("disks.packing_fraction=0.79", "pin.count=0")
        with pytest.raises(SceneError, match="could not be prepared"):
            run_scene(scene, tmp_path / "dense.h5")
        assert list(tmp_path.iterdir()) == []

    def test_existing_output_is_not_overwritten(self, scene_factory, tmp_path):
        (tmp_path / "x.h5").write_text("keep me")
        with pytest.raises(SceneError, match="exists"):
            run_scene(scene_factory(), tmp_path / "x.h5")
        assert (tmp_path / "x.h5").read_text() == "keep me"


class TestOwnership:
    """A run never writes over files it does not own (lock, exclusive publication)."""

    def test_a_second_run_is_refused_while_the_first_writes(self, scene_factory, tmp_path):
        from analysis.atomic import BusyError
        from dem_cell.writers import DemWriter

        out = tmp_path / "r.h5"
        run_scene(scene_factory(), out, stop_after=1)
        before = contents(partial_path(out))
        first = DemWriter(out, scene_factory(), resume=True)  # holds the lock, as a live run
        for kwargs in ({"resume": True}, {"force": True}):
            with pytest.raises(
                BusyError,
                match=r"r.h5: being written by another process \(pid \d+\)",
            ):
                run_scene(scene_factory(), out, **kwargs)
        # nor may any other writer of that name join it: a model run, an image, a folder
        with pytest.warns(UserWarning, match="incomplete"):
            series = read_series(partial_path(out))
        for force in (False, True):
            with pytest.raises(BusyError, match=r"r.h5: being written by another process"):
                write_series(out, series, force=force)
        for replace in (replacing, replacing_dir):
            with pytest.raises(BusyError, match=r"r.h5: being written by another process"):
                with replace(out):
                    pass
        first.close(complete=False)
        after = contents(partial_path(out))
        assert after.keys() == before.keys()
        for name in before:
            np.testing.assert_array_equal(after[name], before[name])

    def test_a_kill_before_the_first_checkpoint_blocks_nothing(self, scene_factory, tmp_path):
        whole = contents(run_scene(scene_factory(), tmp_path / "whole.h5"))
        for mode in ({}, {"resume": True}):
            out = tmp_path / f"killed{len(mode)}.h5"
            pieces = partial_dir(out)
            pieces.mkdir()
            (pieces / "lock").write_text("12345\n")
            (pieces / "base.h5.tmp").write_bytes(b"\x89HDF\r\n torn")
            got = contents(run_scene(scene_factory(), out, **mode))
            assert not pieces.exists() and not partial_path(out).exists()
            for name in whole:
                np.testing.assert_array_equal(got[name], whole[name], err_msg=name)

    def test_resume_after_publication_only_tidies_up(self, scene_factory, tmp_path):
        out = tmp_path / "r.h5"
        run_scene(scene_factory(), out)
        done = contents(out)
        partial_dir(out).mkdir()  # a kill after RUN.h5 was linked, during the clean-up
        (partial_dir(out) / "seg-00000.h5").write_bytes(b"stale")
        assert run_scene(scene_factory(), out, resume=True) == out
        assert not partial_dir(out).exists()
        assert contents(out).keys() == done.keys()

    def test_force_starts_over_and_replaces(self, scene_factory, tmp_path):
        out = tmp_path / "r.h5"
        run_scene(scene_factory("run.displacement_cm=0.3"), out, stop_after=1)
        with pytest.raises(
            SceneError,
            match="unfinished run is there; continue it with --resume or start over with --force",
        ):
            run_scene(scene_factory(), out)
        run_scene(scene_factory(), out, force=True)
        run_scene(scene_factory("run.seed=2"), out, force=True)
        with h5py.File(out, "r") as h5:
            assert h5.attrs["seed"] == 2
        assert sorted(p.name for p in tmp_path.iterdir()) == ["r.h5"]

    def test_a_running_dem_run_is_readable(self, scene_factory, tmp_path):
        from dem_cell.writers import DemWriter

        out = tmp_path / "r.h5"
        run_scene(scene_factory(), out, stop_after=2)
        live = DemWriter(out, scene_factory(), resume=True)  # holds it, as a running run
        try:
            with pytest.warns(UserWarning, match="incomplete"):
                s = read_series(partial_path(out))
            assert s.time.size == 100  # two checkpoints of 0.5 s at 0.01 s
        finally:
            live.close(complete=False)


class TestResumeLength:
    def test_a_shorter_length_than_already_run_is_refused(self, scene_factory, tmp_path):
        run_scene(scene_factory(), tmp_path / "r.h5", stop_after=2)  # 1 s = 0.28 cm done
        with pytest.raises(
            SceneError,
            match=r"asks for 0.2 cm of drive but the run has done "
            r"0.28\d* cm; resume with run.displacement_cm >=",
        ):
            run_scene(scene_factory("run.displacement_cm=0.2"), tmp_path / "r.h5", resume=True)
        assert partial_path(tmp_path / "r.h5").exists()

    def test_a_longer_run_stores_the_length_it_ran(self, scene_factory, tmp_path):
        run_scene(scene_factory("run.displacement_cm=0.3"), tmp_path / "r.h5", stop_after=1)
        longer = scene_factory("run.displacement_cm=0.6")
        out = run_scene(longer, tmp_path / "r.h5", resume=True)
        assert stored_scene(out) == longer
        assert read_series(out).time.size == round(longer.duration / longer.output.sample_interval)
