"""Fixtures shared by every test directory: the tiny test scene."""

from __future__ import annotations

from pathlib import Path

import pytest

#: ``scenes/tiny.toml``: ~115 disks, 0.6 cm of drive, about a second a run.
TINY_SCENE = Path(__file__).resolve().parents[1] / "scenes" / "tiny.toml"


@pytest.fixture(scope="session")
def tiny_scene() -> Path:
    """Path of the tiny test scene (``scenes/tiny.toml``); vary it with overrides."""
    return TINY_SCENE
