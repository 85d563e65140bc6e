"""The report of synthetic sweeps whose laws are known: figures, table verdicts, page."""

from __future__ import annotations

import re

import pytest

from analysis.errors import InputError
from experiments.comparison.claims import comparison, conditions
from experiments.comparison.families import ReportData
from experiments.comparison.run_points import load_points
from experiments.comparison.verdicts import value_range
from experiments.report.figures import FIGURES
from experiments.report.page import write_report


def rows_of(index):
    html = index.read_text()
    table = html[html.index('<table id="comparison-table"') :]
    table = table[: table.index("</table>")]
    out = {}
    for row in re.findall(r"<tr>(.*?)</tr>", table)[1:]:
        cells = [re.sub("<.*?>", "", c) for c in re.findall(r"<td[^>]*>(.*?)</td>", row)]
        out[cells[0]] = cells
    return out


class TestComparison:
    def test_the_built_in_laws_are_recovered(self, synthetic_sweeps):
        data = ReportData(load_points(synthetic_sweeps))
        fit = data.gamma_fit
        assert fit.gamma_c == pytest.approx(0.645, abs=0.02)
        assert fit.beta_ci[0] < 1.53 < fit.beta_ci[1] and fit.beta_ci[1] - fit.beta_ci[0] < 1
        ((slope, err),) = {(round(s, 6), round(e, 6)) for _, s, e in data.rate_slopes[:1]}
        assert slope == pytest.approx(0.18, abs=max(3 * err, 0.05))
        assert all(law.exponent == pytest.approx(1.5, abs=0.2) for _, law, _ in data.size_exponents)

    def test_verdicts_agree_where_the_synthetic_truth_is_the_papers(self, synthetic_sweeps):
        rows = {r.quantity: r for r in comparison(ReportData(load_points(synthetic_sweeps)))}
        for quantity in (
            "critical packing fraction γ_c",
            "exponent β of <F> ~ (γ − γ_c)^β",
            "spectral exponent (log-log slope of P(f) at high f)",
            "tail of P(F/<F>)",
            "correlation length Δx_c = v t_c",
            "growth of <F> with tracer diameter a",
            "growth of <F> with rate ω",
        ):
            assert rows[quantity].verdict == "agree", rows[quantity]
        # the synthetic force is built from AR(1) series whose increments are nearly
        # independent, so a run of strictly falling samples is typically one step long: the
        # durations are unresolved, and that row alone is not judged
        durations = rows.pop("avalanche duration distribution")
        assert durations.verdict == "not measured"
        assert durations.dem.startswith("not measurable at this sampling: releases last 1 ")
        assert len(rows) == 10 and all(r.verdict in ("agree", "disagree") for r in rows.values())

    def test_missing_axes_are_not_measured(self, synthetic_sweeps):
        rows = {r.quantity: r for r in comparison(ReportData(load_points(synthetic_sweeps[1:])))}
        assert rows["critical packing fraction γ_c"].verdict == "not measured"
        assert "packing-fraction axis" in rows["critical packing fraction γ_c"].note


class TestConditions:
    @pytest.mark.parametrize(
        "values, text",
        [([4.93, 4.93], "4.93"), ([4.931, 4.934], "4.93"), ([4.9, 5.1], "4.9–5.1"), ([7.0], "7")],
    )
    def test_a_range_with_equal_ends_is_one_value(self, values, text):
        assert value_range(values) == text

    def test_runs_of_one_length_state_one_drive(self, synthetic_sweeps):
        # every synthetic run drives 1 cm, so the sentence must not read "x–x"
        text = conditions(ReportData(load_points(synthetic_sweeps[2:])))
        drive = re.search(r"analysed drive (\S+) disk diameters", text).group(1)
        assert "–" not in drive and float(drive) > 0


class TestFigures:
    def test_the_spectra_gamma_key_covers_no_data(self, synthetic_sweeps):
        from experiments.report.figures import fig_spectra_gamma

        fig = fig_spectra_gamma(ReportData(load_points(synthetic_sweeps[:1])))
        fig.canvas.draw()
        assert all(ax.get_legend() is None for ax in fig.axes)
        (key,) = fig.legends
        assert len(key.get_texts()) == 13  # one entry per packing fraction
        box = key.get_window_extent()
        assert not any(box.overlaps(ax.get_window_extent()) for ax in fig.axes)


class TestWriteReport:
    def test_every_figure_is_drawn_or_skipped_with_a_reason(self, synthetic_report):
        html = synthetic_report.read_text()
        out = synthetic_report.parent
        for spec in FIGURES:
            if spec.name == "network":  # synthetic runs have no DEM snapshots
                assert re.search(r'id="fig-network">.*not drawn — the runs hold no snapshots', html)
            else:
                assert f'<img src="{spec.name}.png"' in html
                assert (out / f"{spec.name}.png").stat().st_size > 5000
        assert len(rows_of(synthetic_report)) == 11
        assert (out / "summary-0.csv").exists() and 'href="summary-2.csv"' in html

    def test_only_a_reduced_set_is_drawn_from_one_sweep(self, synthetic_sweeps, tmp_path):
        index = write_report(synthetic_sweeps[2:], tmp_path / "r")
        html = index.read_text()
        assert '<img src="mean_size.png"' in html
        assert re.search(r'id="fig-mean_gamma">.*not drawn — needs a packing-fraction', html)
        assert not (tmp_path / "r" / "mean_gamma.png").exists()

    def test_a_report_is_replaced_only_with_force_keeping_a_users_files(
        self, synthetic_sweeps, tmp_path
    ):
        out = tmp_path / "r"
        write_report(synthetic_sweeps[2:], out)
        (out / "notes.txt").write_text("mine")
        (out / "mean_size.png").write_bytes(b"edited")
        before = sorted(p.name for p in out.iterdir())
        with pytest.raises(InputError, match="holds an earlier report; add --force"):
            write_report(synthetic_sweeps[2:], out)
        assert sorted(p.name for p in out.iterdir()) == before
        with pytest.warns(UserWarning, match="mean_size.png: edited since it was written"):
            write_report(synthetic_sweeps[2:], out, force=True)
        assert (out / "notes.txt").read_text() == "mine"  # never deleted: not ours
        assert (out / "mean_size.png").read_bytes() != b"edited"
        assert [p.name for p in tmp_path.iterdir()] == ["r"]
        (tmp_path / "mine").mkdir()
        (tmp_path / "mine" / "thesis.tex").write_text("x")
        with pytest.raises(InputError, match="holds no dragcell report"):
            write_report(synthetic_sweeps[2:], tmp_path / "mine")
        with pytest.raises(InputError, match="not a sweep output directory"):
            write_report([tmp_path / "mine"], tmp_path / "r2")
        assert not (tmp_path / "r2").exists()
