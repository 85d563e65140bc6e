"""Three synthetic sweeps (packing fraction, rate, tracer size) with known laws, run once."""

from __future__ import annotations

import shutil

import pytest

from experiments.sweeps.execution import run_sweep
from experiments.sweeps.file import load_sweep

#: Set in every sweep on the tiny base scene: 1 cm of drive (the synthetic point ignores it).
RUN = '"run.displacement_cm" = 1.0\n'
SWEEPS = {
    "packing": f'[set]\n{RUN}"tracer.diameter_cm" = 1.25\n"drive.frequency_hz" = 5e-4\n[axes]\n'
    "gamma = [0.56, 0.58, 0.60, 0.62, 0.64, 0.66, 0.68, 0.70, 0.72, 0.74, 0.76, 0.78,"
    " 0.80]\n",
    "rate": f'[set]\n{RUN}"disks.packing_fraction" = 0.754\n[axes]\na = [0.744, 1.93]\n'
    "rate = [1.25e-4, 2.5e-4, 5e-4, 1e-3, 2e-3]\n",
    "tracer": f'[set]\n{RUN}"disks.packing_fraction" = 0.754\n"drive.frequency_hz" = 5e-4\n'
    "[axes]\na = [0.744, 0.876, 1.25, 1.61, 1.93]\n",
}


@pytest.fixture(scope="session")
def synthetic_sweeps(tmp_path_factory, tiny_scene):
    """Output directories of the three synthetic sweeps (point ``report_points:synthetic``)."""
    root = tmp_path_factory.mktemp("synthetic")
    shutil.copyfile(tiny_scene, root / "base.toml")
    dirs = []
    for name, body in SWEEPS.items():
        path = root / f"{name}.toml"
        path.write_text(
            f'name = "{name}"\nbase = "base.toml"\npoint = "report_points:synthetic"\n{body}'
        )
        result = run_sweep(load_sweep(path), root / name, workers=2)
        assert result.failed == 0
        dirs.append(root / name)
    return dirs


@pytest.fixture(scope="session")
def synthetic_report(synthetic_sweeps, tmp_path_factory):
    """The report of the three synthetic sweeps: its index.html."""
    from experiments.report.page import write_report

    return write_report(synthetic_sweeps, tmp_path_factory.mktemp("rep") / "report")
