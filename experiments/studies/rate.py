"""The quasi-static limit measured: seed families at rising drive rates in one scene.

``dragcell rate-study SCENE.toml --out DIR`` runs the scene at every rate of ``--rates`` on the
same ``--seeds`` prepared packings (seeds 1..R), each over ``--displacement-cm`` of plate
displacement sampled every ``--sample-displacement-mm`` (so every rate takes the same samples
per disk diameter), with the study's gauge (``--gauge``); the lowest rate runs once more with
``--reference-gauge`` (the gauge shipped before the study), to show what the gauge change
alone does.  Every observable is taken in displacement units (:func:`observables`).  Each
family is judged by its paired bias against the lowest rate in units of the noise of one run,
as the accuracy study judges its settings (:func:`experiments.studies.accuracy_design.table`), and
each observable by its trend with the rate (:func:`trends`, :func:`quasi_static_range`).  This
module holds the study's design and that computation; :mod:`experiments.studies.rate_study`
runs it and writes ``DIR/rate.md`` (every table, :mod:`~experiments.studies.rate_tables`),
``rate.csv``, ``range.csv``, ``trends.csv``, ``rate_coarse.csv`` (the same runs read every 4th
sample), ``rate_vs_reference_gauge.csv``, ``rate.png`` and ``rate_collapse.png``
(:mod:`~experiments.studies.rate_charts`); the design and the results are in ``docs/rate.md``.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from analysis import avalanches, correlation, spectra, tails
from analysis.stats import mean_sem

from . import accuracy, accuracy_design

#: The study's rates [Hz]: the shipped 1 mHz up to 40 mHz, the fastest the step check admits
#: in the paper cell at dt = 1 ms (the plate then moves 0.0086 small diameters per step at the
#: outer ring, against the limit 0.01).
RATES = (1e-3, 2.5e-3, 5e-3, 1e-2, 1.6e-2, 2e-2, 4e-2)
#: The study's gauge: the shipped spring (1000 N/m, zeta 0.5) with a 4 g moving mass, so its
#: resonance (71 Hz, omega dt = 0.45 <= 0.5) stays 3x above the band at every rate.
GAUGE = ("gauge.moving_mass_g=4",)
#: The gauge the lowest rate is also run with (the check that the gauge change alone moves
#: nothing): the shipped gauge before the study, 40 g of moving mass (resonance 24.9 Hz).
REFERENCE_GAUGE = ("gauge.moving_mass_g=40",)
#: Suffix of the lowest rate run with the reference gauge.
CHECK = "_reference_gauge"
#: Spectral band [cycles per mean disk diameter]: 2-8x above the corner 1/(2 pi dx_c) of the
#: measured dx_c = 0.31 d (toward the paper's omega^-2 regime), and at 40 mHz (5.6 d/s) still
#: below f0/3 of the study's gauge.
BAND = (1.0, 4.0)
#: Welch segment [m]: 4 cm ~ 5 diameters, so the band's low end is 5 resolution steps up and
#: 12 cm of series give 5 half-overlapping segments.
SEGMENT = 0.04
#: Run plan: drive, start-up dropped, sample spacing [cm, cm, mm].
DISPLACEMENT_CM, TRANSIENT_CM, SAMPLE_MM = 14.0, 2.0, 0.09
STATISTICAL = (
    "mean",
    "std",
    "dx_c",
    "tail_decay",
    "tail_cv",
    "avalanche_size",
    "avalanche_length",
    "psd_exponent",
)
OBSERVABLES = (*STATISTICAL, "ks", "mean_overlap")
UNITS = {
    "mean": "N",
    "std": "N",
    "dx_c": "m",
    "tail_decay": "-",
    "tail_cv": "-",
    "avalanche_size": "N",
    "avalanche_length": "m",
    "psd_exponent": "-",
    "ks": "-",
    "mean_overlap": "m",
}
TITLES = {
    "mean": "<F>",
    "std": "std(F)",
    "dx_c": "dx_c",
    "tail_decay": "tail decay of F/<F>",
    "tail_cv": "tail CV (1 = exponential)",
    "avalanche_size": "mean avalanche size",
    "avalanche_length": "mean avalanche length",
    "psd_exponent": "spectral exponent",
    "ks": "KS of P(F/<F>)",
    "mean_overlap": "mean overlap",
}
#: Display factor and unit of the dimensional observables in the tables (SI -> mN, mm, um).
DISPLAY_SCALE = {
    "mean": 1e3,
    "std": 1e3,
    "dx_c": 1e3,
    "avalanche_size": 1e3,
    "avalanche_length": 1e3,
    "mean_overlap": 1e6,
}
DISPLAY_UNIT = {
    "mean": "mN",
    "std": "mN",
    "dx_c": "mm",
    "avalanche_size": "mN",
    "avalanche_length": "mm",
    "mean_overlap": "um",
}


def label(rate: float) -> str:
    """Family label of one rate [Hz], e.g. ``f2.5mHz``."""
    return f"f{1e3 * rate:g}mHz"


def families(rates, gauge=GAUGE, reference_gauge=REFERENCE_GAUGE, fixed=()) -> dict[str, list[str]]:
    """Label -> overrides: every rate with ``gauge``; the lowest also with ``reference_gauge``.

    ``fixed`` overrides (the study's scene changes) follow the rate in every family.
    """
    out = {label(r): [f"drive.frequency_hz={r:.12g}", *fixed, *gauge] for r in sorted(rates)}
    low = min(rates)
    out[label(low) + CHECK] = [f"drive.frequency_hz={low:.12g}", *fixed, *reference_gauge]
    return out


def observables(
    force: np.ndarray, dx: float, diameter: float, *, band=BAND, segment: float = SEGMENT
) -> dict[str, float]:
    """Observables of one force series sampled in plate displacement.

    Parameters
    ----------
    force : (n,) ndarray
        Gauge force [N], one sample every ``dx`` of plate displacement at the tracer.
    dx : float
        Displacement between samples [m].
    diameter : float
        Mean disk diameter d [m], the unit of the spectral band.
    band : (float, float)
        Band of the spectral exponent [cycles per diameter].
    segment : float
        Welch segment length [m].

    Returns
    -------
    dict
        ``mean``, ``std`` [N]; ``dx_c`` [m] (exponential fit of C(x)); ``tail_decay`` [-] and
        ``tail_cv`` [-] (mean excess of F/<F> above 1 and its coefficient of variation, 1 for
        an exponential tail: :func:`analysis.tails.tail_shape`); ``avalanche_size`` [N] and
        ``avalanche_length`` [m] (mean size and plate displacement of the releases);
        ``psd_exponent`` [-] (log-log slope of P(q) in ``band``).

    Notes
    -----
    Each analysis function takes the displacement step in place of the time step, so
    correlation lengths, avalanche lengths and spatial frequencies come out directly; with
    the same ``dx`` at every rate the series of two rates are compared sample for sample.
    """
    mean = float(force.mean())
    dx_c = correlation.correlation_time(correlation.autocorrelation(force, dx)).t_c
    tail = tails.tail_shape(force / mean, threshold=1.0, n_boot=2)
    av = avalanches.find_avalanches(force, dx)
    nperseg = min(force.size, max(16, int(round(segment / dx))))
    psd = spectra.power_spectrum(force, dx, nperseg=nperseg)
    fit = spectra.spectral_exponent(psd, (band[0] / diameter, band[1] / diameter))
    return {
        "mean": mean,
        "std": float(force.std()),
        "dx_c": float(dx_c),
        "tail_decay": tail.decay,
        "tail_cv": tail.cv,
        "avalanche_size": float(av.size.mean()),
        "avalanche_length": float(av.duration.mean()),
        "psd_exponent": float(fit.exponent),
    }


def _observe(force: np.ndarray, dt: float, speed: float, *, diameter: float) -> dict:
    return observables(force, dt * speed, diameter)


def read_runs(
    paths: dict[tuple[str, int], Path], diameter: float, transient_cm: float = TRANSIENT_CM
) -> dict[str, dict[int, dict]]:
    """Observables of every run, ``runs[label][seed]`` (see :func:`accuracy.read_point`)."""
    observe = functools.partial(_observe, diameter=diameter)
    runs: dict[str, dict[int, dict]] = {}
    for (lab, s), p in sorted(paths.items()):
        runs.setdefault(lab, {})[s] = accuracy.read_point(p, transient_cm / 100, observe)
    return runs


def coarsen(
    runs: dict[str, dict[int, dict]], diameter: float, every: int
) -> dict[str, dict[int, dict]]:
    """Return the same runs read every ``every``-th sample, as a slower gauge logger would.

    Observables are recomputed from the records' forces; the contact overlap, read from the
    snapshots, and the cost are kept.
    """
    out: dict[str, dict[int, dict]] = {}
    for lab, fam in runs.items():
        for s, r in fam.items():
            force, dt = r["force"][::every], every * r["dt"]
            obs = {
                **observables(force, dt * r["speed"], diameter),
                "mean_overlap": r["obs"]["mean_overlap"],
            }
            out.setdefault(lab, {})[s] = {**r, "force": force, "dt": dt, "obs": obs}
    return out


def rate_table(
    runs: dict[str, dict[int, dict]],
    fams: dict[str, list[str]],
    scene_path,
    reference: str | None = None,
) -> list[dict]:
    """Rows of :func:`accuracy_design.table` against ``reference``, plus rate, gauge and numbers.

    ``reference`` defaults to the lowest rate with the study's gauge; its seeds' spread is the
    noise of one run either way.
    Extra columns: ``frequency_hz``, ``speed_m_s``, ``gauge_resonance_hz``,
    ``band_top_hz`` (the band's upper edge in time frequency), ``gauge_clear`` (band top
    below f0/3), ``inertial_number`` (I from the family's mean force), ``substrate_number``
    (I_b), ``froude_b`` = v / sqrt(mu_b g d), and, for cost, ``speedup`` = cost of the lowest
    rate with the reference gauge over this family's, both per cm of drive.
    """
    from dem_cell.scene import load_scene
    from dem_cell.timescales import inertial_number, mean_diameter, substrate_inertial_number

    rates = {lab: float(over[0].split("=")[1]) for lab, over in fams.items()}
    low = min(rates.values())
    today = label(low) + CHECK
    ref = reference or label(low)
    rows = accuracy_design.table(
        runs,
        load_scene(scene_path).disks.diameters[0],
        reference=ref,
        noise_family=ref,
        statistical=STATISTICAL,
        cost_base=today,
        overrides=fams,
    )
    for row in rows:
        scene = load_scene(scene_path, fams[row["label"]])
        d = mean_diameter(scene)
        top = BAND[1] * scene.speed / d
        row.update(
            {
                "frequency_hz": rates[row["label"]],
                "speed_m_s": scene.speed,
                "gauge_resonance_hz": scene.gauge_resonance,
                "band_top_hz": top,
                "gauge_clear": bool(top <= scene.gauge_resonance / 3),
                "inertial_number": inertial_number(scene, row["mean"]),
                "substrate_number": substrate_inertial_number(scene),
                "froude_b": scene.speed
                / math.sqrt(scene.friction.substrate * scene.friction.gravity * d),
                "speedup": 1.0 / row["cost_ratio"],
                "is_reference": row["label"] == ref,
            }
        )
    return rows


def trends(
    runs: dict[str, dict[int, dict]], rates: dict[str, float], reference: str
) -> dict[str, dict[str, float]]:
    """Linear trend of each observable with the rate, bounded, and the rate it allows.

    Parameters
    ----------
    runs : dict
        ``runs[label][seed]`` records (:func:`accuracy.read_point`).
    rates : dict
        Plate frequency [Hz] of each label to fit; ``reference`` among them.
    reference : str
        The lowest rate: differences are taken to it seed by seed.

    Returns
    -------
    dict
        Per observable of :data:`STATISTICAL`: ``slope`` [unit/Hz] and ``slope_se`` of
        ``obs(f, s) - obs(f_ref, s) = slope (f - f_ref)``, ``dof`` (seeds - 1), ``noise``
        (one run's noise: the reference seeds' spread) and ``limit_hz``: the rate up to which
        the 2-standard-error bound of the trend, ``(|slope| + 2 slope_se) (f - f_ref)``,
        stays below that noise.

    Notes
    -----
    Each seed's differences get their own least-squares slope through the origin; the trend
    is their mean and its error their standard error, with seeds - 1 degrees of freedom: the
    seeds are the independent units (one packing's runs at several rates are correlated).
    Family by family, 6 seeds resolve a bias only to ~0.6 noise units each, and ten
    observables at five rates make a false "outside noise" likely somewhere even with no
    effect at all; a rate effect is a trend, and one slope tests it with every run at once.
    A linear trend bounds a convex (e.g. inertial, ~v^2) effect from above at the low rates.
    """
    f_ref = rates[reference]
    ref = runs[reference]
    labels = [lab for lab in rates if lab != reference]
    seeds = sorted(set(ref).intersection(*(runs[lab] for lab in labels)))  # paired on all
    x = np.array([rates[lab] - f_ref for lab in labels])
    out = {}
    for k in STATISTICAL:
        d = np.array(
            [[runs[lab][s]["obs"][k] - ref[s]["obs"][k] for lab in labels] for s in seeds]
        )  # seeds x rates
        per_seed = d @ x / (x @ x)
        slope, se = mean_sem(per_seed)
        noise = float(np.std([r["obs"][k] for r in ref.values()], ddof=1))
        bound = abs(slope) + 2 * se
        out[k] = {
            "slope": slope,
            "slope_se": se,
            "dof": len(seeds) - 1,
            "noise": noise,
            "limit_hz": f_ref + noise / bound if bound > 0 else math.inf,
        }
    return out


def quasi_static_range(
    runs: dict[str, dict[int, dict]], rates: dict[str, float], reference: str
) -> list[dict]:
    """For each candidate top rate f*, the trend bounds fitted to the rates up to f* only.

    Returns one row per rate above the reference, ascending: ``frequency_hz`` (f*) and, for
    each observable ``k`` of :data:`STATISTICAL`, the trend's shift at f* in units of one
    run's noise, ``shift_<k>`` = slope (f* - f_ref) / noise, its standard error ``se_<k>``,
    the 2-se bound ``bound_<k>`` = |shift| + 2 se, ``resolved_<k>`` (bound < 1: shown to be
    below one run's noise) and ``ok_<k>`` (no shift beyond the noise detected); ``within``:
    every ``ok``; ``resolved``: every ``resolved``.

    A shift is detected when it is significant, |shift| > z se, and not resolved below the
    noise.  z is Student's t with seeds - 1 degrees of freedom at a two-sided level
    Bonferroni-corrected over the observables (0.05 / 8; z = 4.8 for 6 seeds): a 5 % chance
    that a rate with no effect at all is called outside noise on any of them, since one false
    alarm would end the range.  "Not detected" is weaker than "resolved": where a bound is
    above 1 the data cannot exclude a shift of one run's noise, and the tables say so.
    Fitting only the rates up to f* keeps the fastest families from pulling the trend up when
    an effect sets in late; the range ends at the last f* of an unbroken run of ``within``
    rows.
    """
    from scipy.stats import t as student

    f_ref = rates[reference]
    out = []
    for top in sorted(f for f in rates.values() if f > f_ref):
        subset = {lab: f for lab, f in rates.items() if f <= top}
        t = trends(runs, subset, reference)
        row = {"frequency_hz": top}
        for k, v in t.items():
            z = float(student.isf(0.025 / len(STATISTICAL), v["dof"]))
            shift = v["slope"] * (top - f_ref) / v["noise"]
            se = v["slope_se"] * (top - f_ref) / v["noise"]
            resolved = abs(shift) + 2 * se < 1.0
            row.update(
                {
                    f"shift_{k}": shift,
                    f"se_{k}": se,
                    f"bound_{k}": abs(shift) + 2 * se,
                    f"resolved_{k}": bool(resolved),
                    f"ok_{k}": bool(resolved or abs(shift) <= z * se),
                }
            )
        row["within"] = all(row[f"ok_{k}"] for k in t)
        row["resolved"] = all(row[f"resolved_{k}"] for k in t)
        out.append(row)
    return out


def range_end(ranged: list[dict]) -> float | None:
    """Return the last f* [Hz] of the unbroken run of ``within`` rows, None if the first fails."""
    top = None
    for r in ranged:
        if not r["within"]:
            break
        top = r["frequency_hz"]
    return top


def fastest_within(rows: list[dict]) -> dict | None:
    """Return the fastest study-gauge family that, with every slower one, is within noise."""
    best = None
    for row in sorted(
        (r for r in rows if not r["label"].endswith(CHECK)), key=lambda r: r["frequency_hz"]
    ):
        if not (row["within_noise"] and row["gauge_clear"]):
            break
        best = row
    return best
