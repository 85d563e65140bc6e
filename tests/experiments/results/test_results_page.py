"""The results page: what it shows, what it replaces, and its family-wise rule (Holm)."""

import math
import shutil

import pytest

from analysis.errors import InputError
from experiments.comparison.verdicts import Row, Verdict
from experiments.results import friction, onset, packing
from experiments.results.page import (
    GENERATOR,
    RATE_COMMAND,
    family_text,
    summary_text,
    write_results,
)
from experiments.sweeps.execution import run_sweep
from experiments.sweeps.file import load_sweep


@pytest.fixture(scope="module")
def runs(tmp_path_factory, tiny_scene):
    """A runs directory with a three-point "packing" sweep of the model stand-in."""
    root = tmp_path_factory.mktemp("programme")
    shutil.copyfile(tiny_scene, root / "tiny.toml")
    (root / "packing.toml").write_text(
        'name = "packing"\nbase = "tiny.toml"\npoint = "model"\n[set]\n'
        '"run.displacement_cm" = 5.0\n[axes]\ngamma = [0.64, 0.68, 0.72]\n'
    )
    run_sweep(load_sweep(root / "packing.toml"), root / "runs" / "packing", workers=1)
    return root / "runs"


def test_the_page_shows_what_ran_what_did_not_and_the_files_it_rests_on(runs, tmp_path):
    out = tmp_path / "results"
    page = write_results(
        runs,
        out,
        sections=(friction.section, packing.section, onset.section),
    ).read_text()
    assert page.startswith(GENERATOR)
    # three packing fractions are too few for a transition: said in the table, not fitted
    assert "| critical packing fraction γ_c | 0.645 | — | **not measured** |" in page
    assert "## In short" in page and "not measured" in page.split("## Paper against DEM")[0]
    assert "| packing | gamma sweep (first mu_b fit, superseded) | 3 of 3 |" in page
    assert "| tracer | tracer-size sweep | not run | — |" in page
    assert "sweep friction not run yet" in page
    # a section with no data names the command that measures it, never an old number
    assert "dragcell sweep scenes/sweeps/friction.toml --out RUNS/friction" in page
    assert f"Measure it with `{RATE_COMMAND}`" in page and "Superseded" not in page
    # the superseded sweeps' commands are not listed for a rerun
    assert "scenes/sweeps/packing.toml --out" not in page.split("## Cost and how")[1]
    assert (out / "packing-summary.csv").read_text().startswith("point,status")
    assert (out / "report" / "index.html").is_file()
    # a second run replaces the first only with force, and leaves no temporary directory
    with pytest.raises(InputError, match="holds earlier results; add --force"):
        write_results(runs, out, sections=(packing.section,))
    (out / "results.md").write_text((out / "results.md").read_text() + "my edit\n")
    with pytest.warns(UserWarning, match="results.md: edited since it was written"):
        write_results(runs, out, sections=(packing.section,), force=True)
    assert "plate friction" not in (out / "results.md").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_a_directory_that_is_not_a_results_page_is_never_replaced(runs, tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    with pytest.raises(InputError, match="not a results directory"):
        write_results(runs, tmp_path / "mine", sections=())
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep"
    with pytest.raises(InputError, match="no such runs directory"):
        write_results(tmp_path / "nope", tmp_path / "r", sections=())


def test_the_command_fails_in_one_line_on_a_missing_runs_directory(tmp_path, capsys):
    from dragcell.cli import main

    assert main(["results", str(tmp_path / "nope"), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such runs directory" in err


def row(q, verdict, p, null="h0"):
    return Row(q, "paper", "dem", Verdict(verdict), "note", p, null)


class TestFamily:
    def test_holm_decides_which_verdicts_stand(self):
        # m = 4 tests, p = 0.001, 0.02, 0.04, 0.5.  Holm: 4 x 0.001 = 0.004 (stands);
        # 3 x 0.02 = 0.06 > 0.05, so the second verdict falls, and every later one with it.
        rows = [
            row("a", "disagree", 0.001),
            row("b", "agree", 0.02),
            row("c", "disagree", 0.04),
            row("d", "inconclusive", 0.5, ""),
            Row("e", "paper", "dem", Verdict.INCONCLUSIVE, "AICc ranking"),
        ]
        text = family_text(rows)
        lines = {
            ln.split(" | ")[0].lstrip("| "): ln for ln in text.splitlines() if ln.startswith("| ")
        }
        assert "| 0.001 | 0.004 | stands |" in lines["a"]
        assert "| 0.02 | 0.06 | **inconclusive under Holm** |" in lines["b"]
        assert "| 0.04 | 0.08 | **inconclusive under Holm** |" in lines["c"]
        assert "inconclusive (rejects nothing)" in lines["d"]
        assert "4 rows are tests" in text and "2 of them fall" in text
        assert text.endswith("nothing measured): e.")

    def test_no_tests(self):
        assert "no family" in family_text([Row("e", "p", "d", Verdict.AGREE, "n", math.nan)])


def test_studies_annotate_the_rows_and_ageing_results_get_their_section(runs, tmp_path):
    import csv
    import json

    mine = tmp_path / "runs"
    shutil.copytree(runs, mine)
    (mine / "studies").mkdir()
    with open(mine / "studies" / "ingredients.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, ["label", "mean_ok", "within_noise"])
        w.writeheader()
        w.writerows(
            [
                {"label": "default", "mean_ok": "True", "within_noise": "True"},
                {"label": "no_pin", "mean_ok": "False", "within_noise": "False"},
            ]
        )
    (mine / "ageing").mkdir()
    holds = [0.3, 3.0, 30.0, 300.0]
    (mine / "ageing" / "seed1.json").write_text(
        json.dumps(
            {
                "hold": holds,
                "peak": [1.2] * 4,
                "steady": 1.0,
                "steady_peak": 1.2,
                "noise": 0.05,
                "windows": 10,
                "window": 1.0,
                "slope": 0.0,
                "stopped": 1.0,
                "held": [0.9] * 4,
                "relaxation": 0.0,
            }
        )
    )
    out = tmp_path / "results"
    page = write_results(mine, out, sections=(packing.section, onset.section)).read_text()
    row = next(line for line in page.splitlines() if line.startswith("| critical packing"))
    flagged = "Not shown within one run's noise on <F> [mN]: ingredients (docs/ingredients.md)"
    assert f"{flagged}: no_pin." in row
    assert "**1 of 1 packings flat**" in page
    assert (out / "studies" / "ingredients.csv").is_file()
    assert (out / "ageing" / "seed1.json").is_file()


def test_the_summary_names_each_disagreeing_claim_once_with_its_family_wise_standing():
    # one claim at three conditions (two disagree) and one single claim: Holm over the four
    # p-values is analytic (4 x 0.001 = 0.004 and 3 x 0.002 = 0.006 stand at 5 %; the single
    # claim's 2 x 0.04 = 0.08 does not), and the agreeing condition is counted, not listed
    model = "calibrated failure model"
    rows = [
        Row(f"{model} (γ = 0.56)", "reproduces", "worst KS 0.35", Verdict.DISAGREE, "", 0.001),
        Row(f"{model} (γ = 0.64)", "reproduces", "worst KS 0.30", Verdict.DISAGREE, "", 0.002),
        Row(f"{model} (γ = 0.70)", "reproduces", "all within", Verdict.AGREE, "", 0.5),
        Row("tail of P(F/<F>)", "exponential", "CV 0.79", Verdict.DISAGREE, "", 0.04),
    ]
    text = summary_text(rows)
    assert text.startswith("Of 4 claims of the paper: 1 agree, 3 disagree")
    bullets = [line for line in text.splitlines() if line.startswith("- ")]
    assert len(bullets) == 2
    assert bullets[0].startswith(f"- **{model}** (stands under Holm): at 2 of 3 conditions;")
    assert "γ = 0.56: worst KS 0.35; γ = 0.64: worst KS 0.30" in bullets[0]
    assert bullets[1].startswith("- **tail of P(F/<F>)** (inconclusive under Holm): DEM CV 0.79")
