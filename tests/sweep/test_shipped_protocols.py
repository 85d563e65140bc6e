"""The shipped protocols run in the paper's cell, inside the measured quasi-static range."""

from pathlib import Path

import pytest

from dem_cell.scene import scene_from_table
from dem_cell.timescales import quasi_static_factor
from experiments.sweeps.file import load_sweep

SWEEPS = sorted((Path(__file__).parents[2] / "scenes" / "sweeps").glob("*.toml"))


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.stem)
def test_every_point_is_quasi_static_in_the_paper_cell(path):
    sweep = load_sweep(path)
    for point in sweep.points:
        scene = scene_from_table(point.scene)
        # the paper's annulus (Sec. II), never a shrunken cell
        assert (scene.cell.inner_radius, scene.cell.outer_radius) == (0.105, 0.254), point.id
        # inside the range docs/rate.md measured (factor <= 1): a reduced protocol has fewer
        # points and replicas, never a faster drive
        assert quasi_static_factor(scene) <= 1.0 + 1e-12, point.id
        # the same samples per diameter at every rate
        assert scene.output.sample_displacement > 0, point.id
