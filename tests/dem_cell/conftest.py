"""Factory fixtures for tiny DEM scenes (HOOMD ``simulation_factory`` style)."""

from __future__ import annotations

import pytest

from dem_cell.scene import load_scene

#: A tiny cell (~115 disks) for fast end-to-end runs; its 3 cm gap jams near gamma 0.76.
TINY = ["cell.inner_radius_cm=3.0", "cell.outer_radius_cm=6.0", "disks.packing_fraction=0.70",
        "tracer.radius_cm=4.5",
        "pin.radius_cm=4.5", "drive.frequency_hz=0.01", "output.sample_interval_s=0.01",
        "output.snapshot_interval_s=0.5", "output.checkpoint_interval_s=0.5",
        "run.displacement_cm=0.6"]


@pytest.fixture(scope="session")
def tiny():
    """The overrides that make the tiny scene from the packaged default."""
    return list(TINY)


@pytest.fixture
def scene_factory():
    """``make(*overrides)``: the tiny scene with ``section.key=value`` overrides applied."""

    def make(*overrides: str, base: list[str] | None = None):
        return load_scene(None, [*(TINY if base is None else base), *overrides])

    return make
