"""The prose of the gauge section: its conditions, tables, slopes and criterion.

The section's title and the paper's claim, the Markdown that says what the runs were
(:func:`_conditions`), the per-stiffness table (:func:`_table`), the change of <F>, std/<F> and
the release rate with the gauge (:func:`_slope_text`), the criterion of the verdicts and the
section that says what is missing when fewer than two stiffnesses are finished
(:func:`_missing`).
"""

from __future__ import annotations

import math

import numpy as np

from analysis.series import GF
from analysis.stats import mean_sem
from experiments.report.data import RunPoint
from experiments.report.verdicts import Row, Verdict

from .gauge_stats import (
    KIND_LABEL,
    KINDS,
    LEVEL,
    MASS,
    STIFFNESS,
    SWEEP,
    GaugeRun,
    Slope,
    release_range,
)
from .sections import Section, md_table, progress

TITLE = "What k_eff measures: the gauge-stiffness scan"
PAPER_CLAIM = (
    "k_eff = (peak dF/dt)/v is the stiffness of the force chains, independent of "
    "the (much stiffer) gauge"
)


#: The sweep that separates what the shipped scan confounds, and how to price it.
SEPARATED = (
    "`scenes/sweeps/gauge_stiffness.toml` separates them: the stiffness at a fixed moving "
    "mass, sampled finely enough that a release spans ≥ 5 samples (its cost: `dragcell "
    "sweep scenes/sweeps/gauge_stiffness.toml --list`; not run yet)."
)


def _durations(runs: list[GaugeRun]) -> str:
    return release_range(runs)


def _missing(mine: list[RunPoint], done: list[RunPoint], levels: dict) -> Section:
    have = ", ".join(f"{k:g}" for k in levels) or "none"
    why = (
        f"needs finished points at ≥ 2 gauge stiffnesses; finished: {have} N/m "
        f"({progress(mine, SWEEP)})"
        if mine
        else "no point of the gauge sweep was loaded"
    )
    rows = tuple(
        Row(
            f"k_eff from {KIND_LABEL[kind]} against the gauge stiffness k",
            PAPER_CLAIM,
            "—",
            Verdict.NOT_MEASURED,
            why,
        )
        for kind in KINDS
    )
    return Section(TITLE, f"Not measured yet: {why}.", (), rows)


def _conditions(mine: list[RunPoint], done: list[RunPoint]) -> str:
    p, s = done[0], done[0].series()
    meta = p.record.get("metadata") or {}
    res = meta.get("gauge_resonance_hz")
    rate = p.value("drive.frequency_hz")

    def listed(key: str) -> str:
        return ", ".join(f"{v:g}" for v in sorted({q.value(key) for q in done}))

    return (
        f"Runs: {progress(mine, SWEEP)}.  Cell: {meta.get('count', '?')} disks, "
        f"γ = {p.value('disks.packing_fraction')}, tracer a = "
        f"{p.value('tracer.diameter_cm')} cm, plate friction μ_b = "
        f"{p.value('friction.substrate')}, drive "
        f"{'?' if rate is None else f'{1e3 * rate:g}'} mHz, v = {1e3 * s.speed:.3g} mm/s at "
        f"the tracer; gauge stiffness k = {listed(STIFFNESS)} N/m with moving mass "
        f"{listed(MASS)} g"
        + (f" (resonance {res:.3g} Hz)" if res else "")
        + f", damping ratio {p.value('gauge.damping_ratio')}; samples every "
        f"{1e3 * s.dt:.3g} ms (Nyquist frequency {0.5 / s.dt:.3g} Hz); "
        f"{100 * s.duration * s.speed:.3g} cm of drive analysed per run after "
        f"{100 * p.startup().transient:.3g} cm of start-up.  k_eff = peak of the event-rate "
        "distribution (half-sample mode of ln dF/dt, `analysis.avalanches.rate_peak`) over "
        "v, per run; means ± standard error over replicas (the same packings at every k)."
    )


def _pm(values, scale: float = 1.0, digits: int = 3) -> str:
    m, e = mean_sem([v * scale for v in values if np.isfinite(v)])
    if not np.isfinite(m):
        return "n/a"
    return f"{m:.{digits}g}" + (f" ± {e:.2g}" if np.isfinite(e) else "")


def _table(levels: dict[float, list[GaugeRun]]) -> str:
    rows = []
    for k, runs in levels.items():
        rows.append(
            [
                f"{k:g}",
                str(len(runs)),
                *(_pm([r.k_eff[kind] for r in runs]) for kind in KINDS),
                *(_pm([r.k_eff[kind] / k for r in runs]) for kind in KINDS),
                _pm([r.mean for r in runs], 1 / GF),
                _pm([r.cv for r in runs]),
                _pm([r.releases_per_cm for r in runs]),
            ]
        )
    return md_table(
        [
            "k [N/m]",
            "runs",
            "k_eff releases [N/m]",
            "k_eff build-ups [N/m]",
            "k_eff/k releases",
            "k_eff/k build-ups",
            "<F> [gf]",
            "std(F)/<F>",
            "releases per cm",
        ],
        rows,
    )


def _slope_text(slopes: dict[str, Slope], runs: list[GaugeRun], levels: dict) -> str:
    span = math.log(max(levels) / min(levels))
    lines = []
    for name, label, scale, unit in (
        ("mean", "<F>", 1 / GF, " gf"),
        ("cv", "std(F)/<F>", 1.0, ""),
        ("releases_per_cm", "releases per cm", 1.0, " /cm"),
    ):
        s = slopes[name]
        level = float(np.mean([getattr(r, name) for r in runs]))
        if not np.isfinite(s.err):
            lines.append(
                f"- {label}: slope {scale * s.slope:.3g}{unit} per unit ln k, no error "
                "(too few runs for residual degrees of freedom)."
            )
            continue
        lines.append(
            f"- {label}: d/d ln k = {scale * s.slope:.3g} ± {scale * s.err:.2g}{unit} "
            f"({s.dof} dof), i.e. {100 * s.slope * span / level:+.2g}% over the scanned "
            f"factor {max(levels) / min(levels):g} in k: "
            + ("within noise" if s.within_noise else "**beyond noise**")
            + f" (|slope| {'≤' if s.within_noise else '>'} t × s.e. = "
            f"{scale * s.half_width:.2g}{unit})."
        )
    return (
        "A stiffer gauge should not change the mean drag.  Change with k (common slope "
        "against ln k with one intercept per packing, so the noise is the run-to-run "
        f"scatter at fixed packing; within noise = the {100 * LEVEL:.0f}% interval "
        "contains 0):\n\n" + "\n".join(lines)
    )


def _criterion() -> str:
    return (
        "Criterion of the verdicts: the paper reads k_eff as the chains' stiffness, which "
        "cannot depend on the gauge.  q is fitted to every run with one intercept per "
        "packing (the same packings at every k are blocks, not replicas).  If q's 95% "
        "interval contains 1 and excludes 0, k_eff follows the gauge (the DEM's k_eff is the "
        "gauge's: disagree with that reading); if it contains 0 and excludes 1, it is "
        "independent of the gauge (agree); otherwise inconclusive.  A scan that changes the "
        "moving mass with the stiffness, or whose releases last fewer than 5 samples, is "
        "not judged.  The paper's k_eff is a slope of the peak rate over several speeds; "
        "with one speed per run it is the ratio peak / v."
    )
