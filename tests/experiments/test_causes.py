"""The causes section: the load split of snapshot runs and the cost of slide-hold-slide."""

import pytest

from dem_cell.runner import run_scene
from dem_cell.scene import load_scene
from experiments.report.data import RunPoint
from experiments.results import causes
from experiments.sweeps.layout import Status


@pytest.fixture(scope="module")
def onset_points(tmp_path_factory, tiny_scene):
    """One tiny-scene run, standing in for two packings of the snapshot sweep."""
    scene = load_scene(tiny_scene, ["output.snapshot_interval_s=0.2"])
    path = run_scene(scene, tmp_path_factory.mktemp("onset") / "r.h5")
    rec = {"scene": {"disks": {"packing_fraction": 0.7}}}
    return [
        RunPoint(causes.SPLIT_SWEEP, f"gamma0.7_r{r}", Status.OK, rec | {"seed": r}, path, 0.0)
        for r in (1, 2)
    ]


def test_split_table(onset_points):
    (row,) = causes.split_rows(onset_points)
    # gamma, 2 runs, 2 x 10 snapshots (0.2 s apart over ~2.1 s of drive)
    assert row[:3] == ["0.7", "2", "20"]
    plate, walls, outside = (float(c.split(" ± ")[0]) for c in row[3:6])
    # the shares are of the summed drag, so with the contact-torque term they sum to ~1
    # (that term is a lever of a/2 over r_T on the tangential contact forces: < 15 % here)
    assert abs(plate + walls + outside - 1) < 0.15
    assert 0 <= float(row[6].split(" ± ")[0]) <= 1


def test_section_prices_the_paper_protocol():
    body = causes.section([]).body
    assert "Not measured yet" in body and "1135000 steps, ~1.6 core-hours" in body
