"""The studies of the DEM in the paper cell, as data: accuracy settings, ingredients, stability.

Issue 26 redoes the three studies of the DEM itself -- speed against accuracy, the ingredient
table and the stability map -- in the cell the programme's verdicts rest on
(``scenes/paper.toml``: 2443 disks, 10 mHz, the 4 g / 1000 N/m gauge, samples every 0.09 mm,
dt = 1 ms, mu_b = 0.34).  This module holds their designs; the accuracy study and the
ingredient table run through :mod:`~experiments.studies.accuracy` (``dragcell accuracy
scenes/paper.toml --design paper`` or ``--design ingredients``), the stability map's grids are
:data:`STABILITY` (``docs/stability.md``).

What follows the scene, not the demo cell's constants:

- **Sampling.**  The shipped 0.09 mm gives releases of 2-3 samples (median of the runs' mean
  release, 2.5-3.0 in the committed packing, tracer, gauge and friction summaries), which the
  results page cannot judge (``MIN_EVENT_SAMPLES`` = 5).  Every run of these studies samples
  :data:`RESOLVE` times finer (:func:`sample_spacing`: 2 steps at dt = 1 ms, 0.0226 mm), the
  same whole number of steps at every dt of the design, so the settings' release statistics
  are taken on the same lattice.
- **Band.**  The spectral exponent is the slope of P(q) in cycles per mean diameter
  (:data:`BAND_CPD`, as the rate study), cut at a third of the gauge resonance of each
  setting's own scene (:func:`band`): a heavier gauge moves the cut, a faster drive the band's
  time frequencies.
- **Run length.**  :data:`TRANSIENT_CM` (the shipped start-up rule) + :data:`ANALYSED_CM` of
  drive per run.
- **The page's own sampling.**  The same runs are also read every :data:`RESOLVE`-th sample,
  i.e. at the scene's sampling, and judged again (``NAME_reread.md``): what the numerical
  settings do to the numbers the results page reads.

Observables (:func:`observables`): <F>, std(F), the KS distance of P(F/<F>) (the table's),
ln(dx_c / d) -- dx_c is heavy-tailed over runs, so its paired bias is taken in the log, which
a few long runs cannot carry (``issues show 21``) --, the excess CV of P(F/<F>) above <F> (the
tail the page judges), the mean release size and length (in drive) and the excess CV of the
release sizes (the event tail), ln k_eff (the paper's peak release rate over v: against the
iterations and the step it measures the solver's part in k_eff), the spectral exponent;
``dx_c`` [m] and ``release_samples`` (the mean release in samples, which says whether the
sampling resolves them) are kept unjudged.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from analysis import avalanches, correlation, spectra, tails
from dem_cell.sections import Scene
from dem_cell.timescales import mean_diameter

from .accuracy import POOLED_T, SNAPSHOT_S, Design
from .paired import axis

#: How many times finer than the scene the studies sample.
RESOLVE = 4
#: Spectral band [cycles per mean diameter], as the rate study's (2-8x above the corner
#: 1/(2 pi dx_c) of its dx_c = 0.31 d).
BAND_CPD = (1.0, 4.0)
#: Welch segment [mean diameters]: the band's low end 5 resolution steps up.
SEGMENT_D = 5.0
#: Start-up dropped and drive analysed per run [cm]: the shipped start-up rule (3.5 cm) and
#: the issue's >= 12 cm.
TRANSIENT_CM, ANALYSED_CM = 3.5, 12.0
#: Judged against the noise of one run, in the table's order.
STATISTICAL = (
    "mean",
    "std",
    "ln_dx_c",
    "tail_cv",
    "release_size",
    "release_length",
    "release_size_cv",
    "ln_k_eff",
    "psd_exponent",
)
TITLES = {
    "mean": "<F> [mN]",
    "std": "std [mN]",
    "ln_dx_c": "ln(dx_c/d)",
    "tail_cv": "tail CV",
    "release_size": "release [mN]",
    "release_length": "release [mm]",
    "release_size_cv": "release CV",
    "ln_k_eff": "ln k_eff",
    "psd_exponent": "exponent",
    "ks": "KS ratio",
    "mean_overlap": "overlap [um]",
}
SCALE = {"mean": 1e3, "std": 1e3, "release_size": 1e3, "release_length": 1e3, "mean_overlap": 1e6}


def sample_spacing(scene: Scene) -> float:
    """Plate displacement between the studies' samples [m]: :data:`RESOLVE` x finer, whole steps.

    The scene's sample interval (a whole number of steps) over :data:`RESOLVE`, rounded to
    whole steps of the scene's dt (at least one).

    Examples
    --------
    >>> from dem_cell.scene import load_scene
    >>> round(1e3 * sample_spacing(load_scene("paper")), 5)  # 2 steps of 11.28 um
    0.02256
    """
    steps = max(1, round(scene.output.sample_interval / scene.solver.dt / RESOLVE))
    return steps * scene.solver.dt * scene.speed


def band(scene: Scene) -> tuple[float, float]:
    """Band of the spectral exponent [cycles per m] in ``scene``: :data:`BAND_CPD`, gauge-cut.

    The top is the lower of 4 cycles per mean diameter and a third of the gauge resonance
    expressed in drive (``f0 / 3 / v``); in the paper cell 4 / d binds (5.6 Hz at 10 mHz,
    against f0 / 3 = 24 Hz).
    """
    d = mean_diameter(scene)
    top = min(BAND_CPD[1] / d, scene.gauge_resonance / 3 / scene.speed)
    return BAND_CPD[0] / d, top


def band_text(scene: Scene | None) -> str:
    """Word the band for the chart's panel (cycles per diameter, and Hz at the drive)."""
    if scene is None:
        return f"band {BAND_CPD[0]:g}-{BAND_CPD[1]:g} cycles/d"
    lo, hi = band(scene)
    d = mean_diameter(scene)
    return (
        f"band {lo * d:.3g}-{hi * d:.3g} cycles/d "
        f"({lo * scene.speed:.2g}-{hi * scene.speed:.2g} Hz)"
    )


def observables(force: np.ndarray, dx: float, scene: Scene) -> dict[str, float]:
    """Observables of one force series sampled every ``dx`` of drive, in the scene's units.

    Parameters
    ----------
    force : (n,) ndarray
        Gauge force [N] after the start-up.
    dx : float
        Plate displacement at the tracer between samples [m].
    scene : Scene
        The run's scene (mean diameter, gauge resonance, drive speed: :func:`band`).

    Returns
    -------
    dict
        ``mean``, ``std`` [N]; ``ln_dx_c`` [-] = ln(dx_c / d) and ``dx_c`` [m] (exponential fit
        of C(x)); ``tail_cv`` [-] (excess CV of F/<F> above 1, 1 = exponential tail:
        :func:`analysis.tails.tail_shape`); ``release_size`` [N], ``release_length`` [m] (mean
        size and drive of the releases), ``release_size_cv`` [-] (excess CV of size / mean size
        above 1) and ``release_samples`` [-] (mean release in samples); ``ln_k_eff`` [-] =
        ln(k_eff / 1 N/m), k_eff the paper's peak release rate over the drive speed
        (:func:`analysis.avalanches.rate_peak` of releases in drive units: what the solver's
        compliance and the time step could set, ``issues show 21``); ``psd_exponent`` [-]
        (log-log slope of P(q) in :func:`band`).  NaN where a statistic has too little.
    """
    d = mean_diameter(scene)
    mean = float(force.mean())
    dx_c = correlation.correlation_time(correlation.autocorrelation(force, dx)).t_c
    av = avalanches.find_avalanches(force, dx)
    size = av.size.mean() if av.size.size else math.nan
    k_eff = avalanches.rate_peak(av) if av.size.size else math.nan  # [N/m]: dx is drive
    nperseg = min(force.size, max(16, int(round(SEGMENT_D * d / dx))))
    fit = spectra.spectral_exponent(spectra.power_spectrum(force, dx, nperseg=nperseg), band(scene))
    return {
        "mean": mean,
        "std": float(force.std()),
        "ln_dx_c": float(np.log(dx_c / d)) if dx_c > 0 else math.nan,
        "tail_cv": tails.tail_shape(force / mean, threshold=1.0, n_boot=2).cv,
        "release_size": float(size),
        "release_length": float(av.duration.mean()) if av.size.size else math.nan,
        "release_size_cv": _excess_cv(av.size),
        "ln_k_eff": float(np.log(k_eff)) if k_eff > 0 else math.nan,
        "psd_exponent": float(fit.exponent),
        "dx_c": float(dx_c),
        "release_samples": float(av.duration.mean() / dx) if av.size.size else math.nan,
    }


def _excess_cv(values: np.ndarray) -> float:
    """Excess CV of ``values / mean`` above 1, as the results page's event-tail row takes it."""
    if values.size < 2 or not values.mean() > 0:
        return math.nan
    return tails.tail_shape(values / values.mean(), threshold=1.0, n_boot=2).cv


def observe(force: np.ndarray, dt: float, speed: float, scene: Scene) -> dict[str, float]:
    """:func:`observables` of one run of a paper-cell study (``dt`` [s] at ``speed`` [m/s])."""
    return observables(force, dt * speed, scene)


def plan(scene: Scene, displacement_cm: float | None = None) -> tuple[str, ...]:
    """Run plan of every setting: length, the resolving sampling of ``scene``, snapshots."""
    length = TRANSIENT_CM + ANALYSED_CM if displacement_cm is None else displacement_cm
    return (
        f"run.displacement_cm={length:.12g}",
        f"output.sample_displacement_mm={1e3 * sample_spacing(scene):.12g}",
        f"output.snapshot_interval_s={SNAPSHOT_S:.12g}",
    )


_FINE = ("solver.iterations=40", "solver.slop_fraction=1e-4")
#: The accuracy settings valid in the paper cell.  The 4 g gauge (71.4 Hz with the tracer's
#: own 0.97 g) admits dt <= 1.11 ms (omega dt <= 0.5): nothing cheaper than the default by the
#: step, so the cheaper settings are fewer iterations, a larger slop and a weaker or stronger
#: overlap correction (pymunk's collision bias, ``(1 - c)^(1/dt)``: ``docs/dem_cell.md``).  The
#: dts are 1, 1/2, 1/4 and 1/8 ms, so the resolving sampling is the same whole number of steps
#: at each (2, 4, 8, 16).  A longer step needs a heavier gauge: that is an ingredient question
#: (:data:`INGREDIENT_POINTS`, ``gauge40*``), not a numerical setting of this cell.
ACCURACY_POINTS: dict[str, tuple[str, ...]] = {
    "reference": ("solver.dt_s=2.5e-4", *_FINE),
    "check": ("solver.dt_s=1.25e-4", *_FINE),
    "default": (),
    "dt5e-4_it40": ("solver.dt_s=5e-4", *_FINE),
    "dt5e-4": ("solver.dt_s=5e-4",),
    "it40": ("solver.iterations=40",),
    "it10": ("solver.iterations=10",),
    "it5": ("solver.iterations=5",),
    **axis("solver.slop_fraction", ["3e-3", "1e-2"], "slop"),
    **axis("solver.overlap_correction", ["0.05", "0.5"], "corr"),
    "it10_slop1e-2": ("solver.iterations=10", "solver.slop_fraction=1e-2"),
}

ACCURACY = Design(
    name="accuracy-paper",
    points=ACCURACY_POINTS,
    study=tuple(ACCURACY_POINTS),
    reference="reference",
    check="check",
    noise_family="default",
    statistical=STATISTICAL,
    observe=observe,
    plan=plan,
    transient_cm=TRANSIENT_CM,
    titles=TITLES,
    scale=SCALE,
    band=band_text,
    reread=RESOLVE,
    rule=POOLED_T,
)

#: One ingredient removed or changed per setting, against the shipped cell on the same seeds.
#: ``no_contact_friction`` removes friction between disks only together with the walls': pymunk
#: multiplies the two shapes' coefficients (``dem_cell.drive.wall_friction``), so a disk with no
#: friction has none with the rings either, and the scene check refuses ``disk_disk = 0`` with
#: ``disk_wall > 0``.  The heavier gauge (40 g, f0 = 24.9 Hz) is its own question: the 40 g
#: gauge at the shipped dt, then at the longer steps it admits (<= 3.2 ms); at dt = 3 ms the
#: resolving sampling is one step, 0.034 mm instead of 0.023 (the lattice of its releases
#: differs, said in the table's overrides).
INGREDIENT_POINTS: dict[str, tuple[str, ...]] = {
    "default": (),
    "no_plate_torque": ("friction.substrate_spin=false",),
    "disk_disk0.25": ("friction.disk_disk=0.25",),
    "no_contact_friction": ("friction.disk_disk=0", "friction.disk_wall=0"),
    "no_wall_friction": ("friction.disk_wall=0",),
    "restitution0.5": ("friction.restitution=0.5",),
    "tracer_spin": ("tracer.free_spin=true",),
    "no_pin": ("pin.count=0",),
    "gauge40": ("gauge.moving_mass_g=40",),
    "gauge40_dt2e-3": ("gauge.moving_mass_g=40", "solver.dt_s=2e-3"),
    "gauge40_dt3e-3": ("gauge.moving_mass_g=40", "solver.dt_s=3e-3"),
}

#: The accuracy design's runs, observables and tables, over the ingredient settings.
INGREDIENTS = replace(
    ACCURACY,
    name="ingredients-paper",
    points=INGREDIENT_POINTS,
    study=tuple(INGREDIENT_POINTS),
    reference="default",
    check=None,
)

#: The stability map in the paper cell (``docs/stability.md``), each map a grid of scene
#: overrides run from a prepared packing for ``drive_cm`` of drive.  Map A: time step x gauge
#: (stiffness at the shipped 4 g, and moving mass at the shipped 1000 N/m), omega dt from 0.25
#: to beyond the undamped bound 2 (past ``load_scene``'s 0.5, as benchmarks/stability_map.py
#: does); map B: time step x iterations x packing fraction from 0.40 to the preparation's
#: ceiling (``MAX_PACKING_FRACTION`` = 0.80; jamming of this mixture ~0.84), the dts the 4 g
#: gauge admits and, with the 40 g gauge, the longer ones.
STABILITY = {
    "gauge_stiffness": {
        "solver.dt_s": (2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3),
        "gauge.stiffness_N_per_m": (250.0, 1000.0, 4000.0, 16000.0),
        "gauge.damping_ratio": (0.0, 0.5),
        "drive_cm": 1.0,
    },
    "gauge_mass": {
        "solver.dt_s": (5e-4, 1e-3, 2e-3, 4e-3),
        "gauge.moving_mass_g": (1.0, 4.0, 16.0, 40.0),
        "gauge.damping_ratio": (0.0, 0.5),
        "drive_cm": 1.0,
    },
    "contacts": {
        "solver.dt_s": (5e-4, 1e-3),
        "solver.iterations": (1, 2, 5, 10, 20),
        "disks.packing_fraction": (0.40, 0.55, 0.70, 0.754, 0.78, 0.80),
        "drive_cm": 1.0,
    },
    "contacts_heavy_gauge": {
        "gauge.moving_mass_g": (40.0,),
        "solver.dt_s": (2e-3, 3e-3),
        "solver.iterations": (1, 5, 20),
        "disks.packing_fraction": (0.70, 0.80),
        "drive_cm": 1.0,
    },
}
