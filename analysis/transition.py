"""Is there a transition in <F>(gamma)?  The paper's law held against its alternatives.

Geng & Behringer (Sec. III.B.1, Fig. 16a) read a critical packing fraction gamma_c off the mean
drag force: "close to zero", rising linearly, below gamma_c and growing as F_c + d (gamma -
gamma_c)^beta above it (gamma_c = 0.645, beta = 1.53).  A curve through a handful of points
does not show that the data prefer that law.  :func:`compare_transition` fits it together with
the alternatives the data might prefer and ranks them by an information criterion; each
candidate is a law of the mean drag force against the packing fraction gamma with k fitted
parameters, fitted by weighted least squares (the linear parameters in closed form on a grid of
the nonlinear ones, then refined), and its fit is a :class:`ModelFit`:

- ``"line"`` (k = 2): F = c0 + c1 gamma -- no transition;
- ``"exponential"`` (k = 3): F = c + A exp(b (gamma - gamma_mid)) -- smooth monotone growth, no
  transition (the line is its b -> 0 limit);
- ``"jump"`` (k = 5): a line below gamma_c, another line above it, a step between;
- ``"power_law"`` (k = 5): the paper's law, linear below, F_c + d (gamma - gamma_c)^beta above
  (:func:`analysis.critical.gamma_c_fit`);
- ``"offset_power_law"`` (k = 4): F0 below, F0 + d (gamma - gamma_c)^beta above.

The paper's other words about the transition, that the force below gamma_c is "close to zero,
with a small amount of activity", are tested as a number by :func:`below_floor`: the mean force
below gamma_c against a noise floor the caller names, with the verdict and its criterion in a
:class:`FloorTest`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

from ._validate import positive, samples
from .critical import BETA_RANGE, GammaCFit, gamma_c_fit, gamma_c_grid
from .errors import require

#: Grid of b * (gamma range) searched by the exponential fit [-].
EXP_RATE_GRID = np.concatenate([-np.geomspace(40.0, 0.05, 60), np.geomspace(0.05, 40.0, 60)])

#: Models without a transition (the null hypotheses).
NO_TRANSITION = ("line", "exponential")
#: Models with a transition at gamma_c.
TRANSITION = ("jump", "power_law", "offset_power_law")
#: AICc gap to the runner-up above which a preference is called decisive [-].
DECISIVE_DELTA = 4.0

#: Standard errors of the mean the upper or lower bound of :func:`below_floor` lies off [-].
FLOOR_Z = 2.0


@dataclass(frozen=True)
class ModelFit:
    """One candidate model of <F>(gamma), fitted by weighted least squares.

    Attributes
    ----------
    name : str
        Model name (module docstring table).
    params : dict of str to float
        Best-fit parameters: forces and amplitudes [N], ``gamma_c`` [-], ``beta`` [-], the
        exponential's ``b`` [-] (per unit packing fraction), slopes dF/dgamma [N].
    k : int
        Number of fitted parameters [-] (``gamma_c`` counts as one).
    chi2 : float
        Weighted residual sum of squares, sum ((F_model - F) / sigma)^2 [-].
    aicc : float
        Small-sample Akaike criterion chi2 + 2k + 2k(k+1)/(n-k-1) [-].
    bic : float
        Bayesian criterion chi2 + k ln n [-].
    delta_aicc : float
        ``aicc`` minus the smallest ``aicc`` of the comparison [-].
    weight : float
        Akaike weight exp(-delta_aicc/2) / sum over models [-].
    """

    name: str
    params: dict
    k: int
    chi2: float
    aicc: float
    bic: float
    delta_aicc: float
    weight: float

    def predict(self, gamma: ArrayLike) -> np.ndarray:
        """Return the model's <F> [N] at packing fractions ``gamma`` [-]."""
        return _MODELS[self.name](self.params, np.asarray(gamma, dtype=float))


@dataclass(frozen=True)
class TransitionComparison:
    """Candidate models of <F>(gamma) ranked by AICc, with the verdicts they support.

    Attributes
    ----------
    models : tuple of ModelFit
        Every candidate, best (smallest AICc) first.
    preferred : str
        Name of the model with the smallest AICc.
    runner_up : str
        Name of the second best.
    delta : float
        AICc of the runner-up minus that of the preferred model [-] (>= 0).
    decisive : bool
        ``delta > DECISIVE_DELTA`` (= 4).
    transition_delta : float
        Smallest AICc without a transition minus smallest AICc with one [-]; > 0 favours a
        transition.
    transition : str
        ``"transition"``, ``"no transition"`` (each when ``|transition_delta| > 4``) or
        ``"inconclusive"``.
    bic_preferred : str
        Name of the model with the smallest BIC (a cross-check).
    paper : GammaCFit
        The paper's law as fitted by :func:`analysis.critical.gamma_c_fit`, with the 95 %
        bootstrap intervals of ``gamma_c`` [-] and ``beta`` [-].
    offset_gamma_c_ci, offset_beta_ci : tuple of float
        95 % case-bootstrap intervals of gamma_c [-] and beta [-] of the offset power law,
        same resamples as ``paper`` (NaN when ``n_boot`` = 0).
    n : int
        Number of (gamma, <F>) points [-].
    chi2_dof : float
        chi2 / (n - k) of the preferred model [-]; well above 1 means the given sigma
        understate the scatter and every delta above is overstated.
    criterion : str
        The rule in words, for a report table.
    """

    models: tuple[ModelFit, ...]
    preferred: str
    runner_up: str
    delta: float
    decisive: bool
    transition_delta: float
    transition: str
    bic_preferred: str
    paper: GammaCFit
    offset_gamma_c_ci: tuple[float, float]
    offset_beta_ci: tuple[float, float]
    n: int
    chi2_dof: float
    criterion: str

    def model(self, name: str) -> ModelFit:
        """Return the fit of model ``name``."""
        return next(m for m in self.models if m.name == name)


def compare_transition(
    gamma: ArrayLike, force: ArrayLike, sigma: ArrayLike, *, n_boot: int = 200, seed: int = 0
) -> TransitionComparison:
    """Fit no-transition, jump and power-law models to <F>(gamma) and rank them by AICc.

    Parameters
    ----------
    gamma : (n,) array_like
        Packing fractions [-]; repeated values (replicas passed one by one) are allowed.
        At least 7 points and 6 distinct values.
    force : (n,) array_like
        Mean drag force at each point [N] (a replica mean, or one replica's mean).
    sigma : float or (n,) array_like
        Standard error of each ``force`` [N], > 0.  It must contain the scatter between
        replicas (preparations), not only the noise within one run: for replica means, the
        standard error of the mean over replicas.
    n_boot : int
        Case-bootstrap resamples for the gamma_c and beta intervals (>= 0; 0 skips them).
    seed : int
        Seed of the bootstrap, as in :func:`analysis.critical.gamma_c_fit`.

    Returns
    -------
    TransitionComparison
        The fits best first, the preferred model, whether the preference and the
        transition are decisive, gamma_c and beta with their 95 % intervals.

    Notes
    -----
    The likelihood is Gaussian with the given sigma, so -2 ln L = chi2 + const and

        AICc = chi2 + 2k + 2k(k+1)/(n-k-1),        BIC = chi2 + k ln n.

    AICc is primary.  With the 13 or so packing fractions of a sweep the plain AIC is biased
    towards the five-parameter transition models, and AICc's correction removes that bias; it
    penalises them more than BIC does at n < ~20 (2k + 2k(k+1)/(n-k-1) = 18.6 for k = 5,
    n = 13, against k ln n = 12.8), so a transition claimed by AICc is not an artefact of too
    few points.  BIC is reported as a cross-check (``bic_preferred``); it assumes one of the
    candidates is exactly true, which none need be here.  On the straight lines of the
    tests (13 points, 16 seeds) BIC preferred a transition model in 5 seeds, AICc in 1, and
    never decisively.

    Decisive means the runner-up's AICc is more than 4 above the preferred one: an Akaike
    weight ratio above e^2 = 7.4, the point where Burnham & Anderson (Model Selection and
    Multimodel Inference, 2002, Sec. 2.6) say a model has "considerably less" support.  For
    one extra, useless parameter the chi2 drops by a chi2(1) variable, which exceeds
    4 + 2 = 6 (at least the penalty plus the threshold) with probability at most 1.4 %, so a
    decisive choice of a too-rich nested model is rare.  The same threshold decides
    ``transition``: the best transition model against the best smooth one.  Nested models
    (the offset power law is the paper's law with a flat lower branch) will often be within 4
    of each other; then the transition can be decisive while the choice of its form is not.

    Fits: for fixed nonlinear parameters (gamma_c, beta, b) every model is linear in the
    rest, solved in closed form on a grid (gamma_c: ``GAMMA_C_PER_INTERVAL`` = 16 per gap
    between distinct gamma values leaving >= 2 on each side, as in ``gamma_c_fit``; beta:
    41 log-spaced values in ``BETA_RANGE``), then refined by
    :func:`scipy.optimize.least_squares`.  The jump's fit depends only on which points lie
    below gamma_c, so every split is tried and gamma_c is reported at the middle of its gap.
    The paper's law is :func:`analysis.critical.gamma_c_fit` itself.

    Examples
    --------
    >>> g = np.linspace(0.56, 0.80, 13)
    >>> f = np.where(g < 0.645, 0.002, 0.002 + 0.4 * np.clip(g - 0.645, 0, None) ** 1.5)
    >>> cmp = compare_transition(g, f + 1e-4 * np.sin(40 * g), 1e-4, n_boot=0)
    >>> cmp.transition, cmp.model("line").delta_aicc > 100
    ('transition', True)
    """
    require(
        sigma is not None,
        "sigma (the standard errors of force [N]) is required: the "
        "information criteria weigh residuals by it",
    )
    g, f, s = _inputs(gamma, force, sigma)
    n = g.size
    w = 1.0 / s
    paper = gamma_c_fit(g, f, sigma=s, n_boot=n_boot, seed=seed)
    offset, off_ci = _offset_with_ci(g, f, w, n_boot, seed)
    params = {
        "line": _line(g, f, w),
        "exponential": _exponential(g, f, w),
        "jump": _jump(g, f, w),
        "offset_power_law": offset,
        "power_law": {
            "gamma_c": paper.gamma_c,
            "beta": paper.beta,
            "F_c": paper.F_c,
            "slope": paper.slope,
            "d": paper.d,
        },
    }
    fits = _rank(
        [
            (name, p, _K[name], float(np.sum(((_MODELS[name](p, g) - f) * w) ** 2)))
            for name, p in params.items()
        ],
        n,
    )
    best, second = fits[0], fits[1]
    t_delta = min(m.aicc for m in fits if m.name in NO_TRANSITION) - min(
        m.aicc for m in fits if m.name in TRANSITION
    )
    verdict = (
        "transition"
        if t_delta > DECISIVE_DELTA
        else "no transition"
        if t_delta < -DECISIVE_DELTA
        else "inconclusive"
    )
    criterion = (
        f"smallest AICc preferred; decisive if the runner-up is > {DECISIVE_DELTA:g} "
        "above it; transition if the best transition model beats the best smooth "
        f"one by > {DECISIVE_DELTA:g}"
    )
    return TransitionComparison(
        fits,
        best.name,
        second.name,
        second.delta_aicc,
        second.delta_aicc > DECISIVE_DELTA,
        float(t_delta),
        verdict,
        min(fits, key=lambda m: m.bic).name,
        paper,
        off_ci[0],
        off_ci[1],
        n,
        best.chi2 / max(n - best.k, 1),
        criterion,
    )


@dataclass(frozen=True)
class FloorTest:
    """The mean force below gamma_c against a noise floor ("close to zero", paper Sec. III.B).

    Attributes
    ----------
    gamma_c : float
        Packing fraction below which points were averaged [-].
    count : int
        Points with gamma < gamma_c [-].
    mean : float
        Mean <F> of those points [N].
    stderr : float
        Standard error of ``mean`` [N].
    floor : float
        The noise floor it is held against [N].
    close_to_zero : bool or None
        True if mean + 2 stderr <= floor, False if mean - 2 stderr > floor, None otherwise.
    verdict : str
        One line: the verdict, the numbers and the criterion.
    criterion : str
        The rule in words.
    """

    gamma_c: float
    count: int
    mean: float
    stderr: float
    floor: float
    close_to_zero: bool | None
    verdict: str
    criterion: str


def below_floor(
    gamma: ArrayLike,
    force: ArrayLike,
    gamma_c: float,
    floor: float,
    *,
    sigma: ArrayLike | None = None,
) -> FloorTest:
    """Test "the force is close to zero below gamma_c": the mean <F> there against a floor.

    Parameters
    ----------
    gamma : (n,) array_like
        Packing fractions [-].
    force : (n,) array_like
        Mean drag force at each [N].
    gamma_c : float
        Critical packing fraction [-], > 0; points with gamma < gamma_c are averaged.
    floor : float
        Noise floor [N], > 0: the force the measurement cannot tell from zero, e.g. the gauge
        and solver floor (the mean force of a run with no medium in front of the tracer) or
        the replica-to-replica spread at the loosest packing.
    sigma : float or (n,) array_like, optional
        Standard errors of ``force`` [N], > 0; the mean's error is sqrt(sum sigma^2) / m for
        the m points below gamma_c.  Omitted: their standard deviation / sqrt(m) (needs
        m >= 2).

    Returns
    -------
    FloorTest
        Count, mean [N] and its standard error [N], the verdict and the criterion.

    Notes
    -----
    "Close to zero" if mean + 2 SE <= floor (the mean is below the floor at ~97.5 % one-sided
    confidence), "not close to zero" if mean - 2 SE > floor, and inconclusive if the interval
    mean +- 2 SE contains the floor.  Zero itself is not the test: with long runs any
    nonzero mean is significant, while the paper's statement is that the force below
    gamma_c is as small as the measurement resolves ("close to zero, with a small amount of
    activity", Sec. III.B.1).

    Examples
    --------
    >>> g = np.array([0.56, 0.58, 0.60, 0.62, 0.70, 0.75])
    >>> test = below_floor(g, [1e-4, 2e-4, 1e-4, 2e-4, 0.05, 0.1], 0.645, 1e-3, sigma=1e-4)
    >>> test.count, test.close_to_zero
    (4, True)
    """
    g, f, s = _inputs(gamma, force, sigma, min_points=1)
    gamma_c, floor = positive(gamma_c, "gamma_c"), positive(floor, "floor", "[N]")
    low = g < gamma_c
    m = int(low.sum())
    require(
        m >= (1 if s is not None else 2),
        f"{m} point(s) below gamma_c = {gamma_c:g}; the "
        f"test needs {'1' if s is not None else '2 (or sigma)'}",
    )
    mean = float(f[low].mean())
    se = float(
        np.sqrt(np.sum(s[low] ** 2)) / m if s is not None else f[low].std(ddof=1) / np.sqrt(m)
    )
    hi, lo = mean + FLOOR_Z * se, mean - FLOOR_Z * se
    close = True if hi <= floor else False if lo > floor else None
    word = {True: "close to zero", False: "not close to zero", None: "inconclusive"}[close]
    criterion = "close to zero if mean + 2 SE <= floor; not if mean - 2 SE > floor"
    verdict = (
        f"{word}: mean <F> below gamma_c = {gamma_c:g} is {mean:.3g} +- {se:.2g} N "
        f"({m} points) against the floor {floor:.3g} N ({criterion})"
    )
    return FloorTest(gamma_c, m, mean, se, floor, close, verdict, criterion)


# --- models -----------------------------------------------------------------------------


def _p_line(p, g):
    return p["c0"] + p["c1"] * g


def _p_exp(p, g):
    return p["c"] + p["A"] * np.exp(p["b"] * (g - p["gamma_mid"]))


def _p_jump(p, g):
    lo = p["below_F"] + p["below_slope"] * (g - p["gamma_c"])
    hi = p["above_F"] + p["above_slope"] * (g - p["gamma_c"])
    return np.where(g < p["gamma_c"], lo, hi)


def _p_paper(p, g):
    x = g - p["gamma_c"]
    return p["F_c"] + p["slope"] * np.minimum(x, 0) + p["d"] * np.maximum(x, 0) ** p["beta"]


def _p_offset(p, g):
    return p["F0"] + p["d"] * np.maximum(g - p["gamma_c"], 0) ** p["beta"]


_MODELS = {
    "line": _p_line,
    "exponential": _p_exp,
    "jump": _p_jump,
    "power_law": _p_paper,
    "offset_power_law": _p_offset,
}
_K = {"line": 2, "exponential": 3, "jump": 5, "power_law": 5, "offset_power_law": 4}


# --- fits ---------------------------------------------------------------------------------


def _two(h, f, w2):
    """Weighted least squares of f on (1, h), vectorised over h's leading axes."""
    s0, s1, s11 = w2.sum(), h @ w2, (h * h) @ w2
    t0, t1 = f @ w2, (h * f) @ w2
    det = s0 * s11 - s1 * s1
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = (s0 * t1 - s1 * t0) / det
        c0 = (t0 - c1 * s1) / s0
        rss = (f * f) @ w2 - c0 * t0 - c1 * t1
    bad = ~np.isfinite(rss) | (np.abs(det) <= 1e-12 * np.abs(s0 * s11))
    return c0, c1, np.where(bad, np.inf, rss)


def _line(g, f, w):
    c0, c1, _ = _two(g, f, w * w)
    return {"c0": float(c0), "c1": float(c1)}


def _exponential(g, f, w):
    mid, span = 0.5 * (g.min() + g.max()), np.ptp(g)
    b = EXP_RATE_GRID / span
    c0, c1, rss = _two(np.exp(b[:, None] * (g - mid)), f, w * w)
    i = int(np.argmin(rss))
    res = least_squares(
        lambda p: (p[0] + p[1] * np.exp(p[2] * (g - mid)) - f) * w,
        [c0[i], c1[i], b[i]],
        x_scale="jac",
        bounds=([-np.inf, -np.inf, b.min()], [np.inf, np.inf, b.max()]),
    )
    return {
        "c": float(res.x[0]),
        "A": float(res.x[1]),
        "b": float(res.x[2]),
        "gamma_mid": float(mid),
    }


def _jump(g, f, w):
    u = np.unique(g)
    best = (np.inf, None)
    for j in range(2, u.size - 1):  # >= 2 distinct values on each side: a line each
        lo = g < u[j]
        a0, a1, r_lo = _two(g[lo], f[lo], w[lo] ** 2)
        b0, b1, r_hi = _two(g[~lo], f[~lo], w[~lo] ** 2)
        if r_lo + r_hi < best[0]:
            gc = 0.5 * (u[j - 1] + u[j])
            best = (
                r_lo + r_hi,
                {
                    "gamma_c": float(gc),
                    "below_F": float(a0 + a1 * gc),
                    "below_slope": float(a1),
                    "above_F": float(b0 + b1 * gc),
                    "above_slope": float(b1),
                },
            )
    return best[1]


def _offset_single(g, f, w):
    """Grid plus refinement of F0 + d max(g - gc, 0)^beta; returns (gc, beta, F0, d)."""
    u, gcs, betas = gamma_c_grid(g)
    h = np.maximum(g - gcs[:, None], 0)[:, None, :] ** betas[:, None]  # (C, B, n)
    c0, c1, rss = _two(h, f, w * w)
    i, j = np.unravel_index(np.argmin(rss), rss.shape)
    start = [gcs[i], betas[j], c0[i, j], c1[i, j]]
    res = least_squares(
        lambda p: (p[2] + p[3] * np.maximum(g - p[0], 0) ** p[1] - f) * w,
        start,
        bounds=([u[1], BETA_RANGE[0], -np.inf, -np.inf], [u[-2], BETA_RANGE[1], np.inf, np.inf]),
        x_scale="jac",
    )
    return res.x


def _offset_with_ci(g, f, w, n_boot, seed):
    gc, beta, f0, d = _offset_single(g, f, w)
    rng = np.random.default_rng(seed)  # the same resamples as gamma_c_fit's bootstrap
    boot = []
    for _ in range(n_boot):
        idx = rng.integers(0, g.size, g.size)
        if np.unique(g[idx]).size >= 6:
            boot.append(_offset_single(g[idx], f[idx], w[idx])[:2])
    boot = np.array(boot).reshape(-1, 2)
    ci = np.percentile(boot, [2.5, 97.5], axis=0) if boot.size else np.full((2, 2), np.nan)
    params = {"gamma_c": float(gc), "beta": float(beta), "F0": float(f0), "d": float(d)}
    return params, ((float(ci[0, 0]), float(ci[1, 0])), (float(ci[0, 1]), float(ci[1, 1])))


def _rank(rows, n):
    aicc = np.array([c + 2 * k + 2 * k * (k + 1) / (n - k - 1) for _, _, k, c in rows])
    delta = aicc - aicc.min()
    weight = np.exp(-delta / 2) / np.exp(-delta / 2).sum()
    fits = [
        ModelFit(name, p, k, c, float(a), float(c + k * np.log(n)), float(dl), float(wt))
        for (name, p, k, c), a, dl, wt in zip(rows, aicc, delta, weight, strict=True)
    ]
    return tuple(sorted(fits, key=lambda m: m.aicc))


def _inputs(gamma, force, sigma, min_points=7):
    g = samples(gamma, "gamma", min_size=min_points)
    f = samples(force, "force", min_size=min_points)
    require(g.size == f.size, f"gamma and force must have equal lengths, got {g.size} and {f.size}")
    if min_points >= 7:
        require(
            np.unique(g).size >= 6,
            f"gamma has {np.unique(g).size} distinct values, the transition models need at least 6",
        )
    if sigma is None:
        return g, f, None
    s = np.broadcast_to(np.asarray(sigma, dtype=float), g.shape).copy()
    require(bool(np.all(np.isfinite(s) & (s > 0))), "sigma must be finite and > 0 [N]")
    return g, f, s
