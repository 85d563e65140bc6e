"""The causes section: the load split of snapshot runs and the cost of slide-hold-slide."""

import re

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.onset import Interval
from dem_cell.runner import run_scene
from dem_cell.scene import load_scene
from experiments.comparison.run_points import RunPoint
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


@pytest.fixture(scope="module")
def split(onset_points):
    return causes.split_runs(onset_points)


def test_split_table(split):
    (row,) = causes.split_rows(split)
    # gamma, 2 runs, 2 x 10 snapshots (0.2 s apart over ~2.1 s of drive)
    assert row[:3] == ["0.7", "2", "20"]
    plate, walls, outside = (float(c.split(" ± ")[0]) for c in row[3:6])
    # the shares are of the summed drag, so with the contact-torque term they sum to ~1
    # (that term is a lever of a/2 over r_T on the tangential contact forces: < 15 % here)
    assert abs(plate + walls + outside - 1) < 0.15
    assert 0 <= float(row[6]) <= 1


def test_split_table_round_trips_and_refuses_other_tables(split, tmp_path):
    path = tmp_path / "load_split.csv"
    split.write(path, "a test")
    back = causes.read_split(path)
    assert np.array_equal(back.seed, split.seed) and np.allclose(back.drag, split.drag, rtol=1e-5)
    assert path.read_text().startswith("# load split of a test")
    bad = tmp_path / "bad.csv"
    bad.write_text("gamma,mean\n0.6,1\n")
    with pytest.raises(InputError, match="no column"):
        causes.read_split(bad)


def test_network_sets_the_onset_of_spanning_beside_gamma_c():
    # a known logistic: half the snapshots span at 0.60 (analysis/test_percolation checks the
    # estimator's coverage; here the text must carry it and compare it with gamma_c)
    rng = np.random.default_rng(5)
    g = np.repeat(np.round(np.arange(0.50, 0.701, 0.02), 3), 5)
    n = np.full(g.size, 7)
    k = rng.binomial(n, 1 / (1 + np.exp(-(g - 0.60) / 0.02)))
    one = np.ones(g.size)
    split = causes.SplitRuns(
        g,
        np.tile(np.arange(5).astype(str), 11),
        n,
        k,
        1e-2 * one,
        0.8 * one,
        0.0 * one,
        0.2 * one,
        20 * one,
    )
    far = Interval("gamma_c", np.nan, 0.40, 0.52, True, False, 0.52, (0.4, 0.7), g, g)
    text, fig = causes.network(split, gamma_c=far, n_boot=0)
    lo, hi = map(float, re.search(r"γ_p [0-9.]+ \[([0-9.]+), ([0-9.]+)\]", text).groups())
    assert lo <= 0.60 <= hi and "do not overlap" in text and fig is not None


def test_section_prices_the_paper_protocol():
    body = causes.section([]).body
    assert "Not measured yet" in body and "1135000 steps, ~1.6 core-hours" in body
