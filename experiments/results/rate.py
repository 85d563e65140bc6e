"""The DEM's rate dependence of the mean drag, against the paper's logarithmic law.

Geng & Behringer find <F> growing slowly, as a logarithm, with the rotation rate (their
Fig. 3b, and f2 = 22.802 + 2.588 log10(omega) of the product form, Eq. 3): a relative growth
of :data:`~experiments.report.paper.PAPER_RATE_PER_DECADE` = 0.18 <F> per decade at
omega_0 = 5e-4 Hz.  They trace it to slow relaxation (ageing) of the force network.  Rigid
Coulomb disks have no such relaxation, so in quasi-static flow the DEM's <F> is expected not
to grow at all; this section measures by how much it can grow.

The data are the rate study's run files (``dragcell rate-study``, ``docs/rate.md``): one
directory per rate, ``f<rate>mHz/seed<k>.h5``, the same packings (seeds) at every rate.  The
mean force of each run is read from its file after the study's start-up transient, so no
column name of a table can change the answer.  The growth is taken packing by packing
(:func:`~.rate_law.growth_per_decade`), since the packing-to-packing spread of <F> (~19 %) is far
larger than any rate effect looked for.  This module builds the section (its tables, prose and
row); reading the runs and fitting the law are in :mod:`~.rate_law`, the figure in
:mod:`~.rate_figures`.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from scipy.stats import t as student_t

from analysis.errors import InputError, require
from analysis.series import GF
from analysis.stats import mean_sem
from experiments.report.paper import PAPER_RATE_PER_DECADE
from experiments.report.verdicts import Row, Verdict

from .rate_figures import _figure
from .rate_law import (
    QUASI_STATIC_TOP_HZ,
    STRICT_TOP_HZ,
    TRANSIENT_M,
    RateGrowth,
    RateMeans,
    _verdict,
    growth_per_decade,
    paper_growth,
    read_rate_means,
)
from .sections import Section, md_table

#: The plate friction the programme fitted (``experiments.results.friction``) [-].
PROGRAMME_MU_B = 0.39
TITLE = "Rate dependence of the mean drag (paper Fig. 3b, Eq. 3)"


def section(rate_dir: Path) -> Section:
    """Build the rate section of the results page from the rate study in ``rate_dir``.

    Parameters
    ----------
    rate_dir : Path
        Output directory of ``dragcell rate-study`` (``f<rate>mHz/seed<k>.h5``).

    Returns
    -------
    Section
        Body (tables, the growth and its criterion), the ``rate_law`` figure and one row;
        a section saying what is missing, with a "not measured" row, if the study is absent
        or has fewer than 3 rates in the quasi-static range on 2 or more packings.
    """
    try:
        means = read_rate_means(Path(rate_dir))
        law = growth_per_decade(means)
        require(
            law.rates.size >= 3,
            f"{law.rates.size} rates up to {1e3 * QUASI_STATIC_TOP_HZ:g} mHz; a law needs >= 3",
        )
    except InputError as err:
        return Section(TITLE, f"Not measured: {err}.", rows=(_absent(str(err)),))
    try:
        strict = growth_per_decade(means, STRICT_TOP_HZ)
    except InputError:
        strict = None
    body = "\n\n".join(
        [
            _intro(means),
            _table(means),
            _law_text(law, strict, means),
            _cross_check(Path(rate_dir), means),
        ]
    )
    return Section(TITLE, body, (("rate_law", _figure(means, law)),), (_row(law),))


def _row(law: RateGrowth) -> Row:
    verdict, why = _verdict(law)
    lo, hi = law.ci
    f_ref = 1e3 * law.rates[0]
    dem = (
        f"{law.growth:+.3f} ± {law.se:.3f} <F> per decade, {100 * law.level:.0f} % "
        f"[{lo:+.3f}, {hi:+.3f}] ({len(law.seeds)} paired packings, "
        f"{f_ref:g}-{1e3 * law.rates[-1]:g} mHz): |growth| < {law.bound:.3f} per decade"
    )
    note = (
        f"slope of <F>/<F>({f_ref:g} mHz) against log10 f per packing, mean and Student-t "
        f"interval over packings; agree when the paper's value ({PAPER_RATE_PER_DECADE:.3f} "
        f"at 5e-4 Hz, {paper_growth(law.rates[0]):.3f} relative to {f_ref:g} mHz) lies "
        f"inside it: {why}.  Expected: no growth (rigid Coulomb disks do not age, and the "
        "paper ascribes its growth to ageing of the force network).  Cause, measured: "
        "slide-hold-slide (section 'Causes, measured'): on the tiny scene the restart peak "
        "does not grow with the hold time; the paper cell is priced, not run."
    )
    paper = paper_growth(law.rates[0])
    dof = len(law.seeds) - 1
    p = 2 * float(student_t.sf(abs(law.growth - paper) / law.se, dof)) if law.se > 0 else np.nan
    return Row(
        "growth of <F> with rate ω (quasi-static range)",
        f"logarithmic, {PAPER_RATE_PER_DECADE:.2f} <F> per decade at 5e-4 Hz",
        dem,
        verdict,
        note,
        p,
        f"growth = {paper:.3f} per decade" if verdict == Verdict.DISAGREE else "",
    )


def _absent(why: str) -> Row:
    return Row(
        "growth of <F> with rate ω (quasi-static range)",
        f"logarithmic, {PAPER_RATE_PER_DECADE:.2f} <F> per decade at 5e-4 Hz",
        "—",
        Verdict.NOT_MEASURED,
        why,
    )


def _intro(means: RateMeans) -> str:
    mu = "unknown" if means.mu_b is None else f"{means.mu_b:g}"
    return (
        f"The rate study (`docs/rate.md`): the paper cell at plate friction mu_b = {mu} "
        f"(read from the run files; the study predates the programme's fit mu_b = "
        f"{PROGRAMME_MU_B:g}, `experiments.results.friction`), {len(means.seeds)} packings, "
        f"the same at every rate, {', '.join(f'{1e3 * r:g}' for r in means.rates)} mHz; "
        f"<F> of each run after its first {100 * TRANSIENT_M:g} cm of drive.  The law is "
        f"fitted up to {1e3 * QUASI_STATIC_TOP_HZ:g} mHz, the quasi-static range shipped "
        f"(the study's strict rule ends it at {1e3 * STRICT_TOP_HZ:g} mHz); faster rates "
        "are shown, outside the range.  The DEM's contacts are rigid and Coulomb: they do "
        "not age, so no growth is expected; the paper's logarithmic growth is ascribed to "
        "slow relaxation of the force network."
    )


def _table(means: RateMeans) -> str:
    ref = means.mean[0]
    rows = []
    for r, m in zip(means.rates, means.mean, strict=True):
        ok = np.isfinite(m)
        rel = (m / ref)[ok & np.isfinite(ref)]
        rows.append(
            [
                f"{1e3 * r:g}",
                f"{ok.sum()}",
                _pm(m[ok] / GF),
                "1 (reference)" if r == means.rates[0] else _pm(rel),
                "yes" if r <= QUASI_STATIC_TOP_HZ * (1 + 1e-9) else "no (faster)",
            ]
        )
    return md_table(
        [
            "f [mHz]",
            "runs",
            "<F> [gf], mean ± se",
            f"<F>/<F>({1e3 * means.rates[0]:g} mHz), paired",
            "in the range",
        ],
        rows,
    )


def _law_text(law: RateGrowth, strict: RateGrowth | None, means: RateMeans) -> str:
    verdict, why = _verdict(law)
    lo, hi = law.ci
    per_seed = ", ".join(f"{g:+.3f}" for g in law.per_seed)
    text = (
        f"**Growth per decade** ({1e3 * law.rates[0]:g}-{1e3 * law.rates[-1]:g} mHz, "
        f"packings {', '.join(map(str, law.seeds))}): per packing {per_seed}; mean "
        f"**{law.growth:+.3f} ± {law.se:.3f}**, {100 * law.level:.0f} % interval "
        f"[{lo:+.3f}, {hi:+.3f}] (Student's t, {len(law.seeds) - 1} dof), so |growth| < "
        f"{law.bound:.3f} <F> per decade at {100 * law.level:.0f} %.  The paper: "
        f"{PAPER_RATE_PER_DECADE:.3f} per decade at 5e-4 Hz, "
        f"{paper_growth(law.rates[0]):.3f} relative to {1e3 * law.rates[0]:g} mHz (what "
        "the paired slope measures).  Criterion: agree when the paper's value lies inside "
        f"the interval, disagree when outside.  Verdict: **{verdict}** ({why})."
    )
    text += _departure(means, law)
    if strict is not None:
        text += (
            f"  Up to {1e3 * STRICT_TOP_HZ:g} mHz only (the strict range): "
            f"{strict.growth:+.3f} ± {strict.se:.3f} per decade, [{strict.ci[0]:+.3f}, "
            f"{strict.ci[1]:+.3f}]."
        )
    try:
        every = growth_per_decade(means, top_hz=float(means.rates[-1]))
        text += (
            f"  Over every rate to {1e3 * every.rates[-1]:g} mHz (outside the range, for "
            f"information): {every.growth:+.3f} ± {every.se:.3f} per decade."
        )
    except InputError:
        pass
    return text


def _departure(means: RateMeans, law: RateGrowth) -> str:
    """Name the fitted rate whose paired ratio to the reference departs most from 1.

    A law linear in log f cannot follow one family that stands apart; that family widens the
    per-packing scatter, and so the interval, rather than biasing the growth unseen.
    """
    cols = [means.seeds.index(s) for s in law.seeds]
    ratio = means.mean[: law.rates.size, cols] / means.mean[0, cols]
    mean = ratio.mean(axis=1)[1:]
    se = ratio.std(axis=1, ddof=1)[1:] / math.sqrt(len(cols))
    with np.errstate(divide="ignore", invalid="ignore"):  # an exact law has se = 0
        score = np.abs(mean - 1) / se
    if not np.any(np.isfinite(score)):
        return ""
    i = int(np.nanargmax(np.where(np.isfinite(score), score, np.nan)))
    return (
        f"  Largest paired departure from {1e3 * law.rates[0]:g} mHz inside the range: "
        f"{1e3 * law.rates[i + 1]:g} mHz at {mean[i]:.3f} ± {se[i]:.3f} "
        f"({abs(mean[i] - 1) / se[i]:.1f} se)."
    )


def _cross_check(rate_dir: Path, means: RateMeans) -> str:
    """Compare the family means with the study's own ``rate.csv`` (its ``mean`` column)."""
    path = rate_dir / "rate.csv"
    if not path.exists():
        return "Cross-check: no rate.csv beside the runs."
    with open(path, newline="") as fh:
        table = {r.get("label"): r.get("mean") for r in csv.DictReader(fh)}
    diffs = []
    for r, m in zip(means.rates, means.mean, strict=True):
        value = table.get(f"f{1e3 * r:g}mHz")
        if value not in (None, "") and np.all(np.isfinite(m)):
            diffs.append(abs(float(value) / m.mean() - 1))
    if not diffs:
        return "Cross-check: rate.csv holds no mean of these families."
    worst = max(diffs)
    return (
        f"Cross-check: the family means agree with the study's rate.csv to "
        f"{worst:.1e} (relative, largest of {len(diffs)} families)"
        + ("." if worst < 1e-6 else " -- **they differ**: the two readings disagree.")
    )


def _pm(values) -> str:
    v = np.asarray(values, float)
    if v.size == 0:
        return "—"
    if v.size == 1:
        return f"{v[0]:.3g}"
    m, e = mean_sem(v)
    return f"{m:.3g} ± {e:.2g}"
