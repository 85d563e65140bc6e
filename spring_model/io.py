"""Run files of the spring-failure model: the force series plus every failure event."""

from __future__ import annotations

from pathlib import Path

from analysis.runfile import write_series

from .model import ModelRun


def write_run(path: Path, run: ModelRun, *, force: bool = False) -> Path:
    """Write a model run: the series plus every failure event under ``/model/failures``."""
    f = run.failures
    return write_series(
        path,
        run.series,
        force=force,
        groups={
            "model/failures": {
                "time": (f.time, "s"),
                "spring": (f.spring, "1"),
                "force": (f.force, "N"),
                "age": (f.age, "s"),
            }
        },
    )
