"""The onset of <F>(gamma) decided over every run of the packing sweeps, packings as blocks.

The packing sweeps (``packing.toml`` at mu_b = 0.39, ``packing_mu.toml`` at 0.34 on the same
3 seeds, ``packing_onset.toml`` from 0.40 on 5 more, ``packing_onset_topup.toml`` on 3 more)
are one experiment: :func:`read_runs`
reads their finished runs -- from sweep directories or from their committed summary tables --
and :func:`onset_section` fits them with :func:`analysis.onset.onset_analysis` (the plate
friction a factor, each seed a block), judges the paper's gamma_c, beta, the form of the law
and "close to zero below gamma_c", and shows the regime above the paper's range (the jamming
upturn at 0.80) on its own row.  :func:`reference` hands the decided gamma_c and beta to the
page's other claims that need r = (γ − γ_c)/γ_c.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from matplotlib import ticker
from scipy import stats

from analysis.blocks import BlockedRuns, blocked_runs
from analysis.errors import InputError, require
from analysis.laws import PAPER_LAW, PARAMS, SMOOTH, TRANSITION, law_log_force, profile
from analysis.onset import (
    MIN_BOOT_BLOCKS,
    ROBUST_LOWEST,
    TIED_DELTA,
    OnsetAnalysis,
    enough,
    onset_analysis,
    refit_ranges,
    robust_preference,
    tied_onset,
)
from analysis.series import GF
from experiments.comparison.families import Onset
from experiments.comparison.paper import PAPER
from experiments.comparison.run_points import RunPoint
from experiments.comparison.verdicts import Row, Verdict
from experiments.sweeps.grid import GAMMA, MU
from experiments.sweeps.layout import read_summary

from .friction import paper_eq3_gf
from .section import Section, figure, finished, md_table, note_on

#: summary.csv column of a point's stored plate friction (set in [set], not an axis).
_MU = f"scene.{MU}"
#: The paper's range of gamma is 0.561 .. 0.761; the DEM's 0.78 belongs to it, 0.80 (the
#: jamming upturn, <F> up by 70 %) does not and is its own regime.
GAMMA_MAX = 0.785
#: The paper's <F> at gamma_c, its Eq. 3 at r = 0 [gf]: what "close to zero" is held against.
PAPER_FLOOR_GF = float(paper_eq3_gf(PAPER["gamma_c"]))
GAMMA_C = "critical packing fraction γ_c"
BETA = "exponent β of <F> ~ (γ − γ_c)^β"
FORM = "form of <F>(γ)"
FLOOR = "<F> close to zero below γ_c"
JAM = "<F> above the paper's range (γ = 0.80)"


@dataclass(frozen=True)
class PackingRuns:
    """Finished runs of the packing sweeps: one entry per run.

    Attributes
    ----------
    gamma : (n,) ndarray
        Packing fraction [-].
    force : (n,) ndarray
        <F> of the run's analysed series [N].
    seed : (n,) ndarray of str
        Preparation seed (the packing's block).
    mu_b : (n,) ndarray
        Plate friction [-].
    sweep : (n,) ndarray of str
        The sweep (table) each run came from.
    declared : dict of str -> int
        Runs each sweep declares, finished or not (empty when unknown).
    """

    gamma: np.ndarray
    force: np.ndarray
    seed: np.ndarray
    mu_b: np.ndarray
    sweep: np.ndarray
    declared: dict[str, int] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Runs [-]."""
        return int(self.gamma.size)


def read_runs(paths: list[str | Path]) -> PackingRuns:
    """Read the finished runs of packing sweeps from summary tables or sweep directories.

    Parameters
    ----------
    paths : list of path-like
        ``summary.csv`` files (a sweep's, or a committed ``NAME-summary.csv``) or sweep
        output directories.

    Returns
    -------
    PackingRuns
    """
    cols: dict[str, list] = {k: [] for k in ("gamma", "force", "seed", "mu_b", "sweep")}
    declared: dict[str, int] = {}
    for p in map(Path, paths):
        table = p / "summary.csv" if p.is_dir() else p
        if not table.is_file():
            raise InputError(f"{p}: no summary table (a sweep's summary.csv or its directory)")
        rows = read_summary(table)
        for key in (GAMMA, "seed", "mean", _MU, "status"):
            require(
                not rows or key in rows[0],
                f"{table}: no column '{key}': not the summary table of a packing sweep",
            )
        name = table.parent.name if table.name == "summary.csv" else table.stem
        declared[name.removesuffix("-summary")] = len(rows)
        for r in rows:
            if r["status"] != "ok" or r["mean"] is None:
                continue
            cols["gamma"].append(float(r[GAMMA]))
            cols["force"].append(float(r["mean"]))
            cols["seed"].append(str(int(r["seed"])) if isinstance(r["seed"], float) else r["seed"])
            cols["mu_b"].append(float(r[_MU]))
            cols["sweep"].append(name.removesuffix("-summary"))
    require(cols["gamma"], f"{', '.join(map(str, paths))}: no finished runs")
    return PackingRuns(*(np.asarray(cols[k]) for k in cols), declared=declared)


#: The packing sweeps of the programme (``scenes/sweeps/``), analysed as one experiment.
SWEEPS = ("packing", "packing_mu", "packing_onset", "packing_onset_topup")


def runs_of(points: list[RunPoint], sweeps: tuple[str, ...] = SWEEPS) -> PackingRuns:
    """Return the finished runs of the packing sweeps among a results page's points."""
    done = [p for p in finished(points) if p.sweep in sweeps and p.summary.get("mean")]
    return PackingRuns(
        np.array([p.scene.disks.packing_fraction for p in done]),
        np.array([float(p.summary["mean"]) for p in done]),
        np.array([str(p.record.get("seed")) for p in done]),
        np.array([p.scene.friction.substrate for p in done]),
        np.array([p.sweep for p in done]),
    )


def section(points: list[RunPoint], *, n_boot: int = 200) -> Section:
    """Return the onset section of a results page (:func:`onset_section` of its runs).

    ``n_boot``: the seed bootstrap's resamples (0, or >= 40); :func:`reference` with the same
    number reuses this analysis.
    """
    runs = runs_of(points)
    if runs.n == 0:
        why = "no finished run of the packing sweeps"
        return Section(
            "Packing fraction: where does <F> start to rise?",
            f"Not measured yet: {why}.  Measure it with "
            + " then ".join(
                f"`dragcell sweep scenes/sweeps/{s}.toml --out RUNS/{s} --workers 2`"
                for s in SWEEPS[1:]
            )
            + ".",
            rows=tuple(Row(q, p, "—", Verdict.NOT_MEASURED, why) for q, p in _PAPER_ROWS),
        )
    ready = enough(packings(runs)) is None
    analysis = _analysis(runs, n_boot) if ready else None
    sec = onset_section(runs, analysis=analysis, n_boot=n_boot, lowest=ROBUST_LOWEST)
    missing = [s for s in SWEEPS if s not in set(runs.sweep)]
    if not missing:
        return sec
    # the page reads only its runs directory; the committed tables hold more packings, and
    # a reader comparing the two onsets must know they are not the same data
    return replace(
        sec,
        body=sec.body + "\n\n**Not all the packings.**  This section reads the packing sweeps "
        f"in the page's runs directory ({', '.join(f'`{s}`' for s in sorted(set(runs.sweep)))}); "
        f"{', '.join(f'`{s}`' for s in missing)} ran too and {'are' if len(missing) > 1 else 'is'} "
        "not here.  `onset.md` is the same analysis over every committed packing table "
        "(`dragcell gamma-c docs/results/packing*-summary.csv`, the plate friction a factor), "
        "so the two can differ by those packings alone.",
    )


#: Where the page's claims read gamma_c from (:func:`reference`).
SOURCE = "the onset section (every packing, seeds as blocks)"


def reference(points: list[RunPoint], *, n_boot: int = 200) -> Onset | None:
    """Return the onset the page's other claims take r from, or None without packing runs.

    The analysis is the onset section's own (:func:`section` with the same ``n_boot``,
    computed once for both).  r needs a decided transition inside the data; beta is the
    profile interval of the transition law, and is withheld (``problem``) where the section's
    beta row is inconclusive.
    """
    runs = runs_of(points)
    if runs.n == 0:
        return None
    blocks = packings(runs)
    why = enough(blocks)
    if why is not None:
        return Onset(np.nan, np.nan, (np.nan, np.nan), why, SOURCE)
    a = _analysis(runs, n_boot)
    if a.verdict != "transition":
        return Onset(np.nan, np.nan, (np.nan, np.nan), f"no decided onset ({a.verdict})", SOURCE)
    beta = _robust(_row_beta(a), "beta", _refits(a, blocks, ROBUST_LOWEST))
    iv = a.beta
    ci = (np.nan if iv.open_lo else iv.lo, np.nan if iv.open_hi else iv.hi)
    problem = "" if beta.verdict != Verdict.INCONCLUSIVE else f"β is inconclusive ({beta.dem})"
    return Onset(float(a.gamma_c.estimate), float(iv.estimate), ci, problem, SOURCE)


#: The last onset analysis: (key of its runs, analysis); the page's section and its
#: :func:`reference` share it (the seed bootstrap is the costly part).
_LAST: list = []


def _analysis(runs: PackingRuns, n_boot: int = 200) -> OnsetAnalysis:
    """Return :func:`analysis.onset.onset_analysis` of the runs' packings, once per runs."""
    key = (runs.gamma.tobytes(), runs.force.tobytes(), tuple(runs.seed), tuple(runs.mu_b), n_boot)
    if not _LAST or _LAST[0] != key:
        _LAST[:] = [key, onset_analysis(packings(runs), n_boot=n_boot, seed=0)]
    return _LAST[1]


def packings(runs: PackingRuns) -> BlockedRuns:
    """Return the runs inside the paper's range as packings, mu_b a factor."""
    inside = runs.gamma <= GAMMA_MAX
    return blocked_runs(
        runs.gamma[inside], runs.force[inside], runs.seed[inside], runs.mu_b[inside].astype(str)
    )


def onset_section(
    runs: PackingRuns,
    *,
    n_boot: int = 200,
    seed: int = 0,
    analysis: OnsetAnalysis | None = None,
    lowest: tuple[float, ...] = (),
) -> Section:
    """Return the section deciding the onset, with its rows of the paper-vs-DEM table.

    ``analysis``, if given, is :func:`analysis.onset.onset_analysis` of ``packings(runs)``
    already computed (a caller that also prints it need not fit twice).  ``lowest``: refit
    with the data cut below each of these gamma (no bootstrap), shown as a table of how the
    onset moves with the fit range; the verdicts stay with the full range.
    """
    title = "Packing fraction: where does <F> start to rise?"
    blocks = packings(runs)
    why = enough(blocks)
    if why is not None:
        return Section(
            title,
            f"Not measured yet: {why}.",
            rows=tuple(Row(q, p, "—", Verdict.NOT_MEASURED, why) for q, p in _PAPER_ROWS),
        )
    a = analysis or onset_analysis(blocks, n_boot=n_boot, seed=seed)
    refits = _refits(a, blocks, lowest)
    rows = (
        _robust(_row_gamma_c(a, first_step(blocks.gamma)), "gamma_c", refits),
        _robust(_row_beta(a), "beta", refits),
        _robust_form(_row_form(a), refits),
        _row_floor(a, blocks),
        _row_jam(a, blocks, runs),
    )
    parts = [*_body(a, blocks, runs, rows), *_branch(a, blocks, lowest)]
    body = "\n\n".join([*parts, *_ranges(a, blocks, refits, lowest)])
    return Section(title, body, (("onset", _figure(a, blocks, runs)),), rows)


_PAPER_ROWS = (
    (GAMMA_C, "0.645"),
    (BETA, "1.53"),
    (FORM, "linear, then F_c + d (γ − γ_c)^β"),
    (FLOOR, f"yes (below {PAPER_FLOOR_GF:.2f} gf)"),
    (JAM, "outside the paper's range"),
)


def _decided(a: OnsetAnalysis) -> bool:
    return a.verdict in ("transition", "onset below the data")


#: Why a verdict needs the seed bootstrap beside the profile: the profile's F(1, n - k) set
#: assumes independent packings, but one seed builds every gamma and its residuals correlate
#: along gamma (lag-1 0.25 after the per-gamma means; a sceptical re-analysis of the committed
#: tables, docs/onset.md), and synthetic sweeps with that correlation put only ~85 % of the
#: nominal 95 % profile sets over the truth.  The bootstrap resamples whole seeds, so it keeps
#: the correlation; with 8 seeds it is coarse.  A verdict stands only where both say it.
BOTH = "judged by both the profile set and the seed bootstrap: a verdict where they agree"


def judge(iv, boot: tuple[float, float], paper: float) -> tuple[Verdict, str]:
    """Agree / disagree where the profile set and the seed-bootstrap interval say the same.

    ``iv`` is an :class:`analysis.laws.Interval`, ``boot`` the bootstrap's 95 % interval
    (NaN when none ran: the profile alone judges, and the reason says so).
    """
    in_profile = (iv.open_lo or paper >= iv.lo) and (iv.open_hi or paper <= iv.hi)
    if not np.isfinite(boot[0]):
        verdict = Verdict.AGREE if in_profile else Verdict.DISAGREE
        where = "inside" if in_profile else "outside"
        return verdict, f"the paper's value lies {where} the 95 % profile set (no bootstrap)"
    in_boot = boot[0] <= paper <= boot[1]
    if in_profile == in_boot:
        where = "inside" if in_profile else "outside"
        verdict = Verdict.AGREE if in_profile else Verdict.DISAGREE
        return verdict, f"the paper's value lies {where} both the profile set and the bootstrap"
    return Verdict.INCONCLUSIVE, (
        "the paper's value lies inside the "
        + ("profile set but outside the bootstrap" if in_profile else "bootstrap")
        + ("" if in_profile else " but outside the profile set")
    )


def first_step(gamma: np.ndarray) -> float:
    """Return the second-lowest gamma fitted [-] (the lowest when only one).

    A gamma_c resampled below it has no packing between it and the edge of the data to be
    placed by: an interval reaching there is a bound from above, not a range.
    """
    grid = np.unique(np.round(np.asarray(gamma, float), 9))
    return float(grid[1] if grid.size > 1 else grid[0])


def _boot_interval(boot: tuple[float, float], digits: int, edge: float = -np.inf) -> str:
    """Return a seed-bootstrap interval in words, one-sided where it reaches ``edge``."""
    if boot[0] < edge:  # within the first grid step: a bound, not an interval
        return (
            f"<= {boot[1]:.{digits}f} (97.5 %, one-sided: it reaches the first grid step, "
            f"below γ = {edge:g})"
        )
    return f"[{boot[0]:.{digits}f}, {boot[1]:.{digits}f}]"


def _with_boot(text: str, boot: tuple[float, float], digits: int, edge: float = -np.inf) -> str:
    if not np.isfinite(boot[0]):
        return text
    return f"{text}; seed bootstrap {_boot_interval(boot, digits, edge)}"


def _row_gamma_c(a: OnsetAnalysis, edge: float) -> Row:
    iv, paper = a.gamma_c, PAPER["gamma_c"]
    if a.verdict == "no transition":
        verdict, why = Verdict.DISAGREE, "a smooth law is preferred decisively: no onset"
    elif _decided(a):
        verdict, why = judge(iv, a.boot_gamma_c, paper)
    else:
        verdict, why = Verdict.INCONCLUSIVE, "transition against smooth not decisive"
    dem = _with_boot(f"{iv.text()} ({a.verdict})", a.boot_gamma_c, 3, edge)
    return Row(GAMMA_C, f"{paper}", dem, verdict, f"{why}; {BOTH}; {_rule(a)}")


def _row_beta(a: OnsetAnalysis) -> Row:
    iv, paper = a.beta, PAPER["beta"]
    if a.verdict != "transition":
        # with the onset unseen, beta is the curvature of an extrapolated law, traded
        # against gamma_c: shown, not judged
        verdict, why = Verdict.INCONCLUSIVE, f"not judged: {a.verdict}"
    else:
        verdict, why = judge(iv, a.boot_beta, paper)
    dem = _with_boot(iv.text(2), a.boot_beta, 2)
    return Row(BETA, f"{paper}", dem, verdict, f"{why}; same fit as γ_c ({a.law}); {BOTH}")


def _row_form(a: OnsetAnalysis) -> Row:
    best = a.fits[0]
    runner = a.fits[1]
    dem = (
        f"{best.law} preferred (ΔAICc to {runner.law} {a.delta(runner.law):.1f}); transition "
        f"against smooth: {a.preference} (Δ = {a.transition_delta:+.1f})"
    )
    verdict = {
        "transition": Verdict.AGREE,
        "smooth": Verdict.DISAGREE,
        "inconclusive": Verdict.INCONCLUSIVE,
    }[a.preference]
    return Row(FORM, "linear, then F_c + d (γ − γ_c)^β", dem, verdict, _rule(a))


def _rule(a: OnsetAnalysis) -> str:
    return (
        f"{a.n} packings ({a.n_blocks} seeds as blocks) at γ = {a.gamma_range[0]:.2f} .. "
        f"{a.gamma_range[1]:.2f}; {a.criterion}"
    )


def _typical(a: OnsetAnalysis, law: str, g) -> np.ndarray:
    """Return the law's <F> [N] at ``g`` for the typical seed, reference plate friction."""
    return a.fit(law).predict(np.asarray(g, dtype=float))


def _row_floor(a: OnsetAnalysis, b: BlockedRuns) -> Row:
    floor = PAPER_FLOOR_GF
    if not _decided(a) or a.gamma_c.open_lo:
        why = (
            "the onset is at or below the lowest γ simulated: no packing lies below it"
            if a.gamma_c.open_lo
            else "no decided onset"
        )
        return Row(FLOOR, f"yes (below {floor:.2f} gf)", "—", Verdict.INCONCLUSIVE, why)
    below = b.gamma < a.gamma_c.lo
    med, lo, hi = _median_ci(b.select(below))
    verdict = (
        Verdict.AGREE if hi <= floor else Verdict.DISAGREE if lo > floor else Verdict.INCONCLUSIVE
    )
    dem = (
        f"median {med:.2f} gf, 95 % [{lo:.2f}, {hi:.2f}] over {int(below.sum())} packings "
        f"below γ = {a.gamma_c.lo:.3f}"
    )
    note = (
        "median over the packings below the 95 % set of γ_c, at the reference plate friction, "
        "interval by a bootstrap over seeds; close to zero if the interval lies below the "
        "paper's floor (its Eq. 3 at γ_c), not if above"
    )
    return Row(FLOOR, f"yes (below {floor:.2f} gf)", dem, verdict, note)


def _median_ci(b: BlockedRuns, n_boot: int = 2000) -> tuple[float, float, float]:
    """Median <F> [gf] of packings and its 95 % interval, seeds resampled as clusters."""
    f = np.exp(b.log_force) / GF
    rng = np.random.default_rng(0)
    members = [np.flatnonzero(b.block == j) for j in range(len(b.blocks))]
    meds = [
        np.median(
            f[np.concatenate([members[j] for j in rng.integers(0, len(members), len(members))])]
        )
        for _ in range(n_boot)
    ]
    lo, hi = np.percentile(meds, [2.5, 97.5])
    return float(np.median(f)), float(lo), float(hi)


def _row_jam(a: OnsetAnalysis, b: BlockedRuns, runs: PackingRuns) -> Row:
    above = runs.gamma > GAMMA_MAX
    if not above.any():
        return Row(JAM, "outside the paper's range", "—", Verdict.NOT_MEASURED, "no run above")
    ratio, seeds = _jam_ratios(a, b, runs)
    med = float(np.median(ratio))
    # runs of one seed (a packing at two mu_b) are not independent: resample whole seeds
    members = [np.flatnonzero(seeds == u) for u in np.unique(seeds)]
    rng = np.random.default_rng(0)
    meds = [
        np.median(
            ratio[np.concatenate([members[j] for j in rng.integers(0, len(members), len(members))])]
        )
        for _ in range(2000)
    ]
    lo, hi = np.percentile(meds, [2.5, 97.5])
    gammas = ", ".join(f"{g:.2f}" for g in np.unique(runs.gamma[above]))
    dem = (
        f"{med:.2f}x the law's extrapolation, 95 % [{lo:.2f}, {hi:.2f}] ({ratio.size} runs, "
        f"{len(members)} seeds)"
    )
    note = (
        f"γ = {gammas}: each run's <F> over the {a.law} law (the best transition law: a "
        "polynomial's extrapolation is not a law's) fitted up to "
        f"{GAMMA_MAX}, for its own seed; median, interval by a bootstrap over seeds.  Not a "
        "claim of the paper: the regime where the mixture approaches jamming, kept out of the fit"
    )
    return Row(JAM, "outside the paper's range", dem, Verdict.NOT_MEASURED, note)


def _jam_ratios(
    a: OnsetAnalysis, b: BlockedRuns, runs: PackingRuns
) -> tuple[np.ndarray, np.ndarray]:
    """Each run's <F> above the fit range over its seed's onset law, and the runs' seeds."""
    fit = a.fit(a.law)
    above = runs.gamma > GAMMA_MAX
    theta = [fit.theta[p] for p in PARAMS[fit.law]]
    ref = sorted(set(runs.mu_b[runs.gamma <= GAMMA_MAX].astype(str)))[0]
    out, seeds = [], []
    for g, f, s, mu in zip(
        runs.gamma[above], runs.force[above], runs.seed[above], runs.mu_b[above], strict=True
    ):
        if s not in b.blocks:
            continue
        effect = fit.block_effect[b.blocks.index(s)]
        shift = b.factor_effect.get(str(mu), 0.0) if str(mu) != ref else 0.0
        law = law_log_force(fit.law, theta, g, fit.span) + effect + shift
        out.append(f / np.exp(law))
        seeds.append(s)
    return (np.array(out), np.array(seeds)) if out else (np.array([np.nan]), np.array([""]))


def _body(a: OnsetAnalysis, b: BlockedRuns, runs: PackingRuns, rows) -> list[str]:
    sweeps = ", ".join(
        f"`{s}` ({_finished(runs, s)}, mu_b = "
        f"{', '.join(f'{m:g}' for m in np.unique(runs.mu_b[runs.sweep == s]))})"
        for s in np.unique(runs.sweep)
    )
    laws = md_table(
        ["law", "transition", "parameters", "k", "ΔAICc", "σ(ln <F>)"],
        [
            [
                f.law,
                "yes" if f.law in TRANSITION else "no",
                ", ".join(f"{k} = {v:.3g}" for k, v in f.theta.items()),
                str(f.k),
                f"{a.delta(f.law):.1f}",
                f"{f.sigma:.3f}",
            ]
            for f in a.fits
        ],
    )
    factor = "; ".join(
        f"ln <F>(mu_b = {lv}) − ln <F>(mu_b = {sorted(set(runs.mu_b.astype(str)))[0]}) = "
        f"{v:+.3f} ± {b.factor_se.get(lv, np.nan):.3f}"
        for lv, v in b.factor_effect.items()
    )
    edge = first_step(b.gamma)
    boot = (
        f"gamma_c {_boot_interval(a.boot_gamma_c, 3, edge)}, beta "
        f"{_boot_interval(a.boot_beta, 2)}; {a.boot_edge_fraction:.0%} of the "
        "resamples put gamma_c at or below the lowest γ"
        if np.isfinite(a.boot_gamma_c[0])
        else f"not run: {a.n_blocks} seeds (the bootstrap needs >= 5)"
        if a.n_blocks < MIN_BOOT_BLOCKS
        else "not run (no resamples asked for)"
    )
    scatter = (
        f"run scatter {b.run_sd:.3f} in ln <F>"
        if np.isfinite(b.run_sd)
        else "no packing ran twice, so the run scatter is not measured apart from the packings'"
    )
    verdicts = md_table(
        ["claim", "paper", "DEM", "verdict", "criterion / note"],
        [[r.quantity, r.paper, r.dem, f"**{r.verdict}**", r.note] for r in rows],
    )
    form = next((str(r.verdict) for r in rows if r.quantity == FORM), "not judged")
    return [
        f"Runs: {sweeps}; {runs.n} runs in all, {int(np.sum(runs.gamma <= GAMMA_MAX))} of them "
        f"at γ <= {GAMMA_MAX} (the paper's range, 0.561 .. 0.761, and the DEM's 0.78).  "
        f"They are {b.n} packings: a packing is one (γ, seed), whatever mu_b it ran at, and "
        f"its ln <F> is the mean of its runs after the mu_b effect ({factor or 'one mu_b'}; "
        f"estimated inside packings; {scatter}).",
        "**Design.** Every seed is used at every γ (common random numbers), so a seed is a "
        "block: each law below is fitted to ln <F> of every packing with a free effect per "
        "seed, the residual variance estimated (so the spread that the replica means' "
        "standard errors missed is in the likelihood), and ranked by AICc.  Each side, smooth "
        "and transition, holds a law of four parameters (a quartic in ln <F>; the power law "
        "over a line or an exponential branch), so a transition has to beat a smooth curve "
        "as free as itself.  gamma_c and beta "
        "come from the profile likelihood of the best transition law; where the 95 % set "
        "reaches the lowest γ simulated the onset is only bounded from above.  A bootstrap "
        "that resamples whole seeds is the second judge: a verdict on γ_c or β stands where "
        "both say it.",
        laws,
        f"**Full range ({a.gamma_range[0]:g}-{a.gamma_range[1]:g}): {a.verdict}**; the claims "
        "below also "
        f"ask the pre-stated refits, and read the form as **{form}**.  Transition against "
        f"smooth: {a.preference} "
        f"(ΔAICc = {a.transition_delta:+.1f}, decisive beyond {4:g}); the onset of the "
        f"{a.law}: gamma_c {a.gamma_c.text()}, beta {a.beta.text(2)} "
        f"(paper: 0.645 and 1.53).  Seed bootstrap: {boot}.",
        verdicts,
    ]


def _branch(a: OnsetAnalysis, blocks: BlockedRuns, lowest: tuple[float, ...]) -> list[str]:
    """Return the paper's own law beside the best transition law, when that is another one.

    Shown with the refits (``lowest`` non-empty): the paper's gamma_c is a parameter of its
    law (a line below the onset, :data:`analysis.laws.PAPER_LAW`), so its fit says what the
    paper's value would be judged against had its law been the best.
    """
    if not lowest or a.law == PAPER_LAW:
        return []
    fit = a.fit(PAPER_LAW)
    gc = profile(blocks, PAPER_LAW, "gamma_c", fit=fit)
    beta = profile(blocks, PAPER_LAW, "beta", fit=fit)
    return [
        f"**The paper's law.**  Its line below γ_c (`{PAPER_LAW}`) fits worse than the best "
        f"transition law (`{a.law}`) by ΔAICc {a.delta(PAPER_LAW) - a.delta(a.law):.1f} and "
        f"gives γ_c {gc.text()}, β {beta.text(2)} (profile sets; the paper: "
        f"{PAPER['gamma_c']} and {PAPER['beta']})."
    ]


def _refits(
    a: OnsetAnalysis, blocks: BlockedRuns, lowest: tuple[float, ...]
) -> list[tuple[float, OnsetAnalysis]]:
    """Return the analysis refitted with the packings below each ``lowest`` gamma left out.

    The ranges are :func:`analysis.onset.refit_ranges`'s, the ones the plan of a sweep
    (:mod:`analysis.design`) refits too.
    """
    return [(g0, onset_analysis(cut, n_boot=0)) for g0, cut in refit_ranges(blocks, lowest)]


def _robust(row: Row, name: str, refits: list[tuple[float, OnsetAnalysis]]) -> Row:
    """Make a verdict inconclusive where a refit from a higher lowest gamma reverses it.

    The family of fit ranges is stated before the data are read (``ROBUST_LOWEST``); a
    verdict that one of them reverses rests on where the sweep started.
    """
    if row.verdict not in (Verdict.AGREE, Verdict.DISAGREE):
        return row
    paper = PAPER[name]
    flips = []
    for g0, r in refits:
        if not (_decided(r) if name == "gamma_c" else r.verdict == "transition"):
            flips.append(f"from {g0:.2f}: {r.verdict}")
            continue
        iv = getattr(r, name)
        inside = (iv.open_lo or paper >= iv.lo) and (iv.open_hi or paper <= iv.hi)
        if inside != (row.verdict == Verdict.AGREE):
            flips.append(f"from {g0:.2f}: {iv.text(3 if name == 'gamma_c' else 2)}")
    if not flips:
        ranges = ", ".join(f"{g0:.2f}" for g0, _ in refits)
        tail = f"; the same in every refit from a lowest γ of {ranges}" if refits else ""
        return replace(row, note=row.note + tail)
    why = f"{row.verdict} on the full range, reversed by the refit " + "; ".join(flips)
    return replace(row, verdict=Verdict.INCONCLUSIVE, note=f"{why}; {row.note}")


def _robust_form(row: Row, refits: list[tuple[float, OnsetAnalysis]]) -> Row:
    """Make the form's verdict inconclusive where a refit prefers the other side.

    A refit from a higher lowest gamma (``ROBUST_LOWEST``) that prefers transition where the
    full range prefers smooth, or the reverse, reverses it, as :func:`_robust` does for
    gamma_c and beta.
    """
    if row.verdict not in (Verdict.AGREE, Verdict.DISAGREE):
        return row
    side = "transition" if row.verdict == Verdict.AGREE else "smooth"
    # the rule is analysis.onset's, which the plan of a sweep applies to synthetic sweeps
    if robust_preference(side, [r.preference for _, r in refits]) == side:
        ranges = ", ".join(f"{g0:.2f}" for g0, _ in refits)
        tail = f"; the same in every refit from a lowest γ of {ranges}" if refits else ""
        return replace(row, note=row.note + tail)
    flips = [f"from {g0:.2f}: {r.preference}" for g0, r in refits if r.preference != side]
    why = f"{row.verdict} on the full range, reversed by the refit " + "; ".join(flips)
    return replace(row, verdict=Verdict.INCONCLUSIVE, note=f"{why}; {row.note}")


def _ranges(
    a: OnsetAnalysis,
    blocks: BlockedRuns,
    refits: list[tuple[float, OnsetAnalysis]],
    lowest: tuple[float, ...],
) -> list[str]:
    """Return the table of the refits beside the full range (empty without refits).

    Beside each range's best transition law, the union of the gamma_c sets of every
    transition law tied with it (:func:`analysis.onset.tied_onset`): the onset is a parameter
    of its law, and the data do not choose between laws within 2 AICc.
    """
    if not refits:
        return []
    cuts = dict(refit_ranges(blocks, lowest))
    rows = []
    for g0, r in [(float(a.gamma_range[0]), a), *refits]:
        laws, union = tied_onset(cuts.get(g0, blocks), r)
        tied = union.text() + (f" ({', '.join(laws)})" if len(laws) > 1 else " (no tie)")
        rows.append(
            [
                f"{g0:.2f} .. {r.gamma_range[1]:.2f}",
                str(r.n),
                r.law,
                f"{r.transition_delta:+.1f} ({r.preference})",
                r.gamma_c.text(),
                tied,
                r.beta.text(2),
            ]
        )
    head = ["fit range (γ)", "packings", "best transition law", "ΔAICc vs smooth", "γ_c"]
    table = md_table([*head, f"γ_c, laws within {TIED_DELTA:g} AICc", "β"], rows)
    return [
        "**How the onset moves with the fit range.**  The same analysis with the packings "
        "below a lowest γ left out (profile sets, no bootstrap; the verdicts above use the "
        "full range).  Where another transition law fits within "
        f"{TIED_DELTA:g} AICc of the best (Burnham & Anderson's 'substantial support'), the "
        "data do not choose between them and the onset is the union of their 95 % sets:",
        table,
    ]


def _finished(runs: PackingRuns, sweep: str) -> str:
    """Return "n runs", or "n of m runs finished" while the sweep is still running."""
    n, m = int(np.sum(runs.sweep == sweep)), runs.declared.get(sweep)
    return f"{n} runs" if m is None or m == n else f"**{n} of {m} runs finished**: interim"


def _figure(a: OnsetAnalysis, b: BlockedRuns, runs: PackingRuns):
    fig, ax = figure(1, 2, size=(10.5, 4.0))
    left, right = ax[0, 0], ax[0, 1]
    f = np.exp(b.log_force) / GF
    for j in range(len(b.blocks)):
        m = b.block == j
        left.plot(b.gamma[m], f[m], "-", color="0.75", lw=0.7, zorder=1)
    left.plot(b.gamma, f, "o", ms=3, color="0.35", zorder=2, label="packings (one line per seed)")
    above = runs.gamma > GAMMA_MAX
    if above.any():
        ratio_ref = np.exp(-np.array([b.factor_effect.get(str(m), 0.0) for m in runs.mu_b[above]]))
        left.plot(
            runs.gamma[above],
            runs.force[above] * ratio_ref / GF,
            "^",
            ms=4,
            color="C4",
            label=f"γ > {GAMMA_MAX}: its own regime, not fitted",
        )
    grid = np.linspace(b.gamma.min(), b.gamma.max(), 300)
    for law, style in ((a.law, "C3-"), (min(SMOOTH, key=a.delta), "C0--")):
        left.plot(
            grid,
            _typical(a, law, grid) / GF,
            style,
            lw=1.5,
            label=f"{law} (ΔAICc {a.delta(law):.1f})",
        )
    iv = a.gamma_c
    if not iv.open_lo and not iv.open_hi:
        left.axvspan(iv.lo, iv.hi, color="C3", alpha=0.15, label="γ_c, 95 %")
    left.axvline(PAPER["gamma_c"], color="k", ls=":", lw=1, label="paper γ_c = 0.645")
    left.set_yscale("log")
    left.yaxis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
    left.yaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
    left.yaxis.set_minor_formatter(ticker.NullFormatter())
    left.set_xlabel("packing fraction γ")
    left.set_ylabel("<F> [gf] (reference mu_b)")
    left.set_title("(a) <F>(γ), every packing")
    left.legend(fontsize=7, loc="lower right")
    right.plot(iv.grid, iv.deviance, "C3.-", ms=3)
    right.axhline(_q95(a), color="k", lw=0.8, ls="--", label="95 % threshold")
    right.axvline(iv.edge[0], color="0.5", lw=0.8, label="lowest γ simulated")
    right.axvline(PAPER["gamma_c"], color="k", ls=":", lw=1, label="paper γ_c")
    right.set_ylim(0, max(4 * _q95(a), 1.0))
    right.set_xlabel("γ_c")
    right.set_ylabel("profile deviance (Δ rss / σ²)")
    right.set_title(f"(b) profile of γ_c, {a.law}")
    right.legend(fontsize=7, loc="upper right")
    if a.verdict != "transition":
        note_on(left, f"{a.verdict}: γ_c {iv.text()}")
    return fig


def _q95(a: OnsetAnalysis) -> float:
    """Return the 95 % threshold of the profile deviance (as :func:`analysis.laws.profile`)."""
    return float(stats.f.ppf(0.95, 1, max(a.n - a.fit(a.law).k + 1, 1)))
