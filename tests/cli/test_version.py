"""``dragcell --version`` prints the version pyproject.toml declares (what pip installed)."""

import subprocess
import tomllib
from pathlib import Path

PYPROJECT = Path(__file__).resolve().parents[2] / "pyproject.toml"


def test_version_is_the_pyproject_version(tmp_path):
    import sys

    exe = Path(sys.executable).with_name("dragcell")
    out = subprocess.run(
        [str(exe), "--version"], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    version = tomllib.loads(PYPROJECT.read_text())["project"]["version"]
    assert out.stdout.strip() == f"dragcell {version}"
