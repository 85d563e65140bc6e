"""experiments.plan: a top-up reuses the (gamma, seed) points its pilot has already run."""

from pathlib import Path

import numpy as np

from analysis.design import new_packings
from experiments.plan import read_pilot, seed_label
from experiments.sweeps.file import load_sweep
from experiments.sweeps.grid import GAMMA, replica_seed

ROOT = Path(__file__).parents[2]


def test_a_top_up_costs_only_the_points_its_pilot_has_not_run():
    # packing_onset_topup.toml ran its 3 replicas at all 16 gamma (the committed table): its
    # own seeds at 3 replicas are all made already, a 4th replica is 16 new runs, and a new
    # root seed is new everywhere.  The summary table stores seeds as floats, so the match
    # must survive that rounding (seed_label).
    pilot = read_pilot([ROOT / "docs/results/packing_onset_topup-summary.csv"])
    design = load_sweep(ROOT / "scenes/sweeps/packing_onset_topup.toml")
    gamma = np.array(sorted(dict(design.axes)[GAMMA]), dtype=float)
    assert len(pilot.made) == 48 and pilot.runs.n == 48

    def new(root, replicas):
        labels = [seed_label(replica_seed(root, k)) for k in range(replicas)]
        return new_packings(gamma, labels, pilot.made)[0].size

    assert new(design.seed, 3) == 0
    assert new(design.seed, 4) == gamma.size
    assert new(design.seed + 1, 2) == 2 * gamma.size
