"""Speed against accuracy of the DEM: seed ensembles at a fine reference and at cheaper settings.

``dragcell accuracy SCENE.toml --out DIR`` runs every numerical setting of :data:`POINTS` on the
same ``--seeds`` prepared packings (seeds 1..R, each a typical run: the scene's own length unless
``--displacement-cm`` says otherwise) and writes ``DIR/accuracy.csv`` (one row per setting; the
same as Markdown in ``DIR/accuracy.md``),
``DIR/accuracy.png`` (one panel per observable: bias in units of one run's noise against cost,
Pareto front marked) and ``DIR/families.json``.  Cost is CPU time of the run's process per cm of
plate displacement (pymunk steps on one thread), so a shared machine does not distort it.

The study is a generated sweep (:func:`sweep`, :func:`experiments.studies.paired.study_sweep`):
``DIR`` is an ordinary sweep directory (``DIR/points/LABEL_seedK.h5``, ``summary.csv``), run by
the sweep engine with its fingerprints, resume, Dask workers and fault handling, and readable by
``dragcell report`` and ``analyze``; :func:`analyse` is the post-processing step that builds the
tables and the chart from it.  The design is data: :data:`POINTS`, one line per setting.

Observables (:func:`observables`), after a start-up transient: mean <F> and std(F) of the gauge
force, the shape of P(F/<F>) (KS distance), the correlation length dx_c = v t_c (exponential fit
of the autocorrelation), the high-frequency spectral exponent in :data:`BAND` (below the gauge
resonance f0 = 24.9 Hz, above 1/t_c ~ 0.4 Hz) and the mean contact overlap.  :func:`table`
judges every setting against the reference in units of one run's noise (:func:`run_noise`),
:func:`front_choice` picks the cheapest setting within noise on every observable.

Why ensembles.  The dynamics are chaotic: two settings give independent realisations, and one
run of a few cm has a large, heavy-tailed spread (a rare long jam doubles <F>).  So each setting
is judged by its *bias*: the mean over seeds of (setting - reference) on the same packing, with
its standard error from the scatter of those paired differences.  The yardstick is the noise of
one typical run, ``sigma``: the standard deviation of the observable over the seeds of a run at
the shipped settings (:data:`NOISE_FAMILY`; the reference's seeds if it is not in the study).
A setting is *within noise* for an observable when its bias is below what a user sees between
two seeds: either resolved so (``|bias| + 2 se < sigma``) or not detected (``|bias| < 2 se``)
with its estimate below ``sigma`` (:func:`within`).  KS: the mean distance of each seed's
P(F/<F>) to the reference's on the same seed, against the mean distance between two seeds
of the noise family; within noise when that ratio is not significantly above 1
(ratio - 2 se < 1).  That is the demo cell's rule (:data:`FAMILY_2SE`); the paper cell's
designs judge by :data:`POOLED_T` (:class:`Rule`, the design's ``rule``): ``sigma`` pooled
over every setting's seeds unless Bartlett's test rejects a common spread (then the noise
family's own, flagged: :func:`yardstick`), and Student t quantiles on the paired dof in place
of the 2.
Overlap is not a statistical quantity (the rigid limit is 0): it is judged against
:data:`OVERLAP_TOLERANCE` of a small diameter, the order of the real disks' elastic
indentation (:func:`overlap_tolerance`).

The reference is checked the same way: ``check`` halves its time step once more and must be
within noise of it; at twice the reference's cost it gets ``--check-seeds`` seeds (its bias
is paired on the seeds it shares with the reference).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from analysis import correlation, spectra, stats
from analysis.errors import InputError
from analysis.stats import mean_sem
from experiments.sweeps.execution import SweepResult, run_sweep
from experiments.sweeps.file import Sweep

from .paired import axis, read_families, settings, study_sweep

#: Numerical settings: label -> ``section.key=value`` overrides of the scene.  "reference" is the
#: fine run; "check" refines it once more (it must be within noise of the reference: the
#: reference is converged).
POINTS: dict[str, list[str] | tuple[str, ...]] = {
    "reference": ["solver.dt_s=2.5e-4", "solver.iterations=40", "solver.slop_fraction=1e-4"],
    "check": ["solver.dt_s=1.25e-4", "solver.iterations=40", "solver.slop_fraction=1e-4"],
    "default": [],
    "dt5e-4_it40": ["solver.dt_s=5e-4", "solver.iterations=40", "solver.slop_fraction=1e-4"],
    "dt1e-3_it20": ["solver.dt_s=1e-3", "solver.iterations=20"],
    "dt1e-3_it10": ["solver.dt_s=1e-3", "solver.iterations=10"],
    "dt1e-3_it5": ["solver.dt_s=1e-3", "solver.iterations=5"],
    "dt2e-3_it20": ["solver.dt_s=2e-3", "solver.iterations=20"],
    "dt2e-3_it10": ["solver.dt_s=2e-3", "solver.iterations=10"],
    "dt2e-3_it5": ["solver.dt_s=2e-3", "solver.iterations=5"],
    "dt3e-3_it10": ["solver.dt_s=3e-3", "solver.iterations=10"],
    "dt3e-3_it5": ["solver.dt_s=3e-3", "solver.iterations=5"],
    # an axis of one key is one line: a setting per value, labelled by the name and the value
    **axis("solver.slop_fraction", ["1e-2"], "slop"),
    **axis("solver.overlap_correction", ["0.5"], "corr"),
}
#: The settings a bare ``dragcell accuracy`` runs (the rest only with ``--points``).
STUDY = (
    "reference",
    "check",
    "default",
    "dt5e-4_it40",
    "dt1e-3_it10",
    "dt1e-3_it5",
    "dt2e-3_it20",
    "dt2e-3_it10",
    "dt2e-3_it5",
    "dt3e-3_it10",
    "dt3e-3_it5",
)
REFERENCE, CHECK = "reference", "check"
#: The costly refinements, run first; the check gets only ``--check-seeds`` seeds.
FINE = (REFERENCE, CHECK)
#: Whose seed-to-seed spread is the noise of a typical run: a run at the shipped settings.
NOISE_FAMILY = "default"
#: Spectral band [Hz]: below f0/3 (gauge resonance 24.9 Hz) and above 1/t_c (~0.4 Hz).
BAND = (1.0, 8.0)
OBSERVABLES = ("mean", "std", "ks", "dx_c", "psd_exponent", "mean_overlap")
STATISTICAL = ("mean", "std", "dx_c", "psd_exponent")
UNITS = {"mean": "N", "std": "N", "ks": "-", "dx_c": "m", "psd_exponent": "-", "mean_overlap": "m"}
#: Mean overlap allowed, in small diameters (see :func:`overlap_tolerance`).
OVERLAP_TOLERANCE = 1e-3


#: Snapshot interval of every run [s] (the mean contact overlap is read from the snapshots).
SNAPSHOT_S = 2.0


def sweep(
    scene_path,
    *,
    labels: list[str] | None = None,
    seeds: int = 8,
    check_seeds: int = 4,
    displacement_cm: float | None = None,
    point: str = "dem",
    design: Design | None = None,
) -> Sweep:
    """Return the study's generated sweep: every setting of ``labels`` on seeds 1..``seeds``.

    The check gets seeds 1..``check_seeds``.  The reference and the check, the costliest
    settings, run first (the workers' last points are then short ones).  ``design`` (default
    :data:`DEMO`) gives the settings and the run plan, derived from the base scene.

    Raises
    ------
    InputError
        An unknown label, no reference, or a seed count out of range.
    SceneError
        A setting the scene refuses, naming the setting.
    """
    design = design or DEMO
    labels = labels or list(design.study)
    unknown = [lab for lab in labels if lab not in design.points]
    if unknown or design.reference not in labels:
        raise InputError(
            f"--points {' '.join(labels)}: unknown {unknown} or no {design.reference!r}; "
            f"choose from {list(design.points)}"
        )
    if not 3 <= seeds <= 1000:
        raise InputError(f"--seeds {seeds}: must be in [3, 1000] (the noise needs 3 seeds)")
    if design.check in labels and not 3 <= check_seeds <= seeds:
        raise InputError(f"--check-seeds {check_seeds}: must be in [3, --seeds = {seeds}]")
    common = design.plan(_base_scene(scene_path), displacement_cm)
    table = {lab: design.points[lab] for lab in labels}
    main = {lab: o for lab, o in table.items() if lab != design.check}
    checks = {lab: o for lab, o in table.items() if lab == design.check}
    built = [
        *settings(main, range(1, seeds + 1), common),
        *settings(checks, range(1, check_seeds + 1), common),
    ]
    built.sort(key=lambda s: labels.index(s.label))
    length = next((c.partition("=")[2] + " cm" for c in common if c.startswith("run.disp")), "")
    return study_sweep(
        design.name,
        scene_path,
        built,
        description=f"{scene_path}: {seeds} seeds x {length or 'the scene run length'}",
        point=point,
        run_order=[lab for lab in labels if lab in design.fine],
    )


def _base_scene(scene_path):
    """Return the study's base scene, validated once (its notes are the runs' to give)."""
    import warnings

    from dem_cell.scene import load_scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_scene(scene_path)


def study(
    scene_path,
    out: Path,
    *,
    labels: list[str] | None = None,
    seeds: int = 8,
    check_seeds: int = 4,
    displacement_cm: float | None = None,
    transient_cm: float | None = None,
    jobs: int = 1,
    scheduler: str | None = None,
    progress: bool | str = False,
    design: Design | None = None,
) -> tuple[SweepResult, list[dict] | None]:
    """Run every unfinished point of the study, then :func:`analyse` it.

    Returns the sweep engine's result and the table's rows.  A setting with a failed run (a
    monitor stopped it) is left out of the table and listed with its errors beside it
    (:func:`analyse`); the rows are ``None`` only when the reference setting failed.
    ``transient_cm`` defaults to the design's.
    """
    design = design or DEMO
    if jobs < 1:
        raise InputError(f"--jobs {jobs}: must be >= 1")
    transient_cm = design.transient_cm if transient_cm is None else transient_cm
    check_transient(transient_cm)
    plan = sweep(
        scene_path,
        labels=labels,
        seeds=seeds,
        check_seeds=check_seeds,
        displacement_cm=displacement_cm,
        design=design,
    )
    result = run_sweep(plan, out, workers=jobs, scheduler=scheduler, progress=progress)
    if any(pid.rsplit("_seed", 1)[0] == design.reference for pid in result.failed_points):
        return result, None
    return result, analyse(out, transient_cm=transient_cm, design=design)


def check_transient(transient_cm: float) -> None:
    """Refuse a start-up length out of range, in one line."""
    if not 0 <= transient_cm < 1e4:
        raise InputError(f"--transient-cm {transient_cm:g}: must be in [0, 1e4)")


def analyse(
    out: Path, *, transient_cm: float | None = None, design: Design | None = None
) -> list[dict]:
    """Post-process a study: its table, CSV, Markdown, chart and families.

    Reads the finished study directory ``out`` (:func:`sweep` of ``design``, default
    :data:`DEMO`, run by the sweep engine) and writes ``NAME.csv``, ``NAME_runs.csv`` (every
    run's observables: :func:`write_runs`), ``NAME.md``,
    ``families.json`` and ``NAME.png`` into it (``NAME`` the design's); returns the rows of
    :func:`table`.

    Raises
    ------
    InputError
        ``out`` has no reference setting of ``design`` (another design's study), or
        unfinished points.
    """
    design = design or DEMO
    transient_cm = design.transient_cm if transient_cm is None else transient_cm
    check_transient(transient_cm)
    out = Path(out)
    fams = read_families(out, transient_cm / 100, design.observe)
    if design.reference not in fams.runs:
        raise InputError(
            f"{out}: has no {design.reference!r} setting (settings {list(fams.runs)}): "
            f"not a study of the {design.name!r} design"
        )

    def judged(runs, stem: str) -> list[dict]:
        rows = table(
            runs,
            fams.scenes[design.reference].disks.diameters[0],
            reference=design.reference,
            noise_family=design.noise_family,
            statistical=design.statistical,
            overrides=design.points,
            rule=design.rule,
        )
        write_csv(rows, out / f"{stem}.csv")
        (out / f"{stem}.md").write_text(markdown(rows, design))
        return rows

    rows = judged(fams.runs, design.name)
    write_runs(fams.runs, out / f"{design.name}_runs.csv", fams.description)
    if fams.failed:  # a setting that does not run is a result: said beside the table
        with open(out / f"{design.name}.md", "a") as fh:
            fh.write("\n" + failed_text(fams) + "\n")
    if design.reread > 1:
        judged(
            reread(fams.runs, fams.scenes, design.reread, design.observe), f"{design.name}_reread"
        )
    families = {
        r["label"]: {k: (r[k], r[f"{k}_bias"], r[f"{k}_se"]) for k in design.observables}
        for r in rows
    }
    with open(out / "families.json", "w") as fh:
        json.dump(
            {
                "columns": ["family mean", "bias vs reference", "standard error"],
                "families": families,
            },
            fh,
            indent=1,
        )
    chart(
        rows,
        out,
        f"{fams.description}, first {transient_cm:g} cm "
        f"dropped; bias against the {design.reference} on the same seeds",
        design,
        fams.scenes[design.reference],
    )
    return rows


def failed_text(fams) -> str:
    """Say which settings did not run, how many of their runs failed, and the first error."""
    lines = [
        f"- `{label}`: {len(errors)} of {len(fams.settings[label].seeds)} runs stopped "
        f"({errors[0]})"
        for label, errors in fams.failed.items()
    ]
    return (
        "**Settings that did not run** (left out of the table; a monitor or the scene "
        "stopped them):\n\n" + "\n".join(lines)
    )


def reread(
    runs: dict[str, dict[int, dict]], scenes: dict, every: int, observe: Callable[..., dict]
) -> dict[str, dict[int, dict]]:
    """Return the same runs read every ``every``-th sample, their observables recomputed.

    ``scenes[label]`` is each setting's scene (``observe`` takes it); the contact overlap,
    read from the snapshots, and the cost are kept.
    """
    out: dict[str, dict[int, dict]] = {}
    for lab, fam in runs.items():
        for seed, r in fam.items():
            force, dt = r["force"][::every], every * r["dt"]
            obs = {
                **observe(force, dt, r["speed"], scenes[lab]),
                "mean_overlap": r["obs"]["mean_overlap"],
            }
            out.setdefault(lab, {})[seed] = {**r, "force": force, "dt": dt, "obs": obs}
    return out


def overlap_tolerance(small_diameter: float) -> float:
    """Overlap a rigid-disk solver may leave [m]: ``OVERLAP_TOLERANCE`` small diameters.

    The real disks are soft: photoelastic polymer of Young's modulus E ~ 4 MPa (PSM-4 class,
    an assumption like the density), 6.6 mm thick, carrying chain forces F ~ 0.1 N.  A 2D
    (line) Hertz contact indents by ~ (F / (pi E* t)) (2 ln(4R/b) + 1) ~ 2e-6 m x 5 ~ 1e-5 m,
    i.e. ~1e-3 of a diameter: an overlap below that is inside the physics the rigid model
    already leaves out.
    """
    return OVERLAP_TOLERANCE * small_diameter


def observables(force: np.ndarray, dt: float, speed: float) -> dict[str, float]:
    """<F>, std, dx_c [m] and spectral exponent in :data:`BAND` of one force segment [N]."""
    tc = correlation.correlation_time(correlation.autocorrelation(force, dt)).t_c
    fit = spectra.spectral_exponent(spectra.power_spectrum(force, dt), BAND)
    return {
        "mean": float(force.mean()),
        "std": float(force.std()),
        "dx_c": float(tc * speed),
        "psd_exponent": float(fit.exponent),
    }


def observe(force: np.ndarray, dt: float, speed: float, scene=None) -> dict[str, float]:
    """:func:`observables` of one run of a study (its scene is not needed)."""
    return observables(force, dt, speed)


def demo_plan(scene, displacement_cm: float | None) -> tuple[str, ...]:
    """Run plan of the demo design: snapshots every :data:`SNAPSHOT_S`, the scene's length."""
    plan = [f"output.snapshot_interval_s={SNAPSHOT_S:.12g}"]
    if displacement_cm:
        plan.append(f"run.displacement_cm={displacement_cm}")
    return tuple(plan)


@dataclass(frozen=True)
class Rule:
    """How a study judges a paired bias: the yardstick it is measured in and the bound on it.

    Attributes
    ----------
    pooled : bool
        True: one run's noise of an observable is its seed spread pooled over every setting
        of the study (they run on the same packings), unless a test of a common spread
        rejects it (:func:`yardstick`); False: the spread of the noise family's seeds alone.
    level : float or None
        Two-sided level [-] of the bounds on a bias, Student t on the paired differences'
        degrees of freedom, and of the test of a common spread; None: the flat 2 standard
        errors of the rule the demo cell's and the rate study's tables were built with.

    Examples
    --------
    >>> round(POOLED_T.factor(5), 3), FAMILY_2SE.factor(5)
    (2.571, 2.0)
    """

    pooled: bool
    level: float | None

    def factor(self, dof: int) -> float:
        """Return the standard errors in the bound on a bias of ``dof`` degrees of freedom [-]."""
        from scipy.stats import t

        if self.level is None:
            return 2.0
        return float(t.ppf(1 - self.level / 2, dof)) if dof >= 1 else math.inf

    def text(self, family: str) -> str:
        """Return the rule in words, for the head of a table (``family``: the noise family)."""
        if self.level is None:
            return (
                f"Noise: the seed spread of `{family}` (one run's scatter between packings). "
                "Within noise: resolved (|bias| + 2 se < noise) or not detected "
                "(|bias| < 2 se and < noise). Entries: |bias| / noise +- se / noise."
            )
        pct = f"{100 * (1 - self.level):g} %"
        return (
            "Noise of each observable: the seed spread pooled over every setting (pooled "
            "within-setting variance, dof = sum of (seeds - 1)), unless Bartlett's test rejects "
            f"a common spread at {100 * self.level:g} %: then "
            f"the spread of `{family}`'s own seeds, flagged in the noise row. Within noise: "
            "resolved (|bias| + t se < noise) or not detected (|bias| < t se and < noise), t "
            f"the two-sided {pct} Student quantile on the paired differences' dof (seeds - 1: "
            f"t = {self.factor(5):.2f} at 6 seeds, {self.factor(2):.2f} at 3). KS: distance to "
            f"the reference over the mean distance between two `{family}` seeds, within when "
            "ratio - t se < 1. Entries: |bias| / noise +- se / noise; **x**: not within noise."
        )


#: The paper-cell studies' rule: pooled yardstick, Student t bounds at 95 %.
POOLED_T = Rule(pooled=True, level=0.05)
#: The rule of the demo cell's, the rate study's and the freeze tables: one family's spread,
#: flat 2 se (their committed tables were built with it).
FAMILY_2SE = Rule(pooled=False, level=None)


@dataclass(frozen=True)
class Design:
    """One study of numerical settings or ingredients: what runs and what is judged, as data.

    Attributes
    ----------
    name : str
        The study's sweep name (``sweep.json``); a directory holds one design.
    points : mapping
        Label -> ``section.key=value`` overrides of the base scene (TOML units).
    study : tuple of str
        The settings a bare run runs, ``reference`` first.
    reference : str
        The setting every bias is taken against, seed by seed.
    check : str or None
        The reference refined once more; it runs on ``--check-seeds`` seeds only.
    noise_family : str
        Whose seed-to-seed spread is the noise of one run (the shipped settings).
    statistical : tuple of str
        Observables of ``observe`` judged against that noise (``ks`` and
        ``mean_overlap`` are judged always, after them).
    observe : callable
        ``observe(force [N], dt [s], speed [m/s], scene) -> dict`` of one run's observables.
    plan : callable
        ``plan(base scene, displacement_cm or None) -> overrides`` of every setting: the run
        length, the sampling and the snapshots, from the base scene.
    transient_cm : float
        Start-up drive left out of the analysis [cm], unless ``--transient-cm`` says.
    titles, scale, units : mapping
        Column title, display factor from SI and display unit of each observable.
    band : callable
        ``band(scene or None) -> str``: the spectral band as the chart's panel says it.
    order : tuple of str
        The judged columns in the table's order; empty: ``statistical``, then ``ks`` and
        ``mean_overlap``.
    reread : int
        When > 1, the runs are also read every ``reread``-th sample (the scene's own sampling
        when the plan samples finer) and judged again: ``NAME_reread.csv`` and ``.md``.
    rule : Rule
        How a bias is judged (:data:`POOLED_T` in the paper cell, :data:`FAMILY_2SE` here).
    """

    name: str
    points: Mapping[str, Sequence[str]]
    study: tuple[str, ...]
    reference: str
    check: str | None
    noise_family: str
    statistical: tuple[str, ...]
    observe: Callable[..., dict]
    plan: Callable[..., tuple[str, ...]]
    transient_cm: float = 1.0
    titles: Mapping[str, str] = field(default_factory=dict)
    scale: Mapping[str, float] = field(default_factory=dict)
    units: Mapping[str, str] = field(default_factory=dict)
    band: Callable[..., str] = lambda scene: f"band {BAND[0]:g}-{BAND[1]:g} Hz"
    order: tuple[str, ...] = ()
    reread: int = 0
    rule: Rule = FAMILY_2SE

    @property
    def observables(self) -> tuple[str, ...]:
        """Every judged column, in the table's order."""
        return self.order or (*self.statistical, "ks", "mean_overlap")

    @property
    def fine(self) -> tuple[str, ...]:
        """The costly refinements, run first."""
        return tuple(lab for lab in (self.reference, self.check) if lab)


#: The demo cell's design (docs/accuracy.md): :data:`POINTS` with the time-band observables.
DEMO = Design(
    name="accuracy",
    points=POINTS,
    study=STUDY,
    reference=REFERENCE,
    check=CHECK,
    noise_family=NOISE_FAMILY,
    statistical=STATISTICAL,
    observe=observe,
    plan=demo_plan,
    order=OBSERVABLES,
    titles={
        "mean": "<F> [mN]",
        "std": "std [mN]",
        "ks": "KS ratio",
        "dx_c": "dx_c [mm]",
        "psd_exponent": "exponent",
        "mean_overlap": "overlap [um]",
    },
    scale={
        "mean": 1e3,
        "std": 1e3,
        "ks": 1.0,
        "dx_c": 1e3,
        "psd_exponent": 1.0,
        "mean_overlap": 1e6,
    },
)


def ks(a: np.ndarray, b: np.ndarray) -> float:
    """KS distance of P(F/<F>) between two samples."""
    return float(stats.ks_distance(a, b).statistic)


def run_noise(
    family: dict[int, dict], statistical: tuple[str, ...] = STATISTICAL
) -> dict[str, float]:
    """Noise of one typical run: std of each observable over one family's seeds.

    KS: the mean distance between the P(F/<F>) of two different seeds.
    """
    runs = [family[s] for s in sorted(family)]
    if len(runs) < 3:
        raise InputError(f"--seeds {len(runs)}: the noise of a run needs >= 3 seeds")
    out = {k: float(np.std([r["obs"][k] for r in runs], ddof=1)) for k in statistical}
    out["ks"] = float(
        np.mean([ks(a["force"], b["force"]) for i, a in enumerate(runs) for b in runs[i + 1 :]])
    )
    return out


def family_stats(family: dict[int, dict]) -> dict[str, tuple[float, float]]:
    """Mean and standard error of the mean of each observable over a family's seeds."""
    runs = list(family.values())
    return {k: mean_sem([r["obs"][k] for r in runs]) for k in runs[0]["obs"]}


@dataclass(frozen=True)
class Yardstick:
    """One run's noise of one observable: the spread a study's biases are measured in.

    Attributes
    ----------
    sigma : float
        The spread [the observable's unit]: a standard deviation over seeds.
    dof : int
        Its degrees of freedom, sum of (seeds - 1) over the settings it rests on.
    pooled : bool
        Pooled over ``settings`` settings; False: one family's own seeds.
    settings : int
        How many settings' seeds it rests on.
    p_common : float
        p-value of Bartlett's test of a common spread over the settings [-]; NaN when not
        tested.
    """

    sigma: float
    dof: int
    pooled: bool
    settings: int
    p_common: float

    def interval(self, level: float = 0.05) -> tuple[float, float]:
        """Two-sided ``level`` interval of the true spread [unit of ``sigma``], chi^2 on dof.

        Examples
        --------
        >>> lo, hi = Yardstick(1.0, 5, False, 1, math.nan).interval()
        >>> round(lo, 2), round(hi, 2)  # one family of 6 seeds
        (0.62, 2.45)
        """
        from scipy.stats import chi2

        if self.dof < 1:
            return math.nan, math.nan
        lo, hi = chi2.ppf([1 - level / 2, level / 2], self.dof)
        return float(self.sigma * math.sqrt(self.dof / lo)), float(
            self.sigma * math.sqrt(self.dof / hi)
        )


def yardstick(values: Mapping[str, Sequence[float]], own: str, rule: Rule) -> Yardstick:
    """Return one run's noise of one observable from its values by setting and seed.

    Parameters
    ----------
    values : mapping
        Setting label -> the observable on each of its seeds [any unit]; the settings run
        on the same packings.
    own : str
        The setting whose spread is the noise when it is not pooled (the noise family).
    rule : Rule
        ``rule.pooled`` False: the spread of ``own``'s seeds (NaN on a NaN seed, as its
        tables were built).  True: the pooled within-setting standard deviation,
        ``sqrt(sum (n_i - 1) s_i^2 / sum (n_i - 1))`` over the settings with two or more
        finite values, unless Bartlett's test (:func:`scipy.stats.bartlett`) rejects a
        common spread at ``rule.level``; then ``own``'s finite values alone, ``pooled``
        False.

    Notes
    -----
    Bartlett's test, not the Brown-Forsythe (median Levene) one: at 6 seeds per setting the
    robust test has little power (in the paper-cell ingredient table the settings' spreads
    of <F> range over a factor 6, 7.2 mN without contact friction to 45 mN without wall
    friction, and it gives p = 0.25; Bartlett p = 0.019), and Bartlett's excess rejections
    under heavy tails only fall back to the noise family's own spread, never pool
    unequal ones.  The settings share their packings, so their spreads are positively
    correlated: the pooled spread's effective degrees of freedom lie between ``own``'s and
    the nominal sum of (n_i - 1) it reports, and the test has less power than for
    independent groups.

    Examples
    --------
    >>> y = yardstick({"a": [1.0, 2.0, 3.0], "b": [2.0, 4.0, 6.0]}, "a", POOLED_T)
    >>> round(y.sigma, 4), y.dof, y.pooled  # sqrt((2 * 1 + 2 * 4) / 4)
    (1.5811, 4, True)
    """
    if not rule.pooled:
        v = np.asarray(values[own], float)
        return Yardstick(float(np.std(v, ddof=1)), v.size - 1, False, 1, math.nan)
    groups = {lab: np.asarray(v, float) for lab, v in values.items()}
    groups = {lab: v[np.isfinite(v)] for lab, v in groups.items()}
    groups = {lab: v for lab, v in groups.items() if v.size >= 2}
    mine = groups.get(own, np.zeros(0))

    def alone(p: float) -> Yardstick:
        sigma = float(np.std(mine, ddof=1)) if mine.size >= 2 else math.nan
        return Yardstick(sigma, max(mine.size - 1, 0), False, 1, p)

    if len(groups) < 2:
        return alone(math.nan)
    from scipy.stats import bartlett

    with np.errstate(invalid="ignore", divide="ignore"):  # a zero spread: p is NaN
        p = float(bartlett(*groups.values()).pvalue)
    if p < rule.level:
        return alone(p)
    dof = sum(v.size - 1 for v in groups.values())
    ss = sum(float(np.sum((v - v.mean()) ** 2)) for v in groups.values())
    return Yardstick(math.sqrt(ss / dof), dof, True, len(groups), p)


def table(
    runs: dict[str, dict[int, dict]],
    small_diameter: float,
    *,
    reference: str = REFERENCE,
    noise_family: str = NOISE_FAMILY,
    statistical: tuple[str, ...] = STATISTICAL,
    cost_base: str = "default",
    overrides: dict[str, list[str]] = POINTS,
    rule: Rule = FAMILY_2SE,
) -> list[dict]:
    """One row per setting: cost, family means, paired bias against the reference, verdicts.

    ``runs[label][seed]`` is :func:`experiments.studies.paired.read_point`'s record.  Columns
    per observable ``k``: ``k`` (family mean), ``k_bias`` and ``k_se`` (mean and standard error
    of the paired differences to ``reference``), ``k_noise`` (one run's noise,
    :func:`yardstick` under ``rule``: pooled over the settings, or the seed spread of
    ``noise_family``, of the reference without it), ``k_noise_lo`` and ``k_noise_hi`` (its
    95 % chi^2 interval), ``k_noise_dof``, ``k_noise_pooled`` and ``k_noise_p`` (its degrees
    of freedom, whether it is pooled, the p-value of a common spread), ``k_err_over_noise``
    = |bias| / noise, ``k_se_over_noise``, ``k_t`` (standard errors in the bound: Student t
    on the paired dof, or 2), ``k_ucb_over_noise`` = (|bias| + t se) / noise and ``k_ok``.
    For ``ks`` the bias is the mean KS distance to the reference seed by seed and
    ``err_over_noise`` its ratio to the mean distance between two seeds of the noise family;
    for ``mean_overlap`` the value itself over the tolerance.  ``statistical`` names the
    observables of ``obs`` judged against the noise (besides ``ks`` and ``mean_overlap``);
    costs are relative to the family ``cost_base``.
    """
    ref = runs[reference]
    typical = runs.get(noise_family, {})
    own = noise_family if len(typical) >= 3 else reference
    sigma = run_noise(runs[own], statistical)  # checks there are 3 seeds; KS from it
    noise = {
        k: yardstick(
            {lab: [r["obs"][k] for _, r in sorted(fam.items())] for lab, fam in runs.items()},
            own,
            rule,
        )
        for k in statistical
    }
    tol = overlap_tolerance(small_diameter)
    base = runs.get(cost_base)
    base_cost = np.mean([r["cost_s_per_cm"] for r in base.values()]) if base else math.nan
    rows = []
    for label, fam in runs.items():
        seeds = sorted(set(fam) & set(ref))
        t = rule.factor(len(seeds) - 1)
        cost = float(np.mean([r["cost_s_per_cm"] for r in fam.values()]))
        row = {
            "label": label,
            "overrides": " ".join(overrides.get(label, [])),
            "seeds": len(fam),
            "cpu_s": float(sum(r["cpu_s"] for r in fam.values())),
            "cost_s_per_cm": cost,
            "cost_ratio": cost / base_cost,
        }
        for k in statistical:
            d = np.array([fam[s]["obs"][k] - ref[s]["obs"][k] for s in seeds])
            bias, se = mean_sem(d) if label != reference else (0.0, 0.0)
            y = noise[k]
            lo, hi = y.interval()
            row.update(
                {
                    k: float(np.mean([r["obs"][k] for r in fam.values()])),
                    f"{k}_bias": bias,
                    f"{k}_se": se,
                    f"{k}_noise": y.sigma,
                    f"{k}_noise_lo": lo,
                    f"{k}_noise_hi": hi,
                    f"{k}_noise_dof": y.dof,
                    f"{k}_noise_pooled": y.pooled,
                    f"{k}_noise_p": y.p_common,
                    f"{k}_err_over_noise": abs(bias) / y.sigma,
                    f"{k}_se_over_noise": se / y.sigma,
                    f"{k}_t": t,
                    f"{k}_ucb_over_noise": (abs(bias) + t * se) / y.sigma,
                    f"{k}_ok": within(bias, se, y.sigma, t),
                }
            )
        if label == reference:
            dist, se = sigma["ks"], 0.0
        else:
            dist, se = mean_sem(np.array([ks(fam[s]["force"], ref[s]["force"]) for s in seeds]))
        row.update(
            {
                "ks": dist,
                "ks_bias": dist,
                "ks_se": se,
                "ks_noise": sigma["ks"],
                "ks_err_over_noise": dist / sigma["ks"],
                "ks_se_over_noise": se / sigma["ks"],
                "ks_t": t,
                "ks_ucb_over_noise": (dist + t * se) / sigma["ks"],
                "ks_ok": label == reference or bool(dist - t * se < sigma["ks"]),
            }
        )
        ov = np.array([r["obs"]["mean_overlap"] for r in fam.values()])
        ov_ref = np.array(
            [fam[s]["obs"]["mean_overlap"] - ref[s]["obs"]["mean_overlap"] for s in seeds]
        )
        mean_overlap, mean_overlap_se = mean_sem(ov)
        row.update(
            {
                "mean_overlap": mean_overlap,
                "mean_overlap_bias": float(ov_ref.mean()) if label != reference else 0.0,
                "mean_overlap_se": mean_overlap_se,
                "mean_overlap_noise": tol,
                "mean_overlap_err_over_noise": ov.mean() / tol,
                "mean_overlap_se_over_noise": 0.0,
                "mean_overlap_ucb_over_noise": ov.mean() / tol,
                "mean_overlap_ok": bool(ov.mean() < tol),
            }
        )
        row["within_noise"] = all(row[f"{k}_ok"] for k in (*statistical, "ks", "mean_overlap"))
        rows.append(row)
    return rows


def within(bias: float, se: float, sigma: float, t: float = 2.0) -> bool:
    """Bias below one run's noise: resolved so, or undetected with its estimate below it.

    Either the bound ``|bias| + t se`` is below ``sigma``, or the bias is not significant
    (``|bias| < t se``) and its estimate is below ``sigma``; ``t`` is the standard errors of
    the bound (:meth:`Rule.factor`: Student t on the paired dof, or the flat 2).  With R
    seeds the standard error is ~ sqrt(2/R) sigma, so R = 8 cannot resolve a bound below
    sigma; the second clause is then the claim the data support, and the CSV keeps the
    bound (``*_ucb_over_noise``) to say how far it goes.  A NaN anywhere is not within.

    Examples
    --------
    >>> within(0.5, 0.2, 1.0, 2.571), within(0.5, 0.3, 1.0, 2.571), within(1.2, 0.6, 1.0)
    (True, True, False)
    """
    if not (math.isfinite(se) and math.isfinite(sigma)):
        return False
    return bool(abs(bias) + t * se < sigma or (abs(bias) < t * se and abs(bias) < sigma))


def pareto(cost: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Mask of points no other point beats in both cost and |error| (ties kept)."""
    keep = np.ones(cost.size, bool)
    for i in range(cost.size):
        better = (cost <= cost[i]) & (err <= err[i]) & ((cost < cost[i]) | (err < err[i]))
        keep[i] = not np.any(better)
    return keep


def front_choice(rows: list[dict], fine: tuple[str, ...] = FINE) -> dict | None:
    """Return the cheapest setting within noise on every observable (``fine`` excluded)."""
    ok = [r for r in rows if r["within_noise"] and r["label"] not in fine]
    return min(ok, key=lambda r: r["cost_s_per_cm"]) if ok else None


def write_csv(rows: list[dict], path: Path) -> Path:
    """Write the table (SI units; ``*_over_noise`` dimensionless)."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def write_runs(runs: dict[str, dict[int, dict]], path: Path, description: str) -> Path:
    """Write every run's observables, one row per (setting, seed): the pairs behind the table.

    The table's biases are paired means over seeds; these rows let a reader test the same
    pairs by another statistic (a median or a sign test of a heavy-tailed difference).
    Units in the ``#`` header: SI (N, m, s), ``ln_*`` and ``*_cv`` dimensionless.
    """
    keys = sorted({k for by_seed in runs.values() for r in by_seed.values() for k in r["obs"]})
    with open(path, "w", newline="") as fh:
        fh.write(
            f"# Per-run observables of the study ({description}); one row per setting and "
            "seed, the same seeds (packings) at every setting.\n"
            "# Units: mean, std, release_size [N]; dx_c, release_length, mean_overlap [m]; "
            "ln_dx_c = ln(dx_c / mean diameter), ln_k_eff = ln(k_eff / 1 N/m), tail_cv, "
            "release_size_cv, psd_exponent, release_samples [-]; cpu_s [s]; "
            "cost_s_per_cm [s/cm of plate displacement].\n"
        )
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["label", "seed", *keys, "cpu_s", "cost_s_per_cm"])
        for label, by_seed in runs.items():
            for seed in sorted(by_seed):
                r = by_seed[seed]
                obs = [r["obs"].get(k, math.nan) for k in keys]
                w.writerow([label, seed, *obs, r["cpu_s"], r["cost_s_per_cm"]])
    return path


def markdown(rows: list[dict], design: Design | None = None) -> str:
    """Return the table as Markdown: family means, bias / noise (+- se) per observable.

    The rule (:meth:`Rule.text`) heads the table, and its first row is each observable's
    noise: its value, whether it is pooled, its degrees of freedom and the p-value of a
    common spread (a spread that is not common flagged **own**).
    """
    design = design or DEMO
    keys = design.observables
    head = "| setting | seeds | CPU s / cm | cost | " + " | ".join(
        design.titles.get(k, k) for k in keys
    )
    lines = [
        design.rule.text(design.noise_family),
        "",
        head + " | within noise |",
        "|" + "---|" * (len(keys) + 5),
        noise_row(rows[0], design),
    ]
    for r in rows:
        cells = [
            r["label"] + (f" ({r['overrides']})" if r["overrides"] else ""),
            str(r["seeds"]),
            f"{r['cost_s_per_cm']:.3g}",
            f"{r['cost_ratio']:.2f}",
        ]
        for k in keys:
            value = f"{design.scale.get(k, 1.0) * r[k]:.3g}"
            if r["label"] != design.reference and k != "mean_overlap":
                mark = "" if r[f"{k}_ok"] else " **x**"
                value += f" ({r[f'{k}_err_over_noise']:.2f} +- {r[f'{k}_se_over_noise']:.2f}{mark})"
            elif k == "mean_overlap":
                value += f" ({r['mean_overlap_err_over_noise']:.2f} tol.)"
            cells.append(value)
        cells.append("yes" if r["within_noise"] else "no")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def noise_row(row: dict, design: Design) -> str:
    """Return the table's row of each observable's yardstick (from any ``row`` of the table)."""
    family = design.noise_family
    cells = ["noise (one run)", "", "", ""]
    for k in design.observables:
        value = f"{design.scale.get(k, 1.0) * row[f'{k}_noise']:.3g}"
        if k == "mean_overlap":
            cells.append(f"{value} (tol.)")
        elif k == "ks":
            cells.append(f"{value} (`{family}` pairs)")
        elif not design.rule.pooled:
            cells.append(f"{value} (`{family}`, {row[f'{k}_noise_dof']} dof)")
        elif row[f"{k}_noise_pooled"]:
            dof, p = row[f"{k}_noise_dof"], row[f"{k}_noise_p"]
            cells.append(f"{value} (pooled, {dof} dof, p {p:.2g})")
        else:
            cells.append(
                f"{value} (**own** `{family}`, {row[f'{k}_noise_dof']} dof: "
                f"common spread rejected, p {row[f'{k}_noise_p']:.2g})"
            )
    return "| " + " | ".join([*cells, ""]) + " |"


def chart(
    rows: list[dict], out: Path, title: str, design: Design | None = None, scene=None
) -> Path:
    """|bias| / noise against cost, one panel per observable, front joined; returns path.

    Filled markers: within noise on that observable; error bars: one standard error.
    ``scene`` (the reference's) words the spectral band of ``design`` (default :data:`DEMO`).
    """
    design = design or DEMO
    keys = design.observables
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    rows = [r for r in rows if r["label"] != design.reference]
    ncol = 3 if len(keys) <= 6 else 4
    nrow = -(-len(keys) // ncol)
    fig = Figure(figsize=(4.4 * ncol, 3.75 * nrow), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(nrow, ncol)).ravel()
    for ax in axes[len(keys) :]:
        ax.set_visible(False)
    cost = np.array([r["cost_s_per_cm"] for r in rows])
    colours = {design.noise_family: "C3", design.check: "C2"}
    for ax, k in zip(axes, keys, strict=False):
        err = np.array([r[f"{k}_err_over_noise"] for r in rows])
        se = np.array([r[f"{k}_se_over_noise"] for r in rows])
        if not np.isfinite(err).any():  # e.g. the overlap of runs with no snapshot to read
            ax.text(0.5, 0.5, f"{k}: no finite value", ha="center", transform=ax.transAxes)
            ax.set_title(k)
            continue
        front = pareto(cost, np.nan_to_num(err, nan=np.inf))
        for r, c, e, s in zip(rows, cost, err, se, strict=True):
            col = colours.get(r["label"], "C0")
            ax.errorbar(
                c,
                e,
                yerr=s,
                fmt="o",
                color=col,
                mfc=col if r[f"{k}_ok"] else "white",
                ms=6,
                capsize=2,
            )
            ax.annotate(r["label"], (c, e), fontsize=7, xytext=(3, 3), textcoords="offset points")
        order = np.argsort(cost[front])
        ax.plot(cost[front][order], err[front][order], "k--", lw=1, label="Pareto front")
        ax.axhline(
            1.0,
            color="0.5",
            lw=0.8,
            ls=":",
            label="tolerance" if k == "mean_overlap" else "noise of one run",
        )
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("cost [CPU s per cm of plate displacement]")
        ylabel = {
            # the yardstick is the noise family's seeds (table's noise_family), not the reference's
            "ks": f"KS to reference / KS between {design.noise_family} seeds",
            "mean_overlap": f"mean overlap / {OVERLAP_TOLERANCE:g} d",
        }
        if design.rule.pooled and k not in ylabel:  # whose spread: pooled, or flagged own
            whose = "pooled" if rows[0][f"{k}_noise_pooled"] else f"{design.noise_family} only"
            ylabel[k] = f"|bias| / noise of one run ({k}, {whose})"
        ax.set_ylabel(ylabel.get(k, f"|bias| / noise of one run ({k})"))
        band = design.band(scene)
        ax.set_title(k + (f", {band}" if k == "psd_exponent" and band else ""))
        ax.legend(fontsize=7)
    key = [f"red: {design.noise_family}"] if design.noise_family != design.reference else []
    key += [f"green: {design.reference} refined ({design.check})"] if design.check else []
    if design.rule.pooled:
        key += [
            f"noise pooled over the settings, bounds Student t {100 * (1 - design.rule.level):g} %"
        ]
    fig.suptitle(title + "\n" + ", ".join([*key, "filled: within noise"]))
    path = out / f"{design.name}.png"
    fig.savefig(path, dpi=110)
    return path
