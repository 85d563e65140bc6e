"""Time scales: the dimensionless numbers that say whether a run is quasi-static.

The paper's drives (v <= 1 mm/s) would take days of simulated time, so the DEM runs faster.  Its
statistics stay those of the slow experiment as long as the flow is quasi-static.  For
pressure-confined flows the inertial number says when (GDR MiDi, Eur. Phys. J. E 14, 341
(2004): ``I = gamma_dot d / sqrt(P / rho)``, quasi-static below ~1e-3).  Here every disk is also
held by plate friction, so two a-priori numbers enter, both independent of the run:

- ``I_b = (v / a) d / sqrt(mu_b g d)``: the inertial number with the smallest stress that
  holds a chain, one grain's plate friction per unit length ``P_b = mu_b rho_s t g d``;
- ``Fr_b = v / sqrt(mu_b g d)``: a disk pushed to the drive speed slides ``v^2 / (2 mu_b g)``
  on the plate before it stops, ``Fr_b^2 / 2`` diameters.

The limit is measured, not assumed (``docs/rate.md``): in the paper cell the rate study found
no shift beyond the noise of one run on any observable up to :data:`MEASURED_FREQUENCY` (a
judgement on six seeds, stated with its caveats there).  That study
varies only the drive, so it cannot tell which number governs; a scene is called quasi-static
when both numbers are at most their measured values (:data:`LIMIT_SUBSTRATE_NUMBER`,
:data:`LIMIT_FROUDE`), i.e. inside the range measured whichever of them decides.  The
run-dependent ``I`` (with ``P = <F> / a``, the mean gauge force over the tracer diameter) is
still stored with every run, as ``inertial_number``.
"""

from __future__ import annotations

import math

from .sections import Scene

#: Where the rate study (``docs/rate.md``) measured the quasi-static range: in the paper cell
#: (tracer a = 1.25 cm at r = 17.95 cm, disks 0.744/0.876 cm, mu_b = 0.3, g = 9.81 m/s^2) no
#: observable moved beyond the noise of one run up to this plate frequency [Hz].
MEASURED_FREQUENCY = 1e-2
_V = 2 * math.pi * MEASURED_FREQUENCY * 0.1795
_D = 0.5 * (0.744 + 0.876) * 1e-2
#: Largest substrate number I_b and substrate Froude number Fr_b measured quasi-static [1].
LIMIT_SUBSTRATE_NUMBER = (_V / 1.25e-2) * _D / math.sqrt(0.3 * 9.81 * _D)
LIMIT_FROUDE = _V / math.sqrt(0.3 * 9.81 * _D)


def mean_diameter(scene: Scene) -> float:
    """Number-mean disk diameter [m]."""
    small, large = scene.disks.diameters
    return scene.disks.fraction_small * small + (1 - scene.disks.fraction_small) * large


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
    rate = scene.speed / scene.tracer.diameter
    pressure = mean_force / scene.tracer.diameter
    return (
        rate
        * mean_diameter(scene)
        / math.sqrt(pressure / (scene.disks.density * scene.disks.thickness))
    )


def substrate_inertial_number(scene: Scene) -> float:
    """A-priori inertial number ``I_b = (v/a) d / sqrt(mu_b g d)`` [1] (module docstring)."""
    d = mean_diameter(scene)
    if scene.friction.substrate == 0:
        return math.inf
    return (
        scene.speed
        / scene.tracer.diameter
        * d
        / math.sqrt(scene.friction.substrate * scene.friction.gravity * d)
    )


def substrate_froude_number(scene: Scene) -> float:
    """A-priori substrate Froude number ``Fr_b = v / sqrt(mu_b g d)`` [1] (module docstring)."""
    if scene.friction.substrate == 0:
        return math.inf
    return scene.speed / math.sqrt(
        scene.friction.substrate * scene.friction.gravity * mean_diameter(scene)
    )


def quasi_static_factor(scene: Scene) -> float:
    """How far beyond the measured quasi-static range a scene drives [1]; <= 1 is inside.

    The larger of ``I_b / LIMIT_SUBSTRATE_NUMBER`` and ``Fr_b / LIMIT_FROUDE``: both numbers
    are proportional to the drive speed, so this is also the factor to lower the rate by.
    """
    return max(
        substrate_inertial_number(scene) / LIMIT_SUBSTRATE_NUMBER,
        substrate_froude_number(scene) / LIMIT_FROUDE,
    )


def quasi_static_warning(scene: Scene) -> str | None:
    """Return a one-line warning if the scene drives beyond the measured quasi-static range."""
    factor = quasi_static_factor(scene)
    if factor <= 1.0 + 1e-9:  # a scene at the measured limit itself is inside it
        return None
    return (
        f"{scene.source}: drive.frequency_hz = {scene.drive.frequency:g} is beyond the measured "
        f"quasi-static range (I_b = {substrate_inertial_number(scene):.2g}, Fr_b = "
        f"{substrate_froude_number(scene):.2g}; limits {LIMIT_SUBSTRATE_NUMBER:.2g}, "
        f"{LIMIT_FROUDE:.2g}, docs/rate.md); lower it by about {factor:.2g}x"
    )
