"""The candidate laws of <F>(gamma), their fit with a free effect per seed, and its profiles.

Each law is fitted over every packing (:class:`analysis.blocks.BlockedRuns`) by
:func:`fit_law` as ``ln <F> = ln m(gamma; theta) + b_seed + e``, with a free effect per seed
(profiled out exactly, :class:`LawProblem`) and the residual variance estimated, so
overdispersion needs no correction factor; :func:`profile` gives the profile-likelihood
interval of one parameter (``gamma_c`` or ``beta``), one-sided where the set reaches the edge
of the data.  Which law wins, and what that says about an onset, is :mod:`analysis.onset`'s.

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

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats
from scipy.optimize import leastsq

from .blocks import BlockedRuns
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
_LOG_RHO = (-25.0, 8.0)
_KAPPA_MAX = 0.999
#: Steepest ln-slope of the exponential branch [per unit gamma]: e-fold every 0.005.
_SLOPE_MAX = 200.0
#: Bound on the quartic's coefficients (ln <F> per gamma^i; ~1e2-1e3 fit the DEM's) [-].
_POLY_MAX = 1e6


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


class LawProblem:
    """The least-squares problem of one set of packings: the seed effects projected out exactly.

    The residual of ln <F> about a law is projected onto the complement of the seeds'
    indicator columns (an orthonormal basis ``q`` of them, by QR), which is the least-squares
    fit of a free effect per seed done exactly; only the law's nonlinear parameters are then
    searched.  :func:`fit_law` and :func:`profile` fit through it after
    :func:`require_fittable`, and so does the seed bootstrap of
    :func:`analysis.onset.onset_analysis`, which refits resamples without that check (a
    resample it cannot fit is skipped, not refused).

    Parameters
    ----------
    runs : BlockedRuns
        Packings from :func:`analysis.blocks.blocked_runs`.

    Attributes
    ----------
    g, y : (m,) ndarray
        gamma [-] and ln <F> [ln N] of each packing.
    q : (m, B) ndarray
        Orthonormal basis of the seed indicators [-].
    p0 : int
        Number of seeds B, each one free effect [-].
    span : (float, float)
        (gamma_min, gamma_mid) of the packings [-], the ``span`` of :func:`law_log_force`.
    distinct : ndarray
        The distinct gamma, ascending [-].
    block : (m,) ndarray of int
        Seed index of each packing.
    """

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
        """Return the residuals of ln <F> about ``law`` at ``theta``, seed effects removed [-]."""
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
        """Return the lower and upper bounds of ``law``'s parameters, in ``PARAMS`` order.

        gamma_c is searched from the lowest gamma to the third-highest distinct gamma (two
        values above the onset at least), beta over ``BETA_RANGE``.
        """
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
        """Return the starting points of ``law``'s search (a grid over its parameters)."""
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
        """Return the best fit of ``law`` from every start of :meth:`starts`."""
        theta, rss = self.solve(law, self.starts(law))
        return self.wrap(law, theta, rss)

    def wrap(self, law, theta, rss) -> LawFit:
        """Return the :class:`LawFit` of ``law`` at ``theta`` with residual sum ``rss``."""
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
        Packings from :func:`analysis.blocks.blocked_runs`; at least 5 distinct gamma and
        k + 2 packings.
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
    >>> from analysis.blocks import blocked_runs
    >>> g = np.repeat(np.linspace(0.45, 0.78, 12), 3)
    >>> seed = np.tile(["a", "b", "c"], 12)
    >>> F = (0.01 + np.clip(g - 0.55, 0, None) ** 1.5) * np.tile([1.0, 0.9, 1.1], 12)
    >>> fit = fit_law(blocked_runs(g, F, seed), "offset_power_law")
    >>> round(fit.theta["gamma_c"], 3), round(fit.theta["beta"], 2)
    (0.55, 1.5)
    """
    require(law in PARAMS, f"law {law!r}: one of {', '.join(PARAMS)}")
    require_fittable(runs, law)
    prob = LawProblem(runs)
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


def require_fittable(runs: BlockedRuns, law: str) -> None:
    """Raise :class:`~analysis.errors.InputError` unless ``runs`` can be fitted with ``law``.

    A fit needs at least 5 distinct gamma and k + 2 packings, k the law's parameters, one per
    seed and the residual variance.
    """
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
        Packings from :func:`analysis.blocks.blocked_runs`.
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
    require_fittable(runs, law)
    prob = LawProblem(runs)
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
    # the interval's resolution (1/256 of an end step, the bisection's): an optimum closer to
    # an edge than that sits on it -- the fit's gamma_c is bounded by the lowest gamma, so an
    # onset below the data pins it a rounding step inside, never a point to report
    tol_lo, tol_hi = (grid[1] - grid[0]) / 256, (grid[-1] - grid[-2]) / 256
    at_lo, at_hi = theta0[idx] < edge[0] + tol_lo, theta0[idx] > edge[1] - tol_hi
    if at_lo:  # profile an optimum on the edge there: the law can be singular at the edge
        grid[0] = max(grid[0], theta0[idx])
    elif at_hi:
        grid[-1] = min(grid[-1], theta0[idx])
    else:  # a set narrower than a grid step still holds a value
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
    # the global optimum on or beyond an edge (gamma_c at or below the lowest gamma: the law
    # is then a smooth curve over the data) opens the set there even if no grid value is in it
    open_lo, open_hi = bool(inside[0] or at_lo), bool(inside[-1] or at_hi)
    est = np.nan  # a set open on one side has a bound, not a point
    if not open_lo and not open_hi:
        inner = rss_min >= best.rss - 1e-12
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
