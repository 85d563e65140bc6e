"""The gauge's time-step rule, shared by the scene check and the run's monitor.

The gauge is a spring of resonance ``f = sqrt(k/m)/(2 pi)`` integrated with step ``dt``.
Semi-implicit Euler keeps it bounded up to ``omega*dt = 2``; :func:`dem_cell.scene.load_scene`
admits ``omega*dt <= 0.5`` (:data:`OMEGA_DT_MAX`, a margin that keeps the spring's phase error
small) and suggests a step of ``omega*dt = 0.2`` (:data:`OMEGA_DT_SAFE`) when it refuses one;
the monitor (:func:`dem_cell.observers.check`) names the same numbers when a run that got past
the check blows up (docs/stability.md).
"""

from __future__ import annotations

import math
from typing import NamedTuple

#: Largest omega*dt of the gauge a scene may have [-].
OMEGA_DT_MAX = 0.5
#: omega*dt of the step suggested instead of a refused one [-].
OMEGA_DT_SAFE = 0.2


class GaugeStep(NamedTuple):
    """``omega_dt`` = 2 pi f dt [-], ``stable`` (admitted) and the ``safe_dt`` to suggest [s]."""

    omega_dt: float
    stable: bool
    safe_dt: float


def gauge_step(resonance_hz: float, dt: float) -> GaugeStep:
    """Check the step ``dt`` [s] of a gauge of resonance ``resonance_hz`` [Hz].

    Examples
    --------
    >>> step = gauge_step(100.0, 1e-3)
    >>> round(step.omega_dt, 3), step.stable, round(step.safe_dt, 6)
    (0.628, False, 0.000318)
    """
    omega = 2 * math.pi * resonance_hz
    return GaugeStep(omega * dt, omega * dt <= OMEGA_DT_MAX, OMEGA_DT_SAFE / omega)
