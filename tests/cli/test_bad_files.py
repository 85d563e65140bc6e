"""Bad files: one line naming the file, exit status 2, no traceback (issue 12, section 2).

Each case is a file a user may really hand over: cut short by a full disk or a copy, written
by another tool in our format, still being written, or valid but unusual.
"""

import json
import shutil
import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest

from dragcell.cli import main

MODEL = ["model", "--n", "10", "--duration", "3000", "--sample-dt", "0.5"]


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A valid model run file."""
    path = tmp_path_factory.mktemp("good") / "good.h5"
    assert main([*MODEL, "--out", str(path)]) == 0
    return path


def _variant(good, tmp_path, name, edit):
    path = tmp_path / name
    shutil.copy(good, path)
    with h5py.File(path, "a") as h5:
        edit(h5)
    return path


def one_line_error(capsys, argv, *needles):
    """Run ``dragcell ARGV``; check exit 2 and one stderr line naming every needle."""
    capsys.readouterr()
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("dragcell: error: "), err
    for needle in needles:
        assert str(needle) in err, err
    return err


@pytest.fixture
def truncated(good, tmp_path):
    path = tmp_path / "cut.h5"
    data = good.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    return path


class TestTruncated:
    @pytest.mark.parametrize(
        "command",
        [
            ["analyze", "{f}"],
            ["show", "{f}", "--out", "{d}/x.png"],
            ["calibrate", "{f}", "--out", "{d}/c.json"],
            ["compare", "{f}", "{good}"],
        ],
    )
    def test_every_reader_says_truncated(self, capsys, truncated, good, tmp_path, command):
        argv = [a.format(f=truncated, d=tmp_path, good=good) for a in command]
        one_line_error(capsys, argv, truncated, "truncated or damaged")
        assert not list(tmp_path.glob("x.png")) and not list(tmp_path.glob("c.json*"))


class TestMalformed:
    def test_no_series_group(self, capsys, good, tmp_path):
        bad = _variant(good, tmp_path, "bad.h5", lambda h5: h5.__delitem__("series"))
        one_line_error(capsys, ["analyze", bad], bad, "no /series group")

    def test_no_force_dataset(self, capsys, good, tmp_path):
        bad = _variant(good, tmp_path, "bad.h5", lambda h5: h5.__delitem__("series/force"))
        one_line_error(capsys, ["analyze", bad], bad, "no /series/force dataset")

    def test_string_force(self, capsys, good, tmp_path):
        def edit(h5):
            n = h5["series/time"].shape[0]
            del h5["series/force"]
            h5["series/force"] = np.array([b"1.0"] * n)
            h5["series/force"].attrs["units"] = "N"

        bad = _variant(good, tmp_path, "bad.h5", edit)
        one_line_error(capsys, ["analyze", bad], bad, "series/force holds", "not numbers")

    def test_malformed_parameters_json(self, capsys, good, tmp_path):
        bad = _variant(
            good, tmp_path, "bad.h5", lambda h5: h5.attrs.__setitem__("parameters", "{not json")
        )
        one_line_error(capsys, ["analyze", bad], bad, "'parameters' is not valid JSON")

    def test_bad_series_names_the_file(self, capsys, good, tmp_path):
        def edit(h5):
            force = h5["series/force"]
            force[5] = np.nan

        bad = _variant(good, tmp_path, "bad.h5", edit)
        one_line_error(capsys, ["analyze", bad], bad, "non-finite", "first at sample 5")

    def test_a_directory(self, capsys, tmp_path):
        one_line_error(capsys, ["analyze", tmp_path], tmp_path, "is a directory")

    def test_huge_gf_value_is_refused_without_overflow(self, capsys, tmp_path):
        log = tmp_path / "log.csv"
        rows = [f"{0.5 * i},{1e308 if i == 3 else 1 + np.sin(i):.6g}" for i in range(64)]
        log.write_text("time_s,force\n" + "\n".join(rows))
        with np.errstate(all="raise"):  # no overflow on the way to the message
            one_line_error(
                capsys,
                ["analyze", log, "--speed", "1e-3", "--json"],
                log,
                "force reaches 9.81e+305 N",
                "check the force unit",
            )


class TestCompare:
    def test_unknown_figure_format_refused_before_any_work(self, capsys, good, tmp_path):
        one_line_error(
            capsys,
            ["compare", good, good, "--out", tmp_path / "o.xyz"],
            "o.xyz",
            "unknown image format '.xyz'",
            ".png",
        )

    def test_run_file_against_a_gauge_log_without_speed(self, capsys, good, tmp_path):
        """Two valid files, one speed unknown: both spectra stay in frequency (no mixed axes)."""
        with h5py.File(good) as h5:
            t, f = h5["series/time"][()], h5["series/force"][()]
        log = tmp_path / "log.csv"
        np.savetxt(log, np.c_[t, f], delimiter=",", header="time_s,force", comments="")
        out = tmp_path / "overlay.png"
        assert main(["compare", str(good), str(log), "--force-unit", "N", "--out", str(out)]) == 0
        assert out.stat().st_size > 0


class TestBeingWritten:
    def test_a_model_part_held_by_its_writer(self, capsys, good, tmp_path):
        part = tmp_path / "run.h5.part"
        shutil.copy(good, part)
        holder = textwrap.dedent(f"""
            import h5py, sys, time
            f = h5py.File({str(part)!r}, "a")
            print("open", flush=True)
            sys.stdin.read()
        """)
        proc = subprocess.Popen(
            [sys.executable, "-c", holder], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )
        try:
            assert proc.stdout.readline().strip() == "open"
            for argv in (["analyze", part], ["show", part, "--out", tmp_path / "x.png"]):
                one_line_error(capsys, argv, part, "being written by a running process")
        finally:
            proc.communicate("")


class TestNoSilentOverwrite:
    """Every command that writes a file refuses an existing one unless given --force."""

    def test_model_over_an_existing_run(self, capsys, good, tmp_path):
        out = tmp_path / "run.h5"
        shutil.copy(good, out)
        before = out.read_bytes()
        one_line_error(capsys, [*MODEL, "--seed", "3", "--out", out], out, "exists", "--force")
        assert out.read_bytes() == before
        assert main([*MODEL, "--seed", "3", "--out", str(out), "--force"]) == 0
        assert out.read_bytes() != before

    def test_calibrate_simulate_over_an_existing_file(self, capsys, good, tmp_path):
        sim = tmp_path / "sim.h5"
        sim.write_text("keep")
        one_line_error(
            capsys,
            ["calibrate", good, "--out", tmp_path / "c.json", "--simulate", sim],
            sim,
            "exists",
        )
        assert sim.read_text() == "keep" and not (tmp_path / "c.json").exists()

    def test_calibrate_json_and_compare_and_show(self, capsys, good, tmp_path):
        for name, argv in (
            ("c.json", ["calibrate", good, "--out"]),
            ("o.png", ["compare", good, good, "--out"]),
            ("s.png", ["show", good, "--out"]),
        ):
            target = tmp_path / name
            target.write_text("keep")
            one_line_error(capsys, [*argv, target], target, "exists")
            assert target.read_text() == "keep"

    def test_show_into_a_directory_names_a_file(self, capsys, good, tmp_path):
        one_line_error(
            capsys,
            ["show", good, "--out", tmp_path],
            tmp_path,
            "is a directory",
            tmp_path / "figure.png",
        )


def test_calibrate_writes_valid_json_with_null_and_reasons(tmp_path, capsys):
    # one noisy run at one speed: no chi-square (coarse estimator) and a stated k_eff error
    from analysis.runfile import write_series
    from analysis.series import ForceSeries

    rng = np.random.default_rng(0)
    good = tmp_path / "model.h5"
    assert main([*MODEL, "--v", "1e-3", "--out", str(good)]) == 0
    with h5py.File(good) as h5:
        t, f = h5["series/time"][()], h5["series/force"][()]
    noisy = write_series(
        tmp_path / "noisy.h5",
        ForceSeries(
            t, f + rng.normal(0, 2e-3, f.size), 1e-3, "gauge", {"note": "model plus noise"}
        ),
    )
    out = tmp_path / "c.json"
    assert main(["calibrate", str(noisy), "--out", str(out)]) == 0

    def refuse(constant):
        raise ValueError(f"{constant} is not JSON")

    cal = json.loads(out.read_text(), parse_constant=refuse)
    assert cal["method"] == "coarse" and cal["chi2"]["exponential"] is None
    assert "no residual" in cal["notes"]["chi2"]
    assert cal["k_eff_err"] > 0 and "bootstrap" in cal["notes"]["k_eff_err"]
    assert capsys.readouterr().out.count("k_eff = ") == 1
