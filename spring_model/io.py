"""Run files of the spring-failure model: the force series plus every failure event."""

from __future__ import annotations

from pathlib import Path

from analysis.runfile import write_series

from .model import ModelRun


def write_run(path: Path, run: ModelRun, *, force: bool = False) -> Path:
    """Write a model run: the series plus every failure event under ``/model/failures``.

    A run read through a gauge also stores the bare chain force at the samples
    (``/model/chain/force`` [N]); the series' ``force`` is the gauge's reading.
    """
    f = run.failures
    groups = {
        "model/failures": {
            "time": (f.time, "s"),
            "spring": (f.spring, "1"),
            "force": (f.force, "N"),
            "age": (f.age, "s"),
        }
    }
    if run.chain_force is not None:
        groups["model/chain"] = {"force": (run.chain_force, "N")}
    return write_series(path, run.series, force=force, groups=groups)
