"""A synthetic point function with the paper's laws built in, for the report tests.

``synthetic(scene, out)`` writes a force series whose truth is known exactly:

- marginal: exponential, F = <F> (X^2 + Y^2)/2 with X, Y independent unit Ornstein-Uhlenbeck
  processes in the displacement x = v t, so P(F/<F>) = exp(-F/<F>) (excess CV 1);
- correlation: C(dx) = exp(-2 dx / l) with l = 2 mean diameters, so dx_c = one diameter and the
  spectrum is a Lorentzian (log-log slope -2 above its corner);
- mean: <F> = 1 gf (a / 1.25 cm)^1.5 (1 + 0.18 log10(f / 5e-4 Hz)) g(gamma), with
  g = 0.2 + (gamma - 0.645) below gamma_c = 0.645 and g = 0.2 + 100 (gamma - 0.645)^1.53 above:
  the paper's gamma_c and beta, rate growth of 0.18 <F> per decade and a nonlinear a^1.5.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from analysis.runfile import write_series
from analysis.series import ForceSeries

N_SAMPLES = 20_000
PER_LENGTH = 40  # samples per OU correlation length l


def mean_force(gamma: float, a_cm: float, f_hz: float) -> float:
    """The built-in <F> [N]."""
    dg = gamma - 0.645
    g = 0.2 + dg if dg < 0 else 0.2 + 100 * dg**1.53
    return 9.80665e-3 * (a_cm / 1.25) ** 1.5 * (1 + 0.18 * np.log10(f_hz / 5e-4)) * g


def synthetic(scene, out):
    rng = np.random.default_rng(
        scene.run.seed
        + int(1e6 * scene.disks.packing_fraction)
        + int(1e4 * scene.tracer.diameter)
        + int(1e9 * scene.drive.frequency)
    )
    phi = np.exp(-1.0 / PER_LENGTH)
    xy = [
        lfilter([np.sqrt(1 - phi**2)], [1, -phi], rng.normal(size=N_SAMPLES + 2000))[2000:]
        for _ in range(2)
    ]
    shape = 0.5 * (xy[0] ** 2 + xy[1] ** 2)
    length = 2 * 0.5 * (scene.disks.diameters[0] + scene.disks.diameters[1])
    dt = length / PER_LENGTH / scene.speed
    force = (
        mean_force(scene.disks.packing_fraction, 100 * scene.tracer.diameter, scene.drive.frequency)
        * shape
    )
    write_series(
        out,
        ForceSeries(
            np.arange(N_SAMPLES) * dt,
            force,
            scene.speed,
            "synthetic",
            {"law": "tests/experiments/report/report_points.py"},
        ),
    )
