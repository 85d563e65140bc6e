"""The scenes shipped with the package, reachable by name wherever it is installed.

The repository's ``scenes/`` directory (scene TOML files, and the sweep protocols in
``scenes/sweeps/``) is package data of :mod:`dem_cell` (``dem_cell/scenes`` points to it), so
``load_scene("paper")`` works from a notebook in any directory, as
``load_scene("scenes/paper.toml")`` does in the clone.

Examples
--------
>>> sorted(shipped_scenes())[:2]
['demo', 'paper']
>>> scene_path("paper").name
'paper.toml'
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .schema import SceneError, did_you_mean


def _root() -> Path:
    return Path(str(resources.files("dem_cell") / "scenes"))


def shipped_scenes() -> dict[str, Path]:
    """Return the shipped scene files by name (``"paper"`` -> ``.../scenes/paper.toml``)."""
    return {p.stem: p for p in sorted(_root().glob("*.toml"))}


def shipped_sweeps() -> dict[str, Path]:
    """Return the shipped sweep protocols by name (``"rate"`` -> ``.../sweeps/rate.toml``)."""
    return {p.stem: p for p in sorted((_root() / "sweeps").glob("*.toml"))}


def scene_path(name: str) -> Path:
    """Return the file of the shipped scene ``name`` (``"paper"``, ``"demo"``, ...).

    Raises
    ------
    SceneError
        One line naming the unknown scene and the closest shipped name.
    """
    scenes = shipped_scenes()
    if name not in scenes:
        raise SceneError(f"no shipped scene {name!r}{did_you_mean(name, scenes)}")
    return scenes[name]


def is_scene_name(path) -> bool:
    """Return whether ``path`` is a bare name (no directory, no suffix) and not a file here."""
    p = Path(path)
    return p.parent == Path(".") and not p.suffix and not p.exists()
