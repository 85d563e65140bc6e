"""Point functions for the study tests, importable by worker processes.

:func:`synthetic` writes a cheap stand-in for a DEM run of a study: an AR(1) force series
(0.2 s correlation time, 30 % scatter) at a level set by the packing alone (``run.seed``), so
that settings are paired as the DEM's are, with noise that differs between settings (seeded by
the whole scene).  ``solver.iterations = 7`` plants an effect: the force doubles.  Each call is
logged next to the base scene (``scene.source``), one line per point run; the point
``run.seed = 3`` with ``solver.iterations = 7`` fails the first time it runs (a marker file),
as a point of an interrupted study would.
"""

from __future__ import annotations

import json
import math
import zlib
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

from analysis.runfile import write_series
from analysis.series import ForceSeries

#: Samples, sampling interval [s] and drive speed [m/s] of a synthetic run (3 cm of drive).
N, DT, SPEED = 1500, 0.02, 1e-3
#: Iterations that plant the effect, and its factor on the force.
PLANTED, FACTOR = 7, 2.0


def synthetic(scene, out: Path) -> None:
    """Write the synthetic run of ``scene`` to ``out`` (module docstring)."""
    folder = Path(scene.source).parent
    planted = scene.solver.iterations == PLANTED
    marker = folder / "failed-once"
    if planted and scene.run.seed == 3 and not marker.exists():
        marker.write_text("failed once\n")
        raise RuntimeError("deliberate failure of one point, the first time it runs")
    with open(folder / "calls.log", "a") as fh:
        fh.write(f"{scene.run.seed} {scene.solver.iterations}\n")
    level = 0.1 * (1 + 0.1 * np.random.default_rng(scene.run.seed).standard_normal())
    key = zlib.crc32(json.dumps(scene.table, sort_keys=True).encode())
    phi = math.exp(-DT / 0.2)
    noise = lfilter([math.sqrt(1 - phi**2)], [1, -phi], np.random.default_rng(key).normal(size=N))
    force = level * (FACTOR if planted else 1.0) * (1 + 0.3 * noise)
    time = DT * np.arange(1, N + 1)
    write_series(out, ForceSeries(time, force, SPEED, "model", {"scene": scene.table}))
