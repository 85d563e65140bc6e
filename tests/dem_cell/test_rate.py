"""Rate independence inside the measured quasi-static range (slow: ~1 min on one core).

The packaged demo scene at its own rate f and at f/2, same seed, over the same half revolution
(21 cm) and the same samples per diameter: in displacement units the mean and standard
deviation of the gauge force must agree within 3 combined block-bootstrap standard errors, and
both runs must be inside the measured quasi-static range.  ``dragcell rate-study``
(``docs/rate.md``) is the full measurement, in the paper cell, on six seeds.
"""

import numpy as np
import pytest

from analysis.readers import read_series
from dem_cell.runner import run_scene
from dem_cell.scene import load_scene
from dem_cell.timescales import quasi_static_factor


def stats(path, scene, rng):
    s = read_series(path)
    x = s.extra["plate_angle"] * scene.tracer.orbit_radius
    force = s.force[x > 2 * scene.disks.diameters[1]]  # drop the start-up transient
    block = max(1, int(2 * scene.disks.diameters[1] / (x[1] - x[0])))  # blocks of two diameters
    nb = force.size // block
    blocks = force[: nb * block].reshape(nb, block)
    boot = blocks[rng.integers(0, nb, size=(400, nb))].reshape(400, -1)
    return (
        force.mean(),
        boot.mean(axis=1).std(),
        force.std(),
        boot.std(axis=1).std(),
        quasi_static_factor(scene),
    )


@pytest.mark.slow
def test_force_statistics_independent_of_rate(tmp_path):
    rng = np.random.default_rng(0)
    out = []
    f = load_scene(None).drive.frequency
    for rate in (f, f / 2):
        scene = load_scene(
            None,
            [f"drive.frequency_hz={rate!r}", "run.revolutions=0.5", "output.snapshot_interval_s=0"],
        )
        assert scene.output.sample_displacement > 0  # the same samples per diameter at both rates
        out.append(stats(run_scene(scene, tmp_path / f"f{rate}.h5"), scene, rng))
    (m1, dm1, s1, ds1, i1), (m2, dm2, s2, ds2, i2) = out
    assert i1 <= 1.0 and i2 <= 1.0
    assert abs(m1 - m2) < 3 * np.hypot(dm1, dm2)
    assert abs(s1 - s2) < 3 * np.hypot(ds1, ds2)
