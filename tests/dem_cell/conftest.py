"""Factory fixtures for tiny DEM scenes (HOOMD ``simulation_factory`` style)."""

from __future__ import annotations

import pytest

from dem_cell.scene import load_scene


@pytest.fixture
def scene_factory(tiny_scene):
    """``make(*overrides)``: the tiny scene (``scenes/tiny.toml``) with ``section.key=value``
    overrides applied."""

    def make(*overrides: str):
        return load_scene(tiny_scene, list(overrides))

    return make
