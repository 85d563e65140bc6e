"""The shipped scenes, by name, from outside the repository (an installed package's view)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from dem_cell.scene import load_scene
from dem_cell.schema import SceneError
from dem_cell.shipped import scene_path, shipped_scenes, shipped_sweeps

REPO = Path(__file__).resolve().parents[2]


class TestShippedScenes:
    def test_every_scene_and_protocol_of_the_clone_is_shipped(self):
        assert set(shipped_scenes()) == {p.stem for p in (REPO / "scenes").glob("*.toml")}
        assert set(shipped_sweeps()) == {p.stem for p in (REPO / "scenes/sweeps").glob("*.toml")}

    def test_a_name_loads_the_same_scene_as_the_path_from_any_directory(self, tmp_path):
        code = (
            "import json; from dem_cell import load_scene; "
            "print(json.dumps(load_scene('paper').table))"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
        )
        assert json.loads(out.stdout) == json.loads(
            json.dumps(load_scene(REPO / "scenes/paper.toml").table)
        )

    def test_a_file_of_that_name_in_the_working_directory_wins(self, tmp_path, monkeypatch):
        monkeypatch.chdir(tmp_path)
        Path("paper").write_text((REPO / "scenes/tiny.toml").read_text())
        assert load_scene("paper").table == load_scene(REPO / "scenes/tiny.toml").table

    def test_an_unknown_name_is_one_line_with_the_closest(self):
        with pytest.raises(SceneError, match=r"no shipped scene 'papr' \(did you mean 'paper'\?\)"):
            scene_path("papr")
