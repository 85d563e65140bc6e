"""The power of a packing sweep's design, from a pilot: synthetic sweeps analysed as a real one.

Before a sweep spends its core-hours, the question is what it can decide.  A pilot sweep
(or an earlier one) gives the law of <F>(gamma) and the scatter that matters in a block
design: the spread of one packing's ln <F> about the law once its seed's effect is removed,
split into the part that belongs to the packing (its preparation) and the part that is run
noise (measured by runs that share a packing, e.g. at two plate frictions).  A candidate design
(gamma grid, seeds, run length) is then simulated many times from that law and scatter, each
synthetic sweep is analysed by :func:`analysis.onset.onset_analysis` exactly as the real one
will be, and the widths of the resulting intervals and the verdicts are counted.

Run noise is taken to fall as 1 / run length (the runs are many correlation lengths long);
the packing's own part is taken not to fall at all, which is conservative for longer runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .errors import require
from .onset import PARAMS, BlockedRuns, LawFit, law_log_force, onset_analysis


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
        The pilot's packings (:func:`analysis.onset.blocked_runs`).
    fit : LawFit
        A law fitted to them (:func:`analysis.onset.fit_law`).
    length_cm : float
        Drive analysed per pilot run [cm], > 0.

    Returns
    -------
    Scatter
        ``run_sd`` is the pilot's within-packing run scatter (zero when no packing ran twice:
        then all the scatter is counted as the packing's, the conservative choice).

    Examples
    --------
    >>> from analysis.onset import blocked_runs, fit_law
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


def synthetic_runs(
    fit: LawFit,
    scatter: Scatter,
    gamma: ArrayLike,
    seeds: int,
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
    seeds : int
        Seeds (packings per gamma, shared across gamma) [-], >= 2.
    length_cm : float
        Drive analysed per run [cm].
    rng : numpy.random.Generator
        Source of the draws.
    existing : BlockedRuns, optional
        Packings already made (a top-up's earlier sweeps): each is drawn again at its own
        gamma, seed and number of runs, and the ``seeds`` new seeds are added to them.  The
        earlier runs' length is taken as ``scatter.length_cm``.

    Returns
    -------
    BlockedRuns
        One packing per (gamma, seed), one run each, after the existing packings if given.
    """
    require(seeds >= 1 if existing is not None else seeds >= 2, f"seeds = {seeds} too few")
    g = np.asarray(gamma, dtype=float)
    gg = np.repeat(g, seeds)
    block = np.tile(np.arange(seeds), g.size)
    sd = np.full(gg.size, scatter.total_sd(length_cm))
    runs = np.ones(gg.size, dtype=int)
    labels = [f"new{i}" for i in range(seeds)]
    if existing is not None:
        old = [scatter.total_sd(scatter.length_cm, int(r)) for r in existing.runs]
        gg = np.concatenate([existing.gamma, gg])
        block = np.concatenate([existing.block, block + len(existing.blocks)])
        sd = np.concatenate([old, sd])
        runs = np.concatenate([existing.runs, runs])
        labels = [*existing.blocks, *labels]
    theta = [fit.theta[p] for p in PARAMS[fit.law]]
    mean = law_log_force(fit.law, theta, gg, fit.span) + float(fit.block_effect.mean())
    noise = sd * rng.standard_normal(gg.size)
    y = mean + scatter.seed_sd * rng.standard_normal(len(labels))[block] + noise
    return BlockedRuns(gg, y, block, tuple(labels), runs)


@dataclass(frozen=True)
class DesignPower:
    """What a design is expected to decide, from ``n_sim`` synthetic sweeps.

    Attributes
    ----------
    n_sim : int
        Synthetic sweeps analysed [-].
    gamma_c_half_width : float
        Median half-width of the 95 % gamma_c interval over the sweeps where it closed [-]
        (NaN when it never did).
    gamma_c_closed : float
        Fraction of sweeps whose gamma_c interval closed inside the data [-].
    beta_half_width : float
        Median half-width of the 95 % beta interval where it closed [-].
    transition : float
        Fraction of sweeps whose verdict is ``"transition"`` [-].
    no_transition : float
        Fraction whose verdict is ``"no transition"`` [-].
    covered : float
        Fraction of closed gamma_c intervals containing the truth (NaN when the law drawn
        from has no gamma_c) [-].
    """

    n_sim: int
    gamma_c_half_width: float
    gamma_c_closed: float
    beta_half_width: float
    transition: float
    no_transition: float
    covered: float


def design_power(
    fit: LawFit,
    scatter: Scatter,
    gamma: ArrayLike,
    seeds: int,
    length_cm: float,
    *,
    n_sim: int = 100,
    seed: int = 0,
    existing: BlockedRuns | None = None,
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

    Returns
    -------
    DesignPower
    """
    require(n_sim >= 10, f"n_sim = {n_sim} must be >= 10")
    rng = np.random.default_rng(seed)
    truth = fit.theta.get("gamma_c", np.nan)
    hw, bhw, verdicts, cover = [], [], [], []
    for _ in range(n_sim):
        runs = synthetic_runs(fit, scatter, gamma, seeds, length_cm, rng, existing)
        a = onset_analysis(runs, n_boot=0)
        verdicts.append(a.verdict)
        if np.isfinite(a.gamma_c.half_width):
            hw.append(a.gamma_c.half_width)
            if np.isfinite(truth):
                cover.append(a.gamma_c.lo <= truth <= a.gamma_c.hi)
        if np.isfinite(a.beta.half_width):
            bhw.append(a.beta.half_width)
    v = np.array(verdicts)
    return DesignPower(
        n_sim,
        float(np.median(hw)) if hw else np.nan,
        len(hw) / n_sim,
        float(np.median(bhw)) if bhw else np.nan,
        float(np.mean(v == "transition")),
        float(np.mean(v == "no transition")),
        float(np.mean(cover)) if cover else np.nan,
    )
