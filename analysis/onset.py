"""Where <F>(gamma) starts to rise: the candidate laws ranked over every packing, the onset decided.

The packings of one or more sweeps (:func:`analysis.blocks.blocked_runs`, seeds as blocks)
are fitted with every candidate law of :mod:`analysis.laws`; this module turns those fits
into the verdict on the form of <F>(gamma) and its onset:

- :func:`rank_laws` ranks the laws by AICc and prefers "transition" or "smooth" where the
  gap between the best of each side is decisive (:data:`DECISIVE_DELTA`);
- :func:`form_verdict` asks the same of the pre-stated refits cut below
  :data:`ROBUST_LOWEST` (:func:`refit_ranges`, :func:`robust_preference`);
- :func:`onset_analysis` adds the profile-likelihood intervals of gamma_c and beta of the best
  transition law (:func:`analysis.laws.profile`) and a cluster bootstrap over seeds as the
  cross-check; :func:`tied_onset` states gamma_c over the transition laws tied with it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .blocks import BlockedRuns
from .errors import require
from .laws import SMOOTH, TRANSITION, Interval, LawFit, LawProblem, profile, require_fittable

#: AICc gap called decisive (Burnham & Anderson 2002, Sec. 2.6: weight ratio e^2 = 7.4).
DECISIVE_DELTA = 4.0
#: ΔAICc within which two transition laws are read as tied (Burnham & Anderson's "substantial
#: support" for Δ <= 2): their gamma_c sets are reported together, as one union.
TIED_DELTA = 2.0
#: How close to the lowest gamma a bootstrap gamma_c counts as at the edge [-] (a tenth of the
#: finest grid step of the shipped sweeps).
EDGE_TOL = 1e-3
#: Fewest seeds (blocks) for the cluster bootstrap: with 3 seeds there are 10 resamples.
MIN_BOOT_BLOCKS = 5


@dataclass(frozen=True)
class Ranking:
    """Every candidate law fitted to one range of packings, and transition against smooth.

    Attributes
    ----------
    fits : tuple of LawFit
        Every law of ``SMOOTH`` and ``TRANSITION``, best (smallest AICc) first.
    smooth, transition : str
        The best smooth and the best transition law by AICc.
    transition_delta : float
        AICc of the best smooth law minus that of the best transition law [-]; > 0 favours
        a transition.
    preference : str
        ``"transition"`` or ``"smooth"`` where ``|transition_delta| > DECISIVE_DELTA``, else
        ``"inconclusive"``.
    lowest : float
        Lowest gamma of the range [-].
    """

    fits: tuple[LawFit, ...]
    smooth: str
    transition: str
    transition_delta: float
    preference: str
    lowest: float

    def fit(self, law: str) -> LawFit:
        """Return the fit of ``law``."""
        return next(f for f in self.fits if f.law == law)


def rank_laws(runs: BlockedRuns) -> Ranking:
    """Fit every candidate law, rank them by AICc and prefer transition or smooth.

    This is the model comparison of :func:`onset_analysis` without its profiles and
    bootstrap: the cheap part, which the pre-stated refits (:func:`form_verdict`) and the
    power of a design (:mod:`analysis.design`) repeat.

    Parameters
    ----------
    runs : BlockedRuns
        Packings from :func:`analysis.blocks.blocked_runs`.

    Returns
    -------
    Ranking
    """
    for law in (*SMOOTH, *TRANSITION):
        require_fittable(runs, law)
    prob = LawProblem(runs)
    fits = tuple(sorted((prob.fit(law) for law in (*SMOOTH, *TRANSITION)), key=lambda f: f.aicc))
    best_s = min((f for f in fits if f.law in SMOOTH), key=lambda f: f.aicc)
    best_t = min((f for f in fits if f.law in TRANSITION), key=lambda f: f.aicc)
    delta = best_s.aicc - best_t.aicc
    preference = (
        "transition"
        if delta > DECISIVE_DELTA
        else "smooth"
        if delta < -DECISIVE_DELTA
        else "inconclusive"
    )
    return Ranking(fits, best_s.law, best_t.law, float(delta), preference, float(runs.gamma.min()))


#: Lowest gamma of the pre-stated refits: a verdict on the form of <F>(gamma) stands only if
#: the data cut below each of them say the same (the answer must not hang on where the sweep
#: started; 0.56 is where the paper's own data start).
ROBUST_LOWEST = (0.46, 0.50, 0.56)


def enough(runs: BlockedRuns) -> str | None:
    """Return why the packings are too few to decide the onset, or None.

    A decision needs at least 7 distinct gamma and 12 packings (the richest law has 4
    parameters besides the seeds' and the variance; a refit below that is not made).
    """
    distinct = np.unique(runs.gamma).size
    if distinct < 7 or runs.n < 12:
        return f"needs >= 7 packing fractions (has {distinct}) and >= 12 packings (has {runs.n})"
    return None


def refit_ranges(
    runs: BlockedRuns, lowest: tuple[float, ...] = ROBUST_LOWEST
) -> list[tuple[float, BlockedRuns]]:
    """Return the packings cut below each ``lowest`` gamma, where such a refit is made.

    A cut is made only above the data's lowest gamma and where what remains is
    :func:`enough`; the results page and the plan both refit exactly these.
    """
    g_min = float(runs.gamma.min())
    cuts = [(g0, runs.select(runs.gamma >= g0 - 1e-9)) for g0 in lowest if g0 > g_min]
    return [(g0, cut) for g0, cut in cuts if enough(cut) is None]


def robust_preference(full: str, refits: Sequence[str]) -> str:
    """Return the form verdict: the full range's preference where every refit says the same.

    Parameters
    ----------
    full : str
        :attr:`Ranking.preference` on the full range.
    refits : sequence of str
        The preference on each range of :func:`refit_ranges`.

    Returns
    -------
    str
        ``"transition"`` or ``"smooth"`` (decisive on the full range and in every refit), else
        ``"inconclusive"``.

    Examples
    --------
    >>> robust_preference("transition", ["transition", "transition"])
    'transition'
    >>> robust_preference("smooth", ["smooth", "transition"])
    'inconclusive'
    """
    if full not in ("transition", "smooth"):
        return "inconclusive"
    return full if all(r == full for r in refits) else "inconclusive"


@dataclass(frozen=True)
class FormVerdict:
    """Transition against smooth on the full range and on each pre-stated refit.

    Attributes
    ----------
    full : Ranking
        The full range.
    refits : tuple of (float, Ranking)
        Lowest gamma [-] and ranking of each refit of :func:`refit_ranges`.
    verdict : str
        :func:`robust_preference` of them: ``"transition"``, ``"smooth"`` or
        ``"inconclusive"``.
    """

    full: Ranking
    refits: tuple[tuple[float, Ranking], ...]
    verdict: str


def form_verdict(
    runs: BlockedRuns, *, lowest: tuple[float, ...] = ROBUST_LOWEST, full: Ranking | None = None
) -> FormVerdict:
    """Decide transition against smooth as the results page does, refits included.

    Parameters
    ----------
    runs : BlockedRuns
        Packings from :func:`analysis.blocks.blocked_runs` (the full range).
    lowest : tuple of float
        Lowest gamma of the pre-stated refits [-].
    full : Ranking, optional
        :func:`rank_laws` of ``runs``, if already computed.

    Returns
    -------
    FormVerdict
    """
    full = full or rank_laws(runs)
    refits = tuple((g0, rank_laws(cut)) for g0, cut in refit_ranges(runs, lowest))
    verdict = robust_preference(full.preference, [r.preference for _, r in refits])
    return FormVerdict(full, refits, verdict)


@dataclass(frozen=True)
class OnsetAnalysis:
    """The candidate laws of <F>(gamma) over every packing, ranked, with the onset decided.

    Attributes
    ----------
    fits : tuple of LawFit
        Every law, best (smallest AICc) first.
    transition_delta : float
        Best smooth AICc minus best transition AICc [-]; > 0 favours a transition.
    preference : str
        ``"transition"``, ``"smooth"`` (each when ``|transition_delta| > DECISIVE_DELTA``) or
        ``"inconclusive"``.
    law : str
        The transition law whose onset is reported (the best of ``TRANSITION`` by AICc).
    gamma_c, beta : Interval
        Profile-likelihood intervals of that law's gamma_c [-] and beta [-].
    verdict : str
        ``"transition"`` (preferred decisively *and* gamma_c bounded on both sides inside the
        data), ``"onset below the data"`` (a transition law preferred, but the gamma_c set
        reaches the lowest gamma simulated: only the one-sided bound ``gamma_c.bound``),
        ``"no transition"`` (a smooth law preferred decisively) or ``"inconclusive"``.
    boot_gamma_c, boot_beta : (float, float)
        95 % percentile intervals of a cluster bootstrap over seeds (NaN when skipped: fewer
        than ``MIN_BOOT_BLOCKS`` seeds, or ``n_boot`` = 0).
    boot_edge_fraction : float
        Fraction of bootstrap fits whose gamma_c lies at or below the lowest gamma [-].
    n, n_blocks : int
        Packings and seeds fitted [-].
    gamma_range : (float, float)
        Lowest and highest gamma fitted [-].
    criterion : str
        The rule in words.
    """

    fits: tuple[LawFit, ...]
    transition_delta: float
    preference: str
    law: str
    gamma_c: Interval
    beta: Interval
    verdict: str
    boot_gamma_c: tuple[float, float]
    boot_beta: tuple[float, float]
    boot_edge_fraction: float
    n: int
    n_blocks: int
    gamma_range: tuple[float, float]
    criterion: str

    def fit(self, law: str) -> LawFit:
        """Return the fit of ``law``."""
        return next(f for f in self.fits if f.law == law)

    def delta(self, law: str) -> float:
        """AICc of ``law`` minus the best AICc [-]."""
        return self.fit(law).aicc - self.fits[0].aicc


def tied_onset(
    runs: BlockedRuns, a: OnsetAnalysis, within: float = TIED_DELTA
) -> tuple[tuple[str, ...], Interval]:
    """Return the transition laws tied with the best one and the union of their gamma_c sets.

    The onset is a parameter of the law it is read from; where another transition law fits
    within ``within`` AICc of the best (:data:`TIED_DELTA`), choosing between them is not
    supported by the data, so the gamma_c statement is the union of their 95 % profile sets
    (open on a side where any of them is).

    Parameters
    ----------
    runs : BlockedRuns
        The packings ``a`` was fitted to.
    a : OnsetAnalysis
        Their analysis (:func:`onset_analysis`).
    within : float
        ΔAICc to the best transition law within which a law counts as tied [-].

    Returns
    -------
    (laws, Interval)
        The tied laws (the best first) and the union of their gamma_c sets; its estimate is
        the best law's.
    """
    best = a.fit(a.law).aicc
    laws = [a.law] + [
        f.law for f in a.fits if f.law in TRANSITION and f.law != a.law and f.aicc - best <= within
    ]
    sets = [a.gamma_c] + [profile(runs, law, "gamma_c", fit=a.fit(law)) for law in laws[1:]]
    lo = min(sets, key=lambda s: s.lo)
    hi = max(sets, key=lambda s: s.hi)
    open_lo, open_hi = any(s.open_lo for s in sets), any(s.open_hi for s in sets)
    # one open end: the one-sided bound is the widest of the open sets' bounds and the closed
    # sets' far ends (a closed set's 95 % end lies beyond its own one-sided bound: conservative)
    if open_lo and not open_hi:
        bound = max(s.bound if s.open_lo else s.hi for s in sets)
    elif open_hi and not open_lo:
        bound = min(s.bound if s.open_hi else s.lo for s in sets)
    else:
        bound = np.nan
    union = replace(
        a.gamma_c,
        lo=lo.lo,
        hi=hi.hi,
        open_lo=open_lo,
        open_hi=open_hi,
        bound=float(bound),
        estimate=a.gamma_c.estimate if not (open_lo or open_hi) else np.nan,
    )
    return tuple(laws), union


CRITERION = (
    "ln <F> of every packing fitted with a free effect per seed, residual variance "
    "estimated; laws ranked by AICc, a transition preferred when the best transition law "
    f"beats the best smooth one by > {DECISIVE_DELTA:g}; gamma_c and beta by profile "
    "likelihood (95 %, F(1, n - k)); decided only when the gamma_c set closes inside the data"
)


def onset_analysis(
    runs: BlockedRuns, *, n_boot: int = 200, seed: int = 0, points: int = 25
) -> OnsetAnalysis:
    """Rank the laws of <F>(gamma), decide the transition and bound gamma_c and beta.

    Parameters
    ----------
    runs : BlockedRuns
        Packings from :func:`analysis.blocks.blocked_runs`, restricted to the range to be judged.
    n_boot : int
        Cluster-bootstrap resamples over seeds (0 skips them; else >= 40, so that a resample
        lies beyond each 2.5 % tail).
    seed : int
        Seed of the bootstrap's :func:`numpy.random.default_rng`.
    points : int
        Values per profile (see :func:`analysis.laws.profile`).

    Returns
    -------
    OnsetAnalysis

    Examples
    --------
    >>> from analysis.blocks import blocked_runs
    >>> rng = np.random.default_rng(1)
    >>> g = np.repeat(np.arange(0.44, 0.785, 0.02), 6)
    >>> s = np.tile(np.arange(6), g.size // 6)
    >>> F = (0.02 + np.clip(g - 0.56, 0, None) ** 1.5) * np.exp(
    ...     0.1 * rng.standard_normal(6)[s] + 0.05 * rng.standard_normal(g.size))
    >>> a = onset_analysis(blocked_runs(g, F, s), n_boot=0)
    >>> a.verdict, a.gamma_c.lo < 0.56 < a.gamma_c.hi
    ('transition', True)
    """
    require(n_boot == 0 or n_boot >= 40, f"n_boot = {n_boot}: 0 (none) or >= 40 resamples")
    ranked = rank_laws(runs)
    fits, delta, preference = ranked.fits, ranked.transition_delta, ranked.preference
    best_t = ranked.fit(ranked.transition)
    gc = profile(runs, best_t.law, "gamma_c", points=points, fit=best_t)
    beta = profile(runs, best_t.law, "beta", points=points, fit=best_t)
    if preference == "smooth":
        verdict = "no transition"
    elif preference == "transition" and not (gc.open_lo or gc.open_hi):
        verdict = "transition"
    elif preference == "transition" and gc.open_lo and not gc.open_hi:
        verdict = "onset below the data"
    else:
        verdict = "inconclusive"
    boot = _bootstrap(runs, best_t.law, n_boot, seed)
    nan2 = (np.nan, np.nan)
    if boot is None:
        bgc, bbeta, edge_frac = nan2, nan2, np.nan
    else:
        bgc = tuple(map(float, np.percentile(boot[:, 0], [2.5, 97.5])))
        bbeta = tuple(map(float, np.percentile(boot[:, 1], [2.5, 97.5])))
        # the fit's bound is reached through a sine map, so 'at' the edge is within 1e-3
        edge_frac = float(np.mean(boot[:, 0] <= runs.gamma.min() + EDGE_TOL))
    return OnsetAnalysis(
        fits,
        float(delta),
        preference,
        best_t.law,
        gc,
        beta,
        verdict,
        bgc,
        bbeta,
        edge_frac,
        runs.n,
        len(runs.blocks),
        (float(runs.gamma.min()), float(runs.gamma.max())),
        CRITERION,
    )


def _bootstrap(runs: BlockedRuns, law: str, n_boot: int, seed: int) -> np.ndarray | None:
    """gamma_c and beta of ``law`` refitted on seeds resampled with replacement."""
    nb = len(runs.blocks)
    if n_boot == 0 or nb < MIN_BOOT_BLOCKS:
        return None
    rng = np.random.default_rng(seed)
    members = [np.flatnonzero(runs.block == j) for j in range(nb)]
    out = []
    for _ in range(n_boot):
        pick = rng.integers(0, nb, nb)
        idx = np.concatenate([members[j] for j in pick])
        block = np.concatenate([np.full(members[j].size, i) for i, j in enumerate(pick)])
        sample = BlockedRuns(
            runs.gamma[idx], runs.log_force[idx], block, tuple(map(str, range(nb))), runs.runs[idx]
        )
        if np.unique(sample.gamma).size < 5:
            continue
        f = LawProblem(sample).fit(law)
        out.append((f.theta["gamma_c"], f.theta["beta"]))
    return np.array(out) if out else None
