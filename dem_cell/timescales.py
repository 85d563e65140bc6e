"""Time scales: the inertial number that says whether a run is quasi-static.

The paper's drives (v <= 1 mm/s) would take days of simulated time, so the DEM runs faster.  The
statistics stay those of the slow experiment as long as the flow is quasi-static, which the
inertial number measures (GDR MiDi, Eur. Phys. J. E 14, 341 (2004); da Cruz et al., PRE 72,
021309 (2005)): ``I = gamma_dot d / sqrt(P / rho)``, quasi-static for ``I < 1e-3``.

For the drag cell, in 2D units:

- shear rate ``gamma_dot = v / a``: the medium passes the tracer of diameter ``a`` at the drive
  speed ``v = 2 pi f r_tracer``;
- ``d`` the number-mean disk diameter;
- ``P = <F> / a`` [N/m], the mean gauge force spread over the tracer diameter: the stress that
  the force chains carry where the medium is sheared;
- ``rho = rho_s t`` [kg/m^2], the disks' mass per unit area (material density x thickness).

So ``I = (v / a) d sqrt(rho_s t a / <F>)``.  A second, a-priori number uses the smallest stress
that holds a chain, one grain's plate friction per unit length, ``P_b = mu_b rho_s t g d``:
``I_b = (v / a) d / sqrt(mu_b g d)`` (independent of the run; an upper bound on ``I`` whenever
the mean drag exceeds the plate friction of the grains in one diameter of the tracer's path).
"""

from __future__ import annotations

import math

from .scene import Scene

#: Inertial number below which a flow is quasi-static (GDR MiDi 2004).
QUASI_STATIC_LIMIT = 1e-3


def mean_diameter(scene: Scene) -> float:
    """Number-mean disk diameter [m]."""
    small, large = scene.diameters
    return scene.fraction_small * small + (1 - scene.fraction_small) * large


def inertial_number(scene: Scene, mean_force: float) -> float:
    """Inertial number ``I = (v/a) d sqrt(rho_s t a / <F>)`` of a run [1].

    Parameters
    ----------
    scene : Scene
        The scene (drive speed, tracer diameter, disk material).
    mean_force : float
        Mean gauge force of the run [N]; ``<= 0`` gives ``inf`` (no sustained load).
    """
    if mean_force <= 0:
        return math.inf
    rate = scene.speed / scene.tracer_diameter
    pressure = mean_force / scene.tracer_diameter
    return rate * mean_diameter(scene) / math.sqrt(pressure / (scene.density * scene.thickness))


def substrate_inertial_number(scene: Scene) -> float:
    """A-priori inertial number ``I_b = (v/a) d / sqrt(mu_b g d)`` [1] (module docstring)."""
    d = mean_diameter(scene)
    if scene.mu_substrate == 0:
        return math.inf
    return scene.speed / scene.tracer_diameter * d / math.sqrt(scene.mu_substrate
                                                               * scene.gravity * d)


def quasi_static_warning(scene: Scene, mean_force: float) -> str | None:
    """Return a warning text if the inertial number is above :data:`QUASI_STATIC_LIMIT`."""
    value = inertial_number(scene, mean_force)
    if value <= QUASI_STATIC_LIMIT:
        return None
    factor = value / QUASI_STATIC_LIMIT
    return (f"{scene.source}: inertial number I = {value:.2g} > {QUASI_STATIC_LIMIT:g}: the run "
            f"is not quasi-static; lower drive.frequency_hz = {scene.frequency:g} by about "
            f"{factor:.2g}x")
