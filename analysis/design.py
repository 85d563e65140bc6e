"""The power of a packing sweep's design, from a pilot: synthetic sweeps analysed as a real one.

Before a sweep spends its core-hours, the question is what it can decide.  A pilot sweep
(or an earlier one) gives the law of <F>(gamma) and the scatter that matters in a block
design: the spread of one packing's ln <F> about the law once its seed's effect is removed,
split into the part that belongs to the packing (its preparation) and the part that is run
noise (measured by runs that share a packing, e.g. at two plate frictions).  A candidate design
(gamma grid, seeds, run length) is then simulated many times from that law and scatter, each
synthetic sweep is analysed as the real one will be -- every candidate law ranked by AICc, the
verdict on transition against smooth with its pre-stated refits
(:func:`analysis.onset.form_verdict`, the results page's rule), the profile intervals on
gamma_c and beta -- and the verdicts and the widths of the intervals are counted.  Drawn once
from the best transition law and once from the best smooth law of the pilot, the counts say
whether a design decides the right way under either truth.  Only the seed bootstrap, the
page's second judge of gamma_c and beta, is not simulated (:func:`design_power`).

Run noise is taken to fall as 1 / run length (the runs are many correlation lengths long);
the packing's own part is taken not to fall at all, which is conservative for longer runs.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .blocks import BlockedRuns
from .errors import require
from .laws import PARAMS, LawFit, law_log_force, profile
from .onset import ROBUST_LOWEST, form_verdict, rank_laws


@dataclass(frozen=True)
class Scatter:
    """The scatter of ln <F> in a packing sweep, split by where it comes from.

    Attributes
    ----------
    packing_sd : float
        Standard deviation of a packing's own deviation from the law, its seed's effect
        removed, not shrinking with run length [-].
    run_sd : float
        Standard deviation of one run's ln <F> about its packing at ``length_cm`` [-].
    seed_sd : float
        Standard deviation of the seed (block) effects [-]; irrelevant to a blocked
        analysis, used to compare with an unblocked one.
    length_cm : float
        Run length (analysed drive) the scatter was measured at [cm].
    """

    packing_sd: float
    run_sd: float
    seed_sd: float
    length_cm: float

    def total_sd(self, length_cm: float, runs: int = 1) -> float:
        """Scatter of one packing's ln <F> with ``runs`` runs of ``length_cm`` each [-]."""
        run2 = self.run_sd**2 * self.length_cm / length_cm / runs
        return float(np.sqrt(self.packing_sd**2 + run2))


def measured_scatter(runs: BlockedRuns, fit: LawFit, length_cm: float) -> Scatter:
    """Split a pilot's residual scatter into packing and run parts (module docstring).

    Parameters
    ----------
    runs : BlockedRuns
        The pilot's packings (:func:`analysis.blocks.blocked_runs`).
    fit : LawFit
        A law fitted to them (:func:`analysis.laws.fit_law`).
    length_cm : float
        Drive analysed per pilot run [cm], > 0.

    Returns
    -------
    Scatter
        ``run_sd`` is the pilot's within-packing run scatter (zero when no packing ran twice:
        then all the scatter is counted as the packing's, the conservative choice).

    Examples
    --------
    >>> from analysis.blocks import blocked_runs
    >>> from analysis.laws import fit_law
    >>> rng = np.random.default_rng(0)
    >>> g = np.repeat(np.arange(0.44, 0.79, 0.02), 8)
    >>> s = np.tile(np.arange(8), g.size // 8)
    >>> F = (0.02 + np.clip(g - 0.56, 0, None) ** 1.5) * np.exp(0.1 * rng.standard_normal(g.size))
    >>> sc = measured_scatter(blocked_runs(g, F, s), fit_law(blocked_runs(g, F, s),
    ...     "offset_power_law"), 40.0)
    >>> bool(0.08 < sc.packing_sd < 0.12)
    True
    """
    require(length_cm > 0, f"length_cm = {length_cm!r} must be > 0 [cm]")
    run_sd = 0.0 if not np.isfinite(runs.run_sd) else float(runs.run_sd)
    per_packing_run = float(np.mean(run_sd**2 / runs.runs))
    packing2 = max(fit.sigma**2 - per_packing_run, 0.0)
    effects = fit.block_effect
    seed_sd = float(np.std(effects, ddof=1)) if effects.size > 1 else 0.0
    return Scatter(float(np.sqrt(packing2)), run_sd, seed_sd, float(length_cm))


def made_packings(runs: BlockedRuns) -> set[tuple[float, str]]:
    """Return the (gamma, seed) pairs of packings, gamma rounded to 1e-9 as sweeps key them."""
    return {
        (round(float(g), 9), str(runs.blocks[b]))
        for g, b in zip(runs.gamma, runs.block, strict=True)
    }


def new_packings(
    gamma: ArrayLike, seeds: int | Sequence[str], made: Collection[tuple[float, str]] = ()
) -> tuple[np.ndarray, list[str]]:
    """Return the packings a design adds: every gamma x every seed, less those already made.

    Parameters
    ----------
    gamma : (g,) array_like
        The design's packing fractions [-].
    seeds : int or sequence of str
        The number of new seeds (labelled ``new0``, ``new1``, ...), or the seeds' labels: a
        label that a packing in ``made`` carries is that seed.
    made : collection of (float, str)
        (gamma rounded to 1e-9, seed) of the packings already made (:func:`made_packings`);
        they are not made again.

    Returns
    -------
    gamma : (m,) ndarray
        Packing fraction of each new packing, gamma by gamma [-].
    labels : list of str
        Its seed.

    Examples
    --------
    >>> g, s = new_packings([0.5, 0.6, 0.7], ["a", "b"], {(0.5, "a"), (0.6, "a")})
    >>> g.tolist(), s
    ([0.5, 0.6, 0.7, 0.7], ['b', 'b', 'a', 'b'])
    """
    labels = (
        [f"new{i}" for i in range(int(seeds))]
        if isinstance(seeds, int | np.integer)
        else list(dict.fromkeys(map(str, seeds)))
    )
    done = set(made)
    pairs = [
        (float(g), lab)
        for g in np.asarray(gamma, dtype=float)
        for lab in labels
        if (round(float(g), 9), lab) not in done
    ]
    return np.array([g for g, _ in pairs], dtype=float), [lab for _, lab in pairs]


def synthetic_runs(
    fit: LawFit,
    scatter: Scatter,
    gamma: ArrayLike,
    seeds: int | Sequence[str],
    length_cm: float,
    rng: np.random.Generator,
    existing: BlockedRuns | None = None,
) -> BlockedRuns:
    """Draw one synthetic sweep: every gamma x every seed, from a law and its scatter.

    Parameters
    ----------
    fit : LawFit
        The law to draw from (its parameters and force scale).
    scatter : Scatter
        The scatter to draw with.
    gamma : (g,) array_like
        The design's packing fractions [-].
    seeds : int or sequence of str
        Seeds (packings per gamma, shared across gamma) [-], >= 2 (>= 0 with ``existing``);
        or their labels (:func:`new_packings`): a seed of ``existing`` keeps its effect, and
        a packing already made is not drawn twice.
    length_cm : float
        Drive analysed per run [cm].
    rng : numpy.random.Generator
        Source of the draws.
    existing : BlockedRuns, optional
        Packings already made (a top-up's earlier sweeps): each is drawn again at its own
        gamma, seed and number of runs, and the design's new packings are added to them.
        The earlier runs' length is taken as ``scatter.length_cm``.

    Returns
    -------
    BlockedRuns
        One packing per (gamma, seed), one run each for the new ones, after the existing
        packings if given.
    """
    n_seeds = int(seeds) if isinstance(seeds, int | np.integer) else len(set(map(str, seeds)))
    # added to existing packings, no new seed is the existing design redrawn (its own power)
    require(n_seeds >= 0 if existing is not None else n_seeds >= 2, f"seeds = {seeds} too few")
    gg, labs = new_packings(gamma, seeds, made_packings(existing) if existing else ())
    old_labels = list(existing.blocks) if existing is not None else []
    labels = [*old_labels, *(lab for lab in dict.fromkeys(labs) if lab not in old_labels)]
    index = {lab: i for i, lab in enumerate(labels)}
    block = np.array([index[lab] for lab in labs], dtype=int)
    sd = np.full(gg.size, scatter.total_sd(length_cm))
    runs = np.ones(gg.size, dtype=int)
    if existing is not None:
        old = [scatter.total_sd(scatter.length_cm, int(r)) for r in existing.runs]
        gg = np.concatenate([existing.gamma, gg])
        block = np.concatenate([existing.block, block])
        sd = np.concatenate([old, sd])
        runs = np.concatenate([existing.runs, runs])
    theta = [fit.theta[p] for p in PARAMS[fit.law]]
    mean = law_log_force(fit.law, theta, gg, fit.span) + float(fit.block_effect.mean())
    noise = sd * rng.standard_normal(gg.size)
    y = mean + scatter.seed_sd * rng.standard_normal(len(labels))[block] + noise
    return BlockedRuns(gg, y, block, tuple(labels), runs)


#: The target of issue 20: a 95 % half-width on gamma_c of at most this [-].
TARGET_HALF_WIDTH = 0.02


@dataclass(frozen=True)
class DesignPower:
    """What a design is expected to decide, from ``n_sim`` synthetic sweeps.

    The verdict is the results page's on the form of <F>(gamma)
    (:func:`analysis.onset.form_verdict`): every candidate law, transition against smooth
    by ΔAICc beyond ``DECISIVE_DELTA``, and the same preference in every pre-stated refit.
    Each fraction is a binomial estimate over ``n_sim`` sweeps: its standard error is
    sqrt(p (1 - p) / n_sim) <= 0.5 / sqrt(n_sim), and at p = 0 the one-sided 95 % bound on the
    true rate is 3 / n_sim (the rule of three).

    Attributes
    ----------
    n_sim : int
        Synthetic sweeps analysed [-].
    transition, smooth, inconclusive : float
        Fractions of sweeps whose verdict is ``"transition"`` (decisive), ``"smooth"``
        (decisive) and ``"inconclusive"`` [-].
    full_transition, full_smooth : float
        Fractions preferring a transition / a smooth law decisively on the full range alone,
        before the refits [-].
    gamma_c_half_width : float
        Median half-width of the 95 % profile interval on gamma_c of the best transition law,
        over the sweeps where it closed inside the data [-] (NaN when it never did, or when
        intervals were not asked for).
    gamma_c_closed : float
        Fraction of sweeps whose gamma_c interval closed inside the data [-] (NaN when not
        computed).
    beta_half_width : float
        Median half-width of the 95 % beta interval where it closed [-].
    covered : float
        Fraction of closed gamma_c intervals containing the truth (NaN when the law drawn
        from has no gamma_c) [-].
    target : float
        Fraction of sweeps that meet issue 20's target: verdict ``"transition"`` and a closed
        gamma_c interval of half-width <= ``TARGET_HALF_WIDTH`` [-] (NaN when not computed).
    ranges : tuple of (float, float, float)
        For the full range and then each refit: its lowest gamma [-] and the fractions of
        sweeps preferring a transition and a smooth law decisively on it [-] -- which range
        keeps a verdict from standing.
    """

    n_sim: int
    transition: float
    smooth: float
    inconclusive: float
    full_transition: float
    full_smooth: float
    gamma_c_half_width: float
    gamma_c_closed: float
    beta_half_width: float
    covered: float
    target: float
    ranges: tuple[tuple[float, float, float], ...] = ()


def design_power(
    fit: LawFit,
    scatter: Scatter,
    gamma: ArrayLike,
    seeds: int | Sequence[str],
    length_cm: float,
    *,
    n_sim: int = 100,
    seed: int = 0,
    existing: BlockedRuns | None = None,
    lowest: tuple[float, ...] = ROBUST_LOWEST,
    intervals: bool = True,
) -> DesignPower:
    """Analyse ``n_sim`` synthetic sweeps of a design and summarise what they decide.

    Parameters
    ----------
    fit, scatter, gamma, seeds, length_cm
        As for :func:`synthetic_runs`.
    n_sim : int
        Synthetic sweeps (>= 10).
    seed : int
        Seed of the draws; the result is deterministic for a given seed.
    existing : BlockedRuns, optional
        Packings already made, analysed together with the design's (a top-up).
    lowest : tuple of float
        Lowest gamma of the pre-stated refits (:func:`analysis.onset.form_verdict`).
    intervals : bool
        Also profile gamma_c and beta of the best transition law (the costly part; under a
        smooth truth there is no gamma_c to find).

    Returns
    -------
    DesignPower

    Notes
    -----
    Each synthetic sweep is analysed as the real one: :func:`analysis.onset.rank_laws` over
    every candidate law, the refits of :func:`analysis.onset.refit_ranges`, and the profiles
    of :func:`analysis.laws.profile`.  The seed bootstrap, the page's second judge of gamma_c
    and beta (not of the form), is not simulated: 200 refits per sweep would multiply the
    plan's cost by ~40.
    """
    require(n_sim >= 10, f"n_sim = {n_sim} must be >= 10")
    rng = np.random.default_rng(seed)
    truth = fit.theta.get("gamma_c", np.nan)
    hw, bhw, verdicts, full, cover, hits, per_range = [], [], [], [], [], [], []
    lows: list[float] = []
    for _ in range(n_sim):
        runs = synthetic_runs(fit, scatter, gamma, seeds, length_cm, rng, existing)
        ranking = rank_laws(runs)
        form = form_verdict(runs, lowest=lowest, full=ranking)
        verdicts.append(form.verdict)
        full.append(ranking.preference)
        per_range.append([ranking.preference, *(r.preference for _, r in form.refits)])
        lows = [ranking.lowest, *(g0 for g0, _ in form.refits)]
        if not intervals:
            continue
        best = ranking.fit(ranking.transition)
        gc = profile(runs, best.law, "gamma_c", fit=best)
        beta = profile(runs, best.law, "beta", fit=best)
        closed = np.isfinite(gc.half_width)
        if closed:
            hw.append(gc.half_width)
            if np.isfinite(truth):
                cover.append(gc.lo <= truth <= gc.hi)
        hits.append(form.verdict == "transition" and closed and gc.half_width <= TARGET_HALF_WIDTH)
        if np.isfinite(beta.half_width):
            bhw.append(beta.half_width)
    v, f = np.array(verdicts), np.array(full)
    # every sweep of a design has the same gamma, so the same refits
    pr = np.array(per_range)
    ranges = tuple(
        (float(g0), float(np.mean(pr[:, j] == "transition")), float(np.mean(pr[:, j] == "smooth")))
        for j, g0 in enumerate(lows)
    )
    return DesignPower(
        n_sim,
        float(np.mean(v == "transition")),
        float(np.mean(v == "smooth")),
        float(np.mean(v == "inconclusive")),
        float(np.mean(f == "transition")),
        float(np.mean(f == "smooth")),
        float(np.median(hw)) if hw else np.nan,
        len(hw) / n_sim if intervals else np.nan,
        float(np.median(bhw)) if bhw else np.nan,
        float(np.mean(cover)) if cover else np.nan,
        float(np.mean(hits)) if intervals else np.nan,
        ranges,
    )
