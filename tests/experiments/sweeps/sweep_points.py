"""Point functions for the sweep tests, importable by worker processes.

Each takes ``(scene, out)`` like :func:`experiments.sweeps.points.dem_point` and, unless it
misbehaves on purpose, writes the cheap spring-model stand-in
(:func:`experiments.sweeps.points.model_point`).  Markers live next to the base scene file
(``scene.source``), which the tests put in ``tmp_path``, so they are shared by every worker on
this machine.
"""

from __future__ import annotations

import csv
import os
import time
from pathlib import Path

from experiments.sweeps.points import model_point


def _marker(scene, tag: str) -> Path:
    return Path(scene.source).parent / f"{tag}-{scene.drive.frequency:g}-{scene.run.seed}"


def fail_fast_drive(scene, out):
    """Raise for drive.frequency_hz = 0.04, work otherwise."""
    if scene.drive.frequency == 0.04:
        raise RuntimeError(f"deliberate failure at f = {scene.drive.frequency:g} Hz")
    model_point(scene, out)


def die_once(scene, out):
    """Kill the worker process the first time each point runs, work the second time."""
    marker = _marker(scene, "died")
    if not marker.exists():
        marker.write_text("died once\n")
        os._exit(3)
    model_point(scene, out)


def die_fast_drive(scene, out):
    """Kill the worker process every time for drive.frequency_hz = 0.04."""
    if scene.drive.frequency == 0.04:
        os._exit(3)
    model_point(scene, out)


def check_summary(scene, out):
    """Record what summary.csv says while this point runs (``out`` is DIR/points/ID.h5)."""
    table = out.parent.parent / "summary.csv"
    with open(table, newline="") as fh:
        rows = {r["point"]: r["status"] for r in csv.DictReader(fh)}
    seen = Path(scene.source).parent / "seen.csv"
    with open(seen, "a") as fh:
        fh.write(f"{out.stem},{';'.join(f'{k}={v}' for k, v in sorted(rows.items()))}\n")
    model_point(scene, out)


def held(scene, out):
    """Record this worker's pid, wait while the file ``hold`` exists, then work.

    The kill tests stop the coordinator while points wait here; ``hold`` sits next to the
    base scene, and a rerun after it is removed finishes the points.
    """
    here = Path(scene.source).parent
    _marker(scene, "started").write_text(f"{os.getpid()}\n")
    while (here / "hold").exists():
        time.sleep(0.05)
    model_point(scene, out)
