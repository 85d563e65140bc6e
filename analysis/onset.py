"""Where <F>(gamma) starts to rise: the candidate laws fitted over every run, packings as blocks.

A packing-fraction sweep is a block design: the same preparation seeds (packings) are used at
every gamma, and a second sweep at another plate friction reuses them.  The seed effect is
large (about +-12 % in ln <F> in the paper cell) and shared, so fitting replica means with
their standard errors both wastes the design and misstates the noise.  This module works on
every run instead:

- :func:`blocked_runs` collapses the runs to *packings* -- one (gamma, seed) pair, whatever
  factor (``mu_b``) it ran at -- after estimating each factor's effect on ln <F> from the
  contrasts inside packings (the factor scales the force; that is checked, not assumed);
- :func:`fit_law` fits one candidate law ``ln <F> = ln m(gamma; theta) + b_seed + e`` with a
  free effect per seed (profiled out exactly) and the residual variance estimated, so
  overdispersion needs no correction factor;
- :func:`profile` gives the profile-likelihood interval of one parameter (``gamma_c`` or
  ``beta``), one-sided where the set reaches the edge of the data;
- :func:`onset_analysis` ranks the laws by AICc, decides "transition" against "smooth", and
  adds a cluster bootstrap over seeds as the cross-check.

The laws are written without their force scale (it is one of the seed effects):
``"line"`` m = rho + (gamma - gamma_min); ``"exponential"`` m = rho + exp(b (gamma - gamma_mid));
``"quartic"`` ln m = c1 x + c2 x^2 + c3 x^3 + c4 x^4, x = gamma - gamma_mid (a smooth curve
with as many parameters as the richest transition law); ``"offset_power_law"``
m = rho + (gamma - gamma_c)_+^beta; ``"power_law"`` (the paper's Fig. 16a)
m = rho (1 + lambda (gamma - gamma_c)) below gamma_c, rho + (gamma - gamma_c)^beta above,
lambda = kappa / (gamma_c - gamma_min) with 0 <= kappa < 1 so the linear branch stays positive
over the data; ``"exp_power_law"`` m = rho exp(s (gamma - gamma_c)) below gamma_c (ln <F>
linear there, slope s >= 0), rho + (gamma - gamma_c)^beta above.  The first three have no
transition (``SMOOTH``), the last three have one (``TRANSITION``).  Each side holds a law of
four parameters: ``exp_power_law`` alone among the candidates called a smooth exponential a
decisive transition in synthetic sweeps (its ln-linear branch is that flexible), and a smooth
curve of the same freedom is what a sceptic fits against a kink (a cubic in ln <F> tied the
kink law from gamma = 0.50 on); without it, "transition" meant only "better than a line or an
exponential".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats
from scipy.optimize import leastsq

from .errors import require

#: Laws without a transition, and with one at gamma_c; each side has a law of 4 parameters.
SMOOTH = ("line", "exponential", "quartic")
TRANSITION = ("offset_power_law", "power_law", "exp_power_law")
#: The paper's law (its Fig. 16a), shown beside the best transition law when it is not it.
PAPER_LAW = "power_law"
#: Nonlinear parameters of each law, in the order of ``LawFit.theta``.
PARAMS = {
    "line": ("log_rho",),
    "exponential": ("b", "log_rho"),
    "offset_power_law": ("gamma_c", "beta", "log_rho"),
    "power_law": ("gamma_c", "beta", "log_rho", "kappa"),
    "exp_power_law": ("gamma_c", "beta", "log_rho", "slope"),
    "quartic": ("c1", "c2", "c3", "c4"),
}
#: Exponent range searched [-]; an interval reaching it is open on that side.
BETA_RANGE = (0.2, 8.0)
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
_LOG_RHO = (-25.0, 8.0)
_KAPPA_MAX = 0.999
#: Steepest ln-slope of the exponential branch [per unit gamma]: e-fold every 0.005.
_SLOPE_MAX = 200.0
#: Bound on the quartic's coefficients (ln <F> per gamma^i; ~1e2-1e3 fit the DEM's) [-].
_POLY_MAX = 1e6


@dataclass(frozen=True)
class BlockedRuns:
    """Runs of a packing sweep collapsed to packings, each tagged with its seed (block).

    Attributes
    ----------
    gamma : (m,) ndarray
        Packing fraction of each packing [-].
    log_force : (m,) ndarray
        ln <F> of each packing, the mean over its runs after the factor effects [ln N].
    block : (m,) ndarray of int
        Index of each packing's seed into ``blocks``.
    blocks : tuple of str
        The seeds (block labels).
    runs : (m,) ndarray of int
        Runs behind each packing.
    factor_effect : dict of str to float
        ln <F> of each factor level relative to the first (reference) level [-].
    factor_se : dict of str to float
        Standard error of each ``factor_effect`` [-].
    run_sd : float
        Standard deviation of one run's ln <F> about its packing's value [-], from the
        contrasts inside packings (NaN when no packing has two runs).
    """

    gamma: np.ndarray
    log_force: np.ndarray
    block: np.ndarray
    blocks: tuple[str, ...]
    runs: np.ndarray
    factor_effect: dict[str, float] = field(default_factory=dict)
    factor_se: dict[str, float] = field(default_factory=dict)
    run_sd: float = float("nan")

    @property
    def n(self) -> int:
        """Number of packings [-]."""
        return int(self.gamma.size)

    def select(self, mask: ArrayLike) -> BlockedRuns:
        """Return the packings where ``mask`` is true (blocks relabelled, factors kept)."""
        m = np.asarray(mask, dtype=bool)
        used, block = np.unique(self.block[m], return_inverse=True)
        return BlockedRuns(
            self.gamma[m],
            self.log_force[m],
            block,
            tuple(self.blocks[i] for i in used),
            self.runs[m],
            self.factor_effect,
            self.factor_se,
            self.run_sd,
        )


def blocked_runs(
    gamma: ArrayLike, force: ArrayLike, block: ArrayLike, factor: ArrayLike | None = None
) -> BlockedRuns:
    """Collapse the runs of one or more packing sweeps to packings, with factor effects.

    Parameters
    ----------
    gamma : (n,) array_like
        Packing fraction of each run [-].
    force : (n,) array_like
        Mean drag force of each run [N], > 0.
    block : (n,) array_like
        Preparation seed (packing label) of each run; runs with equal gamma and block are
        the same packing.
    factor : (n,) array_like, optional
        Condition that scales the force without changing the packing (e.g. the plate
        friction mu_b); its first level in sorted order is the reference.

    Returns
    -------
    BlockedRuns

    Notes
    -----
    With runs y_r = ln F_r, packing u(r) and factor level l(r), the model is
    y_r = a_u(r) + c_l(r) + e_r.  The factor effects c are the least-squares solution of the
    within-packing contrasts (y and the factor dummies with each packing's mean removed), so
    they are identified only by packings that ran at two or more levels; each packing's value
    is then the mean of y_r - c_l(r) over its runs.  ``run_sd`` is the residual standard
    deviation of those contrasts, with the degrees of freedom they leave; with one level it is
    the scatter of repeated runs of a packing, and nan when no packing ran twice.

    Examples
    --------
    >>> g = [0.6, 0.6, 0.7, 0.7]
    >>> f = np.exp([0.0, -0.1, 1.0, 0.9])
    >>> b = blocked_runs(g, f, ["s1", "s1", "s1", "s1"], factor=[0.4, 0.3, 0.4, 0.3])
    >>> b.n, round(b.factor_effect["0.4"], 3), np.round(b.log_force, 3).tolist()  # at mu 0.3
    (2, 0.1, [-0.1, 0.9])
    """
    g = np.asarray(gamma, dtype=float)
    f = np.asarray(force, dtype=float)
    blk = np.asarray(block).astype(str)
    require(g.ndim == 1 and g.size == f.size == blk.size, "gamma, force and block: equal lengths")
    require(bool(np.all(np.isfinite(g))), "gamma must be finite")
    require(bool(np.all(np.isfinite(f) & (f > 0))), "force must be finite and > 0 [N]")
    y = np.log(f)
    pairs = [(round(float(gi), 9), str(bi)) for gi, bi in zip(g, blk, strict=True)]
    ukeys = sorted(set(pairs))  # packings in order of gamma, then seed
    index = {k: i for i, k in enumerate(ukeys)}
    unit = np.array([index[k] for k in pairs], dtype=int)
    effect, se, run_sd = {}, {}, float("nan")
    shift = np.zeros_like(y)
    if factor is not None:
        lev = np.asarray(factor).astype(str)
        require(lev.size == y.size, "factor must have one level per run")
        levels = sorted(set(lev.tolist()))
        if len(levels) > 1:
            X = np.column_stack([(lev == lv).astype(float) for lv in levels[1:]])
            Xw, yw = _demean(X, unit), _demean(y[:, None], unit)[:, 0]
            rank = np.linalg.matrix_rank(Xw)
            require(
                rank == X.shape[1],
                f"factor levels {levels} never share a packing: their effect on <F> cannot "
                "be told from the packings' own",
            )
            c, *_ = np.linalg.lstsq(Xw, yw, rcond=None)
            dof = y.size - len(ukeys) - rank
            resid = yw - Xw @ c
            if dof > 0:
                s2 = float(resid @ resid) / dof
                run_sd = float(np.sqrt(s2))
                cov = s2 * np.linalg.inv(Xw.T @ Xw)
                se = {lv: float(np.sqrt(cov[i, i])) for i, lv in enumerate(levels[1:])}
            effect = {lv: float(c[i]) for i, lv in enumerate(levels[1:])}
            shift = X @ c
    counts = np.bincount(unit)
    value = np.bincount(unit, weights=y - shift) / counts
    dof = y.size - len(ukeys)
    if not effect and dof > 0:
        # one level: the scatter of repeated runs of a packing, when any packing ran twice
        resid = y - value[unit]
        run_sd = float(np.sqrt(resid @ resid / dof))
    ug = np.array([k[0] for k in ukeys])
    ub = [k[1] for k in ukeys]
    blocks, bidx = np.unique(ub, return_inverse=True)
    return BlockedRuns(ug, value, bidx, tuple(blocks), counts, effect, se, run_sd)


def _demean(X: np.ndarray, group: np.ndarray) -> np.ndarray:
    counts = np.bincount(group)
    means = np.stack([np.bincount(group, weights=col) / counts for col in X.T], axis=1)
    return X - means[group]


# --- the laws ---------------------------------------------------------------------------


def law_log_force(law: str, theta: ArrayLike, gamma: ArrayLike, span: tuple[float, float]):
    """Return ln m(gamma; theta) of a law, up to its force scale (module docstring).

    Parameters
    ----------
    law : str
        One of ``PARAMS``.
    theta : array_like
        The law's nonlinear parameters, in the order of ``PARAMS[law]``.
    gamma : array_like
        Packing fractions [-].
    span : (float, float)
        (gamma_min, gamma_mid) of the data the law was fitted to [-]; the line and the
        exponential are written about them, and the paper's linear branch stays positive
        down to gamma_min.

    Returns
    -------
    ndarray
        ln m [-], of the shape of ``gamma``.
    """
    g = np.asarray(gamma, dtype=float)
    t = np.asarray(theta, dtype=float)
    gmin, gmid = span
    if law == "line":
        m = np.exp(t[0]) + (g - gmin)
    elif law == "exponential":
        m = np.exp(t[1]) + np.exp(np.clip(t[0] * (g - gmid), -700, 700))
    elif law == "offset_power_law":
        m = np.exp(t[2]) + np.clip(g - t[0], 0.0, None) ** t[1]
    elif law == "power_law":
        gc, beta, rho = t[0], t[1], np.exp(t[2])
        lam = t[3] / max(gc - gmin, 1e-9)
        m = np.where(g < gc, rho * (1 + lam * (g - gc)), rho + np.clip(g - gc, 0.0, None) ** beta)
    elif law == "exp_power_law":
        gc, beta, log_rho, slope = t
        below = log_rho + slope * np.minimum(g - gc, 0.0)
        above = np.log(np.exp(log_rho) + np.clip(g - gc, 0.0, None) ** beta)
        return np.where(g < gc, below, above)
    elif law == "quartic":
        x = g - gmid
        return t[0] * x + t[1] * x**2 + t[2] * x**3 + t[3] * x**4
    else:
        raise ValueError(f"law {law!r}: one of {', '.join(PARAMS)}")
    return np.log(np.maximum(m, 1e-300))


@dataclass(frozen=True)
class LawFit:
    """One law fitted over every packing with a free effect per seed.

    Attributes
    ----------
    law : str
        Name of the law (``PARAMS``).
    theta : dict of str to float
        Its nonlinear parameters: ``gamma_c`` [-], ``beta`` [-], ``b`` [per unit gamma],
        ``log_rho`` (ln of the offset over the scale) [-], ``kappa`` [-], ``slope`` (of ln <F>
        below gamma_c) [per unit gamma].
    rss : float
        Residual sum of squares of ln <F> [-].
    k : int
        Fitted parameters: the law's, one per seed (the force scale among them) and the
        residual variance [-].
    n : int
        Packings fitted [-].
    aicc : float
        n ln(rss/n) + 2k + 2k(k+1)/(n-k-1) [-] (Gaussian likelihood, variance estimated).
    sigma : float
        Residual standard deviation of one packing's ln <F>, rss / (n - k + 1) [-].
    span : (float, float)
        (gamma_min, gamma_mid) of the fitted data [-].
    block_effect : (B,) ndarray
        ln-scale effect of each seed, including the force scale [ln N].
    """

    law: str
    theta: dict[str, float]
    rss: float
    k: int
    n: int
    aicc: float
    sigma: float
    span: tuple[float, float]
    block_effect: np.ndarray = field(repr=False)

    def predict(self, gamma: ArrayLike) -> np.ndarray:
        """Return the law's <F> [N] at ``gamma`` [-] for the typical seed (mean effect)."""
        t = [self.theta[p] for p in PARAMS[self.law]]
        return np.exp(law_log_force(self.law, t, gamma, self.span) + self.block_effect.mean())


class _Problem:
    """The least-squares problem of one data set: the seed effects projected out exactly."""

    def __init__(self, runs: BlockedRuns):
        self.g, self.y = runs.gamma, runs.log_force
        D = np.zeros((runs.n, len(runs.blocks)))
        D[np.arange(runs.n), runs.block] = 1.0
        self.q, _ = np.linalg.qr(D)
        self.p0 = len(runs.blocks)
        self.span = (float(self.g.min()), float(0.5 * (self.g.min() + self.g.max())))
        self.distinct = np.unique(self.g)
        self.block = runs.block

    def resid(self, law, theta):
        r = self.y - law_log_force(law, theta, self.g, self.span)
        return r - self.q @ (self.q.T @ r)

    def solve(self, law, starts, fixed=None):
        """Best least-squares fit from several starts; ``fixed`` = {index: value}.

        Levenberg-Marquardt (MINPACK's lmdif through :func:`scipy.optimize.leastsq`,
        whose finite differences run inside MINPACK)
        on unbounded coordinates: each bounded parameter is lo + (hi - lo)(1 + sin z)/2, the
        transformation MINUIT uses, so the bounds hold without a bounded solver's cost.
        """
        fixed = fixed or {}
        lo, hi = self.bounds(law)
        free = np.array([i for i in range(len(lo)) if i not in fixed], dtype=int)
        flo, fspan = lo[free], hi[free] - lo[free]
        base = np.zeros(len(lo))
        for i, v in fixed.items():
            base[i] = v

        def full(z):
            t = base.copy()
            t[free] = flo + fspan * 0.5 * (1.0 + np.sin(z))
            return t

        best_t, best_rss = None, np.inf
        for s in starts:
            u = np.clip((np.asarray(s, dtype=float)[free] - flo) / fspan, 1e-6, 1 - 1e-6)
            z = leastsq(lambda z: self.resid(law, full(z)), np.arcsin(2 * u - 1), full_output=True)[
                0
            ]
            t = full(np.atleast_1d(z))
            rss = float(np.sum(self.resid(law, t) ** 2))
            if rss < best_rss:
                best_t, best_rss = t, rss
        return best_t, best_rss

    def bounds(self, law):
        g0, g1 = float(self.g.min()), float(self.distinct[-3])
        lo, hi = {
            "line": ([-12.0], [_LOG_RHO[1]]),
            "exponential": ([-200.0, _LOG_RHO[0]], [200.0, _LOG_RHO[1]]),
            "offset_power_law": ([g0 - 0.5, *BETA_RANGE[:1], _LOG_RHO[0]], [g1, BETA_RANGE[1], 8]),
            "power_law": (
                [g0, BETA_RANGE[0], _LOG_RHO[0], 0.0],
                [g1, BETA_RANGE[1], 8, _KAPPA_MAX],
            ),
            "exp_power_law": (
                [g0, BETA_RANGE[0], _LOG_RHO[0], 0.0],
                [g1, BETA_RANGE[1], 8, _SLOPE_MAX],
            ),
            "quartic": ([-_POLY_MAX] * 4, [_POLY_MAX] * 4),
        }[law]
        return np.array(lo, dtype=float), np.array(hi, dtype=float)

    def starts(self, law):
        g0, g1 = float(self.g.min()), float(self.distinct[-3])
        if law == "line":
            return [[np.log(x)] for x in (1e-3, 0.05, 1.0)]
        if law == "exponential":
            return [[b, r] for b in (3.0, 10.0, 25.0) for r in (-8.0, -2.0, 1.0)]
        if law == "quartic":  # linear in its coefficients: one start finds the minimum
            return [[0.0, 0.0, 0.0, 0.0]]
        gcs = np.linspace(g0, g1, 4)
        base = [[gc, be, r] for gc in gcs for be in (1.0, 2.5) for r in (-6.0, -2.0)]
        if law == "offset_power_law":
            return base
        extra = (0.1, 0.6) if law == "power_law" else (2.0, 10.0)
        return [s + [k] for s in base for k in extra]

    def fit(self, law) -> LawFit:
        theta, rss = self.solve(law, self.starts(law))
        return self.wrap(law, theta, rss)

    def wrap(self, law, theta, rss) -> LawFit:
        n, k = self.g.size, len(PARAMS[law]) + self.p0 + 1
        aicc = n * np.log(max(rss, 1e-300) / n) + 2 * k + 2 * k * (k + 1) / max(n - k - 1, 1)
        resid = self.y - law_log_force(law, theta, self.g, self.span)
        per_block = np.bincount(self.block, weights=resid) / np.bincount(self.block)
        return LawFit(
            law,
            dict(zip(PARAMS[law], map(float, theta), strict=True)),
            float(rss),
            k,
            n,
            float(aicc),
            float(np.sqrt(rss / max(n - k + 1, 1))),
            self.span,
            per_block,
        )


def fit_law(runs: BlockedRuns, law: str, *, fixed: dict[str, float] | None = None) -> LawFit:
    """Fit one law to every packing with a free effect per seed (module docstring).

    Parameters
    ----------
    runs : BlockedRuns
        Packings from :func:`blocked_runs`; at least 5 distinct gamma and k + 2 packings.
    law : str
        One of ``PARAMS``.
    fixed : dict of str to float, optional
        Parameters held at given values (e.g. ``{"gamma_c": 0.645}``); the rest refitted.
        ``k`` still counts them, so the AICc of a constrained fit is not comparable.

    Returns
    -------
    LawFit

    Examples
    --------
    >>> g = np.repeat(np.linspace(0.45, 0.78, 12), 3)
    >>> seed = np.tile(["a", "b", "c"], 12)
    >>> F = (0.01 + np.clip(g - 0.55, 0, None) ** 1.5) * np.tile([1.0, 0.9, 1.1], 12)
    >>> fit = fit_law(blocked_runs(g, F, seed), "offset_power_law")
    >>> round(fit.theta["gamma_c"], 3), round(fit.theta["beta"], 2)
    (0.55, 1.5)
    """
    require(law in PARAMS, f"law {law!r}: one of {', '.join(PARAMS)}")
    _check(runs, law)
    prob = _Problem(runs)
    if not fixed:
        return prob.fit(law)
    names = PARAMS[law]
    for name in fixed:
        require(name in names, f"fixed parameter {name!r}: {law} has {', '.join(names)}")
    at = {names.index(k): float(v) for k, v in fixed.items()}
    starts = [_reseat_all(s, at) for s in prob.starts(law)]
    theta, rss = prob.solve(law, starts, at)
    return prob.wrap(law, theta, rss)


def _reseat_all(start, at):
    s = np.array(start, dtype=float)
    for i, v in at.items():
        s[i] = v
    return s


def _check(runs: BlockedRuns, law: str) -> None:
    distinct = np.unique(runs.gamma).size
    require(distinct >= 5, f"{distinct} distinct gamma; the laws need at least 5")
    k = len(PARAMS[law]) + len(runs.blocks) + 1
    require(runs.n >= k + 2, f"{runs.n} packings for {k} parameters of {law}: too few")


@dataclass(frozen=True)
class Interval:
    """A profile-likelihood interval of one parameter, open where it reaches an edge.

    Attributes
    ----------
    name : str
        Parameter (``"gamma_c"`` or ``"beta"``).
    estimate : float
        Best-fit value; NaN when the set is open on a side (then there is no point estimate,
        only a bound).
    lo, hi : float
        Ends of the 95 % set [-]; an open end is the edge value and flagged.
    open_lo, open_hi : bool
        The set reaches the lower / upper edge: the parameter is only bounded on the
        other side, at the one-sided 95 % level (``bound``).
    bound : float
        The one-sided 95 % bound when exactly one end is open, else NaN.
    edge : (float, float)
        The range searched: for gamma_c the data's lowest gamma and the third-highest
        distinct gamma; for beta ``BETA_RANGE``.
    grid : (g,) ndarray
        Parameter values profiled.
    deviance : (g,) ndarray
        (rss(value) - rss_min) / sigma^2 at each: the F-type profile statistic [-].
    """

    name: str
    estimate: float
    lo: float
    hi: float
    open_lo: bool
    open_hi: bool
    bound: float
    edge: tuple[float, float]
    grid: np.ndarray = field(repr=False)
    deviance: np.ndarray = field(repr=False)

    @property
    def half_width(self) -> float:
        """Half the interval's width [-] (inf when an end is open)."""
        return np.inf if (self.open_lo or self.open_hi) else 0.5 * (self.hi - self.lo)

    def text(self, digits: int = 3) -> str:
        """Return the interval in words: ``0.552 [0.541, 0.566]``, or a one-sided bound."""
        fmt = f"{{:.{digits}f}}"
        if self.open_lo and self.open_hi:
            return f"not bounded within [{fmt.format(self.edge[0])}, {fmt.format(self.edge[1])}]"
        if self.open_lo:
            return f"<= {fmt.format(self.bound)} (95 %, one-sided; the set reaches the edge)"
        if self.open_hi:
            return f">= {fmt.format(self.bound)} (95 %, one-sided; the set reaches the edge)"
        return f"{fmt.format(self.estimate)} [{fmt.format(self.lo)}, {fmt.format(self.hi)}]"


def profile(
    runs: BlockedRuns, law: str, name: str, *, points: int = 25, fit: LawFit | None = None
) -> Interval:
    """Profile-likelihood 95 % interval of ``gamma_c`` or ``beta`` of a transition law.

    Parameters
    ----------
    runs : BlockedRuns
        Packings from :func:`blocked_runs`.
    law : str
        One of ``TRANSITION``.
    name : str
        ``"gamma_c"`` or ``"beta"``.
    points : int
        Values profiled across the range (>= 9); the ends are then refined by bisection.
    fit : LawFit, optional
        The law's global fit, if already computed.

    Returns
    -------
    Interval

    Notes
    -----
    With the residual variance estimated, the profile statistic
    D(v) = (rss(v) - rss_min) / s^2, s^2 = rss_min / (n - k), is referred to F(1, n - k):
    the 95 % set is D <= F_0.95(1, n - k).  Where the set reaches an edge of the search
    (for gamma_c the lowest gamma simulated: an onset there or below is not seen by the
    data), that side is open and the other end is reported as a one-sided 95 % bound, at
    D = F_0.90(1, n - k).  An estimate at an edge is not reported as a point.
    """
    require(law in TRANSITION, f"law {law!r}: profiles are of {', '.join(TRANSITION)}")
    require(name in ("gamma_c", "beta"), f"parameter {name!r}: 'gamma_c' or 'beta'")
    require(points >= 9, f"points = {points} must be >= 9")
    _check(runs, law)
    prob = _Problem(runs)
    best = fit or prob.fit(law)
    idx = PARAMS[law].index(name)
    lo_b, hi_b = prob.bounds(law)
    edge = (float(runs.gamma.min()), float(hi_b[0])) if name == "gamma_c" else BETA_RANGE
    if name == "gamma_c":
        grid = np.linspace(edge[0], edge[1], points)
    else:
        grid = np.geomspace(edge[0], edge[1], points)
    dof = max(runs.n - best.k + 1, 1)
    s2 = best.rss / dof
    theta0 = np.array([best.theta[p] for p in PARAMS[law]])
    if edge[0] < theta0[idx] < edge[1]:  # a set narrower than a grid step still holds a value
        grid = np.union1d(grid, [theta0[idx]])
    points = grid.size

    cache: dict[float, float] = {}
    warm = [theta0]

    def rss_at(v: float) -> float:
        if v not in cache:
            # the neighbour's optimum, the global one, and two spread starts: a profile is
            # smooth in v, so more starts only repeat the neighbour's answer
            starts = [warm[-1], theta0, *prob.starts(law)[:: max(len(prob.starts(law)) // 2, 1)]]
            theta, rss = prob.solve(law, [_reseat(s, idx, v) for s in starts], {idx: v})
            warm.append(theta)
            cache[v] = rss
        return cache[v]

    dev = np.array([(rss_at(float(v)) - best.rss) / s2 for v in grid])
    rss_min = min(best.rss, min(cache.values()))
    if rss_min < best.rss - 1e-12:  # the profile found a better optimum than the fit
        dev = (np.array([cache[float(v)] for v in grid]) - rss_min) / s2
    q2 = float(stats.f.ppf(0.95, 1, dof))
    q1 = float(stats.f.ppf(0.90, 1, dof))
    inside = dev <= q2
    # the global optimum beyond an edge (gamma_c below the lowest gamma: the law is then a
    # smooth curve over the data) puts the set beyond that edge even if no grid value is in it
    beyond_lo, beyond_hi = theta0[idx] < edge[0], theta0[idx] > edge[1]
    open_lo, open_hi = bool(inside[0] or beyond_lo), bool(inside[-1] or beyond_hi)
    est = np.nan  # a set open on one side has a bound, not a point
    if not open_lo and not open_hi:
        inner = edge[0] < theta0[idx] < edge[1] and rss_min >= best.rss - 1e-12
        est = float(theta0[idx]) if inner else float(grid[np.argmin(dev)])

    def crossing(level: float, side: str) -> float:
        ok = dev <= level
        if not ok.any():
            return np.nan
        i = int(np.argmax(ok)) if side == "lo" else int(points - 1 - np.argmax(ok[::-1]))
        j = i - 1 if side == "lo" else i + 1
        if j < 0 or j >= points:
            return float(grid[i])
        a, b = float(grid[j]), float(grid[i])  # a outside, b inside
        for _ in range(8):  # 1/256 of a grid step
            mid = 0.5 * (a + b)
            if (rss_at(mid) - rss_min) / s2 <= level:
                b = mid
            else:
                a = mid
        return 0.5 * (a + b)

    lo = float(edge[0]) if open_lo else crossing(q2, "lo")
    hi = float(edge[1]) if open_hi else crossing(q2, "hi")
    bound = np.nan
    if open_lo and not open_hi:
        bound = crossing(q1, "hi")
        if not np.isfinite(hi):  # no value inside the data is in the set: below its edge
            hi = bound = float(edge[0])
    elif open_hi and not open_lo:
        bound = crossing(q1, "lo")
        if not np.isfinite(lo):
            lo = bound = float(edge[1])
    return Interval(name, est, lo, hi, open_lo, open_hi, float(bound), edge, grid, dev)


def _reseat(start, idx, value):
    s = np.array(start, dtype=float)
    s[idx] = value
    return s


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
        Packings from :func:`blocked_runs`.

    Returns
    -------
    Ranking
    """
    for law in (*SMOOTH, *TRANSITION):
        _check(runs, law)
    prob = _Problem(runs)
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
        Packings from :func:`blocked_runs` (the full range).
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
        Packings from :func:`blocked_runs`, restricted to the range to be judged.
    n_boot : int
        Cluster-bootstrap resamples over seeds (0 skips them; else >= 40, so that a resample
        lies beyond each 2.5 % tail).
    seed : int
        Seed of the bootstrap's :func:`numpy.random.default_rng`.
    points : int
        Values per profile (see :func:`profile`).

    Returns
    -------
    OnsetAnalysis

    Examples
    --------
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
        f = _Problem(sample).fit(law)
        out.append((f.theta["gamma_c"], f.theta["beta"]))
    return np.array(out) if out else None
