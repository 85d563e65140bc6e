"""What k_eff measures in the DEM: the force chains' stiffness or the gauge's.

Geng & Behringer (Sec. III.A.3, Eq. 2; Sec. IV) read k_eff = (peak avalanche rate dF/dt) / v
as the collective stiffness of the force chains, because their gauge is much stiffer than the
chains.  The DEM's disks are rigid, so its k_eff can only come from the gauge spring and the
contact solver.  The gauge sweep scans the gauge stiffness k (moving mass in step, so the
resonance does not move) on the same packings; :func:`section` measures k_eff per run, fits
k_eff = A k^q and says which one k_eff follows.

k_eff is the paper's and the repository's one definition (:func:`analysis.avalanches.rate_peak`,
as in ``dragcell analyze`` and :func:`spring_model.calibrate.calibrate`): the peak of the
distribution of event rates (size / duration, located as the half-sample mode of ln rate) over
the drive speed.  With one speed per run the paper's least-squares slope of the peak against v
reduces to the ratio peak / v, which is what ``calibrate`` does for a single series.

This module measures each run and reads the fit of q (verdicts, rows, the ``keff_gauge``
figure); the scan's keys, record and fits are in :mod:`~.gauge_stats`, the rest of the
section's prose in :mod:`~.gauge_text`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import t as student_t

from analysis import avalanches
from analysis.errors import InputError
from analysis.exponents import PowerLawInterval
from analysis.stats import mean_sem
from experiments.report.data import RunPoint
from experiments.report.verdicts import MIN_EVENT_SAMPLES, Row, Verdict

from .gauge_stats import (
    KIND_LABEL,
    KINDS,
    LEVEL,
    MASS,
    STIFFNESS,
    SWEEP,
    GaugeRun,
    Slope,
    blocked_exponent,
    design_problem,
    paired_slope,
    stiffness_exponent,
)
from .gauge_text import (
    PAPER_CLAIM,
    SEPARATED,
    TITLE,
    _conditions,
    _criterion,
    _durations,
    _missing,
    _slope_text,
    _table,
)
from .sections import Section, by_value, figure, finished, note_on


def k_eff_of(force: ArrayLike, dt: float, speed: float, kind: str = "release") -> float:
    """Return the paper's k_eff of one series: peak event rate over the drive speed.

    Parameters
    ----------
    force : (n,) array_like
        Gauge force [N].
    dt : float
        Sampling interval [s].
    speed : float
        Drive speed at the tracer [m/s], > 0.
    kind : {"release", "buildup"}
        Force drops (the paper's avalanches) or rises.

    Returns
    -------
    float
        :func:`analysis.avalanches.rate_peak` / ``speed`` [N/m]; NaN when there is no event.

    Examples
    --------
    >>> round(k_eff_of([0.0, 0.1, 0.2, 0.1, 0.0, 0.1], 0.01, 0.5, "buildup"), 9)
    20.0
    """
    av = avalanches.find_avalanches(force, dt, kind=kind)
    return avalanches.rate_peak(av) / speed if av.count else math.nan


def measure(point: RunPoint) -> GaugeRun:
    """Measure k_eff (releases and build-ups), <F>, std/<F> and releases per cm of one run.

    Parameters
    ----------
    point : RunPoint
        A finished point of the gauge sweep (its series has a known drive speed).

    Returns
    -------
    GaugeRun
    """
    s = point.series()
    if s.speed is None:
        raise InputError(f"{point.id}: the run file has no drive speed, k_eff needs one")
    mean = float(s.force.mean())
    drive_cm = 100 * s.duration * s.speed
    rel = point.releases()
    return GaugeRun(
        point.id,
        _replica(point),
        float(point.value(STIFFNESS)),
        {kind: k_eff_of(s.force, s.dt, s.speed, kind) for kind in KINDS},
        mean,
        float(s.force.std() / mean) if mean else math.nan,
        rel.count / drive_cm,
        rel.mean_duration / s.dt,
        1e-3 * float(point.value_or_default(MASS)),
    )


def follows(ci: tuple[float, float]) -> str:
    """Classify an interval of q: ``"gauge"``, ``"medium"`` or ``"open"``.

    ``"gauge"`` when it contains 1 and not 0 (k_eff ~ k), ``"medium"`` when it contains 0 and
    not 1 (k_eff independent of k), ``"open"`` otherwise (both, or neither).

    Examples
    --------
    >>> follows((0.8, 1.1)), follows((-0.2, 0.3)), follows((-0.5, 1.5)), follows((0.3, 0.6))
    ('gauge', 'medium', 'open', 'open')
    """
    has1, has0 = ci[0] <= 1 <= ci[1], ci[0] <= 0 <= ci[1]
    return "gauge" if has1 and not has0 else "medium" if has0 and not has1 else "open"


def section(points: list[RunPoint]) -> Section:
    """Build the gauge-stiffness part of the results page from the gauge sweep's points.

    Parameters
    ----------
    points : list of RunPoint
        Points of any sweeps; those of the ``"gauge"`` sweep are used.

    Returns
    -------
    Section
        A table of k_eff, k_eff/k, <F>, std/<F> and releases per cm against k, the fit of q,
        the figure ``keff_gauge`` and one verdict row per event kind.
    """
    mine = [p for p in points if p.sweep == SWEEP]
    done = finished(mine)
    levels = {k: [measure(p) for p in ps] for k, ps in by_value(done, STIFFNESS).items()}
    if len(levels) < 2:
        return _missing(mine, done, levels)
    fits = {kind: _fit(levels, kind) for kind in KINDS}
    runs = [r for rs in levels.values() for r in rs]
    paired = {kind: blocked_exponent(runs, kind) for kind in KINDS}
    problem = design_problem(runs)
    rows = tuple(_row(kind, fits[kind], paired[kind], problem, runs) for kind in KINDS)
    slopes = {
        name: paired_slope(
            np.log([r.stiffness for r in runs]),
            [getattr(r, name) for r in runs],
            [r.replica for r in runs],
        )
        for name in ("mean", "cv", "releases_per_cm")
    }
    body = "\n\n".join(
        [
            _conditions(mine, done),
            _table(levels),
            _fit_text(fits, paired, problem, runs),
            _slope_text(slopes, runs, levels),
            _criterion(),
        ]
    )
    return Section(TITLE, body, (("keff_gauge", _figure(levels, fits, paired, problem)),), rows)


def _replica(p: RunPoint) -> int:
    rep = p.record.get("replica")
    return int(rep) if rep is not None else int(p.value("run.seed") or 0)


def _fit(levels: dict[float, list[GaugeRun]], kind: str) -> PowerLawInterval | str:
    """Fit the power law of one kind, or say why there is none."""
    k, m = [], []
    for stiffness, runs in levels.items():
        mean, _ = mean_sem([v for r in runs if np.isfinite(v := r.k_eff[kind])])
        if np.isfinite(mean) and mean > 0:
            k.append(stiffness)
            m.append(mean)
    if len(k) < 3:
        return f"only {len(k)} stiffness value(s) with {kind}s; an interval of q needs 3"
    return stiffness_exponent(k, m)


def _finding(fit: Slope) -> tuple[Verdict, str, str]:
    """(verdict, DEM text, interpretation sentence) of the packings-as-blocks fit of q."""
    q = fit.slope
    lo, hi = q - fit.half_width, q + fit.half_width
    qtext = f"q = {q:.2f}, {100 * LEVEL:.0f}% [{lo:.2f}, {hi:.2f}] (packings as blocks)"
    kind = follows((lo, hi))
    if kind == "gauge":
        return (
            Verdict.DISAGREE,
            f"k_eff follows the gauge stiffness ({qtext}), so the DEM's "
            "k_eff is the gauge's, not the chains'",
            "The ramps are the gauge spring loaded at the drive speed, not a property of "
            "the medium.",
        )
    if kind == "medium":
        return (
            Verdict.AGREE,
            f"k_eff is independent of the gauge stiffness ({qtext}), so it is set by the medium",
            "With rigid disks that is the medium as simulated -- the contact solver's "
            "compliance and the disks' rearrangements, not separated here -- not an elastic "
            "chain stiffness.",
        )
    if lo <= 0 <= hi:
        return (
            Verdict.INCONCLUSIVE,
            f"k_eff ∝ k^q with {qtext}",
            "The interval contains both 0 and 1: the scan cannot tell.",
        )
    if lo > 1 or hi < 0:
        return (
            Verdict.INCONCLUSIVE,
            f"k_eff ∝ k^q with {qtext}",
            "The interval lies outside [0, 1]: k_eff changes with the gauge more than a "
            "spring in series with the gauge could make it, which neither reading explains.",
        )
    return (
        Verdict.INCONCLUSIVE,
        f"k_eff ∝ k^q with {qtext}",
        "The interval excludes both 0 and 1: k_eff depends on the gauge only in part (as "
        "a gauge in series with a compliant contact would, 1/k_eff = 1/k + 1/k_c).",
    )


def _p_value(fit: Slope, verdict: Verdict) -> tuple[float, str]:
    """p-value of the null the verdict rejects: q = 1 for "agree", q = 0 otherwise."""
    if not np.isfinite(fit.err) or fit.err <= 0:
        return math.nan, ""
    q0 = 1.0 if verdict == Verdict.AGREE else 0.0
    p = 2 * float(student_t.sf(abs(fit.slope - q0) / fit.err, fit.dof))
    return p, f"q = {q0:g}"


def _row(
    kind: str,
    fit: PowerLawInterval | str,
    paired: Slope | None,
    problem: str | None,
    runs: list[GaugeRun],
) -> Row:
    quantity = f"k_eff from {KIND_LABEL[kind]} against the gauge stiffness k"
    crit = (
        "Criterion: fit ln k_eff = c_packing + q ln k to every run (one intercept per "
        f"packing, the packings as blocks); q's {100 * LEVEL:.0f}% Student-t interval "
        "containing 1 and not 0 = follows the gauge (disagree with the paper's reading), "
        "containing 0 and not 1 = independent of the gauge (agree), otherwise inconclusive; "
        "judged only when the scan varies the stiffness alone and resolves the releases "
        f"(≥ {MIN_EVENT_SAMPLES} samples)."
    )
    if isinstance(fit, str) or paired is None:
        why = fit if isinstance(fit, str) else "too few runs with events"
        return Row(quantity, PAPER_CLAIM, "—", Verdict.INCONCLUSIVE, f"{why}. {crit}")
    verdict, dem, why = _finding(paired)
    p, null = _p_value(paired, verdict)
    if problem:
        return Row(
            quantity,
            PAPER_CLAIM,
            f"{problem.split(':')[0]}: q = {paired.slope:.2f}, {100 * LEVEL:.0f}% "
            f"[{paired.slope - paired.half_width:.2f}, {paired.slope + paired.half_width:.2f}]"
            " (packings as blocks), not judged",
            Verdict.INCONCLUSIVE,
            f"Not judged: {problem}.  {SEPARATED}  {crit}",
            p,
            null,
        )
    return Row(quantity, PAPER_CLAIM, dem, verdict, f"{why} {crit}", p, null)


def _fit_text(
    fits: dict[str, PowerLawInterval | str],
    paired: dict[str, Slope | None],
    problem: str | None,
    runs: list[GaugeRun],
) -> str:
    lines = []
    for kind, fit in fits.items():
        if isinstance(fit, str) or paired[kind] is None:
            lines.append(f"- {KIND_LABEL[kind]}: no fit ({fit}).")
            continue
        verdict, dem, why = _finding(paired[kind])
        lo, hi = fit.exponent_ci
        lines.append(
            f"- {KIND_LABEL[kind]}: through the replica means k_eff = "
            f"{fit.fit.prefactor:.3g} N/m × (k / 1 N/m)^{fit.fit.exponent:.3f} "
            f"({100 * LEVEL:.0f}% [{lo:.2f}, {hi:.2f}], m - 2 dof); with the packings as "
            f"blocks {dem}"
            + (f" (**{verdict}**).  {why}" if not problem else " (not judged, below).")
        )
    caveat = (
        f"Releases last {_durations(runs)} sampling intervals on "
        "average (per run): with events that short a rate is bounded by its size over one "
        "interval, so the sampling may set part of k_eff."
    )
    if problem:
        caveat += f"  **Not judged**: {problem}.  {SEPARATED}"
    return (
        "Fit k_eff = A k^q, through the replica means (the figure's line) and with one "
        "intercept per packing (the verdict's):\n\n" + "\n".join(lines) + "\n\n" + caveat
    )


def _figure(levels: dict[float, list[GaugeRun]], fits: dict, paired: dict, problem):
    fig, axes = figure(size=(5.5, 4.4))
    ax = axes[0, 0]
    k = np.array(list(levels))
    style = {"release": ("C0", "o", 0.96), "buildup": ("C1", "s", 1.04)}
    for kind in KINDS:
        color, marker, shift = style[kind]  # a small shift in k keeps the two kinds apart
        per_run = [(r.stiffness, r.k_eff[kind]) for rs in levels.values() for r in rs]
        ax.plot(
            [x * shift for x, _ in per_run],
            [y for _, y in per_run],
            marker,
            color=color,
            alpha=0.3,
            ms=4,
            ls="none",
            label=f"{KIND_LABEL[kind]}, each run",
        )
        stats = [mean_sem([v for r in levels[x] if np.isfinite(v := r.k_eff[kind])]) for x in k]
        ax.errorbar(
            k * shift,
            [s[0] for s in stats],
            [np.nan_to_num(s[1]) for s in stats],
            fmt=marker,
            color=color,
            capsize=3,
            label=f"{KIND_LABEL[kind]}, mean ± s.e.",
        )
        fit = fits[kind]
        if not isinstance(fit, str):
            grid = np.geomspace(k.min(), k.max(), 50)
            ax.plot(
                grid,
                fit.fit.prefactor * grid**fit.fit.exponent,
                "--",
                color=color,
                label=f"fit, q = {fit.fit.exponent:.2f} [{fit.exponent_ci[0]:.2f}, "
                f"{fit.exponent_ci[1]:.2f}]",
            )
    ax.plot(k, k, ":", color="k", label="k_eff = k (gauge alone)")
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="gauge stiffness k [N/m]",
        ylabel="k_eff = peak dF/dt / v [N/m]",
        title="k_eff against the gauge stiffness (paper Eq. 2)",
    )
    open_fits = [
        kind
        for kind, f in paired.items()
        if problem or f is None or _finding(f)[0] == Verdict.INCONCLUSIVE
    ]
    if problem:
        note_on(ax, "not judged: " + problem.split(",")[0])
    elif open_fits:
        note_on(
            ax, "inconclusive fit: " + ", ".join(KIND_LABEL[x].split(" (")[0] for x in open_fits)
        )
    fig.legend(loc="outside lower center", ncol=2, fontsize=7)
    return fig
