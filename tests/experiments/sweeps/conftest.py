"""Fixtures for the sweep tests: the tiny base scene and sweep files written into tmp_path."""

from __future__ import annotations

import shutil

import pytest


@pytest.fixture
def sweep_file(tmp_path, tiny_scene):
    """``make(body, name="sweep.toml")``: write a sweep file whose base is the tiny scene.

    The scene is copied next to the sweep file (``tmp_path/tiny.toml``): the point functions of
    ``sweep_points`` keep their markers beside the base scene (``scene.source``).
    """
    shutil.copyfile(tiny_scene, tmp_path / "tiny.toml")

    def make(body: str, name: str = "sweep.toml"):
        path = tmp_path / name
        path.write_text('base = "tiny.toml"\n' + body)
        return path

    return make
