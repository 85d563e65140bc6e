"""The paper-vs-DEM table built claim by claim, with each verdict's criterion.

:func:`comparison` builds one :class:`~experiments.comparison.verdicts.Row` per claim (gamma_c,
beta, the spectral exponent, the tails of P(F/<F>) and of the avalanches, dx_c, <F^2>, the
growth with a and omega, the product form) from a
:class:`~experiments.comparison.families.ReportData`; each says "agree", "disagree",
"inconclusive" or "not measured" and states the criterion
(:data:`~experiments.comparison.verdicts.TOL`) and, for a disagreement, its possible causes
(:data:`CAUSES`).  The rows over one value per run (spectrum, tails, Delta x_c) are judged
with the shared packings as blocks in :mod:`~experiments.comparison.blocked`.  :func:`conditions`
is the sentence on the runs behind the numbers.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from analysis import critical
from analysis.errors import require
from analysis.stats import mean_sem

from . import blocked
from .families import Onset, ReportData
from .paper import PAPER, PAPER_RATE_PER_DECADE
from .verdicts import Row, Verdict, value_range


def _pm(value: float, err: float, digits: int = 3) -> str:
    if not np.isfinite(value):
        return "n/a"
    if not np.isfinite(err):
        return f"{value:.{digits}g}"
    return f"{value:.{digits}g} ± {err:.2g}"


def _finite_mean_sem(values) -> tuple[float, float, int]:
    x = [v for v in values if v is not None and np.isfinite(v)]
    return *mean_sem(x), len(x)


def conditions(data: ReportData) -> str:
    """One sentence on the runs behind the numbers: cell, run length, inertial number."""
    gaps = sorted({p.scene.cell.outer_radius - p.scene.cell.inner_radius for p in data.ok})
    drive = [(p.series().duration * p.series().speed) / p.mean_diameter for p in data.ok]
    factor = [(p.record.get("metadata") or {}).get("quasi_static_factor") for p in data.ok]
    factor = [i for i in factor if i is not None and np.isfinite(i)]
    text = (
        f"These {len(data.ok)} runs: annulus gap {', '.join(f'{1e2 * g:.3g}' for g in gaps)} cm "
        f"(paper: 14.9 cm); analysed drive {value_range(drive)} disk diameters per run"
    )
    if factor:
        slow = sum(i <= 1.0 for i in factor)
        text += (
            f"; {slow} of {len(factor)} runs inside the measured quasi-static range "
            f"(drive up to {max(factor):.2g}x its limit, docs/rate.md)"
        )
    return text + ".  Short runs and narrow cells make every DEM number noisy and can shift it."


def comparison(data: ReportData, measured: dict[str, str] | None = None) -> list[Row]:
    """Build the paper-vs-DEM table: one :class:`Row` per claim of the paper.

    Parameters
    ----------
    data : ReportData
        The runs and the onset reference.
    measured : dict of str to str, optional
        Cause texts that replace entries of :data:`CAUSES` (same keys): what a section of the
        results page measured about a disagreement's cause, in place of the untested list.
    """
    unknown = sorted(set(measured or {}) - set(CAUSES))
    require(
        not unknown,
        f"measured causes: unknown key {', '.join(unknown)} (known: {', '.join(CAUSES)})",
    )
    causes = {**CAUSES, **(measured or {})}
    return [
        _row_gamma_c(data),
        _row_beta(data),
        blocked.spectrum_row(data.ok),
        blocked.force_tail_row(data.ok, causes),
        blocked.event_tail_row(data.ok, "size", causes),
        blocked.event_tail_row(data.ok, "duration", causes),
        blocked.dx_c_row(data.ok, causes),
        _row_mean_square(data),
        _row_size(data),
        _row_rate(data),
        _row_product(data),
    ]


def _absent(quantity: str, paper: str, why: str) -> Row:
    return Row(quantity, paper, "—", Verdict.NOT_MEASURED, why)


def gamma_fit_problem(g: critical.GammaCFit) -> str | None:
    """Why the gamma_c fit cannot decide (``None`` when it can): degenerate or too uncertain."""
    if min(abs(g.beta - b) / b for b in critical.BETA_RANGE) < 0.02:
        return (
            f"the fit put β at its search bound ({g.beta:.2g}): the data show no power-law "
            "onset (a jump, or a straight line)"
        )
    widths = (g.gamma_c_ci[1] - g.gamma_c_ci[0], g.beta_ci[1] - g.beta_ci[0])
    if not np.all(np.isfinite(widths)):
        return "no bootstrap interval (too few packing fractions)"
    if widths[0] > 0.1 or widths[1] > 2:
        return (
            f"the bootstrap intervals are too wide (γ_c: {widths[0]:.2g}, β: {widths[1]:.2g})"
            " to decide"
        )
    return None


def _row_gamma_c(d: ReportData) -> Row:
    q, paper = "critical packing fraction γ_c", "0.645"
    if d.onset is not None:
        return _absent(q, paper, f"decided with the packings as blocks in {d.onset.source}")
    g = d.gamma_fit
    if g is None:
        return _absent(q, paper, "needs a packing-fraction axis with ≥ 6 values")
    lo, hi = g.gamma_c_ci
    ok = lo <= PAPER["gamma_c"] <= hi
    note = (
        f"linear-then-power-law fit of <F>(γ), 95% bootstrap interval [{lo:.3g}, {hi:.3g}]; "
        "agree when it contains 0.645 and the fit is conclusive."
    )
    if not ok:
        note += (
            " The DEM's γ is the exact global area fraction of a uniform packing in its "
            "own cell; the paper's γ is a global value for a non-uniform medium, and "
            "frictional disks need γ near random loose packing to hold chains."
        )
    return _fit_row(q, paper, f"{g.gamma_c:.3g} [{lo:.3g}, {hi:.3g}]", ok, note, g)


def _row_beta(d: ReportData) -> Row:
    q, paper = "exponent β of <F> ~ (γ − γ_c)^β", "1.53"
    if d.onset is not None:
        return _absent(q, paper, f"decided with the packings as blocks in {d.onset.source}")
    g = d.gamma_fit
    if g is None:
        return _absent(q, paper, "needs a packing-fraction axis with ≥ 6 values")
    lo, hi = g.beta_ci
    ok = lo <= PAPER["beta"] <= hi
    return _fit_row(
        q,
        paper,
        f"{g.beta:.3g} [{lo:.3g}, {hi:.3g}]",
        ok,
        "same fit, 95% bootstrap interval; agree when it contains 1.53 and the fit is conclusive.",
        g,
    )


def _fit_row(q: str, paper: str, dem: str, ok: bool, note: str, g: critical.GammaCFit) -> Row:
    problem = gamma_fit_problem(g)
    if problem:
        return Row(q, paper, dem, Verdict.INCONCLUSIVE, f"{note} Inconclusive: {problem}.")
    return Row(q, paper, dem, _verdict(ok), note)


def _row_mean_square(d: ReportData) -> Row:
    q, paper = "exponent of <F²> ~ r^x", f"≈ 2β = {2 * PAPER['beta']:.3g}"
    if d.onset is not None:
        return _mean_square_blocked(d, d.onset, q, paper)
    law, g = d.mean_square_law, d.gamma_fit
    if law is None or g is None:
        return _absent(q, paper, "needs ≥ 3 packing fractions above the fitted γ_c")
    problem = gamma_fit_problem(g)
    if problem:
        return Row(
            q,
            paper,
            f"{_pm(law.exponent, law.exponent_err)}",
            Verdict.INCONCLUSIVE,
            f"compared with the DEM's 2β, but the γ_c fit is inconclusive: {problem}.",
        )
    beta_err = (g.beta_ci[1] - g.beta_ci[0]) / (2 * 1.96) if np.isfinite(g.beta_ci[0]) else math.nan
    tol = 2 * math.hypot(
        law.exponent_err if np.isfinite(law.exponent_err) else 0,
        2 * beta_err if np.isfinite(beta_err) else 0,
    )
    ok = abs(law.exponent - 2 * g.beta) <= tol
    return Row(
        q,
        paper,
        f"{_pm(law.exponent, law.exponent_err)} (2β of the DEM = {2 * g.beta:.3g})",
        _verdict(ok),
        "power law of <F²> against r = (γ − γ_c)/γ_c above the DEM's γ_c; agree when it "
        "is within 2 standard errors of twice the DEM's β.",
    )


def _mean_square_blocked(d: ReportData, onset: Onset, q: str, paper: str) -> Row:
    """Return the <F²> row with r from the onset decided elsewhere and the seeds as blocks."""
    how = (
        f"ln <F²> of every run against ln r with one intercept per packing (the same packings at "
        f"every γ), r = (γ − γ_c)/γ_c with γ_c from {onset.source}"
    )
    if onset.problem:
        return _absent(q, paper, f"{how}; not formed: {onset.problem}")
    s = d.mean_square_slope
    if s is None:
        return _absent(q, paper, f"{how}; needs ≥ 3 packing fractions above γ_c")
    lo, hi = onset.beta_ci
    dem = (
        f"x = {s.slope:.3g}, 95 % [{s.slope - s.half_width:.3g}, {s.slope + s.half_width:.3g}] "
        f"(2β of the DEM = {2 * onset.beta:.3g}, 95 % [{2 * lo:.3g}, {2 * hi:.3g}])"
    )
    if not (np.isfinite(s.half_width) and np.isfinite(lo) and np.isfinite(hi)):
        return Row(q, paper, dem, Verdict.INCONCLUSIVE, f"{how}; an interval is open or missing.")
    # both 95 % half-widths as standard errors, combined: the two fits share the runs, so
    # this treats them as independent, which if anything widens the band
    se = math.hypot(s.half_width, hi - lo) / 1.96
    z = abs(s.slope - 2 * onset.beta) / se if se > 0 else math.inf
    verdict = _verdict(z <= 1.96)
    # a test only where it rejects x = 2β; an agreement rejects nothing (outside the family)
    p = 2 * float(stats.norm.sf(z)) if verdict == Verdict.DISAGREE else math.nan
    return Row(
        q,
        paper,
        dem,
        verdict,
        f"{how}; agree when x − 2β is within 1.96 combined standard errors of 0, disagree "
        "when beyond.",
        p,
        "x = 2β" if verdict == Verdict.DISAGREE else "",
    )


def _row_size(d: ReportData) -> Row:
    q, paper = "growth of <F> with tracer diameter a", "faster than linear (nonlinear)"
    laws = d.size_exponents
    if not laws:
        return _absent(q, paper, "needs ≥ 3 tracer diameters at fixed rate and γ")
    p, err = _weighted([law.exponent for _, law, _ in laws], [s.err for _, _, s in laws])
    # one family: its own t interval (its dof); several: the weighted mean's normal one
    half = laws[0][2].half_width if len(laws) == 1 else 1.96 * err
    note = (
        "power law of <F>(a) per rate, the slope of ln <F> on ln a taken in each packing and "
        "averaged (the packings are blocks; one packing: its own regression); agree when "
        "the 95 % interval of the exponent lies above 1, disagree when at or below 1, "
        "inconclusive when it holds 1."
    )
    if not np.isfinite(half):
        return Row(
            q,
            paper,
            f"<F> ~ a^{p:.2f}",
            Verdict.INCONCLUSIVE,
            note + " No interval: too few runs beside one per packing and size.",
        )
    dem = f"<F> ~ a^{_pm(p, err)} ({len(laws)} families)"
    if p - half > 1:
        return Row(q, paper, dem, Verdict.AGREE, note)
    if p + half > 1:
        return Row(q, paper, dem, Verdict.INCONCLUSIVE, note)
    return Row(q, paper, dem, Verdict.DISAGREE, note + " " + CAUSES["size"])


def _row_rate(d: ReportData) -> Row:
    q = "growth of <F> with rate ω"
    paper = f"logarithmic, {PAPER_RATE_PER_DECADE:.2f} <F> per decade"
    slopes = d.rate_slopes
    if not slopes:
        return _absent(q, paper, "needs ≥ 3 rates at fixed a and γ")
    s, err = _weighted([x[1] for x in slopes], [x[2] for x in slopes])
    grows = np.isfinite(err) and s - 2 * err > 0
    ok = grows and abs(s - PAPER_RATE_PER_DECADE) <= 2 * err
    beyond = max(
        (p.record.get("metadata") or {}).get("quasi_static_factor") or 0
        for fam, _, _ in slopes
        for p in fam.points
    )
    note = (
        "fit <F> = A + B ln ω per (a, γ), B ln 10 / <F> averaged over families; agree when "
        "it is above 0 and within 2 standard errors of the paper's value."
    )
    if not grows:
        note += (
            " The DEM's contacts are rate independent (Coulomb friction, no ageing or "
            "viscoelastic relaxation), so in quasi-static flow its statistics depend on "
            "the displacement only; the paper traces its logarithmic growth to slow "
            "relaxation of the force-chain network, which the DEM does not have."
        )
    elif beyond > 1.0:
        note += (
            f" The fastest runs drive {beyond:.2g}x beyond the measured quasi-static "
            "range: growth there is inertial, not the slow relaxation the paper invokes."
        )
    return Row(
        q, paper, f"{_pm(s, err, 2)} <F> per decade ({len(slopes)} families)", _verdict(ok), note
    )


def _row_product(d: ReportData) -> Row:
    q = "product form F = f1(a) f2(ω) f3(r)"
    a, b = PAPER["f2"]
    c, dd, beta = PAPER["f3"]
    paper = (
        f"f2 ∝ {a} + {b} log ω ({PAPER_RATE_PER_DECADE:.2f} per decade at 5e-4 Hz), "
        f"f3 ∝ {c} + {dd} r^{beta}"
    )
    if d.onset is not None and d.onset.problem:
        return _absent(q, paper, f"r needs γ_c, from {d.onset.source}: {d.onset.problem}")
    fit = d.product_fit
    if fit is None or "r" not in fit.fitted:
        return _absent(
            q, paper, "needs points above γ_c along at least the packing-fraction axis and one more"
        )
    pr, er = fit.params, fit.errors
    parts = [f"f3 ∝ 1 + {pr['d']:.3g} r^{_pm(pr['beta'], er.get('beta', math.nan))}"]
    if "omega" in fit.fitted:
        parts.insert(0, f"f2 ∝ 1 + ({_pm(pr['b'], er['b'], 2)}) log10(ω/{fit.omega_ref:.3g} Hz)")
    if "a" in fit.fitted:
        parts.insert(0, f"f1 ∝ a^{_pm(pr['p'], er['p'], 2)}")
    ok = all(
        abs(pr[n] - ref) <= 2 * er.get(n, 0)
        for n, ref in (
            ("beta", beta),
            *((("b", PAPER_RATE_PER_DECADE),) if "omega" in fit.fitted else ()),
        )
    )
    dem = "; ".join(parts) + f" (rms misfit {100 * fit.rms:.2g}%, {len(fit.points)} runs)"
    note = (
        "least squares on ln F of every run above the DEM's γ_c; agree when the rate "
        "coefficient and the exponent of f3 are within 2 standard errors of the paper's."
    )
    if d.onset is not None:
        problem = d.onset.problem or None
    else:
        problem = gamma_fit_problem(d.gamma_fit) if d.gamma_fit else "no γ_c fit"
    if problem:
        return Row(
            q, paper, dem, Verdict.INCONCLUSIVE, f"{note} Inconclusive: r needs γ_c, and {problem}."
        )
    return Row(q, paper, dem, _verdict(ok), note)


#: Possible causes of a disagreement, stated as such (none of them is tested by the report; a
#: results-page section that measures one replaces its text: :func:`comparison`'s ``measured``).
CAUSES = {
    "light": "Possible causes (not tested here): the gauge force sums several contacts at once, "
    "which narrows P(F/<F>), and a few diameters of drive per run sample few chain "
    "failures, which cuts the tail short.",
    "heavy": "Possible causes (not tested here): many tiny drops from the gauge's own ringing "
    "(its resonance is close to the sampling rate) next to rare chain failures make "
    "the scaled distribution broader than exponential.",
    "short_dx": "Possible cause (not tested here): the exponential fit to the start of C(t) "
    "follows the fast decay of gauge ringing and collisions, which a slow gauge "
    "would not resolve, rather than chain rearrangements.",
    "size": "Possible cause (not tested here): in a narrow annulus a large tracer leaves few "
    "disks beside it, so the medium passes it in a confined channel.",
}


def _weighted(values, errors) -> tuple[float, float]:
    v, e = np.asarray(values, float), np.asarray(errors, float)
    good = np.isfinite(e) & (e > 0)
    if good.all():
        w = 1 / e**2
        return float((w * v).sum() / w.sum()), float(1 / math.sqrt(w.sum()))
    return mean_sem(v)


def _verdict(ok: bool) -> Verdict:
    return Verdict.AGREE if ok else Verdict.DISAGREE
