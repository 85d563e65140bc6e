"""The mean drag and the force distribution against the tracer diameter (paper Fig. 18).

Geng & Behringer (Sec. III.B.2, Fig. 18) find <F> growing *faster than linearly* with the
tracer diameter a at gamma = 0.754, and (Sec. III.A.1, Fig. 5) that P(F/<F>) of a larger
tracer has fewer very small forces: a larger tracer always touches some strong chain, and
summing several contacts narrows the scaled distribution towards a Gaussian (the paper's
model, Sec. IV: a sum of n independent chains tends to a Gaussian of relative width
~ 1/sqrt(n)).  The programme's ``tracer`` sweep runs the five diameters of the paper on the
same packings (seeds) at every a, so every trend here is taken packing by packing
(:func:`~.tracer_stats.paired_trend`) and the packings are the independent units.  This module
builds the section (its selection of runs, tables, prose and rows); the statistics are in
:mod:`~.tracer_stats`, the figures in :mod:`~.tracer_figures`.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
from scipy import stats
from scipy.stats import t as student_t

from analysis.errors import InputError
from analysis.exponents import LocalSlope, PowerLawInterval, local_slopes
from analysis.series import GF
from analysis.stats import mean_sem
from experiments.report.data import RunPoint
from experiments.report.verdicts import Row, Verdict

from .gauge_stats import Slope, paired_slope
from .sections import (
    Section,
    by_value,
    finished,
    md_table,
    progress,
)
from .tracer_figures import _mean_figure, _pdf_figure
from .tracer_stats import (
    RATE,
    SIZE,
    SWEEP,
    PairedTrend,
    RunStats,
    _exponent,
    paired_trend,
    run_stats,
    trend_verdict,
)

#: Fewest tracer diameters for a power law with an interval (t on m - 2 >= 1 dof).
MIN_SIZES = 3
TITLE = "Mean drag and P(F/<F>) against the tracer diameter (paper Figs. 5, 18)"
QUANTITIES = {
    "exponent": ("exponent p of <F> ~ a^p", "faster than linear (p > 1), Fig. 18"),
    "width": (
        "width std(F)/<F> of P(F/<F>) against a",
        "narrower for larger a (fewer very small forces, Fig. 5)",
    ),
    "gauss": (
        "Gaussianity of P(F/<F>) against a (excess kurtosis)",
        "closer to Gaussian for larger a (Fig. 5; Sec. IV: a sum of chains)",
    ),
}


def section(points: list[RunPoint]) -> Section:
    """Build the tracer-size section of the results page.

    Parameters
    ----------
    points : list of RunPoint
        Points of any sweeps; those of the ``tracer`` sweep are used, the finished ones
        analysed.

    Returns
    -------
    Section
        A per-diameter table, the power law of <F>(a) with its 95 % interval, the paired
        trends of the width and the excess kurtosis of P(F/<F>), figures ``mean_size`` and
        ``pdf_size``, and three rows; with fewer than 3 diameters finished, a section saying
        so with "not measured" rows.
    """
    mine = [p for p in points if p.sweep == SWEEP]
    done, rate_note = _one_rate(finished(mine))
    groups = by_value(done, SIZE)
    head = f"Sweep `{SWEEP}`: {progress(points, SWEEP)}.{rate_note}"
    if len(groups) < MIN_SIZES:
        why = (
            f"{len(groups)} tracer diameter(s) finished; the power law and the trends need "
            f">= {MIN_SIZES}"
        )
        return Section(
            TITLE,
            f"{head}\n\nNot measured: {why}.",
            rows=tuple(
                Row(q, paper, "—", Verdict.NOT_MEASURED, why) for q, paper in QUANTITIES.values()
            ),
        )
    runs = [run_stats(p) for p in done]
    sizes = np.array(sorted(groups))
    used, balance = _balanced(runs, sizes)
    table = {
        name: [mean_sem([getattr(r, name) for r in used if r.a_cm == a]) for a in sizes]
        for name in ("mean", "width", "kurtosis", "tail_cv")
    }
    fit = _exponent(sizes, table["mean"])
    a_run = np.array([r.a_cm for r in runs])
    f_run = np.array([r.mean for r in runs])
    pack = np.array([r.packing for r in runs])
    blocked = paired_slope(np.log(a_run), np.log(f_run), pack)
    local = local_slopes(a_run, f_run, pack)
    trends = {name: _trend(runs, name) for name in ("width", "kurtosis", "tail_cv", "mean_log")}
    counts = {a: sum(r.a_cm == a for r in used) for a in sizes}
    body = "\n\n".join(
        [
            head,
            _table(sizes, counts, table) + balance,
            _fit_text(fit, trends["mean_log"]),
            _local_text(blocked, local),
            _trend_text(trends),
        ]
    )
    figures = (
        ("mean_size", _mean_figure(runs, sizes, table["mean"], fit)),
        ("pdf_size", _pdf_figure(groups, runs, sizes, table["width"], trends["width"])),
    )
    rows = (
        _exponent_row(blocked, local, sizes.size),
        _trend_row("width", trends),
        _trend_row("gauss", trends),
    )
    return Section(TITLE, body, figures, rows)


def _one_rate(points: list[RunPoint]) -> tuple[list[RunPoint], str]:
    """Keep the most common drive rate: <F> depends on it, so sizes compare at one rate."""
    rates = Counter(p.value(RATE) for p in points)
    if len(rates) <= 1:
        return points, ""
    rate = rates.most_common(1)[0][0]
    return (
        [p for p in points if p.value(RATE) == rate],
        f"  Several rates finished; only f = {rate:g} Hz is used.",
    )


def _balanced(runs: list[RunStats], sizes: np.ndarray) -> tuple[list[RunStats], str]:
    """Keep the packings finished at every size, so each mean is over the same packings.

    A mean over fewer packings at one a would carry the packing spread (~20 %) into the
    power law; while the sweep runs, the means wait for a packing to finish everywhere.
    """
    common = set.intersection(*({r.packing for r in runs if r.a_cm == a} for a in sizes))
    if not common:
        return runs, (
            "\n\nNo packing has finished at every a yet: the means are over "
            "different packings and carry their spread."
        )
    used = [r for r in runs if r.packing in common]
    left = len(runs) - len(used)
    return used, (
        f"\n\n{left} run(s) left out of the means until their packing has finished "
        "at every a (the paired trends use them)."
        if left
        else ""
    )


def _trend(runs: list[RunStats], name: str) -> PairedTrend | None:
    """Return the paired trend of one run statistic (``mean_log``: ln <F>), or ``None``."""
    y = [math.log(r.mean) if name == "mean_log" else getattr(r, name) for r in runs]
    try:
        return paired_trend([r.a_cm for r in runs], [r.packing for r in runs], y)
    except InputError:
        return None


def _table(sizes, counts, table) -> str:
    rows = [
        [
            f"{a:g}",
            f"{counts[a]}",
            _pm(table["mean"][i], scale=1 / GF),
            _pm(table["width"][i]),
            _pm(table["kurtosis"][i]),
            _pm(table["tail_cv"][i]),
        ]
        for i, a in enumerate(sizes)
    ]
    return (
        "Per tracer diameter, mean ± standard error over replicas (each replica one "
        "packing, the same packings at every a):\n\n"
        + md_table(
            [
                "a [cm]",
                "runs",
                "<F> [gf]",
                "std(F)/<F>",
                "excess kurtosis (Gaussian 0, exponential 6)",
                "tail CV above <F> (exponential 1, Gaussian 0.76)",
            ],
            rows,
        )
    )


def _fit_text(fit: PowerLawInterval, paired: PairedTrend | None) -> str:
    lo, hi = fit.exponent_ci
    blo, bhi = fit.exponent_boot_ci
    text = (
        f"**Power law** <F> ~ a^p through the replica means, its error from their scatter "
        "about the line (the packing-to-packing spread is common to every a and cannot "
        f"move p, so it is not used as a weight): p = {fit.fit.exponent:.3f}, "
        f"{100 * fit.level:.0f} % interval [{lo:.3f}, {hi:.3f}]"
        f" (Student's t on m - 2 dof); case bootstrap [{blo:.3f}, {bhi:.3f}].  This fit of "
        "the replica means describes the data; the verdict rests on the blocked fit below."
    )
    if paired is not None:
        half = stats.t.ppf(0.975, paired.n - 1) * paired.se
        text += (
            f"  Paired cross-check (slope of ln <F> against ln a per packing): "
            f"p = {paired.slope:.3f} ± {paired.se:.3f} ({paired.n} packings, 95 % "
            f"[{paired.slope - half:.3f}, {paired.slope + half:.3f}])."
        )
    return text


def _trend_text(trends: dict[str, PairedTrend | None]) -> str:
    parts = []
    for name, label in (
        ("width", "std(F)/<F>"),
        ("kurtosis", "excess kurtosis"),
        ("tail_cv", "tail CV"),
    ):
        t = trends[name]
        parts.append(
            f"d({label})/d ln a = "
            + (
                "not measured (fewer than 2 packings at >= 3 diameters)"
                if t is None
                else f"{t.slope:+.3g} ± {t.se:.2g} ({t.n} packings: "
                + ", ".join(f"{s:+.3g}" for s in t.per_packing)
                + ")"
            )
        )
    n = next((t.n for t in trends.values() if t is not None), 0)
    level = (
        (
            f"; with {n} packings, ±2 se is a {100 * (1 - 2 * stats.t.sf(2, n - 1)):.0f} % "
            "interval (Student's t), not 95 %"
        )
        if n >= 2
        else ""
    )
    return (
        "**Shape of P(F/<F>) against a**, each packing's least-squares slope against ln a, "
        "then their mean ± standard error: " + "; ".join(parts) + ".  Criterion (width: "
        "narrower for larger a; kurtosis: closer to Gaussian for larger a): agree when the "
        "slope is negative beyond 2 standard errors, disagree when positive beyond 2, "
        f"inconclusive otherwise{level}.  Verdicts: width **"
        f"{_trend_verdict(trends['width'])}**, kurtosis **"
        f"{_trend_verdict(trends['kurtosis'])}**.  The excess kurtosis tends to 0 from "
        "above as the distribution becomes Gaussian; a negative slope with a negative "
        "kurtosis would mean flatter than Gaussian, and the table shows which."
    )


def _trend_verdict(t: PairedTrend | None) -> Verdict:
    return Verdict.NOT_MEASURED if t is None else trend_verdict(t)


def _exponent_row(blocked: Slope, local: tuple[LocalSlope, ...], n_sizes: int) -> Row:
    """Return the row of the exponent of <F>(a), packings as blocks, and where it exceeds 1."""
    q, paper = QUANTITIES["exponent"]
    lo, hi = blocked.slope - blocked.half_width, blocked.slope + blocked.half_width
    verdict = (
        Verdict.INCONCLUSIVE
        if not np.isfinite(blocked.half_width)
        else Verdict.AGREE
        if lo > 1
        else Verdict.DISAGREE
        if hi <= 1
        else Verdict.INCONCLUSIVE
    )
    faster = [s for s in local if np.isfinite(s.lo) and s.lo > 1]
    slower = [s for s in local if np.isfinite(s.hi) and s.hi < 1]
    where = (
        "faster than linear between " + ", ".join(f"{s.x_lo:g}-{s.x_hi:g} cm" for s in faster)
        if faster
        else "no neighbouring pair of sizes shows a local slope above 1"
    )
    err = blocked.err
    p_value = (
        2 * float(student_t.sf(abs(blocked.slope - 1) / err, blocked.dof))
        if np.isfinite(err) and err > 0
        else np.nan
    )
    return Row(
        q,
        paper,
        f"p = {blocked.slope:.3g} [{lo:.3g}, {hi:.3g}] (95 %, {n_sizes} diameters, "
        "packings as blocks)",
        verdict,
        "ln <F> of every run against ln a with one intercept per packing (the same packings "
        f"at every a); agree when the 95 % interval lies above 1, disagree when at or below 1, "
        f"inconclusive when it contains 1.  Without a power law: {where}"
        + (
            f"; below 1 between {', '.join(f'{s.x_lo:g}-{s.x_hi:g}' for s in slower)} cm"
            if slower
            else ""
        )
        + " (local log-log slopes, packings as blocks, Student t).",
        p_value,
        "p = 1" if verdict in (Verdict.AGREE, Verdict.DISAGREE) else "",
    )


def _local_text(blocked: Slope, local: tuple[LocalSlope, ...]) -> str:
    lo, hi = blocked.slope - blocked.half_width, blocked.slope + blocked.half_width
    rows = [
        [f"{s.x_lo:g} - {s.x_hi:g}", str(s.n), f"{s.slope:.2f} [{s.lo:.2f}, {s.hi:.2f}]"]
        for s in local
    ]
    return (
        "**The same with the packings as blocks**, the verdict's fit: ln <F> of every run "
        f"against ln a with one intercept per packing, p = {blocked.slope:.3f}, 95 % "
        f"[{lo:.3f}, {hi:.3f}] ({blocked.dof} dof).  Without assuming a power law, the "
        "log-log slope between neighbouring sizes, each packing's own pair (faster than "
        "linear where it exceeds 1):\n\n"
        + md_table(["a [cm]", "packings", "d ln <F> / d ln a, 95 %"], rows)
    )


def _trend_row(which: str, trends: dict[str, PairedTrend | None]) -> Row:
    q, paper = QUANTITIES[which]
    t = trends["width" if which == "width" else "kurtosis"]
    if t is None:
        return Row(q, paper, "—", Verdict.NOT_MEASURED, "needs >= 2 packings at >= 3 diameters")
    label = "std(F)/<F>" if which == "width" else "excess kurtosis"
    return Row(
        q,
        paper,
        f"d({label})/d ln a = {t.slope:+.3g} ± {t.se:.2g} ({t.n} packings)",
        trend_verdict(t),
        f"slope against ln a per packing (the same packings at "
        f"every a), mean ± se over packings; agree when negative beyond 2 se, "
        f"disagree when positive beyond 2 se (with {t.n} packings 2 se is not a 95 % "
        "interval).",
        2 * float(student_t.sf(abs(t.slope) / t.se, t.n - 1)) if t.se > 0 else np.nan,
        "slope = 0" if trend_verdict(t) in (Verdict.AGREE, Verdict.DISAGREE) else "",
    )


def _pm(value: tuple[float, float], scale: float = 1.0) -> str:
    m, e = value
    if not np.isfinite(m):
        return "—"
    return f"{m * scale:.3g}" if not np.isfinite(e) else f"{m * scale:.3g} ± {e * scale:.2g}"
