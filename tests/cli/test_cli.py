"""The command-line contract: outputs other tools script against, and bad input."""

import json
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

import analysis.series
from analysis.series import G_STANDARD
from dragcell.cli import main

SMALL = [
    "--n",
    "10",
    "--k0",
    "1",
    "--thresholds",
    "exponential:0.05",
    "--duration",
    "5000",
    "--sample-dt",
    "0.5",
]


def run_json(capsys, *argv):
    assert main(["analyze", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


class TestModelAndAnalyze:
    def test_model_writes_a_readable_run(self, tmp_path, capsys):
        out = tmp_path / "run.h5"
        assert main(["model", *SMALL, "--v", "1e-3", "--out", str(out)]) == 0
        with h5py.File(out) as h5:
            assert h5.attrs["format"] == "dragcell-run"
            assert h5["series/force"].attrs["units"] == "N"
            assert json.loads(h5.attrs["parameters"])["thresholds"] == "exponential:0.05,0"
            assert h5["model/failures/time"].attrs["units"] == "s"
        capsys.readouterr()
        res = run_json(capsys, str(out))
        for key in ("mean", "std", "psd_exponent", "correlation_time", "correlation_length"):
            assert key in res
        assert set(res["avalanches"]) >= {"count", "mean_size", "mean_duration"}
        assert set(res["buildups"]) >= {"count", "mean_size", "mean_duration"}
        # dx_c = v t_c by definition
        assert res["correlation_length"] == pytest.approx(1e-3 * res["correlation_time"])

    def test_k_eff_from_two_speeds(self, tmp_path, capsys):
        # Between failures all ten springs load at k0 v, so the build-up rate peak is exactly
        # n k0 v and k_eff_buildup = n k0 = 10 N/m up to rounding.
        files = []
        for v in ("5e-4", "1e-3", "2e-3"):
            files.append(str(tmp_path / f"v{v}.h5"))
            assert main(["model", *SMALL, "--v", v, "--out", files[-1]]) == 0
        capsys.readouterr()
        res = run_json(capsys, *files)
        assert len(res["runs"]) == 3
        assert res["k_eff_buildup"] == pytest.approx(10.0, rel=1e-6)
        assert res["k_eff"] is not None

    def test_unknown_speed_gives_null_length(self, tmp_path, capsys):
        log = tmp_path / "log.csv"
        t = np.arange(2000) * 0.1
        rng = np.random.default_rng(0)
        force = 5 + rng.standard_normal(t.size)
        rows = (f"{a:.3f},{b:.5f}" for a, b in zip(t, force, strict=True))
        log.write_text("time_s,force\n" + "\n".join(rows))
        res = run_json(capsys, str(log))
        assert res["correlation_length"] is None
        # grams-force by default: 5 gf = 5 * 9.80665e-3 N (to the 0.1 sigma-of-mean level)
        assert res["mean"] == pytest.approx(
            5 * G_STANDARD * 1e-3, abs=4 * G_STANDARD * 1e-3 / np.sqrt(t.size)
        )

    def test_a_logger_export_with_an_index_column_is_read_by_name(self, tmp_path, capsys):
        # The log: sample index, time in ms, force in gf.  Read by position it gave
        # dt = 1 s and <F> = the mean time stamp; by name, dt = 2 ms and <F> = 5 gf (a sine of
        # whole periods about 5 gf, so the mean is 5 gf to rounding).
        k = np.arange(400)
        force = 5 + np.sin(2 * np.pi * k / 40)
        rows = (f"{i},{2 * i},{f:.12f}" for i, f in zip(k, force, strict=True))
        log = tmp_path / "lab.csv"
        log.write_text("sample,time_ms,force_gf\n" + "\n".join(rows) + "\n")
        res = run_json(capsys, str(log), "--speed", "1e-3", "--force-unit", "gf")
        assert res["dt"] == pytest.approx(2e-3, rel=1e-12)
        assert res["mean"] == pytest.approx(5 * G_STANDARD * 1e-3, rel=1e-9)
        assert main(["analyze", str(log), "--force-unit", "N"]) == 2
        assert "'force_gf' is in gf but --force-unit N" in capsys.readouterr().err

    def test_gauge_log_equals_run_file(self, tmp_path, capsys):
        # The same series as HDF5 (N) and as a CSV in N must give identical statistics.
        out = tmp_path / "run.h5"
        main(["model", *SMALL, "--v", "1e-3", "--out", str(out)])
        with h5py.File(out) as h5:
            t, f = h5["series/time"][()], h5["series/force"][()]
        log = tmp_path / "same.txt"
        np.savetxt(log, np.c_[t, f], fmt="%.17g")
        capsys.readouterr()
        a = run_json(capsys, str(out))
        b = run_json(capsys, str(log), "--force-unit", "N", "--speed", "1e-3")
        for key in ("mean", "std", "psd_exponent", "correlation_time"):
            assert a[key] == pytest.approx(b[key], rel=1e-9)
        assert a["avalanches"] == b["avalanches"]


class TestBadInput:
    @pytest.mark.parametrize(
        "args, match",
        [
            (["--thresholds", "weibull:1"], "unknown threshold law"),
            (["--k0", "-1"], "k0"),
            (["--v=-1e-3"], "--v"),
            (["--thresholds", "uniform:0.9,0.1"], "g1 >= g0"),
            (["--t0", "0.5", "--sample-dt", "0.5"], "t0"),
        ],
    )
    def test_model(self, tmp_path, capsys, args, match):
        out = tmp_path / "x.h5"
        assert main(["model", *args, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert match in err and err.count("\n") == 1 and "Traceback" not in err
        assert list(tmp_path.iterdir()) == []

    @pytest.mark.parametrize(
        "content, match",
        [
            ("", "empty"),
            ("time_s,force\n", "no data"),
            ("time_s,force\n0,1\n1,abc\n", "line 3"),
            (
                "time_s,force\n" + "".join(f"{k},{'nan' if k == 7 else 1}\n" for k in range(40)),
                "non-finite",
            ),
        ],
    )
    def test_csv(self, tmp_path, capsys, content, match):
        log = tmp_path / "log.csv"
        log.write_text(content)
        assert main(["analyze", str(log)]) == 2
        err = capsys.readouterr().err
        assert match in err and err.count("\n") == 1

    @pytest.mark.parametrize(
        "content, match",
        [
            # a Markdown file (as `dragcell analyze README.md`): '#' title, blank, then a line
            # taken for a header that names no time and no force column
            ("# title\n\n```bash\npython3 -m venv .venv\n", "line 3: the header (```bash)"),
            ("# from the logger\ntime_s,force\n0,1\n\n\n1,abc\n", "line 6 is not 2 numbers"),
        ],
    )
    def test_csv_errors_name_the_line_of_the_file(self, tmp_path, capsys, content, match):
        log = tmp_path / "log.md"
        log.write_text(content)
        assert main(["analyze", str(log)]) == 2
        assert match in capsys.readouterr().err

    def test_table_rows_of_unequal_width_name_the_line_of_the_file(self, tmp_path, capsys):
        table = tmp_path / "t.csv"
        table.write_text("gamma,F\n# run 2 lost\n0.7,1\n\n0.71,2,3\n")
        assert main(["gamma-c", str(table)]) == 2
        assert "line 5 has 3 columns" in capsys.readouterr().err

    def test_foreign_hdf5(self, tmp_path, capsys):
        path = tmp_path / "other.h5"
        with h5py.File(path, "w") as h5:
            h5["x"] = np.arange(3)
        assert main(["analyze", str(path)]) == 2
        assert "not a dragcell run file" in capsys.readouterr().err

    def test_exit_code_and_no_traceback_in_a_real_process(self, tmp_path):
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "dragcell.cli",
                "model",
                "--k0",
                "-2",
                "--out",
                str(tmp_path / "x.h5"),
            ],
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 2
        assert proc.stderr.strip().startswith("dragcell: error:") and "Traceback" not in proc.stderr


class TestModelFigures:
    def test_writes_the_nine_figures_replacing_existing_ones_only_with_force(
        self, tmp_path, capsys
    ):
        mine = tmp_path / "fig22_series_and_pdfs.png"
        mine.write_bytes(b"my own figure")
        assert main(["model-figures", "--quick", "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "fig22_series_and_pdfs.png: exists" in err
        assert mine.read_bytes() == b"my own figure" and sorted(tmp_path.iterdir()) == [mine]
        assert main(["model-figures", "--quick", "--out", str(tmp_path), "--force"]) == 0
        pngs = sorted(p.name for p in tmp_path.glob("*.png"))
        assert [p[:5] for p in pngs] == [f"fig{k}" for k in range(21, 30)]
        assert all((tmp_path / p).stat().st_size > 10_000 for p in pngs)
        assert sorted(p.name for p in tmp_path.iterdir()) == pngs  # no temporary file left


class TestPlan:
    def test_one_new_seed_is_a_top_up_only(self, tmp_path, capsys):
        # one seed cannot separate a seed effect from the law on its own; added to a pilot's
        # seeds (--top-up) it can, so the range opens only there (down to 0: the pilot alone)
        table = tmp_path / "t.csv"
        table.write_text("gamma,mean\n0.6,1\n")
        design = str(Path(__file__).parents[2] / "scenes/sweeps/packing_onset_topup.toml")
        assert main(["plan", str(table), "--design", design, "--seeds", "1"]) == 2
        assert "--seeds: each 2 .. 1000" in capsys.readouterr().err
        # with --top-up, 0 new seeds is the pilot as it is: its own power
        assert main(["plan", str(table), "--design", design, "--seeds", "-1", "--top-up"]) == 2
        assert "--seeds: each 0 .. 1000" in capsys.readouterr().err


class TestGammaC:
    def test_recovers_the_papers_fit(self, tmp_path, capsys):
        # <F>(gamma) built from the paper's own fit (eq. 3 at omega_0 = 5e-4 Hz, gamma_c =
        # 0.645, beta = 1.529) plus a linear branch below gamma_c (from 0.29 to 0.54 gf: a
        # mean force is positive, and the fit is of ln <F>) and 2% noise; gamma_c and beta
        # must lie inside their 95% profile intervals.
        rng = np.random.default_rng(1)
        gamma = np.linspace(0.56, 0.76, 21)
        r = np.clip((gamma - 0.645) / 0.645, 0, None)
        f2 = (22.802 + 2.588 * np.log(5e-4)) / 14.51
        force = f2 * (2.502 + 174.91 * r**1.529) + np.where(
            gamma < 0.645, 3.0 * (gamma - 0.645), 0.0
        )
        force *= 1 + 0.02 * rng.standard_normal(gamma.size)
        table = tmp_path / "fg.csv"
        np.savetxt(table, np.c_[gamma, force], delimiter=",", header="gamma,F_gf")
        # a plain table has no seeds: every row is one packing of one block, and it says so
        assert main(["gamma-c", str(table), "--json", "--n-boot", "0"]) == 0
        fit = json.loads(capsys.readouterr().out)
        assert fit["verdict"] == "transition" and "no seed column" in fit["note"]
        lo, hi = fit["gamma_c"]["lo"], fit["gamma_c"]["hi"]
        assert lo <= 0.645 <= hi and hi - lo < 0.04
        assert fit["beta"]["lo"] <= 1.529 <= fit["beta"]["hi"]

    def test_network_table_sets_the_onset_of_spanning_beside(self, tmp_path, capsys):
        # the same paper-law table, plus a load-split table whose spanning follows a known
        # logistic (half the snapshots at 0.70): gamma_p must hold 0.70
        from experiments.results.causes import SplitRuns

        gamma = np.linspace(0.56, 0.76, 21)
        r = np.clip((gamma - 0.645) / 0.645, 0, None)
        force = 2.5 + 174.91 * r**1.529 + np.where(gamma < 0.645, 3.0 * (gamma - 0.645), 0.0)
        table = tmp_path / "fg.csv"
        np.savetxt(table, np.c_[gamma, force], delimiter=",", header="gamma,F_gf")
        rng = np.random.default_rng(2)
        g = np.repeat(gamma, 4)
        n = np.full(g.size, 8)
        k = rng.binomial(n, 1 / (1 + np.exp(-(g - 0.70) / 0.02)))
        one = np.ones(g.size)
        split = tmp_path / "load_split.csv"
        SplitRuns(g, np.tile(np.arange(4).astype(str), 21), n, k, *(one,) * 5).write(split, "x")
        args = ["gamma-c", str(table), "--n-boot", "0", "--network", str(split)]
        assert main([*args, "--json"]) == 0
        gp = json.loads(capsys.readouterr().out)["gamma_p"]
        assert gp["lo"] <= 0.70 <= gp["hi"]
        assert main([*args, "--out", str(tmp_path / "o")]) == 0
        md = (tmp_path / "o" / "onset.md").read_text()
        assert "Onset of spanning" in md and (tmp_path / "o" / "gamma_c_network.png").is_file()
        # the table was given, not computed: nothing rewrites it
        assert not (tmp_path / "o" / "load_split.csv").exists()
        capsys.readouterr()
        assert main(["gamma-c", str(table), "--network", str(tmp_path / "none")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "no such directory or table" in err


class TestCalibrateCompare:
    def test_round_trip(self, tmp_path, capsys):
        files = []
        for v in ("5e-4", "1e-3"):
            files.append(str(tmp_path / f"v{v}.h5"))
            assert (
                main(
                    [
                        "model",
                        *SMALL,
                        "--duration",
                        "2e5",
                        "--v",
                        v,
                        "--f0",
                        "0.01",
                        "--out",
                        files[-1],
                    ]
                )
                == 0
            )
        calib, sim = tmp_path / "calib.json", tmp_path / "sim.h5"
        assert main(["calibrate", *files, "--out", str(calib), "--simulate", str(sim)]) == 0
        cal = json.loads(calib.read_text())
        assert cal["units"]["k_eff"] == "N/m" and cal["law"].startswith("exponential")
        assert abs(cal["n"] - 10) < 3 * cal["n_err"]  # 3 standard errors
        assert "run_length" not in cal["notes"]  # 2e5 s: thousands of t_c and of events
        capsys.readouterr()
        assert (
            main(["compare", files[1], str(sim), "--json", "--out", str(tmp_path / "cmp.png")]) == 0
        )
        res = json.loads(capsys.readouterr().out.split("\nwrote")[0])
        # the calibrated model reproduces its source within statistical distances
        # (statistical levels: see tests/analysis/test_compare.py)
        assert res["ks_force"] < 0.05 and res["log_spectral_distance"] < 0.16
        assert res["notes"] == []
        assert (tmp_path / "cmp.png").stat().st_size > 10_000

    def test_a_run_too_short_to_trust_says_so(self, tmp_path, capsys):
        # 200 s of the model: ~16 correlation times and ~30 build-ups, both far below the
        # thresholds (analysis.runlength); before, n came with a small error and no word
        short, long = tmp_path / "short.h5", tmp_path / "long.h5"
        assert main(["model", *SMALL[:6], "--duration", "200", "--out", str(short)]) == 0
        assert main(["model", *SMALL, "--out", str(long)]) == 0
        capsys.readouterr()
        calib = tmp_path / "c.json"
        assert main(["calibrate", str(short), "--out", str(calib)]) == 0
        err = capsys.readouterr().err
        assert f"warning: {short}: t_c, dx_c and <F> rest on" in err and "x longer" in err
        assert any("x longer" in n for n in json.loads(calib.read_text())["notes"]["run_length"])
        assert main(["compare", str(short), str(long), "--json"]) == 0
        out = capsys.readouterr()
        notes = json.loads(out.out)["notes"]
        assert notes and all(n.startswith(f"{short}: ") for n in notes)
        assert "rest on" in out.err

    def test_per_run_table(self, tmp_path, capsys):
        files = []
        for v in ("5e-4", "1e-3"):
            files.append(str(tmp_path / f"v{v}.h5"))
            main(["model", *SMALL, "--v", v, "--out", files[-1]])
        assert main(["calibrate", *files, "--per-run", "--out", str(tmp_path / "t.json")]) == 0
        rows = json.loads((tmp_path / "t.json").read_text())
        assert [r["input"] for r in rows] == files and rows[0]["gamma"] is None
        assert (tmp_path / "t.csv").read_text().startswith("input,gamma,")


class TestDemo:
    def test_model_part(self, tmp_path, capsys):
        assert main(["demo", "--no-dem", "--out", str(tmp_path)]) == 0
        out = capsys.readouterr().out
        # build-up rates of the model identify n k0 = 10 N/m exactly
        assert "k_eff (build-ups) = 10 +- 0 N/m" in out
        assert len(list(tmp_path.glob("model_v*.h5"))) == 4
        before = {p: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
        assert main(["demo", "--no-dem", "--out", str(tmp_path)]) == 2  # no silent replacing
        assert "exists; choose another name or add --force" in capsys.readouterr().err
        assert {p: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == before
        assert main(["demo", "--no-dem", "--out", str(tmp_path), "--force"]) == 0

    def test_model_part_explains_its_numbers(self, tmp_path, capsys):
        assert main(["demo", "--no-dem", "--out", str(tmp_path)]) == 0
        out = " ".join(capsys.readouterr().out.split())
        coarse = float(re.search(r"k_eff \(releases\) = ([\d.]+)", out).group(1))
        fine = float(re.search(r"twice as finely, the releases give ([\d.]+) N/m", out).group(1))
        # releases are instantaneous, so their rate is a size over one sample interval: half
        # the interval, twice the rate.  Sizes shrink ~10 % and durations ~6 % at the finer
        # sampling (measured 52 -> 118 N/m at two speeds), hence the band around 2
        assert 1.6 < fine / coarse < 2.6
        assert "and the build-ups still 10 N/m" in out
        # the <F>-against-ln v slope carries its error, and the truth (no ageing: 0) is named
        b, err = (float(x) for x in re.search(r"slope b = (\S+) \+- (\S+) N per", out).groups())
        assert err > 0 and abs(b) < 3 * err  # constant thresholds: <F> independent of v
        assert re.search(r"<F> = [\d.]+ \(\+- [\d.e-]+\) [+-][\d.e-]+ \(\+- [\d.e-]+\) ln v", out)

    def test_in_a_log_no_bar_and_commands_that_make_sense(self, tmp_path, capsys, monkeypatch):
        import glob

        import dem_cell.demo

        real, asked = dem_cell.demo.run_demo, []

        def short_dem(out, *, progress=False, force=False):  # the packaged demo over 0.2 cm
            asked.append(progress)
            return real(
                out,
                progress=progress,
                force=force,
                overrides=("run.revolutions=0.005", "output.snapshot_interval_s=0.1"),
            )

        monkeypatch.setattr(dem_cell.demo, "run_demo", short_dem)
        # 0.2 cm of drive is shorter than the default start-up of a DEM run (3.5 cm), which
        # the demo and `analyze` leave out; here a 0.5 mm one (the rule is tested in
        # tests/experiments/sweeps/test_sweep_commands.py::TestOneStartUpRule)
        monkeypatch.setattr(analysis.series, "DEM_TRANSIENT", 5e-4)
        assert main(["demo", "--out", str(tmp_path)]) == 0
        captured = capsys.readouterr()
        assert asked == [False] and "\r" not in captured.err  # capsys is not a terminal
        suggested = [
            line.split("#")[0].split()[1:]
            for line in captured.out.splitlines()
            if line.strip().startswith("dragcell analyze")
        ]
        assert suggested == [
            ["analyze", f"{tmp_path}/model_v*.h5"],
            ["analyze", f"{tmp_path}/dem_demo.h5"],
        ]
        for argv in suggested:
            files = sorted(glob.glob(argv[1]))
            assert files and main(["analyze", "--json", *files]) == 0
            assert json.loads(capsys.readouterr().out)["refused"] is None
        assert main(["analyze", *glob.glob(f"{tmp_path}/*.h5")]) == 0  # what it used to say
        assert "none, since the runs come from different sources" in capsys.readouterr().out

    @pytest.mark.slow
    def test_with_dem(self, tmp_path, capsys):
        assert main(["demo", "--out", str(tmp_path)]) == 0
        out = capsys.readouterr().out
        assert "DEM drag cell" in out and "dem_demo_photoelastic.png" in out
        assert (tmp_path / "dem_demo.h5").exists()
        assert (tmp_path / "dem_demo_photoelastic.png").exists()


def _subparsers():
    import argparse

    from dragcell.cli import build_parser

    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _help(capsys, argv) -> str:
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--help"])
    assert exit_.value.code == 0
    return capsys.readouterr().out


class TestHelp:
    def test_top_level_help_is_plain_text(self, capsys):
        text = _help(capsys, [])
        assert "``" not in text and ":class:" not in text
        assert "2D granular cell" in text.split("positional arguments")[0]

    @pytest.mark.parametrize("command", sorted(_subparsers()))
    def test_every_command_has_a_description_and_every_option_a_help(self, capsys, command):
        parser = _subparsers()[command]
        assert parser.description, f"{command} has no description"
        text = _help(capsys, [command])
        # argparse prints the description between the usage and the argument lists
        head = text.split("\n\n")[1]
        assert not head.startswith(("positional arguments", "options")), text
        assert "``" not in text
        for action in parser._actions:
            if action.dest == "help":
                continue
            name = "/".join(action.option_strings) or action.dest
            assert action.help, f"{command} {name} has no help"
            default = action.default
            if default in (None, False, []) or isinstance(default, list):
                continue
            # one form for every default: "(default X)", never a bare "(X)"
            assert "default" in action.help, f"{command} {name}: default {default!r} not said"
            for group in re.findall(r"\(([^()]*)\)", action.help):
                bare = group.strip()
                assert not (" " not in bare and (_is_number(bare) or bare == str(default))), (
                    f"{command} {name}: {action.help!r}"
                )

    def test_model_duration_states_its_default_like_the_others(self, capsys):
        text = " ".join(_help(capsys, ["model"]).split())
        assert "recorded time [s] (default 1e5)" in text
        assert "(default 0.5)" in text and "(1e5)" not in text


@pytest.mark.parametrize(
    "name",
    [
        "dragcell.demo",
        "experiments.sweeps.grid",
        "experiments.sweeps.points",
        "experiments.sweeps.progress",
    ],
)
def test_examples(name):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0
