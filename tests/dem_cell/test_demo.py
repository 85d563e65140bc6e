"""The demo's picture: labelled pin and tracer, a true scale bar, and a caption saying so."""

from __future__ import annotations

import pytest
from matplotlib.image import imread
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

from dem_cell.demo import SCALE_BAR, picture_caption, save_demo_picture
from dem_cell.picture import read_snapshot
from dragcell.cli import main


@pytest.fixture(scope="module")
def run(tmp_path_factory, tiny_scene):
    out = tmp_path_factory.mktemp("pic") / "run.h5"
    assert (
        main(["run", str(tiny_scene), "--set", "run.displacement_cm=0.2", "--out", str(out)]) == 0
    )
    return out


def test_picture_and_caption(run, tmp_path, monkeypatch):
    drawn = {}
    real = AnchoredSizeBar.__init__

    def spy(self, transform, size, label, *args, **kw):  # what the bar claims to measure
        drawn.update(size=size, label=label)
        real(self, transform, size, label, *args, **kw)

    monkeypatch.setattr(AnchoredSizeBar, "__init__", spy)
    png, caption = save_demo_picture(run, tmp_path / "pic.png")
    assert imread(png).shape[:2] == (962, 832)  # 6.4 x 7.4 in at 130 dpi
    # the bar is SCALE_BAR long in data coordinates, which are metres (plot_photoelastic)
    assert drawn["size"] == SCALE_BAR and drawn["label"] == f"{100 * SCALE_BAR:g} cm"
    _, attrs, cell = read_snapshot(run)
    assert caption == picture_caption(attrs, cell)
    for words in ("stirring pin", "tracer on the force gauge", "Scale bar 5 cm", "force chains"):
        assert words in caption
    assert (
        f"r = {100 * cell['inner_radius']:.3g} and {100 * cell['outer_radius']:.3g} cm" in caption
    )
    assert [p.name for p in tmp_path.iterdir()] == ["pic.png"]  # nothing half-written beside it
