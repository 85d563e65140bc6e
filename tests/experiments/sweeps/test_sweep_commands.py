"""``dragcell sweep`` and ``dragcell report`` on the command line: output and exit status."""

from __future__ import annotations

import json

import pytest

from analysis.series import DEM_TRANSIENT
from dragcell.cli import main
from experiments.sweeps.file import load_sweep
from experiments.sweeps.workers import Task, execute

MODEL = 'point = "{point}"\n[set]\n"run.displacement_cm" = 5.0\n[axes]\nrate = [0.01, 0.04]\n'


class TestSweepCommand:
    def test_list_prints_the_points(self, sweep_file, capsys):
        assert main(["sweep", str(sweep_file(MODEL.format(point="model"))), "--list"]) == 0
        out = capsys.readouterr().out.splitlines()
        assert [line.split("\t")[0] for line in out] == ["rate0.01_r0", "rate0.04_r0", "total"]
        assert "cost not estimated" in out[-1]

    def test_list_estimates_dem_cost(self, sweep_file, capsys):
        # DEM points: the per-point estimate, and a total that is their sum
        from dem_cell.cost import run_cost
        from dem_cell.scene import load_scene

        path = sweep_file(MODEL.format(point="dem"))
        assert main(["sweep", str(path), "--list"]) == 0
        out = capsys.readouterr().out.splitlines()
        costs = [
            run_cost(
                load_scene(
                    path.parent / "tiny.toml",
                    ["run.displacement_cm=5.0", f"drive.frequency_hz={f}"],
                )
            )
            for f in (0.01, 0.04)
        ]
        for line, cost in zip(out[:2], costs, strict=True):
            assert f"\t{cost.steps} steps, {cost.disks} disks" in line and "estimate" in line
        total = sum(c.core_hours for c in costs)
        assert out[2].startswith(f"total\t2 points, ~{total:.3g} core-hours (estimate")

    def test_exit_0_when_all_ok_and_nothing_on_stderr_without_progress(
        self, sweep_file, tmp_path, capsys
    ):
        # exit 1 with failures, and the progress lines of a log: test_execution.py's
        # TestProgressInALog, on this file's failing sweep (one sweep run for both checks)
        ok = sweep_file(MODEL.format(point="model"), "ok.toml")
        argv = ["sweep", str(ok), "--out", str(tmp_path / "a"), "--workers", "2", "--no-progress"]
        assert main(argv) == 0
        out, err = capsys.readouterr()
        assert "2 ok (0 done before), 0 failed" in out
        assert err == ""

    @pytest.mark.parametrize(
        "args, match",
        [
            (["--workers", "0"], "--workers 0 must be in 1.."),
            (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers counts local"),
            ([], "--out DIR is required"),
        ],
    )
    def test_user_errors_exit_2_in_one_line(self, sweep_file, tmp_path, capsys, args, match):
        path = sweep_file(MODEL.format(point="model"))
        out = [] if not args else ["--out", str(tmp_path / "o")]
        assert main(["sweep", str(path), *out, *args]) == 2
        err = capsys.readouterr().err
        assert match in err and err.count("\n") == 1
        assert not (tmp_path / "o").exists()

    def test_a_bad_sweep_file_exits_2(self, sweep_file, tmp_path, capsys):
        path = sweep_file("[axes]\ngamma = [0.7, 0.99]\n")
        assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
        assert "point gamma0.99_r0" in capsys.readouterr().err
        assert not (tmp_path / "o").exists()


class TestOneStartUpRule:
    def test_analyze_and_the_sweep_summary_give_one_mean(self, sweep_file, tmp_path, capsys):
        """A DEM run file: `analyze` and the sweep's summary drop the same start-up.

        Both without a transient of their own, so both take the default rule.  4 cm of drive
        at 40 mHz (~3500 steps of the tiny cell, a few seconds) is less than twice the
        default 3.5 cm, so the rule drops the first half (and warns).  Before the rule,
        `analyze` read the ramp from F = 0 too.
        """
        path = sweep_file(
            '[set]\n"run.displacement_cm" = 4.0\n"drive.frequency_hz" = 0.04\n'
            '"output.snapshot_interval_s" = 10.0\n[axes]\ngamma = [0.7]\n'
        )
        sw = load_sweep(path)
        (p,) = sw.points
        run = tmp_path / "run.h5"
        # the worker's path of every sweep point (run, read back, summarize), without Dask
        outcome = execute(Task(p.id, p.scene, sw.point, sw.transient, str(run), p.notes))
        assert outcome["status"] == "ok", outcome["error"]
        assert main(["analyze", str(run), "--json"]) == 0
        res = json.loads(capsys.readouterr().out)
        assert res["mean"] == outcome["summary"]["mean"]  # one computation: equal to the bit
        assert res["transient"] == outcome["summary"]["transient"]
        assert 0.019 < res["transient"] < DEM_TRANSIENT and res["transient_samples"] > 0
        assert main(["analyze", str(run), "--json", "--transient-cm", "0"]) == 0
        whole = json.loads(capsys.readouterr().out)
        assert whole["transient_samples"] == 0 and whole["n_samples"] > res["n_samples"]
        assert whole["mean"] != res["mean"]  # the ramp from rest moves <F>


class TestReportCommand:
    def test_report_of_a_sweep_and_of_a_non_sweep(self, sweep_file, tmp_path, capsys):
        path = sweep_file(MODEL.format(point="model"))
        # one worker: the sweep is only the report's input (two are run by the test above)
        main(["sweep", str(path), "--out", str(tmp_path / "s"), "--workers", "1"])
        assert main(["report", str(tmp_path / "s"), "--out", str(tmp_path / "r")]) == 0
        assert (tmp_path / "r" / "index.html").exists()
        assert (tmp_path / "r" / "mean_rate.png").exists()
        capsys.readouterr()
        assert main(["report", str(tmp_path), "--out", str(tmp_path / "r2")]) == 2
        assert "not a sweep output directory" in capsys.readouterr().err
