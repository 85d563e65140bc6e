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


# --doctest-modules would collect every conftest.py as a module too; outside a package they
# are all named "conftest", and collecting one after another directory's was loaded fails with
# "import file mismatch".  They hold no docstring examples.
collect_ignore_glob = ["conftest.py", "*/conftest.py"]
