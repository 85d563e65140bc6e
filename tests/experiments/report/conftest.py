"""Three synthetic sweeps (packing fraction, rate, tracer size) with known laws, run once."""

from __future__ import annotations

import fcntl
import pickle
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


def once(tmp_path_factory, worker_id, name: str, build):
    """Return ``build(root)`` computed once per test session, not once per process.

    pytest-xdist's workers share the parent of their temporary directories (unique to the
    session): the first worker to take the lock there builds into ``root`` and leaves the
    result beside it, which the others then read.  What is built is read, never written, by
    the tests.
    """
    if worker_id == "master":  # one process: nothing to share
        return build(tmp_path_factory.mktemp(name))
    root = tmp_path_factory.getbasetemp().parent / name
    done = root.with_suffix(".done")
    with open(root.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            shutil.rmtree(root, ignore_errors=True)  # a worker that died half-way
            root.mkdir()
            done.write_bytes(pickle.dumps(build(root)))
        return pickle.loads(done.read_bytes())


@pytest.fixture(scope="session")
def synthetic_sweeps(tmp_path_factory, tiny_scene, worker_id):
    """Output directories of the three synthetic sweeps (point ``report_points:synthetic``)."""
    return once(tmp_path_factory, worker_id, "synthetic", lambda root: _run(root, tiny_scene))


def _run(root, tiny_scene):
    shutil.copyfile(tiny_scene, root / "base.toml")
    dirs = []
    for name, body in SWEEPS.items():
        path = root / f"{name}.toml"
        path.write_text(
            f'name = "{name}"\nbase = "base.toml"\npoint = "report_points:synthetic"\n{body}'
        )
        # one worker: the report reads the directories, however many processes wrote them
        result = run_sweep(load_sweep(path), root / name)
        assert result.failed == 0
        dirs.append(root / name)
    return dirs


@pytest.fixture(scope="session")
def synthetic_report(synthetic_sweeps, tmp_path_factory, worker_id):
    """The report of the three synthetic sweeps: its index.html."""
    from experiments.report.page import write_report

    return once(
        tmp_path_factory,
        worker_id,
        "synthetic-report",
        lambda root: write_report(synthetic_sweeps, root / "report"),
    )
