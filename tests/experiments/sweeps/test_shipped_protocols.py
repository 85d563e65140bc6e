"""The shipped protocols: the full ones in the paper's cell, the quick ones in the demo cell,
all inside the measured quasi-static range; the quick ones quick, with enough points to fit."""

from functools import cache
from pathlib import Path

import pytest

from dem_cell.cost import run_cost
from dem_cell.scene import load_scene
from dem_cell.timescales import quasi_static_factor
from experiments.sweeps.file import load_sweep

SCENES = Path(__file__).parents[3] / "scenes"
SWEEPS = sorted((SCENES / "sweeps").glob("*.toml"))
QUICK = [p for p in SWEEPS if p.stem.endswith("_quick")]
FULL = [p for p in SWEEPS if p not in QUICK]
#: A quick protocol takes at most 2 min on two cores (4 core-minutes): the cost model's
#: estimate (dem_cell/cost.py: steps only) times 3.1, what packing_quick.toml took against it
#: with preparation, Dask and I/O (112 core-s for an estimate of 36; `time dragcell sweep`).
QUICK_CORE_HOURS = 4 / 60 / 3.1
#: The axis each quick protocol scans and the fewest values the report fits on it take: a
#: rate family >= 3 rates (<F> against ln v), a size family >= 3 sizes (<F> ~ a^p), both
#: experiments/comparison/families.py; the gamma_c fit >= 6 packing fractions (analysis.critical).
QUICK_AXES = {  # (scene attribute, fewest distinct values)
    "rate_quick": ("drive.frequency", 3),
    "tracer_quick": ("tracer.diameter", 3),
    "packing_quick": ("disks.packing_fraction", 6),
}


@cache
def _scenes(path):  # building every point's scene is most of this file's time: once each
    return [(p.id, p.scene) for p in load_sweep(path).points]


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.stem)
def test_every_point_is_quasi_static(path):
    for pid, scene in _scenes(path):
        # inside the range docs/rate.md measured (factor <= 1): a reduced protocol has fewer
        # points, shorter runs or a smaller cell, never a faster drive
        assert quasi_static_factor(scene) <= 1.0 + 1e-12, pid
        # the same samples per diameter at every rate
        assert scene.output.sample_displacement > 0, pid


@pytest.mark.parametrize("path", FULL, ids=lambda p: p.stem)
def test_full_protocols_run_in_the_paper_cell(path):
    for pid, scene in _scenes(path):
        # the paper's annulus (Sec. II), never a shrunken cell
        assert (scene.cell.inner_radius, scene.cell.outer_radius) == (0.105, 0.254), pid


@pytest.mark.parametrize("path", QUICK, ids=lambda p: p.stem)
def test_quick_protocols_run_in_the_demo_cell_with_the_papers_disks(path):
    demo, paper = load_scene(SCENES / "demo.toml"), load_scene(SCENES / "paper.toml")
    for pid, scene in _scenes(path):
        assert scene.cell == demo.cell, pid
        # the disks (and so the lengths in diameters) of the paper
        assert scene.disks.diameters == paper.disks.diameters, pid


@pytest.mark.parametrize("path", QUICK, ids=lambda p: p.stem)
def test_quick_protocols_are_quick(path):
    cost = sum(run_cost(scene).core_hours for _, scene in _scenes(path))
    assert cost <= QUICK_CORE_HOURS, f"{cost:.3g} core-hours"


def test_every_quick_protocol_has_enough_points_for_the_report_fits():
    assert sorted(p.stem for p in QUICK) == sorted(QUICK_AXES)
    for path in QUICK:
        (section, name), fewest = QUICK_AXES[path.stem][0].split("."), QUICK_AXES[path.stem][1]
        values = {getattr(getattr(s, section), name) for _, s in _scenes(path)}
        assert len(values) >= fewest, (path.stem, sorted(values))
