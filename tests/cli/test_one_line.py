"""Input that used to end in a traceback, run away or be silently reinterpreted (issue 25, 6-7).

Every case gives one line naming the field or file and what is allowed, exit status 2, and
writes nothing.
"""

import os

import h5py
import pytest

from analysis.runfile import partial_dir, partial_path
from dragcell.cli import main

MODEL = ["model", "--duration", "100", "--sample-dt", "0.5"]


def one_line_error(capsys, argv, *needles):
    """Run ``dragcell ARGV``; check exit 2 and one stderr line naming every needle."""
    capsys.readouterr()
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("dragcell: error: "), err
    for needle in needles:
        assert str(needle) in err, err
    return err


@pytest.fixture(scope="module")
def dem_run(tmp_path_factory, tiny_scene):
    """A finished tiny DEM run with two snapshots."""
    out = tmp_path_factory.mktemp("dem") / "run.h5"
    argv = ["run", tiny_scene, "--out", out, "--no-progress", "--set", "run.displacement_cm=0.3"]
    assert main([str(a) for a in argv]) == 0
    return out


class TestModelInput:
    @pytest.mark.parametrize(
        ("extra", "needle"),
        [
            (["--seed", "-1"], "--seed = -1 must be an integer >= 0"),
            (["--burn-in", "nan"], "--burn-in = nan must be a time >= 0 s"),
            (["--t0", "10", "--tau1", "0"], "tau1 = 0.0 must be a positive time"),  # not "default"
            (["--n", "1000000000"], "--n = 1000000000 must be an integer in 1..1e+06"),
            (["--reform-length=-1e-3"], "--reform-length = -0.001 must be >= 0 m"),
            (["--n", "100000", "--duration", "1e7"], "GB of failures and samples"),
        ],
    )
    def test_refused_in_one_line_and_nothing_written(self, capsys, tmp_path, extra, needle):
        one_line_error(capsys, [*MODEL, *extra, "--out", tmp_path / "m.h5"], needle)
        assert os.listdir(tmp_path) == []

    def test_gamma_c_needs_enough_resamples_for_its_interval(self, capsys, tmp_path):
        table = tmp_path / "t.csv"
        table.write_text("\n".join(f"{0.6 + 0.01 * k},{k}" for k in range(10)))
        for n in (1, 39):  # 0 skips the seed bootstrap: the profile interval is the primary one
            one_line_error(
                capsys, ["gamma-c", table, "--n-boot", n], f"--n-boot {n} must be 0 (none) or >= 40"
            )


class TestOutputNames:
    def test_an_empty_out_is_refused_by_every_writer(
        self, capsys, tmp_path, tiny_scene, dem_run, monkeypatch
    ):
        monkeypatch.chdir(tmp_path)  # '' is '.': nothing may be written here either
        for argv in (
            ["run", tiny_scene, "--no-progress"],
            [*MODEL],
            ["show", dem_run],
            ["movie", dem_run],
        ):
            one_line_error(capsys, [*argv, "--out", ""])
        assert os.listdir(tmp_path) == []


class TestSceneFiles:
    def test_a_device_or_a_huge_file_is_not_read(self, capsys, tmp_path):
        one_line_error(capsys, ["run", "/dev/zero", "--out", tmp_path / "z.h5"], "not a regular")
        big = tmp_path / "big.toml"
        big.write_text("# x\n" * 300_000)
        one_line_error(capsys, ["run", big, "--out", tmp_path / "z.h5"], "at most 1000 kB")

    def test_a_number_where_a_section_belongs_with_a_set_of_that_section(self, capsys, tmp_path):
        scene = tmp_path / "t5.toml"
        scene.write_text("tracer = 5\n")
        argv = ["run", scene, "--set", "tracer.diameter_cm=1", "--out", tmp_path / "t.h5"]
        one_line_error(capsys, argv, "tracer = 5 is not a section")


class TestDrawing:
    def _copy(self, dem_run, tmp_path, edit):
        path = tmp_path / "edited.h5"
        path.write_bytes(dem_run.read_bytes())
        with h5py.File(path, "a") as h5:
            edit(h5)
        return path

    def test_a_snapshot_without_positions(self, capsys, tmp_path, dem_run):
        def drop(h5):
            for name in h5["snapshots"]:
                del h5["snapshots"][name]["position"]

        path = self._copy(dem_run, tmp_path, drop)
        for argv in (["show", path], ["show", path, "--photoelastic"], ["movie", path]):
            suffix = ".gif" if argv[0] == "movie" else ".png"
            one_line_error(capsys, [*argv, "--out", tmp_path / f"o{suffix}"], "has no position")
        assert sorted(os.listdir(tmp_path)) == ["edited.h5"]

    def test_a_movie_of_a_zero_length_series(self, capsys, tmp_path, dem_run):
        def empty(h5):
            for name in h5["series"]:
                h5["series"][name].resize((0,))

        path = self._copy(dem_run, tmp_path, empty)
        one_line_error(capsys, ["movie", path, "--out", tmp_path / "o.gif"], "0 valid samples")


class TestResume:
    def test_a_truncated_committed_segment(self, capsys, tmp_path, tiny_scene):
        from dem_cell.runner import run_scene
        from dem_cell.scene import load_scene

        out = tmp_path / "r.h5"
        run_scene(load_scene(tiny_scene), out, stop_after=2)
        seg = partial_dir(out) / "seg-00000.h5"
        seg.write_bytes(seg.read_bytes()[: seg.stat().st_size // 2])  # a disk or a copy cut it
        argv = ["run", tiny_scene, "--out", out, "--resume", "--no-progress"]
        one_line_error(capsys, argv, "seg-00000.h5: damaged", "--force")
        assert partial_path(out).exists()  # nothing of the run was deleted


@pytest.fixture
def sweep_file(tmp_path, tiny_scene):
    """``make(body)``: a sweep file over the tiny scene."""

    def make(body: str):
        path = tmp_path / "sweep.toml"
        path.write_text(f"base = {str(tiny_scene)!r}\n" + body)
        return path

    return make


class TestSweepInput:
    def test_a_string_inside_a_list_valued_axis(self, capsys, sweep_file, tmp_path):
        path = sweep_file('[axes]\ngamma = [[0.7, "x"]]\n')
        one_line_error(capsys, ["sweep", path, "--out", tmp_path / "o"], "must be a number")

    def test_a_transient_longer_than_the_run_is_refused_when_the_file_is_loaded(
        self, capsys, sweep_file, tmp_path
    ):
        path = sweep_file("transient_cm = 0.6\n[axes]\ngamma = [0.6]\n")  # the run is 0.6 cm
        one_line_error(capsys, ["sweep", path, "--list"], "transient_cm = 0.6 leaves point")

    def test_workers_are_bounded_by_the_cpus(self, capsys, sweep_file, tmp_path):
        path = sweep_file("[axes]\ngamma = [0.6]\n")
        argv = ["sweep", path, "--out", tmp_path / "o", "--workers", "100000"]
        one_line_error(capsys, argv, "--workers 100000 must be in 1..", "CPUs")
        assert not (tmp_path / "o").exists()
