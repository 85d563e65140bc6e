"""The quasi-static limit measured: seed families at rising drive rates in one scene.

``dragcell rate-study SCENE.toml --out DIR`` runs the scene at every rate of ``--rates`` on the
same ``--seeds`` prepared packings (seeds 1..R), each over ``--displacement-cm`` of plate
displacement sampled every ``--sample-displacement-mm`` (so every rate takes the same samples
per disk diameter), with the study's gauge (``--gauge``); the lowest rate runs once more with
``--reference-gauge`` (the gauge shipped before the study), to show what the gauge change
alone does.  Every observable is taken in displacement units (:func:`observables`).  Each
family is judged by its paired bias against the lowest rate in units of the noise of one run,
as the accuracy study judges its settings (:func:`experiments.studies.accuracy.table`), and
each observable by its trend with the rate (:func:`trends`, :func:`quasi_static_range`).

The study is a generated sweep (:func:`sweep`: one setting per family, the same seeds in each,
:mod:`experiments.studies.paired`), run by the sweep engine into the ordinary sweep directory
``DIR`` (``DIR/points/f<rate>mHz_seed<k>.h5``), and a post-processing step over it
(:func:`analyse`) that writes ``DIR/rate.md`` (every table: :func:`markdown`,
:func:`range_markdown`, :func:`trend_markdown`), ``rate.csv``, ``range.csv``, ``trends.csv``,
``rate_coarse.csv`` (the same runs read every 4th sample), ``rate_vs_reference_gauge.csv``,
``rate.png`` (:func:`chart`) and ``rate_collapse.png`` (:func:`collapse`); the design and the
results are in ``docs/rate.md``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from analysis import avalanches, correlation, spectra, tails
from analysis.errors import InputError
from analysis.stats import mean_sem
from dem_cell.sections import Scene
from experiments.sweeps.execution import SweepResult, run_sweep
from experiments.sweeps.file import Sweep

from . import accuracy
from .paired import Families, Setting, read_families, study_sweep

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


def families(
    rates, gauge=GAUGE, reference_gauge=REFERENCE_GAUGE, fixed=(), check: float | None = None
) -> dict[str, list[str]]:
    """Label -> overrides: every rate with ``gauge``; one rate also with ``reference_gauge``.

    ``fixed`` overrides (the study's scene changes) follow the rate in every family.  The
    gauge check runs at ``check`` [Hz], one of ``rates`` (default the lowest): a slower rate
    added to a finished study keeps its check where it ran, instead of a new one as costly
    as the new rate.
    """
    check = min(rates) if check is None else check
    if not any(math.isclose(check, r, rel_tol=1e-9) for r in rates):
        raise InputError(f"--check-rate {check:g}: must be one of --rates (Hz)")
    out = {label(r): [f"drive.frequency_hz={r:.12g}", *fixed, *gauge] for r in sorted(rates)}
    out[label(check) + CHECK] = [f"drive.frequency_hz={check:.12g}", *fixed, *reference_gauge]
    return out


def check_label(labels) -> str:
    """Return the gauge check's family label among ``labels`` (the one ending in ``CHECK``)."""
    found = [lab for lab in labels if lab.endswith(CHECK)]
    if len(found) != 1:
        raise InputError(f"a rate study holds one gauge check family; found {len(found)}")
    return found[0]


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


def observe(force: np.ndarray, dt: float, speed: float, scene: Scene) -> dict[str, float]:
    """:func:`observables` of one run of the study, in the displacement units of its scene."""
    from dem_cell.timescales import mean_diameter

    return observables(force, dt * speed, mean_diameter(scene))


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
    scenes: dict[str, Scene],
    overrides: dict[str, list[str]],
    reference: str | None = None,
) -> list[dict]:
    """Rows of :func:`accuracy.table` against ``reference``, plus rate, gauge and numbers.

    ``scenes[label]`` is each family's scene, ``overrides[label]`` its overrides (the
    ``overrides`` column).  ``reference`` defaults to the lowest rate with the study's gauge;
    its seeds' spread is the noise of one run either way.
    Extra columns: ``frequency_hz``, ``speed_m_s``, ``gauge_resonance_hz``,
    ``band_top_hz`` (the band's upper edge in time frequency), ``gauge_clear`` (band top
    below f0/3), ``inertial_number`` (I from the family's mean force), ``substrate_number``
    (I_b), ``froude_b`` = v / sqrt(mu_b g d), and, for cost, ``speedup`` = cost of the gauge
    check family (:func:`check_label`) over this family's, both per cm of drive.
    """
    from dem_cell.timescales import inertial_number, mean_diameter, substrate_inertial_number

    rates = {lab: scenes[lab].drive.frequency for lab in runs}
    low = min(rates.values())
    today = check_label(runs)
    ref = reference or label(low)
    rows = accuracy.table(
        runs,
        scenes[ref].disks.diameters[0],
        reference=ref,
        noise_family=ref,
        statistical=STATISTICAL,
        cost_base=today,
        overrides=overrides,
    )
    for row in rows:
        scene = scenes[row["label"]]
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
        ``runs[label][seed]`` records (:func:`experiments.studies.paired.read_point`).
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


def sweep(
    scene_path,
    *,
    rates=RATES,
    gauge=GAUGE,
    reference_gauge=REFERENCE_GAUGE,
    fixed=(),
    seeds: int = 6,
    displacement_cm: float = DISPLACEMENT_CM,
    sample_mm: float = SAMPLE_MM,
    point: str = "dem",
    check: float | None = None,
) -> Sweep:
    """Return the study's generated sweep: every family of :func:`families` on seeds 1..R.

    Each family's scene is loaded (validated) before anything runs, with a snapshot per cm of
    drive.  The study's own families run first, slowest first (the workers' last points are
    then short ones), and the gauge check last: an interrupted study has its rates complete
    first.

    Raises
    ------
    InputError
        Fewer than two rates, a rate <= 0 or a seed count out of range.
    """
    from dem_cell.scene import load_scene

    if len(rates) < 2 or min(rates) <= 0:
        raise InputError(f"--rates {' '.join(map(str, rates))}: give two or more rates > 0 Hz")
    if not 3 <= seeds <= 1000:
        raise InputError(f"--seeds {seeds}: must be in [3, 1000] (the noise needs 3 seeds)")
    common = [f"output.sample_displacement_mm={sample_mm:.12g}"]
    design, steps = [], {}
    for lab, over in families(rates, gauge, reference_gauge, fixed, check).items():
        scene = load_scene(scene_path, [*over, *common, f"run.displacement_cm={displacement_cm}"])
        snap = scene.steps(0.01 / scene.speed) * scene.solver.dt  # a snapshot per cm of drive
        plan = (*common, f"output.snapshot_interval_s={snap:.12g}")
        plan += (f"run.displacement_cm={displacement_cm}",)
        design.append(Setting(lab, tuple(over), tuple(range(1, seeds + 1)), plan))
        steps[lab] = scene.duration / scene.solver.dt
    order = sorted(steps, key=lambda lab: (lab.endswith(CHECK), -steps[lab]))
    return study_sweep(
        "rate",
        scene_path,
        design,
        description=(
            f"{scene_path}: {seeds} seeds x {displacement_cm:g} cm, sampled every {sample_mm:g} mm"
        ),
        point=point,
        run_order=order,
    )


def study(
    scene_path,
    out: Path,
    *,
    rates=RATES,
    gauge=GAUGE,
    reference_gauge=REFERENCE_GAUGE,
    fixed=(),
    seeds: int = 6,
    displacement_cm: float = DISPLACEMENT_CM,
    transient_cm: float = TRANSIENT_CM,
    sample_mm: float = SAMPLE_MM,
    jobs: int = 1,
    scheduler: str | None = None,
    progress: bool | str = False,
    check: float | None = None,
) -> tuple[SweepResult, tuple[list[dict], list[dict]] | None]:
    """Run every unfinished point of the study, then :func:`analyse` it if all are ok.

    Returns the sweep engine's result and, when every point is ok, the family rows
    (:func:`rate_table`) and the range (:func:`quasi_static_range`); ``None`` when a point
    failed (a rerun retries it).
    """
    if jobs < 1:
        raise InputError(f"--jobs {jobs}: must be >= 1")
    if not 0 <= transient_cm < displacement_cm:
        raise InputError(
            f"--transient-cm {transient_cm:g}: must be in [0, --displacement-cm = "
            f"{displacement_cm:g})"
        )
    design = sweep(
        scene_path,
        rates=rates,
        gauge=gauge,
        reference_gauge=reference_gauge,
        fixed=fixed,
        seeds=seeds,
        displacement_cm=displacement_cm,
        sample_mm=sample_mm,
        check=check,
    )
    result = run_sweep(design, out, workers=jobs, scheduler=scheduler, progress=progress)
    if result.failed:
        return result, None
    return result, analyse(out, transient_cm=transient_cm)


def analyse(out: Path, *, transient_cm: float = TRANSIENT_CM) -> tuple[list[dict], list[dict]]:
    """Post-process a finished rate study in ``out``: every table and chart.

    Returns the family rows (:func:`rate_table`) and the range (:func:`quasi_static_range`).
    """
    from dem_cell.timescales import mean_diameter

    out = Path(out)
    fams = read_families(out, transient_cm / 100, observe)
    runs = dict(sorted(fams.runs.items()))  # by label, as the tables have always listed them
    overrides = {lab: list(s.overrides) for lab, s in fams.settings.items()}
    scenes = fams.scenes
    low = label(min(scenes[lab].drive.frequency for lab in runs))
    diameter = mean_diameter(scenes[low])
    rows = rate_table(runs, scenes, overrides)
    accuracy.write_csv(rows, out / "rate.csv")
    study_rates = {r["label"]: r["frequency_hz"] for r in rows if not r["label"].endswith(CHECK)}
    fitted = trends(runs, study_rates, low)
    ranged = quasi_static_range(runs, study_rates, low)
    accuracy.write_csv(ranged, out / "range.csv")
    with open(out / "trends.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["observable", "unit", "slope_per_hz", "slope_se", "noise", "limit_hz"])
        for k, t in fitted.items():
            w.writerow([k, UNITS[k], t["slope"], t["slope_se"], t["noise"], t["limit_hz"]])
    today = rate_table(runs, scenes, overrides, reference=check_label(runs))
    accuracy.write_csv(today, out / "rate_vs_reference_gauge.csv")
    coarse = coarsen(runs, diameter, 4)
    coarse_rows = rate_table(coarse, scenes, overrides)
    accuracy.write_csv(coarse_rows, out / "rate_coarse.csv")
    coarse_range = quasi_static_range(coarse, study_rates, low)
    sample_mm = scenes[low].table["output"]["sample_displacement_mm"]  # as given, not rounded
    (out / "rate.md").write_text(
        markdown(rows)
        + "\n"
        + range_markdown(ranged)
        + "\n"
        + trend_markdown(fitted)
        + f"\nThe same runs read every 4th sample ({4 * sample_mm:g} mm):"
        "\n\n"
        + markdown(coarse_rows)
        + "\n"
        + range_markdown(coarse_range)
        + "\nAgainst the lowest rate with the reference gauge (the "
        "settings before the study):\n\n" + markdown(today)
    )
    what = _title(fams, transient_cm)
    chart(rows, out / "rate.png", f"{what}; paired bias against {low}", fitted)
    collapse(runs, diameter, out / "rate_collapse.png", what)
    return rows, ranged


def _title(fams: Families, transient_cm: float) -> str:
    """``SCENE: R seeds x L cm, first T cm dropped, sampled every S mm``, as the charts say."""
    head, _, sampled = fams.description.rpartition(", sampled")
    return f"{head}, first {transient_cm:g} cm dropped, sampled{sampled}"


def range_markdown(rows: list[dict]) -> str:
    """Return :func:`quasi_static_range` as Markdown: shift at f* +- se [noise units].

    Marks: none = resolved below the noise; (?) = not detected, but a shift of one run's noise
    not excluded; **x** = a shift beyond the noise detected.
    """
    keys = [k for k in STATISTICAL if f"bound_{k}" in rows[0]]
    lines = [
        "| top rate f* [mHz] | " + " | ".join(TITLES[k] for k in keys) + " | within |",
        "|---|" + "---|" * (len(keys) + 1),
    ]
    for r in rows:
        cells = [
            f"{r[f'shift_{k}']:+.2f} +- {r[f'se_{k}']:.2f}"
            + ("" if r[f"resolved_{k}"] else " (?)" if r[f"ok_{k}"] else " **x**")
            for k in keys
        ]
        verdict = "resolved" if r["resolved"] else "not detected" if r["within"] else "**no**"
        lines.append(f"| {1e3 * r['frequency_hz']:g} | " + " | ".join(cells) + f" | {verdict} |")
    return "\n".join(lines) + "\n"


def markdown(rows: list[dict]) -> str:
    """One column per family, one line per observable: mean and |bias| / noise (+- se)."""
    scale, unit = DISPLAY_SCALE, DISPLAY_UNIT
    order = sorted(rows, key=lambda r: (r["frequency_hz"], not r["label"].endswith(CHECK)))
    lines = ["| | " + " | ".join(r["label"] for r in order) + " |", "|---|" + "---|" * len(order)]

    def line(name, cells):
        lines.append(f"| {name} | " + " | ".join(cells) + " |")

    line(
        "gauge f0 [Hz] / band top [Hz]",
        [f"{r['gauge_resonance_hz']:.3g} / {r['band_top_hz']:.3g}" for r in order],
    )
    line("I / I_b", [f"{r['inertial_number']:.2g} / {r['substrate_number']:.2g}" for r in order])
    line(
        "CPU s per cm (speed-up)",
        [f"{r['cost_s_per_cm']:.3g} ({r['speedup']:.1f}x)" for r in order],
    )
    for k in OBSERVABLES:
        cells = []
        for r in order:
            value = f"{scale.get(k, 1.0) * r[k]:.3g}"
            if k == "mean_overlap":
                value += f" ({r['mean_overlap_err_over_noise']:.2f} tol.)"
            elif not r["is_reference"]:
                mark = "" if r[f"{k}_ok"] else " **x**"
                value += f" ({r[f'{k}_err_over_noise']:.2f} +- {r[f'{k}_se_over_noise']:.2f}{mark})"
            cells.append(value)
        name = TITLES[k] + (f" [{unit[k]}]" if k in unit else "")
        if k == "psd_exponent":
            name += f", {BAND[0]:g}-{BAND[1]:g} cycles/d"
        line(name, cells)
    line("within noise", ["yes" if r["within_noise"] else "no" for r in order])
    return "\n".join(lines) + "\n"


def trend_markdown(fitted: dict[str, dict[str, float]]) -> str:
    """Return the trends as Markdown: slope per 10 mHz in noise units, the rate each allows."""
    lines = [
        "| observable | trend per 10 mHz [noise units] | 2-se bound | rate limit [mHz] |",
        "|---|---|---|---|",
    ]
    for k, t in fitted.items():
        per = 1e-2 / t["noise"]
        lines.append(
            f"| {TITLES[k]} | {t['slope'] * per:+.2f} +- {t['slope_se'] * per:.2f} | "
            f"{(abs(t['slope']) + 2 * t['slope_se']) * per:.2f} | "
            f"{1e3 * t['limit_hz']:.3g} |"
        )
    low = min(fitted.values(), key=lambda t: t["limit_hz"])
    name = next(k for k, t in fitted.items() if t is low)
    lines.append(f"\nMeasured limit: {1e3 * low['limit_hz']:.3g} mHz (set by {TITLES[name]}).\n")
    return "\n".join(lines) + "\n"


def chart(rows: list[dict], path: Path, title: str, fitted: dict | None = None) -> Path:
    """|bias| / noise against rate, one panel per observable, and the cost; returns ``path``.

    Filled markers: within noise on that observable; error bars: one standard error; the
    square: the lowest rate with the reference gauge (the gauge check); the dashed line:
    the 2-standard-error bound of the linear trend (:func:`trends`), where ``fitted`` is given.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 9.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 4)
    study = sorted(
        (r for r in rows if not r["label"].endswith(CHECK)), key=lambda r: r["frequency_hz"]
    )
    check = [r for r in rows if r["label"].endswith(CHECK)]
    for ax, k in zip(axes.flat, OBSERVABLES, strict=False):
        for group, marker, colour in ((study, "o", "C0"), (check, "s", "C3")):
            for r in group:
                e, s = r[f"{k}_err_over_noise"], r[f"{k}_se_over_noise"]
                ax.errorbar(
                    1e3 * r["frequency_hz"],
                    e,
                    yerr=s,
                    fmt=marker,
                    color=colour,
                    mfc=colour if r[f"{k}_ok"] else "white",
                    ms=6,
                    capsize=2,
                )
        ax.plot(
            [1e3 * r["frequency_hz"] for r in study],
            [r[f"{k}_err_over_noise"] for r in study],
            color="C0",
            lw=0.8,
        )
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        if fitted and k in fitted:
            t, f0 = fitted[k], study[0]["frequency_hz"]
            grid = np.geomspace(f0, study[-1]["frequency_hz"], 50)
            ax.plot(
                1e3 * grid,
                (abs(t["slope"]) + 2 * t["slope_se"]) * (grid - f0) / t["noise"],
                "k--",
                lw=0.8,
            )
            ax.text(
                0.03,
                0.93,
                f"limit {1e3 * t['limit_hz']:.3g} mHz",
                transform=ax.transAxes,
                fontsize=8,
                va="top",
            )
        ax.set_xscale("log")
        ax.set_xlabel("plate frequency [mHz]")
        ax.set_ylabel(
            "tolerance units"
            if k == "mean_overlap"
            else "KS / KS between seeds"
            if k == "ks"
            else "|bias| / noise of one run"
        )
        extra = f", {BAND[0]:g}-{BAND[1]:g} cycles/d" if k == "psd_exponent" else ""
        ax.set_title(f"({chr(97 + OBSERVABLES.index(k))}) {TITLES[k]}{extra}", fontsize=10)
    ax = axes.flat[len(OBSERVABLES)]
    ax.plot(
        [1e3 * r["frequency_hz"] for r in study],
        [r["cost_s_per_cm"] for r in study],
        "o-",
        color="C0",
        label="study gauge",
    )
    for r in check:
        ax.plot(
            1e3 * r["frequency_hz"], r["cost_s_per_cm"], "s", color="C3", label="reference gauge"
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("plate frequency [mHz]")
    ax.set_ylabel("CPU s per cm of drive")
    ax.set_title(f"({chr(97 + len(OBSERVABLES))}) cost", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    ax = axes.flat[len(OBSERVABLES) + 1]
    ax.axis("off")
    ax.text(
        0.0,
        0.95,
        "circles: study gauge, against the lowest rate\n"
        "red square: lowest rate, reference gauge\nfilled: within the noise of one run\n"
        "dotted line: noise of one run (overlap: tolerance)\nerror bars: one standard error\n"
        "dashed: 2-se bound of the linear trend\n(limit: where it meets the noise)",
        va="top",
        fontsize=9,
        transform=ax.transAxes,
    )
    fig.suptitle(title)
    fig.savefig(path, dpi=100)
    return path


def collapse(runs: dict[str, dict[int, dict]], diameter: float, path: Path, title: str) -> Path:
    """Seed-averaged P(q) against cycles per diameter and P(F/<F>), one curve per family.

    In displacement units the spectra of two rates lie on one curve when the statistics are
    rate independent (the paper's Fig. 6b collapse); the band of the exponent is shaded.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.8), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax_s, ax_p = fig.subplots(1, 2)
    order = sorted(runs, key=lambda lab: (float(lab[1:].split("mHz")[0]), lab))
    colours = {lab: f"C{i}" for i, lab in enumerate(order)}
    edges = np.linspace(0.0, 5.0, 51)
    for lab in order:
        psd, freq, hist = [], None, []
        for r in runs[lab].values():
            dx = r["dt"] * r["speed"]
            nperseg = min(r["force"].size, max(16, int(round(SEGMENT / dx))))
            sp = spectra.power_spectrum(r["force"], dx, nperseg=nperseg)
            freq = sp.freq * diameter  # cycles per diameter
            psd.append(sp.psd / diameter)  # N^2 per (cycle per diameter)
            hist.append(np.histogram(r["force"] / r["force"].mean(), edges, density=True)[0])
        style = "--" if lab.endswith(CHECK) else "-"
        ax_s.loglog(
            freq[1:], np.mean(psd, axis=0)[1:], style, color=colours[lab], lw=1.2, label=lab
        )
        centre = 0.5 * (edges[1:] + edges[:-1])
        ax_p.semilogy(centre, np.mean(hist, axis=0), style, color=colours[lab], lw=1.2, label=lab)
    ax_s.axvspan(*BAND, color="0.9", zorder=0, label="exponent band")
    ax_s.set_xlabel("spatial frequency q [cycles per mean disk diameter]")
    ax_s.set_ylabel("P(q) [N$^2$ per cycle/d]")
    ax_s.set_title("(a) power spectrum in displacement units, seed mean", fontsize=10)
    ax_s.legend(fontsize=7, loc="lower left")
    ax_p.set_xlabel("F / <F>")
    ax_p.set_ylabel("P(F/<F>)")
    ax_p.set_title("(b) force distribution, seed mean", fontsize=10)
    ax_p.legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    fig.savefig(path, dpi=100)
    return path
