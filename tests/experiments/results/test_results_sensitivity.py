"""Each verdict row names the settings and ingredients that move its observables beyond noise."""

from __future__ import annotations

import csv
import doctest

import pytest

from analysis.errors import InputError
from experiments.comparison.verdicts import Row, Verdict
from experiments.results import sensitivity
from experiments.results.sensitivity import annotate, read_studies, sensitivity_text


def _table(path, rows):
    """A study CSV as ``dragcell accuracy`` writes it: label, {obs}_ok, within_noise."""
    keys = ["label", *(f"{k}_ok" for k in ("mean", "ln_k_eff", "psd_exponent")), "within_noise"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        for label, bad in rows:
            w.writerow(
                {
                    "label": label,
                    **{f"{k}_ok": str(k not in bad) for k in ("mean", "ln_k_eff", "psd_exponent")},
                    "within_noise": str(not bad),
                }
            )
    return path


@pytest.fixture
def studies(tmp_path):
    d = tmp_path / sensitivity.STUDIES_DIR
    d.mkdir()
    _table(d / "accuracy.csv", [("default", ()), ("iterations5", ("ln_k_eff",))])
    _table(d / "ingredients.csv", [("default", ()), ("no_pin", ("mean",)), ("gauge40", ())])
    return read_studies(tmp_path)


def test_a_row_lists_exactly_the_settings_beyond_noise_on_its_observables(studies):
    # k_eff rests on ln_k_eff: only iterations5 moves it; <F> rows on mean: only no_pin
    assert sensitivity_text("k_eff from releases (force drops)", studies) == (
        "Not shown within one run's noise on ln k_eff: accuracy (docs/accuracy.md): iterations5."
    )
    assert sensitivity_text("exponent p of <F> ~ a^p", studies) == (
        "Not shown within one run's noise on <F> [mN]: ingredients (docs/ingredients.md): no_pin."
    )


def test_a_row_no_setting_moves_says_so_and_an_untested_one_is_left_alone(studies):
    assert sensitivity_text("spectral exponent (log-log slope)", studies) == (
        "No tested setting or ingredient is flagged on exponent (each within one run's "
        "noise, or a bias too small to resolve)."
    )
    # tail CV is not in these tables: nothing is said rather than a false "none"
    assert sensitivity_text("tail of P(F/<F>)", studies) == ""
    assert sensitivity_text("a quantity no study maps", studies) == ""


def test_annotate_appends_to_the_note_and_leaves_the_rest(studies):
    rows = [
        Row("k_eff from releases", "p", "d", Verdict.AGREE, "criterion."),
        Row("tail of P(F/<F>)", "p", "d", Verdict.AGREE, "criterion."),
    ]
    out = annotate(rows, studies)
    assert (
        out[0].note == "criterion.  Not shown within one run's noise on ln k_eff: "
        "accuracy (docs/accuracy.md): iterations5."
    )
    assert out[1] == rows[1] and annotate(rows, []) == rows


def test_no_studies_directory_is_no_table(tmp_path):
    assert read_studies(tmp_path) == []


def test_a_csv_that_is_not_a_study_is_refused(tmp_path):
    d = tmp_path / sensitivity.STUDIES_DIR
    d.mkdir()
    (d / "x.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="x.csv: not a study table"):
        read_studies(tmp_path)


def test_docstring_examples():
    result = doctest.testmod(sensitivity)
    assert result.attempted > 0 and result.failed == 0
