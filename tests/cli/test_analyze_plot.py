"""``dragcell analyze RUN --plot OUT.png``: one run's figure sheet, written whole, never over."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.image import imread

from analysis.readers import read_series
from analysis.runfile import write_series
from analysis.series import GF, ForceSeries
from analysis.sheet import run_sheet
from dragcell.cli import main


@pytest.fixture
def run(tmp_path):
    """A sawtooth of slow build-ups and fast releases at 1 mm/s, 20 samples per tooth."""
    rng = np.random.default_rng(0)
    t = 0.01 * np.arange(6000)
    tooth = (t % 0.2) / 0.2 + 0.05 * rng.normal(size=t.size)
    return write_series(tmp_path / "run.h5", ForceSeries(t, 0.05 * (1 + tooth), 1e-3, "gauge"))


@pytest.mark.filterwarnings("ignore:default spectral band")
class TestSheet:
    def test_six_panels_as_a_reader_sees_them(self, run):
        series = read_series(run)
        fig = run_sheet(series, label="run.h5")
        fig.canvas.draw()
        assert [ax.get_title(loc="left") for ax in fig.axes] == list("abcdef")
        assert "run.h5" in fig.get_suptitle() and "gf" in fig.get_suptitle()
        # the spectrum names its fit band and the fitted slope, nothing else
        spec = fig.axes[2]
        assert [t.get_text() for t in spec.get_legend().get_texts()][1].startswith("slope")
        # the series is drawn in grams-force: its top is the series' maximum in gf
        (line,) = fig.axes[0].get_lines()
        assert line.get_ydata().max() == pytest.approx(series.force.max() / GF)
        # no line of a log-density panel reaches below the smallest non-empty bin
        for ax in (fig.axes[1], fig.axes[4], fig.axes[5]):
            for ln in ax.get_lines():
                y = np.asarray(ln.get_ydata(), dtype=float)
                assert not np.any(y[np.isfinite(y)] <= 0)


@pytest.mark.filterwarnings("ignore:default spectral band")
class TestPlotOption:
    def test_writes_the_sheet_and_refuses_to_overwrite(self, run, tmp_path, capsys):
        out = tmp_path / "figs" / "sheet.png"
        assert main(["analyze", str(run), "--plot", str(out)]) == 0
        assert imread(out).shape[:2] == (836, 1540)  # 14 x 7.6 in at 110 dpi
        assert f"wrote {out}" in capsys.readouterr().out
        before = out.read_bytes()
        assert main(["analyze", str(run), "--plot", str(out)]) == 2
        assert "exists; choose another name or add --force" in capsys.readouterr().err
        assert out.read_bytes() == before
        assert main(["analyze", str(run), "--plot", str(out), "--force"]) == 0
        assert sorted(p.name for p in out.parent.iterdir()) == ["sheet.png"]  # no temp left

    def test_one_file_only_and_a_known_format(self, run, tmp_path, capsys):
        assert main(["analyze", str(run), str(run), "--plot", str(tmp_path / "s.png")]) == 2
        assert "--plot draws one run; got 2 files" in capsys.readouterr().err
        assert main(["analyze", str(run), "--plot", str(tmp_path / "s.pngx")]) == 2
        assert "unknown image format" in capsys.readouterr().err
        assert list(tmp_path.glob("s.*")) == []
