"""``dragcell run`` / ``dragcell show`` and ``dem_cell.demo.run_demo``."""

import argparse

import pytest

from analysis.readers import read_series
from analysis.series import GF
from dem_cell.demo import run_demo
from dragcell import dem as cli


def dragcell(argv):
    """Parse and run like ``dragcell.cli.main`` (which also loads the other packages' commands)."""
    try:
        from dragcell.cli import main
    except ImportError:  # another package's CLI not there yet: same behaviour, our parsers only
        from analysis.errors import InputError

        def main(args):
            parser = argparse.ArgumentParser(prog="dragcell")
            cli.register(parser.add_subparsers(dest="command", required=True))
            ns = parser.parse_args(args)
            try:
                return ns.func(ns)
            except InputError as exc:
                import sys

                print(f"dragcell: error: {exc}", file=sys.stderr)
                return 2

    return main([str(a) for a in argv])


class TestRunCommand:
    def test_run_then_show(self, tiny_scene, tmp_path, capsys):
        out = tmp_path / "run.h5"
        assert dragcell(["run", tiny_scene, "--set", "run.displacement_cm=0.2", "--out", out]) == 0
        assert out.exists() and read_series(out).source == "dem"
        png = tmp_path / "cell.png"
        assert dragcell(["show", out, "--snapshot", "0", "--out", png]) == 0
        assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"

    def test_show_has_a_key_a_force_scale_a_drive_arrow_and_visible_grains(
        self, tiny_scene, tmp_path
    ):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.collections import EllipseCollection
        from matplotlib.colors import to_rgba
        from matplotlib.patches import FancyArrowPatch

        from dem_cell.picture import MAX_WIDTH, plot_cell, read_snapshot

        out = tmp_path / "run.h5"
        assert dragcell(["run", tiny_scene, "--set", "run.displacement_cm=0.2", "--out", out]) == 0
        data, attrs, cell = read_snapshot(out)
        fig, ax = plt.subplots()
        plot_cell(data, attrs, cell, ax, key=True)
        legend = ax.get_legend()
        labels = [t.get_text() for t in legend.get_texts()]
        assert labels[:4] == ["tracer (on the force gauge)", "pin", "disk", "force-chain member"]
        # the force scale: the widest key line is the largest normal force, in gf (as the paper)
        top = data["contact_normal_force"].max()
        assert labels[4] == f"contact force {top / GF:.3g} gf"
        assert [h.get_linewidth() for h in legend.legend_handles[4:]] == pytest.approx(
            [MAX_WIDTH, MAX_WIDTH / 2, MAX_WIDTH / 5]
        )
        arrows = [p for p in ax.patches if isinstance(p, FancyArrowPatch)]
        assert len(arrows) == 1 and any("drive" in t.get_text() for t in ax.texts)
        (disks,) = [c for c in ax.collections if isinstance(c, EllipseCollection)]
        black = to_rgba("black")
        assert to_rgba(ax.get_facecolor()) == black
        luminance = disks.get_facecolors()[:, :3].mean(axis=1) * disks.get_facecolors()[:, 3]
        edges = disks.get_edgecolors()
        assert luminance.min() > 0.15 and (edges[:, :3].mean(axis=1) * edges[:, 3]).min() > 0.5
        plt.close(fig)

    @pytest.mark.parametrize(
        "bad, text",
        [
            (["--set", "disks.packing_frac=0.7"], "did you mean 'disks.packing_fraction'"),
            (
                ["--set", "disks.packing_fraction=0.95"],
                "disks.packing_fraction = 0.95 is out of range",
            ),
            (
                ["--set", "tracer.diameter_cm=4"],
                "tracer.diameter_cm = 4 is wider than the annulus gap",
            ),
            (
                ["--set", "disks.packing_fraction=0.79", "--set", "pin.count=0"],
                "could not be prepared",
            ),
        ],
    )
    def test_bad_input_exit_2_one_line_no_file(self, tiny_scene, tmp_path, capsys, bad, text):
        out = tmp_path / "bad.h5"
        assert dragcell(["run", tiny_scene, *bad, "--out", out]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and text in err[0] and str(tiny_scene) in err[0]
        assert list(tmp_path.iterdir()) == []

    def test_show_bad_snapshot_index(self, tiny_scene, tmp_path, capsys):
        out = tmp_path / "run.h5"
        dragcell(["run", tiny_scene, "--set", "run.displacement_cm=0.2", "--out", out])
        capsys.readouterr()
        assert dragcell(["show", out, "--snapshot", "7", "--out", tmp_path / "x.png"]) == 2
        assert "--snapshot 7 is out of range" in capsys.readouterr().err

    def test_show_needs_a_dem_run(self, tmp_path, capsys):
        path = tmp_path / "log.csv"
        path.write_text("0,1\n")
        assert dragcell(["show", path, "--out", tmp_path / "x.png"]) == 2
        assert "not an HDF5 run file" in capsys.readouterr().err


class TestRunDemo:
    def test_quick_demo(self, tmp_path):
        path = run_demo(tmp_path, overrides=("run.revolutions=0.005",))  # 0.2 cm, 23 samples
        assert path.name == "dem_demo.h5" and read_series(path).speed > 0

    @pytest.mark.slow
    def test_full_demo(self, tmp_path):
        """The packaged demo as the lead's ``dragcell demo`` runs it (~10 s)."""
        s = read_series(run_demo(tmp_path))
        assert s.force.mean() > 0 and s.time.size > 1000
