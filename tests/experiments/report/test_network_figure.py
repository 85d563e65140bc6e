"""The report's network figure on real DEM snapshots: three network panels, one photoelastic."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from dem_cell.runner import run_scene
from dem_cell.scene import load_scene
from experiments.report.figures import fig_network
from experiments.sweeps.grid import GAMMA

#: On the tiny scene: 0.2 cm of drive with a snapshot every 0.2 s (three).
OVERRIDES = ["output.snapshot_interval_s=0.2", "run.displacement_cm=0.2"]


@dataclass
class Point:
    path: Path
    gamma: float

    def axis(self, key: str) -> float:
        assert key == GAMMA
        return self.gamma


@dataclass
class Family:
    points: list


class Data:
    """Just what ``fig_network`` reads of a ReportData: one packing-fraction family."""

    def __init__(self, points):
        self.fam = Family(points)

    def family(self, axis, min_values=2):
        return self.fam if axis == GAMMA else None


@pytest.mark.filterwarnings("ignore:.*not quasi-static")
def test_network_figure_gains_a_photoelastic_panel(tmp_path, tiny_scene):
    run = run_scene(load_scene(tiny_scene, OVERRIDES), tmp_path / "tiny.h5")
    fig = fig_network(Data([Point(run, g) for g in (0.66, 0.68, 0.70)]))
    axes = fig.axes
    assert len(axes) == 4 and not axes[0].images and len(axes[-1].images) == 1
    assert "photoelastic" in axes[-1].get_title() and "0.7" in axes[-1].get_title()
    image = axes[-1].images[0].get_array()
    assert image.shape == (800, 800, 3) and image.max() > 0
