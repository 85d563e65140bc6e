"""RunPoint: the lazily built scene belongs to the point it was built for."""

from __future__ import annotations

import dataclasses

from experiments.comparison.run_points import RunPoint
from experiments.sweeps.grid import GAMMA


def test_a_copy_with_a_new_record_reads_its_own_scene():
    # a copy made by dataclasses.replace must not share the original's cache: reading the
    # copy's scene first must leave the original at its own packing fraction, and back
    table = {"scene": {"disks": {"packing_fraction": 0.7}}}
    original = RunPoint("packing", "gamma0.7_r0", "ok", table, None, 0.0)
    copy = dataclasses.replace(original, record={"scene": {"disks": {"packing_fraction": 0.8}}})
    assert copy.axis(GAMMA) == 0.8
    assert original.axis(GAMMA) == 0.7
    assert copy.axis(GAMMA) == 0.8
