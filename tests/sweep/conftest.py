"""Fixtures for the sweep tests: a tiny base scene and sweep files written into tmp_path."""

from __future__ import annotations

import pytest

#: The tiny cell of tests/dem_cell/conftest.py (~115 disks, 0.6 cm of drive: ~1 s a run).
TINY_SCENE = """\
[cell]
inner_radius_cm = 3.0
outer_radius_cm = 6.0
[disks]
packing_fraction = 0.70
[tracer]
radius_cm = 4.5
[pin]
radius_cm = 4.5
[drive]
frequency_hz = 0.01
[run]
displacement_cm = 0.6
[output]
sample_interval_s = 0.01
snapshot_interval_s = 0.5
checkpoint_interval_s = 0.5
"""


@pytest.fixture
def sweep_file(tmp_path):
    """``make(body, name="sweep.toml")``: write a sweep file whose base is the tiny scene."""
    (tmp_path / "tiny.toml").write_text(TINY_SCENE)

    def make(body: str, name: str = "sweep.toml"):
        path = tmp_path / name
        path.write_text('base = "tiny.toml"\n' + body)
        return path

    return make
